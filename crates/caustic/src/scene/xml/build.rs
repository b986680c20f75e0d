//! Phase two: [`Tree`] → [`SceneParts`]. Each plugin reads its named parameters with
//! Mitsuba 3's defaults through [`Params`]; whatever a plugin did not read is an error.
//! BSDFs are in `bsdfs.rs`.

// `!(x > 0.0)` is used on purpose: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::sensors::SensorParts;
use super::shapes::Template;
use super::tree::{Kind, Loc, Tree, Value};
use crate::accel::Instancing;
use crate::bsdf::{Bsdf, Diffuse};
use crate::light::Light;
use crate::math::SamplerSpec;
use crate::medium::volume::Volume;
use crate::medium::Medium;
use crate::scene::params::PluginSpec;
use crate::scene::{SceneError, SceneParts};
use crate::shape::Shape;
use crate::texture::bitmap::SourceDepth;
use crate::texture::{Bitmap, MeshAttributeTexture, Texture};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub(super) struct Builder<'t> {
    pub(super) tree: &'t Tree,
    pub(super) main_dir: PathBuf,
    pub(super) warnings: Vec<String>,
    pub(super) shapes: Vec<Shape>,
    pub(super) bsdfs: Vec<Bsdf>,
    pub(super) lights: Vec<Light>,
    pub(super) bsdf_index: HashMap<usize, u32>,
    pub(super) bsdf_values: HashMap<usize, Bsdf>,
    pub(super) default_bsdf: Option<u32>,
    pub(super) black_bsdf: Option<u32>,
    pub(super) textures: HashMap<usize, Texture>,
    pub(super) bitmaps: HashMap<(PathBuf, bool), (Arc<Bitmap>, SourceDepth)>,
    pub(super) groups: HashMap<usize, Arc<Vec<Template>>>,
    /// Shapegroups already built into `shapes` for instancing: object → group index.
    pub(super) group_index: HashMap<usize, u32>,
    pub(super) instancing: Instancing,
    /// Objects being built, to report reference cycles instead of recursing forever.
    pub(super) stack: Vec<usize>,
    pub(super) degenerate_warned: HashSet<usize>,
    /// Every external file the scene reads (meshes, bitmaps, environment maps), resolved.
    pub(super) files: Vec<PathBuf>,
    /// The shape each area emitter object is attached to.
    pub(super) emitter_owner: HashMap<usize, usize>,
    /// The `mesh_attribute` textures made, and where, to bind once the shapes are built.
    pub(super) mesh_attribute_textures: Vec<(Arc<MeshAttributeTexture>, Loc)>,
    /// `<volume>` objects built (a grid file is read once however often it is referenced).
    pub(super) volumes: HashMap<usize, Arc<Volume>>,
    /// The media built (`Scene::media`) and the object each came from.
    pub(super) media: Vec<Medium>,
    pub(super) medium_index: HashMap<usize, u32>,
}

/// What the builder makes of a document: the world, and how the file asks to render it.
pub(super) struct Built {
    pub(super) parts: SceneParts,
    /// The `<integrator>` element's type and parameters (None: the file has none).
    pub(super) integrator: Option<PluginSpec>,
    /// The sensor's `<sampler>`: sample_count and seed.
    pub(super) spp: u32,
    pub(super) seed: u64,
    pub(super) sampler: SamplerSpec,
    pub(super) warnings: Vec<String>,
    pub(super) files: Vec<PathBuf>,
}

/// Builds the scene parts from a parsed tree.
pub(super) fn build(tree: &Tree, main_dir: &Path, warnings: Vec<String>) -> Result<Built, SceneError> {
    let mut b = Builder::new(tree, main_dir, warnings);
    let (parts, integrator, spp, seed, sampler) = b.scene()?;
    Ok(Built { parts, integrator, spp, seed, sampler, warnings: b.warnings, files: b.files })
}

