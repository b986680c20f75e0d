//! Integrators: estimators over the same building blocks (scene queries, BSDFs, light
//! sampling, photon maps). Each has a settings struct apart from the algorithm.

pub mod aov;
pub mod direct;
pub mod irradiance_cache;
pub mod moment;
pub mod path;
pub mod photon_map;
pub mod ppb;
pub mod vcm;
pub mod volpath;

pub use aov::{AovIntegrator, AovKind, AovSettings};
pub use direct::{DirectIntegrator, DirectSettings};
pub use moment::{MomentIntegrator, MomentSettings};
pub use path::{PathIntegrator, PathSettings};
pub use photon_map::{PhotonMapSettings, PhotonMapper};
pub use ppb::PpbSettings;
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
    Direct(DirectSettings),
    /// `moment`: nested per-pixel integrators and the moments of their samples.
    Moment(MomentSettings),
    /// `aov`: what camera rays hit, beside nested per-pixel integrators.
    Aov(AovSettings),
    /// `ppm`, `sppm`, `pppm`: driven pass by pass by [`crate::progressive::ProgressiveRenderer`],
    /// not by [`Integrator`].
    Progressive(ProgressiveSettings),
    /// `lighttracer`/`ptracer`, `bdpt`, `vcm` (modes vcm, bpm, ppm): rendered iteration by
    /// iteration by [`vcm::BidirRenderer`], not by [`Integrator`].
    Bidir(BidirSettings),
    /// `ppb`: progressive photon beams, rendered pass by pass by [`ppb::PpbRenderer`].
    Ppb(PpbSettings),
}

impl Default for IntegratorSettings {
    fn default() -> Self {
        IntegratorSettings::Path(PathSettings::default())
    }
}

