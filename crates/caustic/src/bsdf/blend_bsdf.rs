//! `blendbsdf` — a linear blend of two BSDFs (as Mitsuba 3's `blendbsdf`):
//! f = (1 − w)·f₀ + w·f₁, pdf = (1 − w)·p₀ + w·p₁, with w clamped to [0, 1].
//!
//! | parameter | type          | default | meaning |
//! |-----------|---------------|---------|---------|
//! | weight    | float/texture | —       | blend weight w (0: the first BSDF, 1: the second); required |
//! | (bsdf)    | bsdf × 2      | —       | the two nested BSDFs, in file order |
//!
//! Sampling picks the first BSDF with probability 1 − w and the second with w (u1 rescaled for
//! the nested lobe choice); a smooth sample's pdf and weight are those of the whole mixture
//! (Mitsuba 3.9's one-sample MIS of the two), a delta sample keeps the nested weight and the
//! conventional pdf 1.

use super::{Bsdf, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct BlendBsdf {
    pub weight: Texture,
    pub nested: Box<[Bsdf; 2]>,
}

impl BlendBsdf {
    pub fn new(weight: Texture, first: Bsdf, second: Bsdf) -> BlendBsdf {
        BlendBsdf { weight, nested: Box::new([first, second]) }
    }

    pub fn flags(&self) -> BsdfFlags {
        self.nested[0].flags() | self.nested[1].flags()
    }

    /// w at `uv`, clamped to [0, 1] (NaN counts as 0).
    #[inline]
    pub fn weight_at(&self, uv: Vec2) -> f32 {
        let w = self.weight.eval_1(uv);
        if w > 0.0 {
            w.min(1.0)
        } else {
            0.0
        }
    }

    #[inline]
    pub fn eval(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let w = self.weight_at(si.uv);
        let mut f = Color::BLACK;
        if w < 1.0 {
            f += self.nested[0].eval_local(mode, si, wo) * (1.0 - w);
        }
        if w > 0.0 {
            f += self.nested[1].eval_local(mode, si, wo) * w;
        }
        f
    }

    #[inline]
    pub fn pdf(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let w = self.weight_at(si.uv);
        let mut p = 0.0;
        if w < 1.0 {
            p += self.nested[0].pdf_local(mode, si, wo) * (1.0 - w);
        }
        if w > 0.0 {
            p += self.nested[1].pdf_local(mode, si, wo) * w;
        }
        p
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let w = self.weight_at(si.uv);
        // As Mitsuba: the first BSDF for u1 > w, the second for u1 ≤ w.
        let (chosen, u) = if u1 > w { (0, (u1 - w) / (1.0 - w)) } else { (1, u1 / w) };
        let u = if u.is_finite() { u.clamp(0.0, ONE_MINUS_EPS) } else { 0.0 };
        let mut ls = self.nested[chosen].sample_local(mode, si, u, u2)?;
        if ls.flags.is_delta() {
            return Some(ls);
        }
        let pdf = self.pdf(mode, si, ls.wo);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        ls.weight = self.eval(mode, si, ls.wo) / pdf;
        ls.pdf = pdf;
        Some(ls)
    }
}

/// Largest f32 below 1.
const ONE_MINUS_EPS: f32 = 1.0 - f32::EPSILON / 2.0;
