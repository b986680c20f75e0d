//! The untyped scene tree (phase one of loading, as pbrt-v4's parser entities): objects with
//! a plugin kind and type, named properties and nested objects, each remembering its file,
//! line and element. [`Params`] reads an object's properties for the typed build phase and
//! reports every property that no builder read.

use crate::math::{Color, Spectrum, SpectrumRole, Transform};
use crate::scene::SceneError;
use glam::Vec3;
use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where something was written: file, line and a rendering of the element
/// (`shape type="sphere" id="ball"`, shown as `<shape type="sphere" id="ball">`).
#[derive(Clone, Debug)]
pub struct Loc {
    pub file: Arc<PathBuf>,
    /// Directory used to resolve relative file names written in this file.
    pub dir: Arc<PathBuf>,
    pub line: u32,
    pub element: String,
}

impl Loc {
    pub fn error(&self, message: impl Into<String>) -> SceneError {
        SceneError::At {
            file: (*self.file).clone(),
            line: self.line,
            element: self.element.clone(),
            message: message.into(),
        }
    }

    /// `file:line: <element>: message`, the form used for warnings.
    pub fn warning(&self, message: impl std::fmt::Display) -> String {
        format!("{}:{}: <{}>: {}", self.file.display(), self.line, self.element, message)
    }

    /// Resolves a file name written in this file: relative to the directory of the file it
    /// appears in, then to each of `search_dirs` in order (the scene's `<path>` folders, then
    /// the main scene's directory); a name found nowhere resolves against this file's
    /// directory (the error then names that path).
    pub fn resolve(&self, name: &str, search_dirs: &[PathBuf]) -> PathBuf {
        let p = Path::new(name);
        if p.is_absolute() {
            return p.to_path_buf();
        }
        let local = self.dir.join(p);
        if local.exists() {
            return local;
        }
        search_dirs.iter().map(|d| d.join(p)).find(|c| c.exists()).unwrap_or(local)
    }
}

/// Plugin kinds (the element name of an object).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    Scene,
    Shape,
    Bsdf,
    Texture,
    Emitter,
    Sensor,
    Film,
    Sampler,
    Rfilter,
    Integrator,
    Volume,
    Medium,
    Phase,
}

impl Kind {
    pub fn from_tag(tag: &str) -> Option<Kind> {
        Some(match tag {
            "scene" => Kind::Scene,
            "shape" => Kind::Shape,
            "bsdf" => Kind::Bsdf,
            "texture" => Kind::Texture,
            "emitter" => Kind::Emitter,
            "sensor" => Kind::Sensor,
            "film" => Kind::Film,
            "sampler" => Kind::Sampler,
            "rfilter" => Kind::Rfilter,
            "integrator" => Kind::Integrator,
            "volume" => Kind::Volume,
            "medium" => Kind::Medium,
            "phase" => Kind::Phase,
            _ => return None,
        })
    }

    pub fn tag(self) -> &'static str {
        match self {
            Kind::Scene => "scene",
            Kind::Shape => "shape",
            Kind::Bsdf => "bsdf",
            Kind::Texture => "texture",
            Kind::Emitter => "emitter",
            Kind::Sensor => "sensor",
            Kind::Film => "film",
            Kind::Sampler => "sampler",
            Kind::Rfilter => "rfilter",
            Kind::Integrator => "integrator",
            Kind::Volume => "volume",
            Kind::Medium => "medium",
            Kind::Phase => "phase",
        }
    }
}

/// A typed property value.
#[derive(Clone, Debug)]
pub enum Value {
    Integer(i64),
    Float(f64),
    Boolean(bool),
    String(String),
    Rgb(Color),
    /// A `<spectrum>` as written; reduced to RGB by whoever reads it ([`Value::color`]), as
    /// Mitsuba's RGB variants reduce it when a plugin asks for a texture.
    Spectrum(Spectrum),
    Point(Vec3),
    Vector(Vec3),
    Transform(Transform),
    /// A nested object or a `<ref>` (an index into [`Tree::objects`] once resolved).
    Object(usize),
}

