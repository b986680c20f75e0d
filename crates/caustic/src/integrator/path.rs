//! `path` — unidirectional path tracing with next-event estimation and MIS (power heuristic),
//! Russian roulette after `rr_depth`.
//!
//! | parameter        | type    | default | meaning |
//! |------------------|---------|---------|---------|
//! | max_depth        | integer | -1      | longest path in segments (-1: unbounded; 1: only emitters seen directly) |
//! | rr_depth         | integer | 5       | path depth at which Russian roulette starts |
//! | hide_emitters    | boolean | false   | emitters seen directly by the camera are black |
//! | max_sample_value | float   | 0 (off) | clamp each sample's largest channel (biased; off by default) |

use crate::bsdf::{BsdfFlags, TransportMode};
use crate::geometry::Ray;
use crate::math::{power_heuristic, Color, Sampler};
use crate::scene::Scene;

#[derive(Clone, Debug, PartialEq)]
pub struct PathSettings {
    pub max_depth: i32,
    pub rr_depth: i32,
    pub hide_emitters: bool,
    /// 0 disables clamping.
    pub max_sample_value: f32,
}

impl Default for PathSettings {
    fn default() -> Self {
        PathSettings { max_depth: -1, rr_depth: 5, hide_emitters: false, max_sample_value: 0.0 }
    }
}

#[derive(Clone, Debug)]
pub struct PathIntegrator {
    pub settings: PathSettings,
}

impl PathIntegrator {
    pub fn new(settings: PathSettings) -> PathIntegrator {
        PathIntegrator { settings }
    }

    pub fn li(&self, scene: &Scene, primary: &Ray, sampler: &mut Sampler) -> Color {
        let max_depth = if self.settings.max_depth < 0 { u32::MAX } else { self.settings.max_depth as u32 };
        let rr_depth = self.settings.rr_depth.max(1) as u32;
        let mut l = Color::BLACK;
        let mut throughput = Color::WHITE;
        let mut ray = *primary;
        // Solid-angle pdf of the BSDF sample that produced `ray`, and whether it was a delta lobe.
        let mut prev_pdf = 1.0f32;
        let mut prev_delta = true;
        let mut prev_p = ray.o;
        let mut eta_scale = 1.0f32;
        // Number of segments of the path so far, including `ray`.
        let mut depth = 1u32;
        if max_depth == 0 {
            return l;
        }
        loop {
            let Some(si) = scene.intersect(&ray) else {
                if !(depth == 1 && self.settings.hide_emitters) {
                    for &li in &scene.infinite_lights {
                        let light = &scene.lights[li as usize];
                        let le = light.radiance_infinite(ray.d);
                        if le.is_black() {
                            continue;
                        }
                        let pdf_light = || light.pdf_li(&scene.shapes, prev_p, ray.d, ray.d, ray.d);
                        let w = emission_mis_weight(scene, li, prev_delta, prev_pdf, pdf_light);
                        l += throughput * le * w;
                    }
                }
                break;
            };
            let shape = &scene.shapes[si.shape as usize];

            // Emission at the hit point, MIS-weighted against light sampling.
            if let Some(light_index) = shape.light {
                if !(depth == 1 && self.settings.hide_emitters) {
                    let light = &scene.lights[light_index as usize];
                    let le = light.radiance_area(si.ng, si.uv, -ray.d);
                    if !le.is_black() {
                        let pdf_light = || light.pdf_li(&scene.shapes, prev_p, si.p, si.ng, ray.d);
                        let w = emission_mis_weight(scene, light_index, prev_delta, prev_pdf, pdf_light);
                        l += throughput * le * w;
                    }
                }
            }
            if depth >= max_depth {
                break;
            }

            let bsdf = &scene.bsdfs[shape.bsdf as usize];
            let flags = bsdf.flags();

            // Next-event estimation.
            if flags.has_smooth() {
                if let Some((light_index, pmf, _)) = scene.light_sampler.sample(sampler.next_1d()) {
                    let light = &scene.lights[light_index];
                    let u = sampler.next_2d();
                    if let Some(ls) = light.sample_li(&scene.shapes, si.p, u) {
                        if ls.pdf > 0.0 && !ls.radiance.is_black() {
                            let f = bsdf.eval(TransportMode::Radiance, &si, ls.wi);
                            if !f.is_black() && !scene.occluded(si.p, si.ng, ls.wi, ls.dist) {
                                let pdf_light = pmf * ls.pdf;
                                let w = if ls.is_delta {
                                    1.0
                                } else {
                                    power_heuristic(pdf_light, bsdf.pdf(TransportMode::Radiance, &si, ls.wi))
                                };
                                l += throughput * f * ls.radiance * (w / pdf_light);
                            }
                        }
                    }
                } else {
                    // keep the sample stream aligned whether or not lights exist
                    let _ = sampler.next_2d();
                }
            }

            // Continue the path by sampling the BSDF.
            let u1 = sampler.next_1d();
            let u2 = sampler.next_2d();
            let Some(bs) = bsdf.sample(TransportMode::Radiance, &si, u1, u2) else {
                break;
            };
            throughput *= bs.weight;
            prev_delta = bs.flags.intersects(BsdfFlags::DELTA);
            prev_pdf = bs.pdf;
            prev_p = si.p;
            if bs.flags.intersects(BsdfFlags::TRANSMISSION) {
                eta_scale *= bs.eta * bs.eta;
            }
            ray = Scene::spawn_ray(&si, bs.wo);
            depth += 1;

            // Russian roulette (Mitsuba 3's rule: survival ∝ throughput·η², capped at 0.95).
            if depth > rr_depth {
                let q = (throughput.max_component() * eta_scale).min(0.95);
                if !(sampler.next_1d() < q) {
                    break;
                }
                throughput /= q;
            }
            if throughput.is_black() {
                break;
            }
        }
        if self.settings.max_sample_value > 0.0 {
            let m = l.max_component();
            if m > self.settings.max_sample_value {
                l *= self.settings.max_sample_value / m;
            }
        }
        l
    }
}

/// MIS weight of emission found by BSDF sampling against next-event estimation (power
/// heuristic). `pdf_li` is the solid-angle density with which NEE would have chosen the same
/// point, before the light-selection probability; after a delta lobe NEE could not have.
#[inline]
pub(crate) fn emission_mis_weight(
    scene: &Scene,
    light: u32,
    prev_delta: bool,
    prev_pdf: f32,
    pdf_li: impl FnOnce() -> f32,
) -> f32 {
    if prev_delta {
        1.0
    } else {
        power_heuristic(prev_pdf, scene.light_sampler.pmf(light as usize) * pdf_li())
    }
}
