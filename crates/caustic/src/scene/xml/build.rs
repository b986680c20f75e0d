//! Phase two: [`Tree`] → [`SceneParts`]. Each plugin reads its named parameters with
//! Mitsuba 3's defaults through [`Params`]; whatever a plugin did not read is an error.
//! BSDFs are in `bsdfs.rs`.

// `!(x > 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::tree::{Kind, Loc, Params, Tree, Value};
use crate::bsdf::{Bsdf, Diffuse};
use crate::camera::{Camera, FovAxis};
use crate::film::Filter;
use crate::geometry::Aabb;
use crate::image_io::read_image;
use crate::integrator::{BidirMode, BidirSettings, IntegratorSettings, PathSettings, PhotonMapSettings};
use crate::light::{AreaLight, ConstantLight, DirectionalLight, Envmap, Light, PointLight, SpotLight};
use crate::math::{Color, Mat3, Transform};
use crate::photon::Kernel;
use crate::progressive::{ProgressiveMethod, ProgressiveSettings};
use crate::scene::mesh_io::{read_obj, read_ply, MeshData};
use crate::scene::{SceneError, SceneParts};
use crate::shape::{Disk, Geometry, Shape, Sphere, TriangleMesh};
use crate::texture::{Bitmap, Texture};
use glam::Vec3;
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Largest accepted film (pixels); larger requests are errors instead of failed allocations.
const MAX_FILM_PIXELS: u64 = 1 << 26;

/// Geometry of a shape before it is placed in the world.
#[derive(Clone, Debug)]
enum Geom {
    Mesh { data: Arc<MeshData>, face_normals: bool },
    Rectangle,
    Cube,
    Disk,
    Sphere { center: Vec3, radius: f32 },
}

/// A shape with its object-to-world transform; instances copy templates with a composed
/// transform.
#[derive(Clone, Debug)]
struct Template {
    geom: Geom,
    to_world: Transform,
    flip_normals: bool,
    bsdf: u32,
    /// Area emitter radiance and the `<emitter>` object (for messages).
    emitter: Option<(Texture, usize)>,
    name: String,
    object: usize,
}

pub(super) struct Builder<'t> {
    pub(super) tree: &'t Tree,
    pub(super) main_dir: PathBuf,
    pub(super) warnings: Vec<String>,
    pub(super) shapes: Vec<Shape>,
    pub(super) bsdfs: Vec<Bsdf>,
    pub(super) lights: Vec<Light>,
    pub(super) bsdf_index: HashMap<usize, u32>,
    pub(super) bsdf_values: HashMap<usize, Bsdf>,
    default_bsdf: Option<u32>,
    black_bsdf: Option<u32>,
    textures: HashMap<usize, Texture>,
    bitmaps: HashMap<(PathBuf, bool), Arc<Bitmap>>,
    groups: HashMap<usize, Arc<Vec<Template>>>,
    /// Objects being built, to report reference cycles instead of recursing forever.
    stack: Vec<usize>,
    degenerate_warned: HashSet<usize>,
    /// Every external file the scene reads (meshes, bitmaps, environment maps), resolved.
    pub(super) files: Vec<PathBuf>,
}

struct SensorParts {
    camera: Camera,
    filter: Filter,
    spp: u32,
    seed: u64,
}

/// Builds the scene parts from a parsed tree.
pub(super) fn build(
    tree: &Tree,
    main_dir: &Path,
    warnings: Vec<String>,
) -> Result<(SceneParts, Vec<String>, Vec<PathBuf>), SceneError> {
    let mut b = Builder::new(tree, main_dir, warnings);
    let parts = b.scene()?;
    Ok((parts, b.warnings, b.files))
}

/// Builds the settings of the one `<integrator>` directly inside the root (an error if there
/// is none or more than one), with the same checks as in a scene.
pub(super) fn build_integrator(
    tree: &Tree,
    main_dir: &Path,
    warnings: Vec<String>,
) -> Result<(IntegratorSettings, Vec<String>), SceneError> {
    let mut b = Builder::new(tree, main_dir, warnings);
    let root = tree.root();
    let mut found = None;
    for p in &root.props {
        p.used.set(true);
        match p.value {
            Value::Object(o) if tree.objects[o].kind == Kind::Integrator && found.is_none() => found = Some(o),
            _ => return Err(p.loc.error("expected exactly one <integrator> element")),
        }
    }
    let o = found.ok_or_else(|| root.loc.error("expected an <integrator> element"))?;
    let settings = b.integrator(o)?;
    Ok((settings, b.warnings))
}

impl<'t> Builder<'t> {
    fn new(tree: &'t Tree, main_dir: &Path, warnings: Vec<String>) -> Builder<'t> {
        Builder {
            tree,
            main_dir: main_dir.to_path_buf(),
            warnings,
            shapes: Vec::new(),
            bsdfs: Vec::new(),
            lights: Vec::new(),
            bsdf_index: HashMap::new(),
            bsdf_values: HashMap::new(),
            default_bsdf: None,
            black_bsdf: None,
            textures: HashMap::new(),
            bitmaps: HashMap::new(),
            groups: HashMap::new(),
            stack: Vec::new(),
            degenerate_warned: HashSet::new(),
            files: Vec::new(),
        }
    }
}

fn fov_axis(s: &str) -> Option<FovAxis> {
    Some(match s.to_ascii_lowercase().as_str() {
        "x" => FovAxis::X,
        "y" => FovAxis::Y,
        "diagonal" => FovAxis::Diagonal,
        "smaller" => FovAxis::Smaller,
        "larger" => FovAxis::Larger,
        _ => return None,
    })
}

impl<'t> Builder<'t> {
    /// Records an external file the scene reads (once each, in reading order).
    pub(super) fn note_file(&mut self, path: &Path) {
        if !self.files.iter().any(|f| f == path) {
            self.files.push(path.to_path_buf());
        }
    }

    pub(super) fn warn(&mut self, loc: &Loc, msg: impl std::fmt::Display) {
        self.warnings.push(loc.warning(msg));
    }

