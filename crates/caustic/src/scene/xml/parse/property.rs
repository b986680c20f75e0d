//! Typed property elements (`<integer>`, `<float>`, `<boolean>`, `<string>`, `<rgb>`,
//! `<point>`, `<vector>`, `<spectrum>`, and `<transform>` through [`super::transform`]) and
//! spectrum plugins, read into [`Value`]s.

use super::super::tree::{Loc, Value};
use super::{no_children, Ctx, Parser};
use crate::math::{Color, Spectrum};
use crate::scene::SceneError;
use glam::Vec3;
use roxmltree::Node;
use std::collections::HashMap;

/// Splits "1, 2 3" into numbers.
pub(super) fn numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>().map_err(|_| format!("'{t}' is not a number")))
        .collect()
}

pub(super) fn finite(v: &[f64], what: &str) -> Result<(), String> {
    if v.iter().all(|x| x.is_finite() && (*x as f32).is_finite()) {
        Ok(())
    } else {
        Err(format!("{what} contains a NaN or infinite value"))
    }
}

impl Parser {
    /// `<spectrum filename="….spd">`: reads the file (a text file of `wavelength value` lines).
    fn spectrum_file(&mut self, ctx: &Ctx, name: &str) -> Result<Spectrum, String> {
        let path = self.resolve_file(ctx, name);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read spectrum file '{}': {e}", path.display()))?;
        let s = Spectrum::parse_spd(&text).map_err(|e| format!("spectrum file '{}': {e}", path.display()))?;
        if !self.includes.contains(&path) {
            self.includes.push(path);
        }
        Ok(s)
    }

    /// `<spectrum type="…" name="…">` (a spectrum plugin, which Mitsuba makes a texture): the
    /// ones Mitsuba 3's RGB variants can evaluate, `uniform` (`value`) and `srgb` (`color`),
    /// become constant colours; `blackbody`, `regular` and `irregular` only work in Mitsuba's
    /// spectral variants, which caustic (an RGB renderer) does not have.
    pub(super) fn spectrum_object(
        &mut self,
        ctx: &Ctx,
        parent: usize,
        node: Node,
        loc: &Loc,
    ) -> Result<(String, Value), SceneError> {
        let a = self.attrs(ctx, node, loc, &["name", "type"])?;
        let name = a.get("name").ok_or_else(|| loc.error("<spectrum type=...> needs a name attribute here"))?.clone();
        let ty = a.get("type").cloned().unwrap_or_default();
        let expected: &[(&str, &str)] = match ty.as_str() {
            "uniform" => &[("value", "float")],
            "srgb" => &[("color", "rgb")],
            "blackbody" | "regular" | "irregular" => {
                return Err(loc.error(format!(
                    "the '{ty}' spectrum is only evaluated by Mitsuba 3's spectral variants (its RGB variants \
                     refuse it when rendering) and caustic renders in RGB; give the spectrum as \
                     <spectrum name=\"{name}\" value=\"wavelength:value, ...\"/> instead"
                )))
            }
            other => {
                return Err(loc.error(format!(
                    "unknown spectrum type '{other}' (supported in RGB rendering: uniform, srgb; or give value=\"...\" or filename=\"...\" without a type)"
                )))
            }
        };
        let mut value = None;
        for child in node.children().filter(|c| c.is_element()) {
            let tag = child.tag_name().name();
            let cloc = self.loc(ctx, child, Self::describe(child));
            let (pname, v) = self.parse_property(ctx, parent, child, &cloc)?;
            match expected.iter().find(|(n, _)| *n == pname) {
                Some((_, t)) if *t == tag || (tag == "integer" && *t == "float") => value = Some(v),
                Some((n, t)) => {
                    return Err(
                        cloc.error(format!("parameter '{n}' of <spectrum type=\"{ty}\"> expects <{t}>, got <{tag}>"))
                    )
                }
                None => {
                    let names: Vec<&str> = expected.iter().map(|(n, _)| *n).collect();
                    return Err(cloc.error(format!(
                        "unknown parameter '{pname}' of <spectrum type=\"{ty}\"> (known parameters: {})",
                        names.join(", ")
                    )));
                }
            }
        }
        let c = match value {
            Some(Value::Float(f)) => Color::splat(f as f32),
            Some(Value::Integer(i)) => Color::splat(i as f32),
            Some(Value::Rgb(c)) => c,
            _ => {
                return Err(loc
                    .error(format!("<spectrum type=\"{ty}\"> needs a <{}> named '{}'", expected[0].1, expected[0].0)))
            }
        };
        Ok((name, Value::Rgb(c)))
    }

