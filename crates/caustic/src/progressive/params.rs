//! The progressive family's parameter parser: the table in [`crate::progressive`],
//! snake_case or the camelCase names listed there.

use super::{PhotonEstimate, PhotonKernel, ProgressiveMethod, ProgressiveSettings};
use crate::scene::params::ParamSet;
use crate::scene::SceneError;

impl ProgressiveSettings {
    /// `ppm`, `sppm` or `pppm`'s settings from a parameter set (XML, `-P`, Python).
    pub fn from_params(p: &ParamSet, method: ProgressiveMethod) -> Result<ProgressiveSettings, SceneError> {
        let d = ProgressiveSettings::new(method);
        // The name the file uses (the camelCase one when present).
        let name = |snake: &'static str, camel: Option<&'static str>| match camel {
            Some(c) if p.has(c) => c,
            _ => snake,
        };
        let int = |snake: &'static str, camel: Option<&'static str>, default: i64, lo: i64, hi: i64| {
            p.int_in(name(snake, camel), default, lo, hi)
        };
        let float = |snake: &'static str,
                     camel: Option<&'static str>,
                     default: f32|
         -> Result<(f32, &'static str), SceneError> {
            let n = name(snake, camel);
            Ok((p.float(n, default)?, n))
        };
        let error = |n: &'static str, v: f32, expected: &str| {
            p.error_at(n, format!("parameter '{n}' of {} is {v}; expected {expected}", p.what()))
        };
        let photons_per_pass =
            int("photons_per_pass", Some("photonCount"), d.photons_per_pass as i64, 1, u32::MAX as i64)?;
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
        let (footprint_scale, n) = float("footprint_scale", None, d.footprint_scale)?;
        if !(footprint_scale >= 0.0) || !footprint_scale.is_finite() {
            return Err(error(n, footprint_scale, "a finite value ≥ 0 (0: one global initial radius)"));
        }
        let estimate =
            p.choice("estimate", d.estimate, &[("gather", PhotonEstimate::Gather), ("splat", PhotonEstimate::Splat)])?;
        let kernel = p.choice(
            "kernel",
            d.kernel,
            &[("constant", PhotonKernel::Constant), ("differential", PhotonKernel::Differential)],
        )?;
        let (differential_scale, n) = float("differential_scale", None, d.differential_scale)?;
        if !(differential_scale > 0.0) || !differential_scale.is_finite() {
            return Err(error(n, differential_scale, "a finite value > 0"));
        }
        let (differential_min_radius, n) = float("differential_min_radius", None, d.differential_min_radius)?;
        if !(differential_min_radius > 0.0) || !differential_min_radius.is_finite() {
            return Err(error(n, differential_min_radius, "a finite value > 0 (relative to the scene radius)"));
        }
        let (differential_max_radius, n) = float("differential_max_radius", None, d.differential_max_radius)?;
        if !(differential_max_radius >= differential_min_radius) || !differential_max_radius.is_finite() {
            return Err(error(
                n,
                differential_max_radius,
                &format!("a finite value ≥ differential_min_radius ({differential_min_radius})"),
            ));
        }
        let passes_name = name("passes", Some("maxPasses"));
        let passes = p.int(passes_name, d.passes)?;
        if passes < -1 || passes == 0 {
            return Err(p.error_at(
                passes_name,
                format!(
                    "parameter '{passes_name}' of {} is {passes}; expected -1 (until the time budget) or a count ≥ 1",
                    p.what()
                ),
            ));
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
            hide_emitters: p.bool("hide_emitters", d.hide_emitters)?,
            footprint_scale,
            estimate,
            kernel,
            differential_scale,
            differential_min_radius,
            differential_max_radius,
        })
    }
}
