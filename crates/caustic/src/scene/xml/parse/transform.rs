//! `<transform>` elements: `translate`, `scale`, `rotate`, `matrix` and `lookat` operations,
//! each applied after the previous ones (as in Mitsuba).

use super::super::tree::Loc;
use super::property::{finite, numbers};
use super::{no_children, Ctx, Parser};
use crate::math::{Frame, Transform};
use crate::scene::SceneError;
use glam::{Mat4, Vec3};
use roxmltree::Node;
use std::collections::HashMap;

impl Parser {
    pub(super) fn parse_transform(&mut self, ctx: &Ctx, node: Node, loc: &Loc) -> Result<Transform, SceneError> {
        let mut m = Transform::IDENTITY;
        for child in node.children() {
            if child.is_text() && child.text().is_some_and(|t| !t.trim().is_empty()) {
                return Err(loc.error("unexpected text inside <transform>"));
            }
            if !child.is_element() {
                continue;
            }
            let op_tag = child.tag_name().name();
            let op_loc = self.loc(ctx, child, op_tag.to_string());
            let bad = |msg: String| op_loc.error(format!("{msg} (in <{}>)", loc.element));
            no_children(child, &op_loc)?;
            let op = match op_tag {
                "translate" => {
                    let a = self.attrs(ctx, child, &op_loc, &["value", "x", "y", "z"])?;
                    Transform::translate(vec3_attrs(&a, 0.0, false).map_err(bad)?)
                }
                "scale" => {
                    let a = self.attrs(ctx, child, &op_loc, &["value", "x", "y", "z"])?;
                    let v = vec3_attrs(&a, 1.0, true).map_err(bad)?;
                    Transform::scale(v).ok_or_else(|| bad(format!("scale ({}, {}, {}) gives a singular transform", v.x, v.y, v.z)))?
                }
                "rotate" => {
                    let a = self.attrs(ctx, child, &op_loc, &["value", "x", "y", "z", "angle"])?;
                    let angle_s = a.get("angle").ok_or_else(|| bad("<rotate> needs an angle attribute (degrees)".into()))?;
                    let angle = angle_s.trim().parse::<f64>().map_err(|_| bad(format!("expected a float angle, got '{angle_s}'")))?;
                    finite(&[angle], "the angle").map_err(bad)?;
                    let mut b = a.clone();
                    b.remove("angle");
                    let axis = vec3_attrs(&b, 0.0, false).map_err(bad)?;
                    Transform::rotate(axis, angle as f32).ok_or_else(|| bad("the rotation axis is zero".into()))?
                }
                "matrix" => {
                    let a = self.attrs(ctx, child, &op_loc, &["value"])?;
                    let s = a.get("value").ok_or_else(|| bad("<matrix> needs a value attribute".into()))?;
                    let v = numbers(s).map_err(|e| bad(format!("expected 16 or 9 numbers: {e}")))?;
                    finite(&v, "the matrix").map_err(bad)?;
                    let f: Vec<f32> = v.iter().map(|&x| x as f32).collect();
                    // Row-major in the file; glam is column-major.
                    let mat = match f.len() {
                        16 => Mat4::from_cols_array(&[
                            f[0], f[4], f[8], f[12], f[1], f[5], f[9], f[13], f[2], f[6], f[10], f[14], f[3], f[7], f[11], f[15],
                        ]),
                        9 => Mat4::from_cols_array(&[
                            f[0], f[3], f[6], 0.0, f[1], f[4], f[7], 0.0, f[2], f[5], f[8], 0.0, 0.0, 0.0, 0.0, 1.0,
                        ]),
                        n => return Err(bad(format!("expected 16 or 9 numbers, got {n}"))),
                    };
                    Transform::from_matrix(mat).ok_or_else(|| bad("the matrix is singular".into()))?
                }
                "lookat" => {
                    let a = self.attrs(ctx, child, &op_loc, &["origin", "target", "up"])?;
                    let get = |k: &str| -> Result<Option<Vec3>, SceneError> {
                        let Some(s) = a.get(k) else { return Ok(None) };
                        let v = numbers(s).map_err(|e| bad(format!("{k}: expected 3 numbers: {e}")))?;
                        finite(&v, k).map_err(bad)?;
                        match v.as_slice() {
                            [x, y, z] => Ok(Some(Vec3::new(*x as f32, *y as f32, *z as f32))),
                            _ => Err(bad(format!("{k}: expected 3 numbers, got {}", v.len()))),
                        }
                    };
                    let origin = get("origin")?.ok_or_else(|| bad("<lookat> needs origin".into()))?;
                    let target = get("target")?.ok_or_else(|| bad("<lookat> needs target".into()))?;
                    let dir = target - origin;
                    if dir.length() == 0.0 {
                        return Err(bad("origin and target coincide".into()));
                    }
                    // Without `up`, any vector perpendicular to the view direction (as Mitsuba).
                    let up = get("up")?.unwrap_or_else(|| Frame::from_normal(dir.normalize()).s);
                    Transform::look_at(origin, target, up).ok_or_else(|| bad("up is parallel to the view direction".into()))?
                }
                _ => {
                    return Err(op_loc.error(format!(
                        "unknown transform operation <{op_tag}> in <{}>; expected translate, rotate, scale, matrix or lookat",
                        loc.element
                    )))
                }
            };
            // Mitsuba: each new operation is applied after the previous ones.
            m = op.after(&m);
        }
        if !m.m.is_finite() || !m.inv.is_finite() {
            return Err(loc.error("the transform is singular or not finite"));
        }
        Ok(m)
    }
}

/// `value="x, y, z"` (or a single number when `allow_single`) or x/y/z attributes.
fn vec3_attrs(a: &HashMap<String, String>, default: f64, allow_single: bool) -> Result<Vec3, String> {
    let v = if let Some(s) = a.get("value") {
        if a.contains_key("x") || a.contains_key("y") || a.contains_key("z") {
            return Err("give either value or x/y/z, not both".into());
        }
        let v = numbers(s)?;
        match v.as_slice() {
            [x, y, z] => [*x, *y, *z],
            [x] if allow_single => [*x; 3],
            _ => {
                return Err(format!(
                    "expected {} numbers in value, got {}",
                    if allow_single { "1 or 3" } else { "3" },
                    v.len()
                ))
            }
        }
    } else {
        let mut v = [default; 3];
        for (i, k) in ["x", "y", "z"].iter().enumerate() {
            if let Some(s) = a.get(*k) {
                v[i] = s.trim().parse::<f64>().map_err(|_| format!("expected a number for {k}, got '{s}'"))?;
            }
        }
        v
    };
    finite(&v, "the vector")?;
    Ok(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32))
}
