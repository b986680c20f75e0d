//! Format-neutral parameter sets: the named values one plugin (today: an integrator) is
//! built from, whatever wrote them — an XML element (`<integer name="max_depth" value="8"/>`),
//! the CLI (`-P max_depth=8`) or Python keywords (`max_depth=8`). Each value remembers where
//! it came from, so that every error names the file and line, the `-P` argument or the
//! keyword. As for the XML builder's own reader, every read marks a parameter as used and
//! [`ParamSet::finish`] reports whatever no parser read, listing the names it knows.
//!
//! Values are typed where the writer types them (XML, Python) and text where it does not
//! (`-P`): text is parsed when read, as the type the parser asks for.

use crate::scene::xml::Loc;
use crate::scene::SceneError;
use std::cell::{Cell, RefCell};

/// Where a parameter (or the set) was written.
#[derive(Clone, Debug)]
pub enum Origin {
    /// An XML element: file, line, element.
    Xml(Loc),
    /// Anything else, named as a user would find it (`-P alpha=2`, `keyword 'alpha'`).
    Other(String),
}

impl Origin {
    pub fn error(&self, message: impl Into<String>) -> SceneError {
        match self {
            Origin::Xml(loc) => loc.error(message),
            Origin::Other(what) => SceneError::Param { origin: what.clone(), message: message.into() },
        }
    }

    /// One line for a warning: `file:line: <element>: message` or `origin: message`.
    pub fn warning(&self, message: impl std::fmt::Display) -> String {
        match self {
            Origin::Xml(loc) => loc.warning(message),
            Origin::Other(what) => format!("{what}: {message}"),
        }
    }
}

/// A parameter's value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Int(i64),
    Float(f64),
    Bool(bool),
    Str(String),
    /// Untyped text (`-P name=value`), parsed as the type the reader asks for.
    Text(String),
    /// A value no parameter set reads (an XML `<rgb>`, `<transform>` or a nested object
    /// other than an integrator inside an `<integrator>`): the tag, for messages.
    Unsupported(String),
    /// A nested plugin (an `<integrator>` inside `moment` or `aov`), unbuilt; the parameter's
    /// name is Mitsuba's name of the child (its `name` attribute, else `_arg_N` counting the
    /// unnamed children), which names its output channels.
    Plugin(Box<PluginSpec>),
}

