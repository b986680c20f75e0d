//! Mitsuba 3 XML scene loader.
//!
//! Two phases, as pbrt-v4: [`parse`] turns the XML (with `<default>`/`$name` substitution,
//! `<include>`, `<ref>`, `<alias>` and transforms) into an untyped tree of objects that
//! remember their file, line and element; [`build`] then constructs the typed scene, reading
//! each plugin's parameters with Mitsuba 3's names and defaults. Every parameter that no
//! plugin reads is an error naming the file, line and element (Mitsuba's "unreferenced
//! property"), as are unknown plugin types, wrong value types, NaN/Inf values and singular
//! transforms. Recoverable oddities (e.g. a sample count rounded for a sampler's pattern) become warnings.
//!
//! Supported plugins: shapes `obj ply rectangle disk sphere cube shapegroup instance`; BSDFs
//! `diffuse dielectric thindielectric conductor roughconductor roughdielectric plastic
//! roughplastic twosided mask normalmap bumpmap principled principledthin blendbsdf null`; textures `bitmap`; emitters `area point spot
//! directional constant envmap`; sensors `perspective thinlens`; film `hdrfilm`; rfilters
//! `box gaussian tent`; samplers `independent stratified multijitter orthogonal ldsampler`; media `homogeneous`
//! (shapes' `interior`/`exterior`, the sensor's medium) with phase functions `isotropic hg`. The `<integrator>` element is handed out
//! unbuilt ([`Loaded::integrator`], a format-neutral [`PluginSpec`]): the estimators sit
//! above the scene, and `crate::job` builds their settings from it with the registry.

mod bsdfs;
mod build;
mod emitters;
mod integrators;
mod media;
mod parse;
mod sensors;
mod shapes;
mod textures;
mod tree;
mod values;
mod volumes;

pub use tree::Loc;
pub use values::ior_by_name;

use crate::math::SamplerSpec;
use crate::scene::params::PluginSpec;
use crate::scene::{Scene, SceneError};
use std::path::{Path, PathBuf};

/// Options for loading a scene.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// `-D name=value` overrides of `<default name=... value=...>` parameters.
    pub defaults: Vec<(String, String)>,
}

/// A loaded scene with the loader's warnings (each names file, line and element) and what
/// the file says about rendering it.
#[derive(Debug)]
pub struct Loaded {
    pub scene: Scene,
    /// The `<integrator>` element, unbuilt (None when the file has none: Mitsuba's default,
    /// `path`).
    pub integrator: Option<PluginSpec>,
    /// The sensor's `<sampler>` `sample_count` (4 by default) and `seed` (0).
    pub spp: u32,
    pub seed: u64,
    /// The sensor's sampler pattern (independent when the file names none).
    pub sampler: SamplerSpec,
    pub warnings: Vec<String>,
    /// Every file the scene read besides the main document: included XML files first, then
    /// meshes, bitmaps and environment maps, as resolved paths (what a remote worker needs
    /// to load the same scene).
    pub files: Vec<PathBuf>,
}

/// Loads a scene file; relative paths inside it resolve against its directory.
pub fn load_file(path: &Path, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SceneError::File { file: path.to_path_buf(), message: format!("cannot read scene file: {e}") })?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    load_str(&text, &path.to_string_lossy(), &dir, opts)
}

/// Loads a scene from a string. `name_for_messages` names it in errors and warnings;
/// `base_dir` resolves relative paths (includes, meshes, textures).
pub fn load_str(xml: &str, name_for_messages: &str, base_dir: &Path, opts: &LoadOptions) -> Result<Loaded, SceneError> {
    let parsed = parse::parse(xml, Path::new(name_for_messages), base_dir, &opts.defaults)?;
    let built = build::build(&parsed.tree, base_dir, parsed.warnings)?;
    let scene = Scene::new(built.parts)?;
    let mut files = parsed.includes;
    files.extend(built.files);
    Ok(Loaded {
        scene,
        integrator: built.integrator,
        spp: built.spp,
        seed: built.seed,
        sampler: built.sampler,
        warnings: built.warnings,
        files,
    })
}
