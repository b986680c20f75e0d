//! `<integrator>` elements of the XML builder and each estimator family's parameters.

use super::build::Builder;
use super::tree::Params;
use crate::integrator::{BidirMode, BidirSettings, IntegratorSettings, PathSettings, PhotonMapSettings};
use crate::photon::Kernel;
use crate::progressive::{ProgressiveMethod, ProgressiveSettings};
use crate::scene::SceneError;

impl<'t> Builder<'t> {
    pub(super) fn integrator(&mut self, o: usize) -> Result<IntegratorSettings, SceneError> {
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