    /// Marks `o` as being built; a second entry is a reference cycle.
    pub(super) fn enter(&mut self, o: usize) -> Result<(), SceneError> {
        if let Some(i) = self.stack.iter().position(|&s| s == o) {
            let names: Vec<String> = self.stack[i..]
                .iter()
                .chain(std::iter::once(&o))
                .map(|&s| self.tree.objects[s].id.clone().unwrap_or_else(|| self.tree.objects[s].loc.element.clone()))
                .collect();
            return Err(self.tree.objects[o].loc.error(format!("reference cycle: {}", names.join(" -> "))));
        }
        self.stack.push(o);
        Ok(())
    }

    pub(super) fn leave(&mut self) {
        self.stack.pop();
    }

    fn scene(&mut self) -> Result<SceneParts, SceneError> {
        let tree = self.tree;
        let mut sensor: Option<SensorParts> = None;
        let mut integrator: Option<(IntegratorSettings, usize)> = None;
        for p in &tree.root().props {
            p.used.set(true);
            let Value::Object(o) = p.value else {
                return Err(p.loc.error("properties are not allowed directly inside <scene>"));
            };
            let obj = &tree.objects[o];
            match obj.kind {
                Kind::Shape => self.top_level_shape(o)?,
                Kind::Bsdf => {
                    self.bsdf_index(o)?;
                }
                Kind::Texture => {
                    self.texture_object(o)?;
                }
                Kind::Emitter => self.top_level_emitter(o)?,
                Kind::Sensor => {
                    let s = self.sensor(o)?;
                    if sensor.is_none() {
                        sensor = Some(s);
                    } else {
                        self.warn(&obj.loc, "only the first <sensor> is used");
                    }
                }
                Kind::Integrator => {
                    if let Some((_, first)) = integrator {
                        return Err(obj.loc.error(format!(
                            "the scene has more than one <integrator> (first at line {})",
                            tree.objects[first].loc.line
                        )));
                    }
                    integrator = Some((self.integrator(o)?, o));
                }
                Kind::Film | Kind::Sampler | Kind::Rfilter => {
                    return Err(obj.loc.error(format!("<{}> must be nested inside a <sensor>", obj.kind.tag())));
                }
                Kind::Scene => return Err(obj.loc.error("<scene> cannot be nested")),
            }
        }
        let sensor = match sensor {
            Some(s) => s,
            None => self.default_sensor(),
        };
        if self.bsdfs.is_empty() {
            // Scene::new requires every shape's BSDF to exist; keep the list non-empty.
            self.default_bsdf();
        }
        Ok(SceneParts {
            shapes: std::mem::take(&mut self.shapes),
            bsdfs: std::mem::take(&mut self.bsdfs),
            lights: std::mem::take(&mut self.lights),
            camera: sensor.camera,
            filter: sensor.filter,
            spp: sensor.spp,
            seed: sensor.seed,
            integrator: integrator.map(|(s, _)| s).unwrap_or_default(),
        })
    }

    fn black_bsdf(&mut self) -> u32 {
        if let Some(i) = self.black_bsdf {
            return i;
        }
        let i = self.bsdfs.len() as u32;
        self.bsdfs.push(Bsdf::Diffuse(Diffuse::new(Texture::constant(0.0))));
        self.black_bsdf = Some(i);
        i
    }

    fn default_bsdf(&mut self) -> u32 {
        if let Some(i) = self.default_bsdf {
            return i;
        }
        let i = self.bsdfs.len() as u32;
        self.bsdfs.push(Bsdf::Diffuse(Diffuse::new(Texture::constant(0.5))));
        self.default_bsdf = Some(i);
        i
    }

    // -----------------------------------------------------------------------------------------
    // Shapes
    // -----------------------------------------------------------------------------------------

    fn top_level_shape(&mut self, o: usize) -> Result<(), SceneError> {
        let obj = &self.tree.objects[o];
        if obj.ty == "shapegroup" {
            self.shapegroup(o)?;
            return Ok(());
        }
        let mut out = Vec::new();
        self.shape_templates(o, &mut out)?;
        for t in out {
            self.instantiate(t)?;
        }
        Ok(())
    }

    /// The templates of a shapegroup (built once, shared by its instances).
    fn shapegroup(&mut self, o: usize) -> Result<Arc<Vec<Template>>, SceneError> {
        if let Some(g) = self.groups.get(&o) {
            return Ok(g.clone());
        }
        self.enter(o)?;
        let p = Params::new(self.tree, o);
        let mut out = Vec::new();
        for (child, prop) in p.nested(Kind::Shape) {
            let c = &self.tree.objects[child];
            if c.ty == "shapegroup" {
                return Err(prop.loc.error("a <shape type=\"shapegroup\"> cannot contain another shapegroup"));
            }
            self.shape_templates(child, &mut out)?;
        }
        for t in &out {
            if let Some((_, e)) = &t.emitter {
                return Err(self.tree.objects[*e]
                    .loc
                    .error("emitters inside a shapegroup are not supported (instancing of emitters)"));
            }
        }
        p.finish()?;
        self.leave();
        let g = Arc::new(out);
        self.groups.insert(o, g.clone());
        Ok(g)
    }