impl ParamValue {
    fn describe(&self) -> String {
        match self {
            ParamValue::Int(i) => format!("the integer {i}"),
            ParamValue::Float(f) => format!("the float {f}"),
            ParamValue::Bool(b) => format!("the boolean {b}"),
            ParamValue::Str(s) => format!("the string '{s}'"),
            ParamValue::Text(s) => format!("'{s}'"),
            ParamValue::Unsupported(tag) => tag.clone(),
            ParamValue::Plugin(spec) => format!("a nested <integrator type=\"{}\">", spec.ty),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub value: ParamValue,
    pub origin: Origin,
    used: Cell<bool>,
}

impl Param {
    pub fn new(name: impl Into<String>, value: ParamValue, origin: Origin) -> Param {
        Param { name: name.into(), value, origin, used: Cell::new(false) }
    }
}

/// The parameters of one plugin, with the plugin's own origin (for errors about the set).
#[derive(Clone, Debug)]
pub struct ParamSet {
    /// What the set builds, for messages: `<integrator type="sppm">`, `integrator 'sppm'`.
    pub what: String,
    pub origin: Origin,
    params: Vec<Param>,
    known: RefCell<Vec<&'static str>>,
}

impl ParamSet {
    pub fn new(what: impl Into<String>, origin: Origin) -> ParamSet {
        ParamSet { what: what.into(), origin, params: Vec::new(), known: RefCell::new(Vec::new()) }
    }

    /// Adds a parameter, replacing one of the same name (a later writer overrides: `-P` over
    /// the scene file).
    pub fn set(&mut self, p: Param) {
        self.params.retain(|q| q.name != p.name);
        self.params.push(p);
    }

    /// Adds a parameter; a second one of the same name is an error (as Mitsuba's loader).
    /// Unnamed entries (nested objects) are always added.
    pub fn push_unique(&mut self, p: Param) -> Result<(), SceneError> {
        if !p.name.is_empty() && self.params.iter().any(|q| q.name == p.name) {
            return Err(p.origin.error(format!("parameter '{}' of {} is given twice", p.name, self.what)));
        }
        self.params.push(p);
        Ok(())
    }

    /// The same parameters, none of them read yet (to build from a set again).
    pub fn fresh(&self) -> ParamSet {
        let params =
            self.params.iter().map(|p| Param::new(p.name.clone(), p.value.clone(), p.origin.clone())).collect();
        ParamSet { what: self.what.clone(), origin: self.origin.clone(), params, known: RefCell::new(Vec::new()) }
    }

    /// True when any parameter of these names is present (does not mark them as used).
    pub fn has_any(&self, names: &[&str]) -> bool {
        self.params.iter().any(|p| names.contains(&p.name.as_str()))
    }

    /// The set's own origin (errors about the plugin rather than one parameter).
    pub fn error(&self, message: impl Into<String>) -> SceneError {
        self.origin.error(message)
    }

    /// An error at parameter `name` when it is present, else at the set.
    pub fn error_at(&self, name: &str, message: impl Into<String>) -> SceneError {
        match self.params.iter().find(|p| p.name == name) {
            Some(p) => p.origin.error(message),
            None => self.origin.error(message),
        }
    }

    /// `<integrator type="sppm">`, for messages.
    pub fn what(&self) -> &str {
        &self.what
    }

    fn declare(&self, name: &'static str) {
        let mut k = self.known.borrow_mut();
        if !k.contains(&name) {
            k.push(name);
        }
    }

    /// The parameter called `name`, marked as used.
    pub fn get(&self, name: &'static str) -> Option<&Param> {
        self.declare(name);
        let p = self.params.iter().find(|p| p.name == name)?;
        p.used.set(true);
        Some(p)
    }

    /// True when the parameter is present (does not mark it as used).
    pub fn has(&self, name: &'static str) -> bool {
        self.declare(name);
        self.params.iter().any(|p| p.name == name)
    }

    fn type_error(&self, p: &Param, expected: &str) -> SceneError {
        p.origin.error(format!(
            "parameter '{}' of {} expects {expected}, got {}",
            p.name,
            self.what,
            p.value.describe()
        ))
    }

    pub fn float_opt(&self, name: &'static str) -> Result<Option<f32>, SceneError> {
        let Some(p) = self.get(name) else { return Ok(None) };
        let v = match &p.value {
            ParamValue::Float(f) => *f,
            ParamValue::Int(i) => *i as f64,
            ParamValue::Text(t) => t.trim().parse::<f64>().map_err(|_| self.type_error(p, "a float"))?,
            _ => return Err(self.type_error(p, "a float")),
        };
        let f = v as f32;
        if !f.is_finite() {
            return Err(p.origin.error(format!("parameter '{name}' of {} is {v}; expected a finite float", self.what)));
        }
        Ok(Some(f))
    }

    pub fn float(&self, name: &'static str, default: f32) -> Result<f32, SceneError> {
        Ok(self.float_opt(name)?.unwrap_or(default))
    }

    pub fn int_opt(&self, name: &'static str) -> Result<Option<i64>, SceneError> {
        let Some(p) = self.get(name) else { return Ok(None) };
        match &p.value {
            ParamValue::Int(i) => Ok(Some(*i)),
            ParamValue::Float(f) if f.fract() == 0.0 && f.abs() < 9e15 => Ok(Some(*f as i64)),
            ParamValue::Text(t) => t.trim().parse::<i64>().map(Some).map_err(|_| self.type_error(p, "an integer")),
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
            return Err(self.error_at(
                name,
                format!("parameter '{name}' of {} is {v}; expected a value in [{lo}, {hi}]", self.what),
            ));
        }
        Ok(v)
    }

    pub fn bool(&self, name: &'static str, default: bool) -> Result<bool, SceneError> {
        let Some(p) = self.get(name) else { return Ok(default) };
        match &p.value {
            ParamValue::Bool(b) => Ok(*b),
            ParamValue::Text(t) => match t.trim() {
                "true" => Ok(true),
                "false" => Ok(false),
                _ => Err(self.type_error(p, "a boolean (true or false)")),
            },
            _ => Err(self.type_error(p, "a boolean")),
        }
    }

    pub fn string(&self, name: &'static str, default: &'static str) -> Result<String, SceneError> {
        let Some(p) = self.get(name) else { return Ok(default.to_string()) };
        match &p.value {
            ParamValue::Str(s) | ParamValue::Text(s) => Ok(s.clone()),
            _ => Err(self.type_error(p, "a string")),
        }
    }

    /// A string parameter naming one of `options` (name, value): the value of the name given,
    /// `default` when absent; any other name is an error that names the parameter and lists
    /// the options, one wording for every such parameter.
    pub fn choice<T: Copy>(&self, name: &'static str, default: T, options: &[(&str, T)]) -> Result<T, SceneError> {
        if !self.has(name) {
            return Ok(default);
        }
        let given = self.string(name, "")?;
        if let Some((_, v)) = options.iter().find(|(n, _)| *n == given) {
            return Ok(*v);
        }
        let names: Vec<String> = options.iter().map(|(n, _)| format!("'{n}'")).collect();
        let expected = match names.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => "nothing".into(),
        };
        Err(self.error_at(name, format!("parameter '{name}' of {} is '{given}'; expected {expected}", self.what)))
    }

    /// The nested plugins, in the order written, with their names, marked as used.
    pub fn plugins(&self) -> Vec<(String, &PluginSpec)> {
        self.params
            .iter()
            .filter_map(|p| match &p.value {
                ParamValue::Plugin(spec) => {
                    p.used.set(true);
                    Some((p.name.clone(), &**spec))
                }
                _ => None,
            })
            .collect()
    }

    /// Reports the first parameter nobody read.
    pub fn finish(&self) -> Result<(), SceneError> {
        if let Some(p) = self.params.iter().find(|p| !p.used.get()) {
            let known = self.known.borrow();
            let list = if known.is_empty() {
                "it takes no parameters".to_string()
            } else {
                format!("known parameters: {}", known.join(", "))
            };
            return Err(match &p.value {
                ParamValue::Unsupported(tag) if p.name.is_empty() => {
                    p.origin.error(format!("unexpected nested {tag} in {} ({list})", self.what))
                }
                ParamValue::Plugin(spec) => p.origin.error(format!(
                    "unexpected nested <integrator type=\"{}\"> in {} (only moment and aov nest integrators)",
                    spec.ty, self.what
                )),
                _ => p.origin.error(format!("unknown parameter '{}' of {} ({list})", p.name, self.what)),
            });
        }
        Ok(())
    }
}

/// A plugin to build: its type (`sppm`) and parameters.
#[derive(Clone, Debug)]
pub struct PluginSpec {
    pub ty: String,
    pub params: ParamSet,
}

impl PartialEq for PluginSpec {
    /// Same type and the same named values (origins aside).
    fn eq(&self, o: &PluginSpec) -> bool {
        self.ty == o.ty
            && self.params.params.len() == o.params.params.len()
            && self.params.params.iter().zip(&o.params.params).all(|(a, b)| a.name == b.name && a.value == b.value)
    }
}
