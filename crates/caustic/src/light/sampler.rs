//! Light selection. NEE picks lights uniformly or in proportion to power; emission sampling
//! (photons, light paths) always uses power.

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
