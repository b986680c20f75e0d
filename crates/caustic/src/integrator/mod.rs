//! Integrators: estimators over the same building blocks (scene queries, BSDFs, light
//! sampling, photon maps). Each has a settings struct apart from the algorithm.

pub mod irradiance_cache;
pub mod path;
pub mod photon_map;
pub mod vcm;

pub use path::{PathIntegrator, PathSettings};
pub use photon_map::{PhotonMapSettings, PhotonMapper};
pub use vcm::{BidirMode, BidirSettings};

use crate::geometry::Ray;
use crate::math::{Color, Sampler};
use crate::progressive::ProgressiveSettings;
use crate::scene::Scene;

/// The settings of every estimator family: what a job renders with (`crate::job::RenderJob`),
/// read by the registry (`crate::job::registry`) from the scene's `<integrator>`, `-P` or
/// Python keywords, and turned into a renderer of passes by `crate::job::registry::build`.
#[derive(Clone, Debug, PartialEq)]
pub enum IntegratorSettings {
    Path(PathSettings),
    PhotonMap(PhotonMapSettings),
    /// `ppm`, `sppm`, `pppm`: driven pass by pass by [`crate::progressive::ProgressiveRenderer`],
    /// not by [`Integrator`].
    Progressive(ProgressiveSettings),
    /// `lighttracer`/`ptracer`, `bdpt`, `vcm` (modes vcm, bpm, ppm): rendered iteration by
    /// iteration by [`vcm::BidirRenderer`], not by [`Integrator`].
    Bidir(BidirSettings),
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
            IntegratorSettings::Bidir(b) => b.mode.name(),
        }
    }

    /// True for the progressive family (rendered by [`crate::progressive`], not [`Integrator`]).
    pub fn is_progressive(&self) -> bool {
        matches!(self, IntegratorSettings::Progressive(_))
    }

    /// (max_depth, rr_depth): every integrator has both.
    pub fn depths(&self) -> (i32, i32) {
        match self {
            IntegratorSettings::Path(s) => (s.max_depth, s.rr_depth),
            IntegratorSettings::PhotonMap(s) => (s.max_depth, s.rr_depth),
            IntegratorSettings::Progressive(s) => (s.max_depth, s.rr_depth),
            IntegratorSettings::Bidir(s) => (s.max_depth, s.rr_depth),
        }
    }

    /// The same settings with another max_depth and rr_depth.
    pub fn with_depths(mut self, max_depth: i32, rr_depth: i32) -> IntegratorSettings {
        match &mut self {
            IntegratorSettings::Path(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
            IntegratorSettings::PhotonMap(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
            IntegratorSettings::Progressive(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
            IntegratorSettings::Bidir(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
        }
        self
    }
}

/// A per-pixel estimator of radiance along camera rays, with whatever its preprocess built.
#[derive(Debug)]
pub enum Integrator {
    Path(PathIntegrator),
    PhotonMap(Box<PhotonMapper>),
}

impl Integrator {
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
            Integrator::PhotonMap(p) => {
                let s = &p.settings;
                // Primary ray, light samples, gather rays: a path-traced sample is about four.
                (1 + s.direct_samples + s.gather_samples.max(s.glossy_samples)).div_ceil(4).max(1)
            }
        }
    }

    /// Adds this thread's counts of work into the integrator's totals (the photon mapper's
    /// [`PhotonMapper::work`]); the render loop calls it after every tile.
    pub fn flush_counters(&self) {
        if let Integrator::PhotonMap(p) = self {
            p.flush_counters();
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
