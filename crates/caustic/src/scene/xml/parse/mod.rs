//! Phase one: XML text → [`Tree`]. Handles `<default>` and `$name` substitution (overrides
//! from the command line win), `<include>` (relative to the including file, with cycle
//! detection), `<ref>`, `<alias>`, `id=` on any object, typed property elements and
//! `<transform>` operations (each new operation is left-multiplied, as in Mitsuba).
//!
//! This file walks the document (objects, includes, `<default>`s, `<ref>`/`<alias>`
//! resolution); typed property elements and spectra are read in [`property`], `<transform>`
//! operations in [`transform`].

mod property;
mod transform;

use super::tree::{Kind, Loc, Object, Prop, Tree, Value};
use crate::scene::SceneError;
use roxmltree::{Document, Node};
use std::cell::Cell;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Result of phase one.
pub struct Parsed {
    pub tree: Tree,
    pub warnings: Vec<String>,
    /// Included files, in reading order.
    pub includes: Vec<PathBuf>,
}

struct Ctx<'d, 'i> {
    doc: &'d Document<'i>,
    file: Arc<PathBuf>,
    dir: Arc<PathBuf>,
}

struct RefFixup {
    object: usize,
    prop: usize,
    id: String,
    loc: Loc,
}

struct Parser {
    tree: Tree,
    /// `$name` values: command-line overrides first, then `<default>`s as they appear.
    params: HashMap<String, String>,
    overrides: Vec<String>,
    declared_defaults: HashSet<String>,
    substituted: HashSet<String>,
    /// Files being parsed, outermost first (for include cycles).
    include_stack: Vec<PathBuf>,
    includes: Vec<PathBuf>,
    fixups: Vec<RefFixup>,
    aliases: Vec<(String, String, Loc)>,
    warnings: Vec<String>,
    /// Current object nesting depth (bounded, so that hostile input cannot exhaust the stack).
    depth: usize,
    /// The main scene file's directory: searched for includes after the including file's
    /// directory and the `<path>` folders (Mitsuba resolves includes against the scene's
    /// folder, so an included file may name a sibling relative to the main file).
    main_dir: PathBuf,
}

/// Deepest accepted nesting of objects.
const MAX_DEPTH: usize = 64;
/// Longest accepted attribute value after `$name` substitution.
const MAX_VALUE_LEN: usize = 1 << 20;

/// Parses a scene document. `file` names it in messages, `dir` resolves relative paths.
pub fn parse(text: &str, file: &Path, dir: &Path, defaults: &[(String, String)]) -> Result<Parsed, SceneError> {
    let mut p = Parser {
        tree: Tree::default(),
        params: HashMap::new(),
        overrides: Vec::new(),
        declared_defaults: HashSet::new(),
        substituted: HashSet::new(),
        include_stack: vec![std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf())],
        includes: Vec::new(),
        fixups: Vec::new(),
        aliases: Vec::new(),
        warnings: Vec::new(),
        depth: 0,
        main_dir: dir.to_path_buf(),
    };
    for (k, v) in defaults {
        p.params.insert(k.clone(), v.clone());
        p.overrides.push(k.clone());
    }
    p.parse_document(text, Arc::new(file.to_path_buf()), Arc::new(dir.to_path_buf()), None)?;
    p.resolve()?;
    for name in &p.overrides {
        if !p.declared_defaults.contains(name) && !p.substituted.contains(name) {
            p.warnings.push(format!(
                "{}: parameter override '{name}' is not used: the scene has no <default name=\"{name}\"> and never writes ${name}",
                file.display()
            ));
        }
    }
    Ok(Parsed { tree: p.tree, warnings: p.warnings, includes: p.includes })
}

impl Parser {
    fn parse_document(
        &mut self,
        text: &str,
        file: Arc<PathBuf>,
        dir: Arc<PathBuf>,
        parent: Option<usize>,
    ) -> Result<(), SceneError> {
        let doc = Document::parse(text).map_err(|e| {
            let pos = e.pos();
            SceneError::File {
                file: (*file).clone(),
                message: format!("malformed XML (line {}, column {}): {e}", pos.row, pos.col),
            }
        })?;
        let ctx = Ctx { doc: &doc, file, dir };
        let root = doc.root_element();
        let loc = self.loc(&ctx, root, root.tag_name().name().to_string());
        if root.tag_name().name() != "scene" {
            return match parent {
                // An included file may hold a single object instead of a scene.
                Some(parent) if Kind::from_tag(root.tag_name().name()).is_some() => {
                    self.parse_child(&ctx, parent, root)
                }
                _ => Err(loc.error("the root element must be <scene version=\"3.x.y\">")),
            };
        }
        let attrs = self.attrs(&ctx, root, &loc, &["version"])?;
        self.check_version(attrs.get("version").map(String::as_str), &loc)?;
        let index = match parent {
            Some(p) => p,
            None => {
                self.tree.objects.push(Object {
                    kind: Kind::Scene,
                    ty: String::new(),
                    id: None,
                    loc,
                    props: Vec::new(),
                });
                0
            }
        };
        self.parse_children(&ctx, index, root)
    }