    /// Builds the templates of one `<shape>` (one, or a group's copies for an `instance`).
    fn shape_templates(&mut self, o: usize, out: &mut Vec<Template>) -> Result<(), SceneError> {
        let tree = self.tree;
        let obj = &tree.objects[o];
        let p = Params::new(tree, o);
        let name = obj.id.clone().unwrap_or_else(|| format!("{} (line {})", obj.ty, obj.loc.line));
        if obj.ty == "instance" {
            // Instances are flattened into world-space copies of the group's shapes for now;
            // a two-level BVH that shares the group's geometry can come later.
            let to_world = p.transform("to_world")?;
            let groups: Vec<_> = p.nested(Kind::Shape);
            let [(g, gprop)] = groups.as_slice() else {
                return Err(obj
                    .loc
                    .error("<shape type=\"instance\"> needs exactly one <ref id=\"...\"/> to a shapegroup"));
            };
            if tree.objects[*g].ty != "shapegroup" {
                return Err(gprop.loc.error(format!(
                    "an instance must refer to a <shape type=\"shapegroup\">, not <{}>",
                    tree.objects[*g].loc.element
                )));
            }
            p.finish()?;
            let group = self.shapegroup(*g)?;
            for t in group.iter() {
                let mut c = t.clone();
                c.to_world = to_world.after(&t.to_world);
                c.name = format!("{name}/{}", t.name);
                out.push(c);
            }
            return Ok(());
        }
        let to_world = p.transform("to_world")?;
        let flip_normals = p.bool("flip_normals", false)?;
        let geom = match obj.ty.as_str() {
            "obj" | "ply" => {
                let (file, floc) = p.string_required("filename")?;
                let face_normals = p.bool("face_normals", false)?;
                let path = floc.resolve(file, &self.main_dir);
                self.note_file(&path);
                let data = if obj.ty == "obj" {
                    let flip_tex = p.bool("flip_tex_coords", true)?;
                    read_obj(&path, flip_tex)
                } else {
                    read_ply(&path)
                }
                .map_err(|e| floc.error(format!("cannot load mesh: {e}")))?;
                if data.skipped_faces > 0 {
                    self.warn(&obj.loc, format!("{}: skipped {} faces with fewer than 3 vertices", path.display(), data.skipped_faces));
                }
                Geom::Mesh { data: Arc::new(data), face_normals }
            }
            "rectangle" => Geom::Rectangle,
            "cube" => Geom::Cube,
            "disk" => Geom::Disk,
            "sphere" => {
                let center = p.vec3_opt("center")?.unwrap_or(Vec3::ZERO);
                let radius = p.float("radius", 1.0)?;
                if !(radius > 0.0) {
                    let l = p.get("radius").map(|q| &q.loc).unwrap_or(&obj.loc);
                    return Err(l.error(format!("sphere radius is {radius}; expected a positive value")));
                }
                Geom::Sphere { center, radius }
            }
            "shapegroup" => return Err(obj.loc.error("a shapegroup can only appear at the top level of the scene")),
            other => {
                return Err(obj.loc.error(format!(
                    "unknown shape type '{other}' (supported: obj, ply, rectangle, disk, sphere, cube, shapegroup, instance)"
                )))
            }
        };
        let emitter = match p.nested_one(Kind::Emitter)? {
            Some((e, _)) => Some((self.area_emitter(e)?, e)),
            None => None,
        };
        let bsdf = match p.nested_one(Kind::Bsdf)? {
            Some((b, _)) => self.bsdf_index(b)?,
            // Mitsuba 3: a shape without a BSDF is diffuse 0.5, except an emitter, which is black.
            None if emitter.is_some() => self.black_bsdf(),
            None => self.default_bsdf(),
        };
        p.finish()?;
        out.push(Template { geom, to_world, flip_normals, bsdf, emitter, name, object: o });
        Ok(())
    }

    fn area_emitter(&mut self, e: usize) -> Result<Texture, SceneError> {
        let obj = &self.tree.objects[e];
        if obj.ty != "area" {
            return Err(obj.loc.error(format!(
                "only <emitter type=\"area\"> can be nested in a shape, not '{}'; move it to the top level",
                obj.ty
            )));
        }
        let p = Params::new(self.tree, e);
        let radiance = self.texture_param(&p, "radiance", 1.0)?;
        self.sampling_weight(&p)?;
        p.finish()?;
        Ok(radiance)
    }

    fn instantiate(&mut self, t: Template) -> Result<(), SceneError> {
        let obj = &self.tree.objects[t.object];
        let geometry = match t.geom {
            Geom::Mesh { data, face_normals } => {
                let data = Arc::try_unwrap(data).unwrap_or_else(|a| (*a).clone());
                let build = TriangleMesh::new(
                    data.positions,
                    data.normals,
                    data.uvs,
                    data.indices,
                    &t.to_world,
                    face_normals,
                    t.flip_normals,
                )
                .map_err(|e| {
                    let file = Params::new(self.tree, t.object)
                        .string_opt("filename")
                        .ok()
                        .flatten()
                        .map(|(f, _)| f.to_string())
                        .unwrap_or_default();
                    obj.loc.error(format!("invalid mesh '{file}': {e}"))
                })?;
                if build.degenerate_dropped > 0 && self.degenerate_warned.insert(t.object) {
                    self.warn(
                        &obj.loc,
                        format!("dropped {} degenerate (zero-area) triangles", build.degenerate_dropped),
                    );
                }
                Geometry::Mesh(build.mesh)
            }
            Geom::Rectangle => Geometry::Mesh(TriangleMesh::rectangle(&t.to_world, t.flip_normals)),
            Geom::Cube => Geometry::Mesh(TriangleMesh::cube(&t.to_world, t.flip_normals)),
            Geom::Disk => Geometry::Disk(Disk::new(t.to_world, t.flip_normals)),
            Geom::Sphere { center, radius } => {
                let m = t.to_world.after(&Transform::translate(center));
                let l = Mat3::from_mat4(m.m);
                let (c0, c1, c2) = (l.x_axis, l.y_axis, l.z_axis);
                let s = c0.length();
                let tol = 1e-4 * s.max(1e-30);
                let similar = (c1.length() - s).abs() <= tol
                    && (c2.length() - s).abs() <= tol
                    && c0.dot(c1).abs() <= tol * s
                    && c0.dot(c2).abs() <= tol * s
                    && c1.dot(c2).abs() <= tol * s;
                if !similar {
                    return Err(obj.loc.error(
                        "a sphere's to_world may only rotate, scale uniformly and translate (non-uniform scales and shears are not permitted)",
                    ));
                }
                Geometry::Sphere(Sphere {
                    center: m.point(Vec3::ZERO),
                    radius: radius * s,
                    flip_normals: t.flip_normals,
                })
            }
        };
        let index = self.shapes.len() as u32;
        let mut shape = Shape::new(geometry, t.bsdf, t.name);
        if let Some((radiance, e)) = t.emitter {
            let area = shape.surface_area();
            if !(area > 0.0) || !area.is_finite() {
                return Err(self.tree.objects[e].loc.error(format!(
                    "the emitting shape '{}' has zero surface area (area light with no area)",
                    shape.name
                )));
            }
            shape.light = Some(self.lights.len() as u32);
            self.lights.push(Light::Area(AreaLight { shape: index, radiance }));
        }
        self.shapes.push(shape);
        Ok(())
    }

