//! Integrators: estimators over the same building blocks (scene queries, BSDFs, light
//! sampling). Each has a settings struct apart from the algorithm.

pub mod path;

pub use path::{PathIntegrator, PathSettings};

use crate::geometry::Ray;
use crate::math::{Color, Sampler};
use crate::scene::Scene;

/// The integrator chosen by the scene's `<integrator>` element (or the CLI).
#[derive(Clone, Debug, PartialEq)]
pub enum IntegratorSettings {
    Path(PathSettings),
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
        }
    }

    /// Names accepted by `--integrator` and `<integrator type=...>`.
    pub const NAMES: &'static [&'static str] = &["path"];

    /// Default settings for an integrator name.
    pub fn from_name(name: &str) -> Option<IntegratorSettings> {
        match name {
            "path" => Some(IntegratorSettings::Path(PathSettings::default())),
            _ => None,
        }
    }
}

/// A per-pixel estimator of radiance along camera rays.
#[derive(Clone, Debug)]
pub enum Integrator {
    Path(PathIntegrator),
}

impl Integrator {
    pub fn new(settings: &IntegratorSettings) -> Integrator {
        match settings {
            IntegratorSettings::Path(s) => Integrator::Path(PathIntegrator::new(s.clone())),
        }
    }

    /// Radiance arriving along `ray` (towards its origin).
    #[inline]
    pub fn li(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler) -> Color {
        match self {
            Integrator::Path(p) => p.li(scene, ray, sampler),
        }
    }
}
