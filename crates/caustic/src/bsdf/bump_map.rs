//! `bumpmap` — perturbs the shading frame with the gradient of a height texture and evaluates
//! the nested BSDF in the perturbed frame (Mitsuba 3.9's `bumpmap`, after Blinn 1978,
//! "Simulation of Wrinkled Surfaces").
//!
//! | parameter              | type    | default | meaning |
//! |------------------------|---------|---------|---------|
//! | (texture)              | texture | —       | the height h, any name (load with `raw = true`) |
//! | (bsdf)                 | bsdf    | —       | the nested BSDF |
//! | scale                  | float   | 1       | heights are `scale` · h |
//! | flip_invalid_normals   | boolean | true    | mirror a perturbed normal facing away from `wi` |
//! | use_shadowing_function | boolean | true    | multiply by the shadow-terminator term |
//!
//! * The displaced surface p + s·h(u, v)·n has tangents ∂p/∂u + s·∂h/∂u·n and
//!   ∂p/∂v + s·∂h/∂v·n (the tangent-plane parts of the hit's dp/du, dp/dv, Mitsuba's
//!   `frame()`); the bumped normal is their normalised cross product, turned to the side of the
//!   geometric normal. The gradient is the texture's `eval_1_grad`
//!   ([`crate::texture::Texture::eval_1_grad`]: the bilinear interpolant's for bitmaps, zero
//!   for constants). A zero height gives the shading frame back, so the nested BSDF unchanged.
//! * The tangent is dp/du projected onto the perturbed plane, as `normalmap`
//!   ([`super::normal_map`]); flipping, the shadow term (Conty Estevez et al. 2019, eq. 3) and
//!   the side checks are `normalmap`'s ([`super::normal_map::eval_in_frame`]).

use super::normal_map::{eval_in_frame, pdf_in_frame, perturbed_frame, sample_in_frame};
use super::{Bsdf, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{Color, Frame};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct BumpMap {
    pub height: Texture,
    pub scale: f32,
    pub flip_invalid_normals: bool,
    pub use_shadowing_function: bool,
    pub nested: Box<Bsdf>,
}

impl BumpMap {
    /// Mitsuba's defaults: flip invalid normals, use the shadowing function.
    pub fn new(height: Texture, scale: f32, nested: Bsdf) -> BumpMap {
        BumpMap { height, scale, flip_invalid_normals: true, use_shadowing_function: true, nested: Box::new(nested) }
    }

    pub fn flags(&self) -> BsdfFlags {
        self.nested.flags()
    }

    /// The bumped frame, in the local coordinates of `si.sh_frame`, and the interaction the
    /// nested BSDF sees.
    #[inline]
    pub fn perturb(&self, si: &SurfaceInteraction) -> (SurfaceInteraction, Frame) {
        let grad = self.height.eval_1_grad(si) * self.scale;
        // In shading-local coordinates the shading normal is +z: replacing the normal
        // component of dp/du by the height's derivative is setting z.
        let du = si.to_local(si.dp_du);
        let dv = si.to_local(si.dp_dv);
        let du_b = Vec3::new(du.x, du.y, grad.x);
        let dv_b = Vec3::new(dv.x, dv.y, grad.y);
        let mut n = du_b.cross(dv_b).try_normalize().unwrap_or(Vec3::Z);
        if si.to_local(si.ng).dot(n) < 0.0 {
            n = -n;
        }
        if self.flip_invalid_normals && si.wi.z * si.wi.dot(n) <= 0.0 {
            n = Vec3::new(-n.x, -n.y, n.z);
        }
        let s_base = Vec3::new(du.x, du.y, 0.0).try_normalize().unwrap_or(Vec3::X);
        perturbed_frame(si, n, s_base, || Frame::from_normal(n).s)
    }

    #[inline]
    pub fn eval(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let (psi, frame) = self.perturb(si);
        eval_in_frame(&self.nested, mode, si, &psi, &frame, wo, self.use_shadowing_function)
    }

    #[inline]
    pub fn pdf(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let (psi, frame) = self.perturb(si);
        pdf_in_frame(&self.nested, mode, &psi, &frame, wo)
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let (psi, frame) = self.perturb(si);
        sample_in_frame(&self.nested, mode, si, &psi, &frame, u1, u2, self.use_shadowing_function)
    }
}