    // -----------------------------------------------------------------------------------------
    // Textures
    // -----------------------------------------------------------------------------------------

    /// A spectrum-or-texture parameter: a number, `<rgb>`, `<spectrum>` or nested/referenced
    /// `<texture>`; `default` when absent.
    pub(super) fn texture_param(
        &mut self,
        p: &Params,
        name: &'static str,
        default: f32,
    ) -> Result<Texture, SceneError> {
        let Some(prop) = p.get(name) else { return Ok(Texture::constant(default)) };
        let c = match prop.value {
            Value::Float(f) => Color::splat(f as f32),
            Value::Integer(i) => Color::splat(i as f32),
            Value::Rgb(c) | Value::Spectrum(c) => c,
            Value::Object(o) if self.tree.objects[o].kind == Kind::Texture => return self.texture_object(o),
            _ => return Err(p.type_error(prop, "a <float>, <rgb>, <spectrum> or <texture>")),
        };
        p.check_color(prop, c)?;
        Ok(Texture::Constant(c))
    }

    pub(super) fn texture_object(&mut self, o: usize) -> Result<Texture, SceneError> {
        if let Some(t) = self.textures.get(&o) {
            return Ok(t.clone());
        }
        let t = Texture::Bitmap(self.bitmap_texture(o)?);
        self.textures.insert(o, t.clone());
        Ok(t)
    }

    /// A `<texture type="bitmap">` as a bitmap (also for normal maps).
    pub(super) fn bitmap_texture(&mut self, o: usize) -> Result<Arc<Bitmap>, SceneError> {
        let obj = &self.tree.objects[o];
        if obj.ty != "bitmap" {
            return Err(obj.loc.error(format!("unknown texture type '{}' (supported: bitmap)", obj.ty)));
        }
        let p = Params::new(self.tree, o);
        let (file, floc) = p.string_required("filename")?;
        let raw = p.bool("raw", false)?;
        match p.string("filter_type", "bilinear")? {
            "bilinear" => {}
            "nearest" => self.warn(&obj.loc, "filter_type 'nearest' is not supported; using bilinear filtering"),
            other => {
                return Err(p
                    .get("filter_type")
                    .map(|q| &q.loc)
                    .unwrap_or(&obj.loc)
                    .error(format!("unknown filter_type '{other}' (expected bilinear or nearest)")))
            }
        }
        match p.string("wrap_mode", "repeat")? {
            "repeat" => {}
            m @ ("mirror" | "clamp") => self.warn(&obj.loc, format!("wrap_mode '{m}' is not supported; using repeat")),
            other => {
                return Err(p
                    .get("wrap_mode")
                    .map(|q| &q.loc)
                    .unwrap_or(&obj.loc)
                    .error(format!("unknown wrap_mode '{other}' (expected repeat, mirror or clamp)")))
            }
        }
        if let Some(q) = p.get("to_uv") {
            return Err(q.loc.error("to_uv on bitmap textures is not supported yet"));
        }
        p.finish()?;
        let path = floc.resolve(file, &self.main_dir);
        self.note_file(&path);
        self.load_bitmap(&path, raw, floc)
    }

    fn load_bitmap(&mut self, path: &Path, raw: bool, loc: &Loc) -> Result<Arc<Bitmap>, SceneError> {
        let key = (path.to_path_buf(), raw);
        if let Some(b) = self.bitmaps.get(&key) {
            return Ok(b.clone());
        }
        let b = Arc::new(read_image(path, raw).map_err(|e| loc.error(format!("cannot load image: {e}")))?);
        self.bitmaps.insert(key, b.clone());
        Ok(b)
    }

    // -----------------------------------------------------------------------------------------
    // Emitters
    // -----------------------------------------------------------------------------------------

    fn sampling_weight(&mut self, p: &Params) -> Result<(), SceneError> {
        let w = p.float("sampling_weight", 1.0)?;
        if w != 1.0 {
            self.warn(p.loc(), "sampling_weight is ignored: lights are chosen in proportion to their power");
        }
        Ok(())
    }

