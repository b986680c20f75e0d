//! Integrators: estimators over the same building blocks (scene queries, BSDFs, light
//! sampling, photon maps). Each has a settings struct apart from the algorithm.

pub mod irradiance_cache;
pub mod path;
pub mod photon_map;

pub use path::{PathIntegrator, PathSettings};
pub use photon_map::{PhotonMapSettings, PhotonMapper};

use crate::geometry::Ray;
use crate::math::{Color, Sampler};
use crate::photon::tracer::TraceProgress;
use crate::progressive::{ProgressiveMethod, ProgressiveSettings};
use crate::scene::Scene;
use std::sync::atomic::AtomicBool;

/// The integrator chosen by the scene's `<integrator>` element (or the CLI).
#[derive(Clone, Debug, PartialEq)]
pub enum IntegratorSettings {
    Path(PathSettings),
    PhotonMap(PhotonMapSettings),
    /// `ppm`, `sppm`, `pppm`: driven pass by pass by [`crate::progressive::ProgressiveRenderer`],
    /// not by [`Integrator`].
    Progressive(ProgressiveSettings),
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings::Path(PathSettings::default())
    }
}

impl IntegratorSettings {
    pub fn name(&self) -> &'static str {
        match self {
            IntegratorSettings::Path(_) => "path",
            IntegratorSettings::PhotonMap(_) => "photonmapper",
            IntegratorSettings::Progressive(p) => p.method.name(),
        }
    }

    /// Names accepted by `--integrator` and `<integrator type=...>`.
    pub const NAMES: &'static [&'static str] = &["path", "photonmapper", "ppm", "sppm", "pppm"];

    /// True for the progressive family (rendered by [`crate::progressive`], not [`Integrator`]).
    pub fn is_progressive(&self) -> bool {
        matches!(self, IntegratorSettings::Progressive(_))
    }

    /// Default settings for an integrator name.
    pub fn from_name(name: &str) -> Option<IntegratorSettings> {
        match name {
            "path" => Some(IntegratorSettings::Path(PathSettings::default())),
            "photonmapper" => Some(IntegratorSettings::PhotonMap(PhotonMapSettings::default())),
            other => ProgressiveMethod::from_name(other)
                .map(|m| IntegratorSettings::Progressive(ProgressiveSettings::new(m))),
        }
    }
}

/// A per-pixel estimator of radiance along camera rays, with whatever its preprocess built.
#[derive(Debug)]
pub enum Integrator {
    Path(PathIntegrator),
    PhotonMap(Box<PhotonMapper>),
}

impl Integrator {
    /// Builds the scene's integrator, running its preprocess (photon tracing) to completion.
    pub fn new(scene: &Scene) -> Integrator {
        Integrator::build(scene, None, None, None)
    }

    /// Builds the scene's integrator; `stop` ends a preprocess early (what was computed is
    /// kept), `progress` reports photon tracing, and photon tracing ends after the batch in
    /// which `time_limit` runs out.
    ///
    /// # Panics
    /// For progressive settings ([`IntegratorSettings::is_progressive`]): those render pass by
    /// pass through [`crate::progressive::ProgressiveRenderer`]; callers dispatch on
    /// `is_progressive` first (as the CLI does).
    pub fn build(
        scene: &Scene,
        stop: Option<&AtomicBool>,
        progress: Option<&(dyn Fn(TraceProgress) + Sync)>,
        time_limit: Option<std::time::Duration>,
    ) -> Integrator {
        match &scene.integrator {
            IntegratorSettings::Path(s) => Integrator::Path(PathIntegrator::new(s.clone())),
            IntegratorSettings::PhotonMap(s) => Integrator::PhotonMap(Box::new(PhotonMapper::build(
                scene,
                s.clone(),
                scene.seed,
                stop,
                progress,
                time_limit,
            ))),
            IntegratorSettings::Progressive(p) => panic!(
                "integrator '{}' is progressive: render it with caustic::progressive::ProgressiveRenderer",
                p.method.name()
            ),
        }
    }

    /// Messages from the preprocess (empty for integrators without one).
    pub fn warnings(&self) -> &[String] {
        match self {
            Integrator::Path(_) => &[],
            Integrator::PhotonMap(p) => &p.warnings,
        }
    }

    /// Rough cost of one camera sample relative to a path-traced one (sizes render passes).
    pub fn relative_cost(&self) -> u32 {
        match self {
            Integrator::Path(_) => 1,
            Integrator::PhotonMap(p) => p.settings.gather_samples.max(p.settings.glossy_samples).max(1),
        }
    }

    /// Radiance arriving along `ray` (towards its origin).
    #[inline]
    pub fn li(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler) -> Color {
        match self {
            Integrator::Path(p) => p.li(scene, ray, sampler),
            Integrator::PhotonMap(p) => p.li(scene, ray, sampler),
        }
    }
}
