//! The job layer: what to render the world with. A [`RenderJob`] is the estimator's settings,
//! the samples (passes, iterations) and the seed; the scene ([`crate::scene::Scene`]) is the
//! world alone. Loading a Mitsuba XML file gives both ([`load_file`]): the scene loader hands
//! out the `<integrator>` element as a format-neutral parameter set, which [`registry`]
//! builds with the estimator's own parser. The CLI's `--integrator` / `-P name=value` and
//! Python's keywords go through the same parser ([`Overrides`]), so a parameter means the
//! same and is checked the same wherever it is written.

pub mod registry;
pub mod render;

use crate::integrator::IntegratorSettings;
use crate::math::SamplerSpec;
use crate::scene::params::{Origin, Param, ParamSet, PluginSpec};
use crate::scene::xml::{self, LoadOptions};
use crate::scene::{Scene, SceneError};
use std::path::{Path, PathBuf};

/// How to render a scene: estimator settings, samples per pixel (passes, iterations) and the
/// seed of every random stream (sampling, photon maps).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderJob {
    pub integrator: IntegratorSettings,
    pub spp: u32,
    pub seed: u64,
    /// The sensor's sampler: the pattern of the per-pixel estimators' camera samples.
    pub sampler: SamplerSpec,
}

/// Changes to the file's integrator: another estimator (`--integrator`, Python's
/// `integrator=`) and parameters on top (`-P name=value`, Python keywords).
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub integrator: Option<String>,
    pub params: Vec<Param>,
}

impl Overrides {
    /// `-P name=value` arguments (values are text, parsed as the parameter's type).
    pub fn with_cli_params(integrator: Option<&str>, args: &[String]) -> Result<Overrides, SceneError> {
        let mut params = Vec::new();
        for a in args {
            let bad = || SceneError::Param {
                origin: format!("-P {a}"),
                message: "expected NAME=VALUE (an integrator parameter, e.g. -P max_depth=8)".into(),
            };
            let (k, v) = a.split_once('=').ok_or_else(bad)?;
            if k.trim().is_empty() {
                return Err(bad());
            }
            params.push(Param::new(
                k.trim(),
                crate::scene::params::ParamValue::Text(v.to_string()),
                Origin::Other(format!("-P {a}")),
            ));
        }
        Ok(Overrides { integrator: integrator.map(str::to_string), params })
    }

    pub fn is_empty(&self) -> bool {
        self.integrator.is_none() && self.params.is_empty()
    }
}

/// The integrator a file asks for: its `<integrator>`, or Mitsuba's default (`path`).
pub fn file_integrator(spec: Option<&PluginSpec>) -> PluginSpec {
    spec.cloned().unwrap_or_else(|| PluginSpec {
        ty: "path".into(),
        params: ParamSet::new("the default integrator 'path'", Origin::Other("the scene's default integrator".into())),
    })
}

/// Builds the settings of `spec` changed by `ov`. With another estimator (`ov.integrator`),
/// the file's parameters are dropped except `max_depth` and `rr_depth`, which carry over
/// unless `ov` sets them (estimators compared on one scene sample the same paths); without,
/// `ov`'s parameters are set over the file's.
pub fn integrator_settings(spec: &PluginSpec, ov: &Overrides) -> Result<IntegratorSettings, SceneError> {
    match &ov.integrator {
        None => {
            let mut merged = spec.params.fresh();
            for p in &ov.params {
                merged.set(p.clone());
            }
            registry::settings(&PluginSpec { ty: spec.ty.clone(), params: merged })
        }
        Some(name) => {
            let file = registry::settings(spec)?;
            let what = format!("integrator '{name}'");
            let mut params = ParamSet::new(what.clone(), Origin::Other(what));
            for p in &ov.params {
                params.set(p.clone());
            }
            let chosen =
                registry::settings(&PluginSpec { ty: name.clone(), params: params.fresh() }).map_err(|e| match e {
                    // An unknown name given outside a file: say which option gave it.
                    SceneError::Param { message, .. } if registry::lookup(name).is_none() => {
                        SceneError::Param { origin: format!("--integrator {name}"), message }
                    }
                    e => e,
                })?;
            let (file_max, file_rr) = file.depths();
            let (max, rr) = chosen.depths();
            let max = if params.has_any(&["max_depth", "maxDepth"]) { max } else { file_max };
            let rr = if params.has_any(&["rr_depth", "rrDepth"]) { rr } else { file_rr };
            Ok(chosen.with_depths(max, rr))
        }
    }
}

/// A loaded scene with its job, the loader's warnings and the files it read.
#[derive(Debug)]
pub struct Loaded {
    pub scene: Scene,
    pub job: RenderJob,
    /// The file's `<integrator>` as written (what overrides apply to).
    pub integrator_spec: PluginSpec,
    pub warnings: Vec<String>,
    pub files: Vec<PathBuf>,
}

impl Loaded {
    fn from_xml(l: xml::Loaded, ov: &Overrides) -> Result<Loaded, SceneError> {
        let spec = file_integrator(l.integrator.as_ref());
        let integrator = integrator_settings(&spec, ov)?;
        let mut warnings = l.warnings;
        warnings.extend(registry::sampler_warning(&integrator, l.sampler));
        let requested = ov.integrator.as_deref().unwrap_or(&spec.ty);
        warnings.extend(registry::integrator_warnings(&l.scene, requested, &integrator));
        Ok(Loaded {
            scene: l.scene,
            job: RenderJob { integrator, spp: l.spp, seed: l.seed, sampler: l.sampler },
            integrator_spec: spec,
            warnings,
            files: l.files,
        })
    }
}

/// Loads a scene file and its job; relative paths inside it resolve against its directory.
pub fn load_file(path: &Path, opts: &LoadOptions, ov: &Overrides) -> Result<Loaded, SceneError> {
    Loaded::from_xml(xml::load_file(path, opts)?, ov)
}

/// Loads a scene and its job from a string ([`xml::load_str`]).
pub fn load_str(
    text: &str,
    name_for_messages: &str,
    base_dir: &Path,
    opts: &LoadOptions,
    ov: &Overrides,
) -> Result<Loaded, SceneError> {
    Loaded::from_xml(xml::load_str(text, name_for_messages, base_dir, opts)?, ov)
}