    fn top_level_emitter(&mut self, o: usize) -> Result<(), SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let light = match obj.ty.as_str() {
            "area" => return Err(obj.loc.error("an <emitter type=\"area\"> must be nested inside a <shape>")),
            "point" => {
                let intensity = p.color("intensity", Color::WHITE)?;
                let position = match (p.vec3_opt("position")?, p.transform_opt("to_world")?) {
                    (Some(_), Some(_)) => return Err(obj.loc.error("give either position or to_world, not both")),
                    (Some(pos), None) => pos,
                    (None, Some(t)) => t.point(Vec3::ZERO),
                    (None, None) => Vec3::ZERO,
                };
                Light::Point(PointLight { position, intensity })
            }
            "spot" => {
                let intensity = p.color("intensity", Color::WHITE)?;
                let to_world = p.transform("to_world")?;
                let cutoff = p.float("cutoff_angle", 20.0)?;
                if !(cutoff > 0.0 && cutoff <= 90.0) {
                    return Err(obj
                        .loc
                        .error(format!("cutoff_angle is {cutoff}; expected a value in (0, 90] degrees")));
                }
                let beam = p.float("beam_width", cutoff * 0.75)?;
                if !(beam >= 0.0) {
                    return Err(obj.loc.error(format!("beam_width is {beam}; expected a non-negative angle")));
                }
                if beam > cutoff {
                    self.warn(&obj.loc, format!("beam_width {beam} exceeds cutoff_angle {cutoff}; clamped"));
                }
                if let Some(q) = p.get("texture") {
                    return Err(q.loc.error("spot light textures are not supported yet"));
                }
                Light::Spot(SpotLight::new(&to_world, intensity, cutoff, beam))
            }
            "directional" => {
                let irradiance = p.color("irradiance", Color::WHITE)?;
                let d = match (p.vec3_opt("direction")?, p.transform_opt("to_world")?) {
                    (Some(_), Some(_)) => return Err(obj.loc.error("give either direction or to_world, not both")),
                    (Some(d), None) => d,
                    (None, Some(t)) => t.vector(Vec3::Z),
                    (None, None) => Vec3::Z,
                };
                if !(d.length() > 0.0) {
                    return Err(obj.loc.error("the direction of a directional light must not be zero"));
                }
                Light::Directional(DirectionalLight {
                    direction: d.normalize(),
                    irradiance,
                    scene_center: Vec3::ZERO,
                    scene_radius: 1.0,
                })
            }
            "constant" => {
                let radiance = p.color("radiance", Color::WHITE)?;
                Light::Constant(ConstantLight { radiance, scene_center: Vec3::ZERO, scene_radius: 1.0 })
            }
            "envmap" => {
                let (file, floc) = p.string_required("filename")?;
                let scale = p.float("scale", 1.0)?;
                if !(scale >= 0.0) {
                    return Err(obj.loc.error(format!("envmap scale is {scale}; expected a non-negative value")));
                }
                let to_world = p.transform("to_world")?;
                match p.string("filter_type", "bilinear")? {
                    "bilinear" => {}
                    "nearest" => {
                        self.warn(&obj.loc, "filter_type 'nearest' is not supported; using bilinear filtering")
                    }
                    other => {
                        return Err(obj
                            .loc
                            .error(format!("unknown filter_type '{other}' (expected bilinear or nearest)")))
                    }
                }
                if p.bool("mis_compensation", false)? {
                    self.warn(&obj.loc, "mis_compensation is not supported; ignored");
                }
                let path = floc.resolve(file, &self.main_dir);
                self.note_file(&path);
                let bitmap = self.load_bitmap(&path, false, floc)?;
                Light::Envmap(Envmap::new(bitmap, scale, to_world))
            }
            other => {
                return Err(obj.loc.error(format!(
                    "unknown emitter type '{other}' (supported: area, point, spot, directional, constant, envmap)"
                )))
            }
        };
        self.sampling_weight(&p)?;
        p.finish()?;
        self.lights.push(light);
        Ok(())
    }

    // -----------------------------------------------------------------------------------------
    // Sensor, film, sampler, filter, integrator
    // -----------------------------------------------------------------------------------------