    fn check_version(&mut self, version: Option<&str>, loc: &Loc) -> Result<(), SceneError> {
        let Some(v) = version else {
            return Err(loc.error("missing version attribute; expected <scene version=\"3.0.0\">"));
        };
        let major = v.split('.').next().and_then(|m| m.trim().parse::<u32>().ok());
        match major {
            Some(3) => Ok(()),
            Some(2) => {
                self.warnings.push(loc.warning(format!("scene version {v} (Mitsuba 2): loading it with Mitsuba 3 semantics")));
                Ok(())
            }
            Some(0) | Some(1) => Err(loc.error(format!(
                "scene version {v}: Mitsuba 0.6-style scenes (camelCase names) are not supported; convert the scene to version 3 (snake_case names)"
            ))),
            _ => Err(loc.error(format!("unsupported scene version '{v}'; expected 3.x.y"))),
        }
    }

    fn line(&self, ctx: &Ctx, node: Node) -> u32 {
        ctx.doc.text_pos_at(node.range().start).row
    }

    fn loc(&self, ctx: &Ctx, node: Node, element: String) -> Loc {
        Loc { file: ctx.file.clone(), dir: ctx.dir.clone(), line: self.line(ctx, node), element }
    }

    /// The element as written, with its identifying attributes (before substitution).
    fn describe(node: Node) -> String {
        let mut s = node.tag_name().name().to_string();
        for key in ["name", "type", "id"] {
            if let Some(v) = node.attribute(key) {
                s.push_str(&format!(" {key}=\"{v}\""));
            }
        }
        s
    }

    /// Substitutes `$name` parameters in an attribute value.
    fn substitute(&mut self, value: &str, loc: &Loc) -> Result<String, SceneError> {
        if !value.contains('$') {
            return Ok(value.to_string());
        }
        let mut out = String::with_capacity(value.len());
        let mut rest = value;
        while let Some(i) = rest.find('$') {
            out.push_str(&rest[..i]);
            let after = &rest[i + 1..];
            let n = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
            if n == 0 {
                out.push('$');
                rest = after;
                continue;
            }
            let name = &after[..n];
            match self.params.get(name) {
                Some(v) => out.push_str(v),
                None => {
                    return Err(loc.error(format!(
                        "undefined parameter '${name}': declare it with <default name=\"{name}\" value=\"...\"/> or set it with -D {name}=..."
                    )))
                }
            }
            if out.len() > MAX_VALUE_LEN {
                return Err(
                    loc.error(format!("the value is longer than {MAX_VALUE_LEN} bytes after substituting ${name}"))
                );
            }
            self.substituted.insert(name.to_string());
            rest = &after[n..];
        }
        out.push_str(rest);
        Ok(out)
    }

    /// The element's attributes after substitution; any attribute not in `allowed` is an error.
    fn attrs(
        &mut self,
        _ctx: &Ctx,
        node: Node,
        loc: &Loc,
        allowed: &[&str],
    ) -> Result<HashMap<String, String>, SceneError> {
        let mut out = HashMap::new();
        for a in node.attributes() {
            if !allowed.contains(&a.name()) {
                let list = if allowed.is_empty() { "none".to_string() } else { allowed.join(", ") };
                return Err(loc.error(format!("unexpected attribute '{}' (allowed: {list})", a.name())));
            }
            let v = self.substitute(a.value(), loc)?;
            out.insert(a.name().to_string(), v);
        }
        Ok(out)
    }

    fn parse_children(&mut self, ctx: &Ctx, parent: usize, node: Node) -> Result<(), SceneError> {
        for child in node.children() {
            if child.is_element() {
                self.parse_child(ctx, parent, child)?;
            } else if child.is_text() && child.text().is_some_and(|t| !t.trim().is_empty()) {
                let loc = self.loc(ctx, child, Self::describe(node));
                return Err(loc.error(format!("unexpected text '{}'", child.text().unwrap_or("").trim())));
            }
        }
        Ok(())
    }

    fn parent_what(&self, parent: usize) -> String {
        format!("<{}>", self.tree.objects[parent].loc.element)
    }