    /// Parses a property element into (name, value).
    pub(super) fn parse_property(
        &mut self,
        ctx: &Ctx,
        parent: usize,
        node: Node,
        loc: &Loc,
    ) -> Result<(String, Value), SceneError> {
        let tag = node.tag_name().name();
        let allowed: &[&str] = match tag {
            "point" | "vector" => &["name", "value", "x", "y", "z"],
            "spectrum" => &["name", "value", "filename"],
            "transform" => &["name"],
            _ => &["name", "value"],
        };
        let a = self.attrs(ctx, node, loc, allowed)?;
        let name = a.get("name").ok_or_else(|| loc.error(format!("<{tag}> needs a name attribute")))?.clone();
        let in_parent = self.parent_what(parent);
        let bad = |msg: String| loc.error(format!("{msg} (parameter '{name}' of {in_parent})"));
        if tag == "transform" {
            return Ok((name.clone(), Value::Transform(self.parse_transform(ctx, node, loc)?)));
        }
        no_children(node, loc)?;
        if tag == "spectrum" {
            let s = match (a.get("value"), a.get("filename")) {
                (Some(v), None) => Spectrum::parse(v),
                (None, Some(f)) => self.spectrum_file(ctx, f),
                _ => Err("<spectrum> needs either a value or a filename attribute (but not both)".to_string()),
            };
            return Ok((name.clone(), Value::Spectrum(s.map_err(bad)?)));
        }
        let value = |a: &HashMap<String, String>| -> Result<String, SceneError> {
            a.get("value").cloned().ok_or_else(|| loc.error(format!("<{tag} name=\"{name}\"> needs a value attribute")))
        };
        let v = match tag {
            "integer" => {
                let s = value(&a)?;
                Value::Integer(s.trim().parse::<i64>().map_err(|_| bad(format!("expected an integer, got '{s}'")))?)
            }
            "float" => {
                let s = value(&a)?;
                let f = s.trim().parse::<f64>().map_err(|_| bad(format!("expected a float, got '{s}'")))?;
                if !f.is_finite() || !(f as f32).is_finite() {
                    return Err(bad(format!("expected a finite float, got '{s}'")));
                }
                Value::Float(f)
            }
            "boolean" => {
                let s = value(&a)?;
                match s.trim().to_ascii_lowercase().as_str() {
                    "true" => Value::Boolean(true),
                    "false" => Value::Boolean(false),
                    _ => return Err(bad(format!("expected a boolean (true or false), got '{s}'"))),
                }
            }
            "string" => Value::String(value(&a)?),
            "rgb" => {
                let s = value(&a)?;
                let v = numbers(&s).map_err(|e| bad(format!("expected 1 or 3 numbers, got '{s}': {e}")))?;
                finite(&v, "the colour").map_err(bad)?;
                match v.as_slice() {
                    [g] => Value::Rgb(Color::splat(*g as f32)),
                    [r, g, b] => Value::Rgb(Color::new(*r as f32, *g as f32, *b as f32)),
                    _ => return Err(bad(format!("expected 1 or 3 numbers, got {}", v.len()))),
                }
            }
            _ => {
                // point / vector
                let v = if let Some(s) = a.get("value") {
                    if a.contains_key("x") || a.contains_key("y") || a.contains_key("z") {
                        return Err(bad("give either value=\"x, y, z\" or x/y/z attributes, not both".into()));
                    }
                    let v = numbers(s).map_err(|e| bad(format!("expected 3 numbers, got '{s}': {e}")))?;
                    match v.as_slice() {
                        [x, y, z] => [*x, *y, *z],
                        [x] => [*x; 3],
                        _ => return Err(bad(format!("expected 3 numbers, got {}", v.len()))),
                    }
                } else {
                    let mut v = [0.0; 3];
                    for (i, k) in ["x", "y", "z"].iter().enumerate() {
                        if let Some(s) = a.get(*k) {
                            v[i] = s
                                .trim()
                                .parse::<f64>()
                                .map_err(|_| bad(format!("expected a number for {k}, got '{s}'")))?;
                        }
                    }
                    v
                };
                finite(&v, "the vector").map_err(bad)?;
                let v = Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32);
                if tag == "point" {
                    Value::Point(v)
                } else {
                    Value::Vector(v)
                }
            }
        };
        Ok((name, v))
    }
}