    fn sensor(&mut self, o: usize) -> Result<SensorParts, SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let thin = match obj.ty.as_str() {
            "perspective" => false,
            "thinlens" => true,
            other => {
                return Err(obj.loc.error(format!("unknown sensor type '{other}' (supported: perspective, thinlens)")))
            }
        };
        let to_world = p.transform("to_world")?;
        let l = Mat3::from_mat4(to_world.m);
        if [l.x_axis, l.y_axis, l.z_axis].iter().any(|c| (c.length() - 1.0).abs() > 1e-3) {
            let loc = p.get("to_world").map(|q| &q.loc).unwrap_or(&obj.loc);
            return Err(loc.error("scale factors in the camera-to-world transform are not allowed (as in Mitsuba)"));
        }
        let (width, height, filter) = match p.nested_one(Kind::Film)? {
            Some((f, _)) => self.film(f)?,
            None => (768, 576, Filter::Gaussian { stddev: 0.5 }),
        };
        let (spp, seed) = match p.nested_one(Kind::Sampler)? {
            Some((s, _)) => self.sampler(s)?,
            None => (4, 0),
        };
        let aspect = width as f32 / height as f32;
        let (fov, axis) = match (p.has("fov"), p.has("focal_length")) {
            (true, true) => return Err(obj.loc.error("give either fov or focal_length, not both")),
            (true, false) => {
                let fov = p.float("fov", 45.0)?;
                let axis_s = p.string("fov_axis", "x")?;
                let axis = fov_axis(axis_s).ok_or_else(|| {
                    p.get("fov_axis")
                        .map(|q| &q.loc)
                        .unwrap_or(&obj.loc)
                        .error(format!("unknown fov_axis '{axis_s}' (expected x, y, diagonal, smaller or larger)"))
                })?;
                (fov, axis)
            }
            (false, _) => {
                // Mitsuba: focal length on a 36 × 24 mm film, as a diagonal field of view.
                let s = p.string("focal_length", "50mm")?;
                let v: f32 = s.trim().trim_end_matches("mm").trim().parse().map_err(|_| {
                    p.get("focal_length")
                        .map(|q| &q.loc)
                        .unwrap_or(&obj.loc)
                        .error(format!("cannot parse focal_length '{s}' (expected e.g. \"50mm\")"))
                })?;
                if !(v > 0.0 && v.is_finite()) {
                    return Err(obj.loc.error(format!("focal_length is {v}; expected a positive value")));
                }
                if p.has("fov_axis") {
                    p.string("fov_axis", "x")?;
                    self.warn(&obj.loc, "fov_axis is ignored when focal_length is given (the diagonal is used)");
                }
                (2.0 * ((36.0f32 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * v)).atan().to_degrees(), FovAxis::Diagonal)
            }
        };
        if !(fov > 0.0 && fov < 180.0) {
            return Err(p
                .get("fov")
                .map(|q| &q.loc)
                .unwrap_or(&obj.loc)
                .error(format!("fov is {fov}; expected a value in (0, 180) degrees")));
        }
        let near = p.float("near_clip", 0.01)?;
        let far = p.float("far_clip", 10000.0)?;
        if !(near > 0.0) {
            return Err(obj.loc.error(format!("near_clip is {near}; it must be greater than zero")));
        }
        if !(near < far) {
            return Err(obj.loc.error(format!("near_clip ({near}) must be smaller than far_clip ({far})")));
        }
        let focus = p.float("focus_distance", far)?;
        let aperture = if thin {
            let a = p
                .float_opt("aperture_radius")?
                .ok_or_else(|| obj.loc.error("<sensor type=\"thinlens\"> needs an aperture_radius"))?;
            if !(a >= 0.0) {
                return Err(obj.loc.error(format!("aperture_radius is {a}; expected a non-negative value")));
            }
            if !(focus > 0.0) {
                return Err(obj.loc.error(format!("focus_distance is {focus}; expected a positive value")));
            }
            a
        } else {
            0.0
        };
        for k in ["principal_point_offset_x", "principal_point_offset_y"] {
            let k: &'static str = k;
            if p.float(k, 0.0)? != 0.0 {
                return Err(p.get(k).map(|q| &q.loc).unwrap_or(&obj.loc).error(format!("{k} is not supported yet")));
            }
        }
        let open = p.float("shutter_open", 0.0)?;
        let close = p.float("shutter_close", 0.0)?;
        if close > open {
            self.warn(&obj.loc, "motion blur is not supported; shutter_open/shutter_close are ignored");
        }
        if let Some(q) = p.get("srf") {
            return Err(q.loc.error("sensor response functions (srf) are not supported"));
        }
        let _ = aspect;
        p.finish()?;
        let camera = Camera::new(to_world, fov, axis, width, height, near, far, aperture, focus);
        Ok(SensorParts { camera, filter, spp, seed })
    }

    /// Mitsuba's fallback when a scene has no sensor: a 45° perspective camera on −z of the
    /// scene's bounding box, looking along +z at the whole scene.
    fn default_sensor(&mut self) -> SensorParts {
        let mut bounds = Aabb::EMPTY;
        for s in &self.shapes {
            bounds = bounds.union(&s.bounds());
        }
        let root = self.tree.root().loc.clone();
        self.warn(&root, "the scene has no <sensor>; using a 45° perspective camera that sees the whole scene");
        let (to_world, near, far, focus) = if bounds.is_empty() || !bounds.min.is_finite() || !bounds.max.is_finite() {
            (Transform::IDENTITY, 0.01, 10000.0, 10000.0)
        } else {
            let c = bounds.center();
            let ext = bounds.extent();
            let m = ext.max_element().max(1e-3);
            let distance = m / (2.0 * 22.5f32.to_radians().tan());
            (
                Transform::translate(Vec3::new(c.x, c.y, bounds.min.z - distance)),
                distance / 100.0,
                m * 5.0 + distance,
                distance + ext.z / 2.0,
            )
        };
        let camera = Camera::new(to_world, 45.0, FovAxis::X, 768, 576, near, far, 0.0, focus);
        SensorParts { camera, filter: Filter::Gaussian { stddev: 0.5 }, spp: 4, seed: 0 }
    }

    fn film(&mut self, o: usize) -> Result<(u32, u32, Filter), SceneError> {
        let obj = &self.tree.objects[o];
        if obj.ty != "hdrfilm" {
            return Err(obj.loc.error(format!("unknown film type '{}' (supported: hdrfilm)", obj.ty)));
        }
        let p = Params::new(self.tree, o);
        let width = p.int("width", 768)?;
        let height = p.int("height", 576)?;
        for (k, v) in [("width", width), ("height", height)] {
            if !(1..=1 << 20).contains(&v) {
                let loc = p.get(k).map(|q| &q.loc).unwrap_or(&obj.loc);
                return Err(loc.error(format!("film {k} is {v}; expected at least 1 (film is {width}x{height})")));
            }
        }
        if width as u64 * height as u64 > MAX_FILM_PIXELS {
            return Err(obj
                .loc
                .error(format!("film {width}x{height} is too large (at most {MAX_FILM_PIXELS} pixels)")));
        }
        for k in ["crop_offset_x", "crop_offset_y", "crop_width", "crop_height"] {
            let k: &'static str = k;
            if let Some(q) = p.get(k) {
                return Err(q.loc.error(format!("{k}: crop windows are not supported yet")));
            }
        }
        self.ignored_format(&p, "file_format", &["openexr", "exr"])?;
        self.ignored_format(&p, "pixel_format", &["rgb", "rgba"])?;
        self.ignored_format(&p, "component_format", &["float16", "float32"])?;
        for k in ["sample_border", "compensate"] {
            let k: &'static str = k;
            if p.bool(k, false)? {
                self.warn(&obj.loc, format!("{k} is not supported; ignored"));
            }
        }
        let filter = match p.nested_one(Kind::Rfilter)? {
            Some((f, _)) => self.rfilter(f)?,
            None => Filter::Gaussian { stddev: 0.5 },
        };
        p.finish()?;
        Ok((width as u32, height as u32, filter))
    }

    /// Film output settings caustic does not use: silent for the usual values, else a warning.
    fn ignored_format(&mut self, p: &Params, k: &'static str, silent: &[&str]) -> Result<(), SceneError> {
        if let Some((v, l)) = p.string_opt(k)? {
            if !silent.contains(&v.to_ascii_lowercase().as_str()) {
                self.warn(l, format!("{k} '{v}' is ignored: caustic writes RGB float images in the format of the output file's extension"));
            }
        }
        Ok(())
    }

    fn rfilter(&mut self, o: usize) -> Result<Filter, SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        // The film splats to at most 16 pixels per axis: radius ≤ 7.5.
        let f = match obj.ty.as_str() {
            "box" => Filter::Box,
            "gaussian" => {
                let s = p.float("stddev", 0.5)?;
                if !(s > 0.0 && 4.0 * s <= 7.5) {
                    return Err(obj.loc.error(format!("gaussian stddev is {s}; expected a value in (0, 1.875]")));
                }
                Filter::Gaussian { stddev: s }
            }
            "tent" => {
                let r = p.float("radius", 1.0)?;
                if !(r > 0.0 && r <= 7.5) {
                    return Err(obj.loc.error(format!("tent radius is {r}; expected a value in (0, 7.5]")));
                }
                Filter::Tent { radius: r }
            }
            other => {
                return Err(obj.loc.error(format!("unknown rfilter type '{other}' (supported: box, gaussian, tent)")))
            }
        };
        p.finish()?;
        Ok(f)
    }

    fn sampler(&mut self, o: usize) -> Result<(u32, u64), SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        match obj.ty.as_str() {
            "independent" => {}
            "stratified" | "multijitter" | "ldsampler" | "orthogonal" | "correlated" => {
                p.bool("jitter", true)?;
                self.warn(
                    &obj.loc,
                    format!("sampler '{}' is treated as 'independent': caustic uses independent sampling", obj.ty),
                );
            }
            other => return Err(obj.loc.error(format!("unknown sampler type '{other}' (supported: independent)"))),
        }
        let spp = p.int_in("sample_count", 4, 1, u32::MAX as i64)? as u32;
        let seed = p.int_in("seed", 0, 0, i64::MAX)? as u64;
        p.finish()?;
        Ok((spp, seed))
    }

    fn integrator(&mut self, o: usize) -> Result<IntegratorSettings, SceneError> {
        let obj = &self.tree.objects[o];
        let p = Params::new(self.tree, o);
        let s = match obj.ty.as_str() {
            "path" => {
                let d = PathSettings::default();
                let max_sample_value = p.float("max_sample_value", d.max_sample_value)?;
                if !(max_sample_value >= 0.0) {
                    return Err(obj
                        .loc
                        .error(format!("max_sample_value is {max_sample_value}; expected ≥ 0 (0 disables clamping)")));
                }
                IntegratorSettings::Path(PathSettings {
                    max_depth: p.int_in("max_depth", d.max_depth as i64, -1, i32::MAX as i64)? as i32,
                    rr_depth: p.int_in("rr_depth", d.rr_depth as i64, 1, i32::MAX as i64)? as i32,
                    hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
                    max_sample_value,
                })
            }
            "photonmapper" => IntegratorSettings::PhotonMap(photon_map_settings(&p)?),
            "lighttracer" | "ptracer" | "bdpt" | "vcm" | "bpm" | "vcm:bpm" | "vcm:ppm" => {
                IntegratorSettings::Bidir(bidir_settings(&p, obj.ty.as_str())?)
            }
            "ppm" | "sppm" | "pppm" => match ProgressiveMethod::from_name(obj.ty.as_str()) {
                Some(method) => IntegratorSettings::Progressive(progressive_settings(&p, method)?),
                None => unreachable!("ppm, sppm and pppm are progressive methods"),
            },
            other => IntegratorSettings::from_name(other).ok_or_else(|| {
                obj.loc.error(format!(
                    "unknown integrator type '{other}' (supported: {})",
                    IntegratorSettings::NAMES.join(", ")
                ))
            })?,
        };
        p.finish()?;
        Ok(s)
    }
}