impl IntegratorSettings {
    pub fn name(&self) -> &'static str {
        match self {
            IntegratorSettings::Path(s) => s.name(),
            IntegratorSettings::PhotonMap(_) => "photonmapper",
            IntegratorSettings::Direct(_) => "direct",
            IntegratorSettings::Moment(_) => "moment",
            IntegratorSettings::Aov(_) => "aov",
            IntegratorSettings::Progressive(p) => p.method.name(),
            IntegratorSettings::Bidir(b) => b.mode.name(),
            IntegratorSettings::Ppb(_) => "ppb",
        }
    }

    /// True when camera rays do not see emitters (`hide_emitters`; `moment` and `aov` give
    /// their first nested integrator's, false without one).
    pub fn hides_emitters(&self) -> bool {
        match self {
            IntegratorSettings::Path(s) => s.hide_emitters,
            IntegratorSettings::PhotonMap(s) => s.hide_emitters,
            IntegratorSettings::Direct(s) => s.hide_emitters,
            IntegratorSettings::Moment(m) => m.nested.first().is_some_and(|n| n.1.hides_emitters()),
            IntegratorSettings::Aov(a) => a.nested.first().is_some_and(|n| n.1.hides_emitters()),
            IntegratorSettings::Progressive(s) => s.hide_emitters,
            IntegratorSettings::Bidir(s) => s.hide_emitters,
            IntegratorSettings::Ppb(s) => s.hide_emitters,
        }
    }

    /// True for the progressive family (rendered by [`crate::progressive`], not [`Integrator`]).
    pub fn is_progressive(&self) -> bool {
        matches!(self, IntegratorSettings::Progressive(_))
    }

    /// True for the integrators rendered sample by sample along camera rays ([`Integrator`]):
    /// those `moment` and `aov` can nest.
    pub fn is_per_pixel(&self) -> bool {
        !matches!(self, IntegratorSettings::Progressive(_) | IntegratorSettings::Bidir(_) | IntegratorSettings::Ppb(_))
    }

    /// (max_depth, rr_depth): every integrator has both but `direct` (max_depth 2, since it
    /// sees emitters and the light they send to the first surface) and `aov` without a
    /// nested integrator (1); `moment` and `aov` give their first nested integrator's.
    pub fn depths(&self) -> (i32, i32) {
        match self {
            IntegratorSettings::Direct(_) => (2, 5),
            IntegratorSettings::Moment(m) => m.nested[0].1.depths(),
            IntegratorSettings::Aov(a) => a.nested.first().map_or((1, 5), |n| n.1.depths()),
            IntegratorSettings::Path(s) => (s.max_depth, s.rr_depth),
            IntegratorSettings::PhotonMap(s) => (s.max_depth, s.rr_depth),
            IntegratorSettings::Progressive(s) => (s.max_depth, s.rr_depth),
            IntegratorSettings::Bidir(s) => (s.max_depth, s.rr_depth),
            IntegratorSettings::Ppb(s) => (s.max_depth, s.rr_depth),
        }
    }

    /// The same settings with another max_depth and rr_depth (those of `moment`'s and `aov`'s
    /// nested integrators; `direct` has none).
    pub fn with_depths(mut self, max_depth: i32, rr_depth: i32) -> IntegratorSettings {
        match &mut self {
            IntegratorSettings::Direct(_) => {}
            IntegratorSettings::Moment(m) => {
                for n in &mut m.nested {
                    n.1 = n.1.clone().with_depths(max_depth, rr_depth);
                }
            }
            IntegratorSettings::Aov(a) => {
                for n in &mut a.nested {
                    n.1 = n.1.clone().with_depths(max_depth, rr_depth);
                }
            }
            IntegratorSettings::Path(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
            IntegratorSettings::PhotonMap(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
            IntegratorSettings::Progressive(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
            IntegratorSettings::Bidir(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
            IntegratorSettings::Ppb(s) => (s.max_depth, s.rr_depth) = (max_depth, rr_depth),
        }
        self
    }
}

/// A per-pixel estimator of radiance along camera rays, with whatever its preprocess built.
#[derive(Debug)]
pub enum Integrator {
    Path(PathIntegrator),
    PhotonMap(Box<PhotonMapper>),
    Direct(DirectIntegrator),
    Moment(Box<MomentIntegrator>),
    Aov(Box<AovIntegrator>),
}

impl Integrator {
    /// The registry name.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Path(p) => p.settings.name(),
            Integrator::PhotonMap(_) => "photonmapper",
            Integrator::Direct(_) => "direct",
            Integrator::Moment(_) => "moment",
            Integrator::Aov(_) => "aov",
        }
    }

    /// The nested integrators of `moment` and `aov` (empty for the others).
    pub fn nested(&self) -> &[(String, Integrator)] {
        match self {
            Integrator::Moment(m) => &m.nested,
            Integrator::Aov(a) => &a.nested,
            _ => &[],
        }
    }

    /// Messages from the preprocess (empty for integrators without one).
    pub fn warnings(&self) -> Vec<String> {
        match self {
            Integrator::PhotonMap(p) => p.warnings.clone(),
            _ => self.nested().iter().flat_map(|(_, i)| i.warnings()).collect(),
        }
    }

    /// The extra film channels each sample writes (Mitsuba's AOV names; empty for the
    /// integrators that write radiance only).
    pub fn channel_names(&self) -> Vec<String> {
        match self {
            Integrator::Moment(m) => m.channel_names(),
            Integrator::Aov(a) => a.channel_names(),
            _ => Vec::new(),
        }
    }

    /// True when camera rays do not see emitters (`hide_emitters`).
    pub fn hides_emitters(&self) -> bool {
        match self {
            Integrator::Path(p) => p.settings.hide_emitters,
            Integrator::PhotonMap(p) => p.settings.hide_emitters,
            Integrator::Direct(d) => d.settings.hide_emitters,
            Integrator::Moment(_) | Integrator::Aov(_) => self.nested().first().is_some_and(|n| n.1.hides_emitters()),
        }
    }

    /// Radiance along the camera ray `ray`, writing the sample's extra channels (as many as
    /// [`Integrator::channel_names`]) into `channels`.
    #[inline]
    pub fn sample(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler, channels: &mut [f32]) -> Color {
        match self {
            Integrator::Moment(m) => m.sample(scene, ray, sampler, channels),
            Integrator::Aov(a) => a.sample(scene, ray, sampler, channels),
            _ => self.li(scene, ray, sampler),
        }
    }

    /// Rough cost of one camera sample relative to a path-traced one (sizes render passes).
    pub fn relative_cost(&self) -> u32 {
        match self {
            Integrator::Path(_) => 1,
            Integrator::Direct(d) => (1 + d.settings.emitter_samples + d.settings.bsdf_samples).div_ceil(4).max(1),
            Integrator::Moment(_) | Integrator::Aov(_) => {
                self.nested().iter().map(|(_, i)| i.relative_cost()).sum::<u32>().max(1)
            }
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
        match self {
            Integrator::PhotonMap(p) => p.flush_counters(),
            _ => self.nested().iter().for_each(|(_, i)| i.flush_counters()),
        }
    }

    /// Radiance arriving along `ray` (towards its origin).
    #[inline]
    pub fn li(&self, scene: &Scene, ray: &Ray, sampler: &mut Sampler) -> Color {
        match self {
            Integrator::Path(p) => p.li(scene, ray, sampler),
            Integrator::PhotonMap(p) => p.li(scene, ray, sampler),
            Integrator::Direct(d) => d.li(scene, ray, sampler),
            // Their radiance; their channels need [`Integrator::sample`].
            Integrator::Moment(_) | Integrator::Aov(_) => {
                let mut channels = vec![0.0; self.channel_names().len()];
                self.sample(scene, ray, sampler, &mut channels)
            }
        }
    }
}
