//! Light selection. Two distributions over `Scene::lights`:
//! * [`LightSampler::next_event`] for next-event estimation: pbrt-v4's `BVHLightSampler` rule
//!   (Pharr et al., *Physically Based Rendering*, 4th ed., §12.6.3): each light at infinity
//!   with power is chosen with probability 1 / (n_infinite + 1) — by count, the finite lights
//!   counting as one more — and the finite lights share the rest in proportion to power
//!   (all of it when there are no infinite lights, nothing when there are no finite ones).
//!   Power alone gives a constant sky, whose "power" is that of a sphere around the whole
//!   scene, nearly all selections even where a small spot light lights what the camera sees
//!   (Mitsuba 3's `spot_direct` test: sky 0.993, spot 0.0068).
//! * [`LightSampler::power`] for emission (photons, light subpaths): flux is what those
//!   paths distribute, so selection stays proportional to it.
//!
//! Every density that stands for "next-event estimation would choose this light" (MIS of
//! emission found by BSDF sampling, p_direct of the bidirectional family) uses
//! `Scene::light_sampler`; every one that stands for "a light path starts here" uses
//! `Scene::emission_sampler`.

use super::Light;
use crate::math::Distribution1D;
use crate::shape::Shape;

#[derive(Clone, Debug)]
pub struct LightSampler {
    distribution: Distribution1D,
}

impl LightSampler {
    /// Power-proportional selection; lights with zero power are never chosen.
    pub fn power(lights: &[Light], shapes: &[Shape]) -> LightSampler {
        let w: Vec<f32> = lights.iter().map(|l| l.power(shapes).average()).collect();
        LightSampler { distribution: Distribution1D::new(&w) }
    }

    /// Next-event selection (pbrt-v4's rule, module docs): lights at infinity by count with
    /// the finite lights as one more, the finite lights by power among themselves. Lights
    /// with zero power are never chosen.
    pub fn next_event(lights: &[Light], shapes: &[Shape]) -> LightSampler {
        let power: Vec<f64> = lights.iter().map(|l| (l.power(shapes).average() as f64).max(0.0)).collect();
        let is_used = |i: usize| power[i] > 0.0 && power[i].is_finite();
        let n_infinite = (0..lights.len()).filter(|&i| lights[i].is_infinite() && is_used(i)).count();
        let finite_power: f64 =
            (0..lights.len()).filter(|&i| !lights[i].is_infinite() && is_used(i)).map(|i| power[i]).sum();
        let slots = n_infinite as f64 + if finite_power > 0.0 { 1.0 } else { 0.0 };
        let w: Vec<f32> = (0..lights.len())
            .map(|i| {
                if !is_used(i) {
                    0.0
                } else if lights[i].is_infinite() {
                    (1.0 / slots) as f32
                } else {
                    (power[i] / finite_power / slots) as f32
                }
            })
            .collect();
        LightSampler { distribution: Distribution1D::new(&w) }
    }

    pub fn uniform(n: usize) -> LightSampler {
        LightSampler { distribution: Distribution1D::new(&vec![1.0; n]) }
    }

    /// (light index, selection probability, remapped u).
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.distribution.is_empty() {
            return None;
        }
        let (i, p, ur) = self.distribution.sample_discrete(u);
        if p > 0.0 {
            Some((i, p, ur))
        } else {
            None
        }
    }

    #[inline]
    pub fn pmf(&self, light: usize) -> f32 {
        if self.distribution.is_empty() {
            0.0
        } else {
            self.distribution.discrete_pdf(light)
        }
    }
}