/// `<integrator type="photonmapper">`: snake_case names, or Mitsuba 0.6's camelCase originals.
fn photon_map_settings(p: &Params) -> Result<PhotonMapSettings, SceneError> {
    let d = PhotonMapSettings::default();
    let int = |snake: &'static str, camel: &'static str, default: i64, lo: i64, hi: i64| -> Result<i64, SceneError> {
        if p.has(camel) {
            p.int_in(camel, default, lo, hi)
        } else {
            p.int_in(snake, default, lo, hi)
        }
    };
    let float = |snake: &'static str, camel: &'static str, default: f32| -> Result<f32, SceneError> {
        let v = if p.has(camel) { p.float(camel, default)? } else { p.float(snake, default)? };
        if !(v >= 0.0) || !v.is_finite() {
            let name = if p.has(camel) { camel } else { snake };
            return Err(p.loc().error(format!("{name} is {v}; expected a finite value ≥ 0")));
        }
        Ok(v)
    };
    let kernel = match p.string("kernel", "cone")? {
        "constant" => Kernel::Constant,
        "cone" => Kernel::Cone { k: 1.1 },
        "gaussian" => Kernel::Gaussian,
        other => {
            return Err(p.loc().error(format!("unknown kernel '{other}' (expected constant, cone or gaussian)")));
        }
    };
    let irrcache_quality = float("irrcache_quality", "quality", d.irrcache_quality)?;
    if !(irrcache_quality > 0.0) {
        let name = if p.has("quality") { "quality" } else { "irrcache_quality" };
        return Err(p.loc().error(format!("{name} is {irrcache_quality}; expected a finite value > 0")));
    }
    let max = u32::MAX as i64;
    Ok(PhotonMapSettings {
        global_photons: int("global_photons", "globalPhotons", d.global_photons as i64, 0, max)? as usize,
        caustic_photons: int("caustic_photons", "causticPhotons", d.caustic_photons as i64, 0, max)? as usize,
        lookup_size: int("lookup_size", "lookupSize", d.lookup_size as i64, 1, 4096)? as usize,
        gather_lookup_size: int("gather_lookup_size", "gatherLookupSize", d.gather_lookup_size as i64, 1, 4096)?
            as usize,
        global_lookup_radius: float("global_lookup_radius", "globalLookupRadius", d.global_lookup_radius)?,
        caustic_lookup_radius: float("caustic_lookup_radius", "causticLookupRadius", d.caustic_lookup_radius)?,
        direct_samples: int("direct_samples", "directSamples", d.direct_samples as i64, 0, max)? as u32,
        glossy_samples: int("glossy_samples", "glossySamples", d.glossy_samples as i64, 0, max)? as u32,
        gather_samples: int("gather_samples", "gatherSamples", d.gather_samples as i64, 0, max)? as u32,
        max_depth: int("max_depth", "maxDepth", d.max_depth as i64, -1, i32::MAX as i64)? as i32,
        rr_depth: int("rr_depth", "rrDepth", d.rr_depth as i64, 1, i32::MAX as i64)? as i32,
        kernel,
        specular_threshold: float("specular_threshold", "specularThreshold", d.specular_threshold)?,
        direct_visualization: p.bool("direct_visualization", d.direct_visualization)?,
        irradiance_cache: p.bool("irradiance_cache", d.irradiance_cache)?,
        irrcache_quality,
        irrcache_resolution: int("irrcache_resolution", "resolution", d.irrcache_resolution as i64, 1, 256)? as u32,
        irrcache_gradients: if p.has("gradients") {
            p.bool("gradients", d.irrcache_gradients)?
        } else {
            p.bool("irrcache_gradients", d.irrcache_gradients)?
        },
    })
}