    fn add_prop(&mut self, parent: usize, name: Option<String>, value: Value, loc: Loc) -> Result<usize, SceneError> {
        if let Some(n) = &name {
            if let Some(first) = self.tree.objects[parent].props.iter().find(|p| p.name.as_ref() == Some(n)) {
                return Err(loc.error(format!(
                    "parameter '{n}' of {} is given twice (first at line {})",
                    self.parent_what(parent),
                    first.loc.line
                )));
            }
        }
        let props = &mut self.tree.objects[parent].props;
        props.push(Prop { name, value, loc, used: Cell::new(false) });
        Ok(props.len() - 1)
    }

    fn parse_child(&mut self, ctx: &Ctx, parent: usize, node: Node) -> Result<(), SceneError> {
        let tag = node.tag_name().name();
        let loc = self.loc(ctx, node, Self::describe(node));
        match tag {
            "default" => {
                let a = self.attrs(ctx, node, &loc, &["name", "value"])?;
                let (Some(name), Some(value)) = (a.get("name"), a.get("value")) else {
                    return Err(loc.error("<default> needs name and value attributes"));
                };
                if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                    return Err(loc.error(format!("invalid parameter name '{name}' (use letters, digits and _)")));
                }
                self.declared_defaults.insert(name.clone());
                self.params.entry(name.clone()).or_insert_with(|| value.clone());
                no_children(node, &loc)
            }
            "path" => {
                // Mitsuba 3's <path value="…"/>: a directory prepended to the file resolver's
                // search paths (relative to this file's directory); only directly in <scene>.
                let a = self.attrs(ctx, node, &loc, &["value"])?;
                let value = a.get("value").ok_or_else(|| loc.error("<path> needs a value attribute"))?;
                no_children(node, &loc)?;
                if self.tree.objects[parent].kind != Kind::Scene {
                    return Err(loc.error("<path> can only be a child of <scene>"));
                }
                let p = Path::new(value);
                let dir = if p.is_absolute() { p.to_path_buf() } else { ctx.dir.join(p) };
                if !dir.is_dir() {
                    return Err(loc.error(format!("folder '{}' not found", dir.display())));
                }
                self.tree.search_paths.insert(0, dir);
                Ok(())
            }
            "include" => {
                let a = self.attrs(ctx, node, &loc, &["filename"])?;
                let name = a.get("filename").ok_or_else(|| loc.error("<include> needs a filename attribute"))?;
                no_children(node, &loc)?;
                self.include(ctx, parent, name, &loc)
            }
            "alias" => {
                let a = self.attrs(ctx, node, &loc, &["id", "as"])?;
                let (Some(id), Some(alias)) = (a.get("id"), a.get("as")) else {
                    return Err(loc.error("<alias> needs id and as attributes"));
                };
                self.aliases.push((id.clone(), alias.clone(), loc.clone()));
                no_children(node, &loc)
            }
            "ref" => {
                let a = self.attrs(ctx, node, &loc, &["id", "name"])?;
                let id = a.get("id").ok_or_else(|| loc.error("<ref> needs an id attribute"))?.clone();
                no_children(node, &loc)?;
                let prop = self.add_prop(parent, a.get("name").cloned(), Value::Object(usize::MAX), loc.clone())?;
                self.fixups.push(RefFixup { object: parent, prop, id, loc });
                Ok(())
            }
            "spectrum" if node.attribute("type").is_some() => {
                let (name, value) = self.spectrum_object(ctx, parent, node, &loc)?;
                self.add_prop(parent, Some(name), value, loc).map(|_| ())
            }
            "integer" | "float" | "boolean" | "string" | "rgb" | "spectrum" | "point" | "vector" | "transform" => {
                let (name, value) = self.parse_property(ctx, parent, node, &loc)?;
                self.add_prop(parent, Some(name), value, loc).map(|_| ())
            }
            "scene" => {
                Err(loc.error("<scene> cannot be nested; use <include filename=\"...\"/> to merge another file"))
            }
            _ => {
                let Some(kind) = Kind::from_tag(tag) else {
                    let hint = if tag.chars().any(|c| c.is_ascii_uppercase()) {
                        " (Mitsuba 0.6-style camelCase names are not supported; Mitsuba 3 uses snake_case)"
                    } else {
                        ""
                    };
                    return Err(loc.error(format!(
                        "unknown element <{tag}> in {}{hint}; expected an object (shape, bsdf, texture, emitter, sensor, film, sampler, rfilter, integrator, medium, phase, volume), a property (integer, float, boolean, string, rgb, spectrum, point, vector, transform), ref, default, include, path or alias",
                        self.parent_what(parent)
                    )));
                };
                let (index, name) = self.parse_object(ctx, kind, node, loc.clone())?;
                self.add_prop(parent, name, Value::Object(index), loc).map(|_| ())
            }
        }
    }

    fn parse_object(
        &mut self,
        ctx: &Ctx,
        kind: Kind,
        node: Node,
        loc: Loc,
    ) -> Result<(usize, Option<String>), SceneError> {
        let a = self.attrs(ctx, node, &loc, &["type", "id", "name"])?;
        let ty = a.get("type").ok_or_else(|| loc.error(format!("<{}> needs a type attribute", kind.tag())))?.clone();
        let id = a.get("id").cloned();
        let index = self.tree.objects.len();
        if let Some(id) = &id {
            if let Some(&other) = self.tree.ids.get(id) {
                let o = &self.tree.objects[other].loc;
                return Err(loc.error(format!("duplicate id '{id}' (first used at {}:{})", o.file.display(), o.line)));
            }
            self.tree.ids.insert(id.clone(), index);
        }
        if self.depth >= MAX_DEPTH {
            return Err(loc.error(format!("objects are nested more than {MAX_DEPTH} levels deep")));
        }
        self.tree.objects.push(Object { kind, ty, id, loc, props: Vec::new() });
        self.depth += 1;
        let r = self.parse_children(ctx, index, node);
        self.depth -= 1;
        r?;
        Ok((index, a.get("name").cloned()))
    }

    /// A file named in this document: this file's directory first, then the `<path>` search
    /// paths, then the main scene's directory (as Mitsuba's file resolver); a name found
    /// nowhere resolves against this file's directory (the error then names that path).
    fn resolve_file(&self, ctx: &Ctx, name: &str) -> PathBuf {
        let p = Path::new(name);
        if p.is_absolute() {
            return p.to_path_buf();
        }
        let local = ctx.dir.join(p);
        if local.exists() {
            return local;
        }
        self.tree
            .search_paths
            .iter()
            .chain(std::iter::once(&self.main_dir))
            .map(|d| d.join(p))
            .find(|c| c.exists())
            .unwrap_or(local)
    }

    fn include(&mut self, ctx: &Ctx, parent: usize, name: &str, loc: &Loc) -> Result<(), SceneError> {
        let path = self.resolve_file(ctx, name);
        let canonical = std::fs::canonicalize(&path)
            .map_err(|e| loc.error(format!("cannot read included file '{}': {e}", path.display())))?;
        if let Some(i) = self.include_stack.iter().position(|p| *p == canonical) {
            let chain: Vec<String> = self.include_stack[i..]
                .iter()
                .chain(std::iter::once(&canonical))
                .map(|p| p.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default())
                .collect();
            return Err(loc.error(format!("include cycle: {}", chain.join(" -> "))));
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| loc.error(format!("cannot read included file '{}': {e}", path.display())))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        if !self.includes.contains(&path) {
            self.includes.push(path.clone());
        }
        self.include_stack.push(canonical);
        let r = self.parse_document(&text, Arc::new(path), Arc::new(dir), Some(parent));
        self.include_stack.pop();
        r
    }

    /// Resolves aliases and references once every id is known (forward references work).
    fn resolve(&mut self) -> Result<(), SceneError> {
        for (id, alias, loc) in std::mem::take(&mut self.aliases) {
            let target = *self.tree.ids.get(&id).ok_or_else(|| loc.error(format!("<alias>: unknown id '{id}'")))?;
            if self.tree.ids.contains_key(&alias) {
                return Err(loc.error(format!("<alias>: id '{alias}' is already used")));
            }
            self.tree.ids.insert(alias, target);
        }
        for f in std::mem::take(&mut self.fixups) {
            let target = *self
                .tree
                .ids
                .get(&f.id)
                .ok_or_else(|| f.loc.error(format!("unknown id '{}': no object has id=\"{}\"", f.id, f.id)))?;
            if target == f.object {
                return Err(f.loc.error(format!("object '{}' refers to itself", f.id)));
            }
            self.tree.objects[f.object].props[f.prop].value = Value::Object(target);
        }
        Ok(())
    }
}

fn no_children(node: Node, loc: &Loc) -> Result<(), SceneError> {
    for c in node.children() {
        if c.is_element() {
            return Err(loc.error(format!("unexpected nested <{}>", c.tag_name().name())));
        }
        if c.is_text() && c.text().is_some_and(|t| !t.trim().is_empty()) {
            return Err(loc.error(format!("unexpected text '{}'", c.text().unwrap_or("").trim())));
        }
    }
    Ok(())
}