impl Value {
    /// The colour of a number, `<rgb>` or `<spectrum>` read as `role` (None for other values).
    /// Numbers and `<rgb>` are taken as written whatever the role (Mitsuba's `srgb` plugin in
    /// RGB variants); a spectrum is converted by [`Spectrum::to_rgb`].
    pub fn color(&self, role: SpectrumRole) -> Option<Color> {
        Some(match self {
            Value::Float(f) => Color::splat(*f as f32),
            Value::Integer(i) => Color::splat(*i as f32),
            Value::Rgb(c) => *c,
            Value::Spectrum(s) => s.to_rgb(role),
            _ => return None,
        })
    }

    /// The element that writes this kind of value, for messages.
    pub fn tag(&self, tree: &Tree) -> String {
        match self {
            Value::Integer(_) => "<integer>".into(),
            Value::Float(_) => "<float>".into(),
            Value::Boolean(_) => "<boolean>".into(),
            Value::String(_) => "<string>".into(),
            Value::Rgb(_) => "<rgb>".into(),
            Value::Spectrum(_) => "<spectrum>".into(),
            Value::Point(_) => "<point>".into(),
            Value::Vector(_) => "<vector>".into(),
            Value::Transform(_) => "<transform>".into(),
            Value::Object(o) => format!("<{}>", tree.objects[*o].kind.tag()),
        }
    }
}

/// A property: a named value, or a nested object (named or not).
#[derive(Debug)]
pub struct Prop {
    pub name: Option<String>,
    pub value: Value,
    pub loc: Loc,
    pub used: Cell<bool>,
}

#[derive(Debug)]
pub struct Object {
    pub kind: Kind,
    pub ty: String,
    pub id: Option<String>,
    pub loc: Loc,
    pub props: Vec<Prop>,
}

/// The parsed scene: an arena of objects; object 0 is the root `<scene>`.
#[derive(Debug, Default)]
pub struct Tree {
    pub objects: Vec<Object>,
    pub ids: HashMap<String, usize>,
    /// `<path value="…">` folders, the last one given first (Mitsuba prepends them).
    pub search_paths: Vec<PathBuf>,
}

impl Tree {
    pub fn root(&self) -> &Object {
        &self.objects[0]
    }
}

/// Reads the properties of one object during the typed build phase. Every read marks the
/// property as used; [`Params::finish`] reports whatever was left unread (Mitsuba's
/// "unreferenced property" check), listing the parameters the plugin knows.
pub struct Params<'t> {
    pub tree: &'t Tree,
    pub index: usize,
    known: RefCell<Vec<&'static str>>,
}

impl<'t> Params<'t> {
    pub fn new(tree: &'t Tree, index: usize) -> Params<'t> {
        Params { tree, index, known: RefCell::new(Vec::new()) }
    }

    pub fn object(&self) -> &'t Object {
        &self.tree.objects[self.index]
    }

