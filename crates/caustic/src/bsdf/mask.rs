//! `mask` — cut-outs (leaves, fences): with probability `opacity` the nested BSDF, otherwise a
//! straight pass-through (as Mitsuba 3's `mask`). The pass-through has flags
//! `NULL | DELTA_TRANSMISSION`, `wo = −wi` and weight 1 in both transport modes; integrators
//! do not count it as a scattering event.
//!
//! | parameter | type          | default | meaning |
//! |-----------|---------------|---------|---------|
//! | opacity   | float/texture | 0.5     | probability of an interaction with the nested BSDF, clamped to [0, 1] |
//! | (bsdf)    | bsdf          | —       | the nested BSDF |
//!
//! eval and pdf are the nested ones times the opacity; a sampled non-delta lobe also has its
//! pdf multiplied by the opacity (Mitsuba leaves it unscaled in `sample`, which is inconsistent
//! with its `pdf`), so that MIS sees the same density from both.

use super::{Bsdf, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Mask {
    pub opacity: Texture,
    pub nested: Box<Bsdf>,
}

impl Mask {
    pub fn new(opacity: Texture, nested: Bsdf) -> Mask {
        Mask { opacity, nested: Box::new(nested) }
    }

    pub fn flags(&self) -> BsdfFlags {
        self.nested.flags() | BsdfFlags::NULL | BsdfFlags::DELTA_TRANSMISSION
    }

    /// Opacity at `uv`, clamped to [0, 1] (NaN counts as transparent).
    #[inline]
    pub fn opacity_at(&self, uv: Vec2) -> f32 {
        let a = self.opacity.eval_1(uv);
        if a > 0.0 {
            a.min(1.0)
        } else {
            0.0
        }
    }

    #[inline]
    pub fn eval(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        self.nested.eval_local(mode, si, wo) * self.opacity_at(si.uv)
    }

    #[inline]
    pub fn pdf(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        self.nested.pdf_local(mode, si, wo) * self.opacity_at(si.uv)
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let opacity = self.opacity_at(si.uv);
        if u1 < opacity {
            // Reuse u1 for the nested lobe choice: u1/opacity is uniform on [0, 1).
            let mut ls = self.nested.sample_local(mode, si, (u1 / opacity).min(ONE_MINUS_EPS), u2)?;
            // Weight: opacity·f / (opacity·pdf) = the nested weight.
            if !ls.flags.is_delta() {
                ls.pdf *= opacity;
            }
            Some(ls)
        } else {
            Some(LocalSample {
                wo: -si.wi,
                pdf: 1.0,
                weight: Color::WHITE,
                eta: 1.0,
                flags: BsdfFlags::NULL | BsdfFlags::DELTA_TRANSMISSION,
            })
        }
    }
}

/// Largest f32 below 1.
const ONE_MINUS_EPS: f32 = 1.0 - f32::EPSILON / 2.0;