impl<'t> Builder<'t> {
    pub(super) fn new(tree: &'t Tree, main_dir: &Path, warnings: Vec<String>) -> Builder<'t> {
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
            group_index: HashMap::new(),
            instancing: Instancing::default(),
            stack: Vec::new(),
            degenerate_warned: HashSet::new(),
            files: Vec::new(),
            emitter_owner: HashMap::new(),
            mesh_attribute_textures: Vec::new(),
            volumes: HashMap::new(),
            media: Vec::new(),
            medium_index: HashMap::new(),
        }
    }
}

impl<'t> Builder<'t> {
    /// Records an external file the scene reads (once each, in reading order).
    pub(super) fn note_file(&mut self, path: &Path) {
        if !self.files.iter().any(|f| f == path) {
            self.files.push(path.to_path_buf());
        }
    }

    /// Where relative file names are looked for after their own file's directory: the
    /// `<path>` folders, then the main scene's directory.
    pub(super) fn search_dirs(&self) -> Vec<PathBuf> {
        let mut v = self.tree.search_paths.clone();
        v.push(self.main_dir.clone());
        v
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

    fn scene(&mut self) -> Result<(SceneParts, Option<PluginSpec>, u32, u64, SamplerSpec), SceneError> {
        let tree = self.tree;
        let mut sensor: Option<SensorParts> = None;
        let mut integrator: Option<(PluginSpec, usize)> = None;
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
                // Built (and checked) here; media use it where they reference it.
                Kind::Volume => {
                    self.volume_object(o)?;
                }
                // An area emitter, film, sampler or filter declared at the top level with an
                // id is built where it is referenced (Mitsuba allows any object there).
                Kind::Emitter | Kind::Film | Kind::Sampler | Kind::Rfilter | Kind::Medium | Kind::Phase
                    if self.declaration(o) => {}
                Kind::Medium | Kind::Phase => {
                    return Err(obj.loc.error(format!(
                        "a top-level <{}> needs an id (a shape's interior/exterior or the sensor refers to it with <ref id=…/>)",
                        obj.kind.tag()
                    )))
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
        self.bind_mesh_attributes()?;
        if self.bsdfs.is_empty() {
            // Scene::new requires every shape's BSDF to exist; keep the list non-empty.
            self.default_bsdf();
        }
        let parts = SceneParts {
            shapes: std::mem::take(&mut self.shapes),
            bsdfs: std::mem::take(&mut self.bsdfs),
            lights: std::mem::take(&mut self.lights),
            camera: sensor.camera,
            filter: sensor.filter,
            instancing: std::mem::take(&mut self.instancing),
            media: std::mem::take(&mut self.media),
            camera_medium: sensor.medium,
        };
        Ok((parts, integrator.map(|(s, _)| s), sensor.spp, sensor.seed, sensor.sampler))
    }

    /// True for a top-level object with an id that only a `<ref>` instantiates: an area
    /// emitter (its shape is the referencing one), a film, sampler or rfilter (their sensor).
    /// One that nothing references is a warning.
    fn declaration(&mut self, o: usize) -> bool {
        let obj = &self.tree.objects[o];
        let declared = obj.id.is_some() && (obj.kind != Kind::Emitter || obj.ty == "area");
        if declared {
            let referenced = self
                .tree
                .objects
                .iter()
                .skip(1)
                .any(|x| x.props.iter().any(|p| matches!(p.value, Value::Object(r) if r == o)));
            if !referenced {
                let loc = obj.loc.clone();
                self.warn(&loc, "declared with an id at the top level but never referenced: not used");
            }
        }
        declared
    }

    pub(super) fn black_bsdf(&mut self) -> u32 {
        if let Some(i) = self.black_bsdf {
            return i;
        }
        let i = self.bsdfs.len() as u32;
        self.bsdfs.push(Bsdf::Diffuse(Diffuse::new(Texture::constant(0.0))));
        self.black_bsdf = Some(i);
        i
    }

    pub(super) fn default_bsdf(&mut self) -> u32 {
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
}