    pub fn loc(&self) -> &'t Loc {
        &self.object().loc
    }

    /// `<shape type="sphere">`, for messages.
    pub fn what(&self) -> String {
        format!("<{}>", self.object().loc.element)
    }

    /// Declares that the plugin knows `name` (for the list in the unused-parameter error).
    pub fn declare(&self, name: &'static str) {
        let mut k = self.known.borrow_mut();
        if !k.contains(&name) {
            k.push(name);
        }
    }

    /// The property called `name` (marked as used).
    pub fn get(&self, name: &'static str) -> Option<&'t Prop> {
        self.declare(name);
        let p = self.object().props.iter().find(|p| p.name.as_deref() == Some(name))?;
        p.used.set(true);
        Some(p)
    }

    /// True when the property is present (does not mark it as used).
    pub fn has(&self, name: &'static str) -> bool {
        self.declare(name);
        self.object().props.iter().any(|p| p.name.as_deref() == Some(name))
    }

    pub fn type_error(&self, p: &Prop, expected: &str) -> SceneError {
        p.loc.error(format!(
            "parameter '{}' of {} expects {expected}, got {}",
            p.name.as_deref().unwrap_or("?"),
            self.what(),
            p.value.tag(self.tree)
        ))
    }

    pub fn float_opt(&self, name: &'static str) -> Result<Option<f32>, SceneError> {
        let Some(p) = self.get(name) else { return Ok(None) };
        let v = match p.value {
            Value::Float(f) => f,
            Value::Integer(i) => i as f64,
            _ => return Err(self.type_error(p, "a float")),
        };
        let f = v as f32;
        if !f.is_finite() {
            return Err(p.loc.error(format!("parameter '{name}' of {} is {v}; expected a finite float", self.what())));
        }
        Ok(Some(f))
    }

    pub fn float(&self, name: &'static str, default: f32) -> Result<f32, SceneError> {
        Ok(self.float_opt(name)?.unwrap_or(default))
    }

    pub fn int_opt(&self, name: &'static str) -> Result<Option<i64>, SceneError> {
        let Some(p) = self.get(name) else { return Ok(None) };
        match p.value {
            Value::Integer(i) => Ok(Some(i)),
            Value::Float(f) if f.fract() == 0.0 && f.abs() < 9e15 => Ok(Some(f as i64)),
            _ => Err(self.type_error(p, "an integer")),
        }
    }

    pub fn int(&self, name: &'static str, default: i64) -> Result<i64, SceneError> {
        Ok(self.int_opt(name)?.unwrap_or(default))
    }

    /// An integer in `[lo, hi]`.
    pub fn int_in(&self, name: &'static str, default: i64, lo: i64, hi: i64) -> Result<i64, SceneError> {
        let v = self.int(name, default)?;
        if v < lo || v > hi {
            let p = self.get(name).map(|p| &p.loc).unwrap_or(self.loc());
            return Err(
                p.error(format!("parameter '{name}' of {} is {v}; expected a value in [{lo}, {hi}]", self.what()))
            );
        }
        Ok(v)
    }

    pub fn bool(&self, name: &'static str, default: bool) -> Result<bool, SceneError> {
        let Some(p) = self.get(name) else { return Ok(default) };
        match p.value {
            Value::Boolean(b) => Ok(b),
            _ => Err(self.type_error(p, "a boolean")),
        }
    }

    pub fn string_opt(&self, name: &'static str) -> Result<Option<(&'t str, &'t Loc)>, SceneError> {
        let Some(p) = self.get(name) else { return Ok(None) };
        match &p.value {
            Value::String(s) => Ok(Some((s.as_str(), &p.loc))),
            _ => Err(self.type_error(p, "a string")),
        }
    }

    pub fn string(&self, name: &'static str, default: &'t str) -> Result<&'t str, SceneError> {
        Ok(self.string_opt(name)?.map(|(s, _)| s).unwrap_or(default))
    }

    /// A required string (e.g. `filename`).
    pub fn string_required(&self, name: &'static str) -> Result<(&'t str, &'t Loc), SceneError> {
        self.string_opt(name)?
            .ok_or_else(|| self.loc().error(format!("{} needs a <string name=\"{name}\"> parameter", self.what())))
    }

    /// A colour: `<rgb>`, `<spectrum>`, `<float>` or `<integer>`, finite and ≥ 0, with a
    /// spectrum reduced to RGB for `role`: a reflectance is [`SpectrumRole::Reflectance`], emitted quantities (`radiance`,
    /// `intensity`, `irradiance`) are [`SpectrumRole::Emission`], physical constants such as
    /// a conductor's `eta` and `k` are [`SpectrumRole::Unbounded`].
    pub fn color_as_opt(&self, name: &'static str, role: SpectrumRole) -> Result<Option<Color>, SceneError> {
        let Some(p) = self.get(name) else { return Ok(None) };
        let c = match p.value.color(role) {
            Some(c) => c,
            None if matches!(p.value, Value::Object(_)) => {
                return Err(
                    self.type_error(p, "a colour (<rgb>, <spectrum> or <float>; textures are not supported here)")
                )
            }
            None => return Err(self.type_error(p, "a colour (<rgb>, <spectrum> or <float>)")),
        };
        self.check_color(p, c)?;
        Ok(Some(c))
    }

    /// An emitted quantity (`radiance`, `intensity`, `irradiance`): Mitsuba's
    /// `get_emissive_texture` for a constant.
    pub fn emission(&self, name: &'static str, default: Color) -> Result<Color, SceneError> {
        Ok(self.color_as_opt(name, SpectrumRole::Emission)?.unwrap_or(default))
    }

    /// A physical quantity that may exceed 1 (Mitsuba's `get_unbounded_texture` for a constant).
    pub fn unbounded_color(&self, name: &'static str, default: Color) -> Result<Color, SceneError> {
        Ok(self.color_as_opt(name, SpectrumRole::Unbounded)?.unwrap_or(default))
    }

    pub fn check_color(&self, p: &Prop, c: Color) -> Result<(), SceneError> {
        if !c.is_valid() {
            return Err(p.loc.error(format!(
                "parameter '{}' of {} is ({}, {}, {}); expected finite non-negative values",
                p.name.as_deref().unwrap_or("?"),
                self.what(),
                c.r,
                c.g,
                c.b
            )));
        }
        Ok(())
    }

    /// A `<point>` or `<vector>` (either is accepted).
    pub fn vec3_opt(&self, name: &'static str) -> Result<Option<Vec3>, SceneError> {
        let Some(p) = self.get(name) else { return Ok(None) };
        match p.value {
            Value::Point(v) | Value::Vector(v) => Ok(Some(v)),
            _ => Err(self.type_error(p, "a <point> or <vector>")),
        }
    }

    /// A `<transform>` (identity when absent).
    pub fn transform_opt(&self, name: &'static str) -> Result<Option<Transform>, SceneError> {
        let Some(p) = self.get(name) else { return Ok(None) };
        match p.value {
            Value::Transform(t) => Ok(Some(t)),
            _ => Err(self.type_error(p, "a <transform>")),
        }
    }

    pub fn transform(&self, name: &'static str) -> Result<Transform, SceneError> {
        Ok(self.transform_opt(name)?.unwrap_or(Transform::IDENTITY))
    }

    /// Nested objects of `kind` (named or unnamed, inline or `<ref>`), marked as used.
    pub fn nested(&self, kind: Kind) -> Vec<(usize, &'t Prop)> {
        self.object()
            .props
            .iter()
            .filter_map(|p| match p.value {
                Value::Object(o) if self.tree.objects[o].kind == kind => {
                    p.used.set(true);
                    Some((o, p))
                }
                _ => None,
            })
            .collect()
    }

    /// At most one nested object of `kind`.
    pub fn nested_one(&self, kind: Kind) -> Result<Option<(usize, &'t Prop)>, SceneError> {
        let v = self.nested(kind);
        if v.len() > 1 {
            return Err(v[1].1.loc.error(format!("{} takes at most one nested <{}>", self.what(), kind.tag())));
        }
        Ok(v.into_iter().next())
    }

    /// Reports the first property nobody read.
    pub fn finish(&self) -> Result<(), SceneError> {
        for p in &self.object().props {
            if p.used.get() {
                continue;
            }
            let known = self.known.borrow();
            let list = if known.is_empty() {
                "it takes no parameters".to_string()
            } else {
                format!("known parameters: {}", known.join(", "))
            };
            return Err(match (&p.name, &p.value) {
                (Some(n), _) => p.loc.error(format!("unknown parameter '{n}' of {} ({list})", self.what())),
                (None, Value::Object(o)) => p.loc.error(format!(
                    "unexpected nested <{}> in {} ({list})",
                    self.tree.objects[*o].kind.tag(),
                    self.what()
                )),
                (None, _) => p.loc.error(format!("unexpected element in {}", self.what())),
            });
        }
        Ok(())
    }
}
