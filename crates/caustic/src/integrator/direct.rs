//! `direct` — Mitsuba 3's direct illumination integrator (src/integrators/direct.cpp): emitters
//! seen by the camera plus light arriving at the first surface straight from an emitter,
//! estimated with `emitter_samples` light samples and `bsdf_samples` BSDF samples combined by
//! the power heuristic over the sample counts (Veach 1997, §9.2.4: each technique's density
//! weighted by its share of the samples, each sample by 1 / its technique's count).
//!
//! | parameter       | type    | default | meaning |
//! |-----------------|---------|---------|---------|
//! | shading_samples | integer | 1       | sets both `emitter_samples` and `bsdf_samples` (not together with them) |
//! | emitter_samples | integer | shading_samples | light samples per camera sample (next-event estimation) |
//! | bsdf_samples    | integer | shading_samples | BSDF samples per camera sample |
//! | hide_emitters   | boolean | false   | camera rays pass through area emitters and do not see the environment |
//!
//! One departure from Mitsuba 3.9: a sample of a delta light (point, spot, directional) is
//! weighted by 1/`emitter_samples` like any other light sample; Mitsuba gives it weight 1 for
//! each of the `emitter_samples` samples, which multiplies those lights by the sample count.
//! The images agree for `emitter_samples` = 1 (the default).

use crate::bsdf::TransportMode;
use crate::geometry::Ray;
use crate::math::{Color, Sampler};
use crate::scene::params::ParamSet;
use crate::scene::{Scene, SceneError};
use crate::transport::{next_event, skip_area_emitters, LightStrategy};

#[derive(Clone, Debug, PartialEq)]
pub struct DirectSettings {
    pub emitter_samples: u32,
    pub bsdf_samples: u32,
    pub hide_emitters: bool,
}

impl Default for DirectSettings {
    fn default() -> Self {
        DirectSettings { emitter_samples: 1, bsdf_samples: 1, hide_emitters: false }
    }
}

impl DirectSettings {
    /// `direct`'s parameters (the table above).
    pub fn from_params(p: &ParamSet) -> Result<DirectSettings, SceneError> {
        if p.has("shading_samples") && (p.has("emitter_samples") || p.has("bsdf_samples")) {
            return Err(p.error_at(
                "shading_samples",
                format!(
                    "{}: cannot specify both 'shading_samples' and ('emitter_samples' and/or 'bsdf_samples')",
                    p.what()
                ),
            ));
        }
        let max = u32::MAX as i64 / 2;
        let shading = p.int_in("shading_samples", 1, 0, max)?;
        let emitter_samples = p.int_in("emitter_samples", shading, 0, max)? as u32;
        let bsdf_samples = p.int_in("bsdf_samples", shading, 0, max)? as u32;
        if emitter_samples + bsdf_samples == 0 {
            return Err(p.error(format!("{}: must have at least 1 BSDF or emitter sample", p.what())));
        }
        Ok(DirectSettings { emitter_samples, bsdf_samples, hide_emitters: p.bool("hide_emitters", false)? })
    }
}

#[derive(Clone, Debug)]
pub struct DirectIntegrator {
    pub settings: DirectSettings,
}

/// Mitsuba's `mis_weight`: the power heuristic, 0 where it is not finite.
#[inline]
fn mis_weight(pdf_a: f32, pdf_b: f32) -> f32 {
    let (a, b) = (pdf_a * pdf_a, pdf_b * pdf_b);
    let w = a / (a + b);
    if w.is_finite() {
        w
    } else {
        0.0
    }
}

impl DirectIntegrator {
    pub fn new(settings: DirectSettings) -> DirectIntegrator {
        DirectIntegrator { settings }
    }

    /// Radiance along the camera ray `primary`.
    pub fn li(&self, scene: &Scene, primary: &Ray, sampler: &mut Sampler) -> Color {
        let s = &self.settings;
        let ray = if s.hide_emitters { skip_area_emitters(scene, primary) } else { *primary };
        let mode = TransportMode::Radiance;
        let mut result = Color::BLACK;
        let Some(si) = scene.intersect(&ray) else {
            if !s.hide_emitters {
                for &li in &scene.infinite_lights {
                    result += scene.lights[li as usize].radiance_infinite(ray.d);
                }
            }
            return result;
        };
        if !s.hide_emitters {
            if let Some(light) = scene.shapes[si.shape as usize].light {
                result += scene.lights[light as usize].radiance_area(si.ng, &si, -ray.d);
            }
        }
        let bsdf = &scene.bsdfs[scene.shapes[si.shape as usize].bsdf as usize];
        let total = (s.emitter_samples + s.bsdf_samples) as f32;
        let (frac_lum, frac_bsdf) = (s.emitter_samples as f32 / total, s.bsdf_samples as f32 / total);
        // Emitter sampling.
        if bsdf.flags().has_smooth() {
            let weight_lum = 1.0 / s.emitter_samples as f32;
            for _ in 0..s.emitter_samples {
                result += next_event(scene, &si, LightStrategy::Native, sampler, |ls| {
                    let f = bsdf.eval(mode, &si, ls.wi);
                    if f.is_black() {
                        return Color::BLACK;
                    }
                    let pdf_bsdf = bsdf.pdf(mode, &si, ls.wi);
                    let mis = if ls.is_delta { 1.0 } else { mis_weight(ls.pdf() * frac_lum, pdf_bsdf * frac_bsdf) };
                    f * ls.radiance * (mis * weight_lum / ls.pdf())
                });
            }
        }
        // BSDF sampling.
        let weight_bsdf = 1.0 / s.bsdf_samples.max(1) as f32;
        let receiver = scene.receiver(&si);
        for _ in 0..s.bsdf_samples {
            let u1 = sampler.next_1d();
            let u2 = sampler.next_2d();
            let Some(bs) = bsdf.sample(mode, &si, u1, u2) else { continue };
            let delta = bs.flags.is_delta();
            let next = Scene::spawn_ray(&si, bs.wo);
            let emitter_pdf = |light: u32, pdf_li: f32| {
                if delta {
                    0.0
                } else {
                    scene.light_sampler.pmf_at(&receiver, light as usize) * pdf_li
                }
            };
            match scene.intersect(&next) {
                Some(hit) => {
                    let Some(light) = scene.shapes[hit.shape as usize].light else { continue };
                    let l = &scene.lights[light as usize];
                    let le = l.radiance_area(hit.ng, &hit, -bs.wo);
                    if le.is_black() {
                        continue;
                    }
                    let pdf = emitter_pdf(light, l.pdf_li(&scene.shapes, si.p, hit.p, hit.ng, bs.wo));
                    result += bs.weight * le * (mis_weight(bs.pdf * frac_bsdf, pdf * frac_lum) * weight_bsdf);
                }
                None => {
                    for &li in &scene.infinite_lights {
                        let l = &scene.lights[li as usize];
                        let le = l.radiance_infinite(bs.wo);
                        if le.is_black() {
                            continue;
                        }
                        let pdf = emitter_pdf(li, l.pdf_li(&scene.shapes, si.p, bs.wo, bs.wo, bs.wo));
                        result += bs.weight * le * (mis_weight(bs.pdf * frac_bsdf, pdf * frac_lum) * weight_bsdf);
                    }
                }
            }
        }
        result
    }
}
