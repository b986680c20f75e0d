//! `photonmapper`'s parameter parser (the table in [`super`]): snake_case names,
//! or Mitsuba 0.6's camelCase originals.

use super::PhotonMapSettings;
use crate::photon::Kernel;
use crate::scene::params::ParamSet;
use crate::scene::SceneError;

impl PhotonMapSettings {
    /// The settings from a parameter set (XML, `-P`, Python); unread parameters are left for
    /// the caller's [`ParamSet::finish`].
    pub fn from_params(p: &ParamSet) -> Result<PhotonMapSettings, SceneError> {
        let d = PhotonMapSettings::default();
        let int =
            |snake: &'static str, camel: &'static str, default: i64, lo: i64, hi: i64| -> Result<i64, SceneError> {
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
                return Err(p.error(format!("{name} is {v}; expected a finite value ≥ 0")));
            }
            Ok(v)
        };
        let cone = Kernel::Cone { k: 1.1 };
        let kernel = p.choice(
            "kernel",
            cone,
            &[("constant", Kernel::Constant), ("cone", cone), ("gaussian", Kernel::Gaussian)],
        )?;
        let irrcache_quality = float("irrcache_quality", "quality", d.irrcache_quality)?;
        if !(irrcache_quality > 0.0) {
            let name = if p.has("quality") { "quality" } else { "irrcache_quality" };
            return Err(p.error(format!("{name} is {irrcache_quality}; expected a finite value > 0")));
        }
        use super::{CausticKernel, VolumeEstimate};
        let volume_estimate = p.choice(
            "volume_estimate",
            VolumeEstimate::Bre,
            &[("bre", VolumeEstimate::Bre), ("raymarch", VolumeEstimate::RayMarch)],
        )?;
        let caustic_kernel = p.choice(
            "caustic_kernel",
            CausticKernel::Knn,
            &[("knn", CausticKernel::Knn), ("differential", CausticKernel::Differential)],
        )?;
        let differential_scale = float("differential_scale", "differential_scale", d.differential_scale)?;
        if !(differential_scale > 0.0) {
            return Err(p.error(format!("differential_scale is {differential_scale}; expected a finite value > 0")));
        }
        let differential_min_radius =
            float("differential_min_radius", "differential_min_radius", d.differential_min_radius)?;
        let differential_max_radius =
            float("differential_max_radius", "differential_max_radius", d.differential_max_radius)?;
        if !(differential_max_radius > 0.0 && differential_min_radius <= differential_max_radius) {
            return Err(p.error(format!(
                "differential_min_radius {differential_min_radius} and differential_max_radius \
                 {differential_max_radius}: expected 0 ≤ min ≤ max and max > 0"
            )));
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
            precomputed_irradiance: p.bool("precomputed_irradiance", d.precomputed_irradiance)?,
            precomputed_caustics: p.bool("precomputed_caustics", d.precomputed_caustics)?,
            hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
            volume_photons: int("volume_photons", "volumePhotons", d.volume_photons as i64, 0, max)? as usize,
            volume_lookup_size: int("volume_lookup_size", "volumeLookupSize", d.volume_lookup_size as i64, 1, 4096)?
                as usize,
            volume_lookup_radius: float("volume_lookup_radius", "volumeLookupRadius", d.volume_lookup_radius)?,
            volume_estimate,
            volume_medium_tags: d.volume_medium_tags,
            step_size: float("step_size", "stepSize", d.step_size)?,
            caustic_kernel,
            differential_scale,
            differential_min_radius,
            differential_max_radius,
        })
    }
}