/// `<integrator type="vcm">`, `"bdpt"`, `"lighttracer"` / `"ptracer"`: the parameter table of
/// [`crate::integrator::vcm`].
fn bidir_settings(p: &Params, ty: &str) -> Result<BidirSettings, SceneError> {
    let mode = match ty {
        "vcm" => match p.string("mode", "vcm")? {
            "vcm" => BidirMode::Vcm,
            "bpm" => BidirMode::Bpm,
            "ppm" => BidirMode::Ppm,
            other => {
                let loc = p.get("mode").map(|q| &q.loc).unwrap_or(p.loc());
                return Err(loc.error(format!("unknown vcm mode '{other}' (expected vcm, bpm or ppm)")));
            }
        },
        "bdpt" => BidirMode::Bdpt,
        // bpm, vcm:bpm, vcm:ppm: the type fixes the mode (a `mode` parameter is then unknown).
        other => BidirMode::from_name(other).unwrap_or(BidirMode::LightTrace),
    };
    let d = BidirSettings::new(mode);
    let loc_of = |n: &'static str| p.get(n).map(|q| &q.loc).unwrap_or(p.loc());
    let mut s = BidirSettings {
        max_depth: p.int_in("max_depth", d.max_depth as i64, -1, i32::MAX as i64)? as i32,
        rr_depth: p.int_in("rr_depth", d.rr_depth as i64, 1, i32::MAX as i64)? as i32,
        ..d
    };
    s.mis_power = match p.string("heuristic", "power")? {
        "power" => 2.0,
        "balance" => 1.0,
        other => {
            return Err(loc_of("heuristic").error(format!("unknown heuristic '{other}' (expected power or balance)")));
        }
    };
    if mode == BidirMode::Vcm || mode == BidirMode::Bpm || mode == BidirMode::Ppm {
        let rf = p.float("radius_factor", d.radius_factor)?;
        if !(rf > 0.0) || !rf.is_finite() {
            return Err(loc_of("radius_factor")
                .error(format!("parameter 'radius_factor' of {} is {rf}; expected a finite value > 0", p.what())));
        }
        let alpha = p.float("alpha", d.alpha)?;
        if !(alpha > 0.0 && alpha <= 1.0) {
            return Err(loc_of("alpha")
                .error(format!("parameter 'alpha' of {} is {alpha}; expected a value in (0, 1]", p.what())));
        }
        s.radius_factor = rf;
        s.alpha = alpha;
    }
    Ok(s)
}

/// `<integrator type="ppm">`, `"sppm"`, `"pppm"`: the parameters of the table in
/// [`crate::progressive`], snake_case or the camelCase names listed there.
fn progressive_settings(p: &Params, method: ProgressiveMethod) -> Result<ProgressiveSettings, SceneError> {
    let d = ProgressiveSettings::new(method);
    // The name the file uses (the camelCase one when present).
    let name = |snake: &'static str, camel: Option<&'static str>| match camel {
        Some(c) if p.has(c) => c,
        _ => snake,
    };
    let int = |snake: &'static str, camel: Option<&'static str>, default: i64, lo: i64, hi: i64| {
        p.int_in(name(snake, camel), default, lo, hi)
    };
    let float =
        |snake: &'static str, camel: Option<&'static str>, default: f32| -> Result<(f32, &'static str), SceneError> {
            let n = name(snake, camel);
            Ok((p.float(n, default)?, n))
        };
    let loc_of = |n: &'static str| p.get(n).map(|q| &q.loc).unwrap_or(p.loc());
    let error = |n: &'static str, v: f32, expected: &str| {
        let loc = loc_of(n);
        loc.error(format!("parameter '{n}' of {} is {v}; expected {expected}", p.what()))
    };
    let photons_per_pass = int("photons_per_pass", Some("photonCount"), d.photons_per_pass as i64, 1, u32::MAX as i64)?;
    let (initial_radius, n) = float("initial_radius", Some("initialRadius"), d.initial_radius)?;
    if !(initial_radius >= 0.0) || !initial_radius.is_finite() {
        return Err(error(n, initial_radius, "a finite value ≥ 0 (0: automatic)"));
    }
    let (alpha, n) = float("alpha", None, d.alpha)?;
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(error(n, alpha, "a value in (0, 1)"));
    }
    let (specular_threshold, n) = float("specular_threshold", Some("specularThreshold"), d.specular_threshold)?;
    if !(specular_threshold >= 0.0) || !specular_threshold.is_finite() {
        return Err(error(n, specular_threshold, "a finite value ≥ 0"));
    }
    let passes_name = name("passes", Some("maxPasses"));
    let passes = p.int(passes_name, d.passes)?;
    if passes < -1 || passes == 0 {
        let loc = loc_of(passes_name);
        return Err(loc.error(format!(
            "parameter '{passes_name}' of {} is {passes}; expected -1 (until the time budget) or a count ≥ 1",
            p.what()
        )));
    }
    let ppm_samples = if method == ProgressiveMethod::Ppm {
        p.int_in("ppm_samples", d.ppm_samples as i64, 1, 4096)? as u32
    } else {
        d.ppm_samples
    };
    let eye_samples = if method == ProgressiveMethod::Ppm {
        d.eye_samples
    } else {
        p.int_in("eye_samples", d.eye_samples as i64, 0, 1024)? as u32
    };
    Ok(ProgressiveSettings {
        method,
        photons_per_pass: photons_per_pass as usize,
        initial_radius,
        alpha,
        max_depth: int("max_depth", Some("maxDepth"), d.max_depth as i64, -1, i32::MAX as i64)? as i32,
        rr_depth: int("rr_depth", Some("rrDepth"), d.rr_depth as i64, 1, i32::MAX as i64)? as i32,
        passes,
        ppm_samples,
        eye_samples,
        specular_threshold,
    })
}
