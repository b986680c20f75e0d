//! `normalmap` — perturbs the shading frame with a tangent-space normal map and evaluates the
//! nested BSDF in the perturbed frame (as Mitsuba 3.9's `normalmap` with its defaults
//! `flip_invalid_normals = true` and `use_shadowing_function = true`).
//!
//! | parameter | type    | default | meaning |
//! |-----------|---------|---------|---------|
//! | normalmap | texture | —       | tangent-space normals, n = 2·rgb − 1 (load with `raw = true`) |
//! | (bsdf)    | bsdf    | —       | the nested BSDF |
//!
//! * The tangent frame is (dp_du projected onto the shading plane, n × that, n); without a
//!   usable dp_du the shading frame's own tangent is used.
//! * A perturbed normal facing away from `wi` is mirrored about the shading normal
//!   (Schüssler et al. 2017, "Microfacet-based Normal Mapping", §4.3, as Mitsuba's
//!   `flip_invalid_normals`).
//! * The response is multiplied by the shadow-terminator term of Conty Estevez et al. 2019,
//!   "A Microfacet-Based Shadowing Function to Solve the Bump Terminator Problem", eq. 3.
//! * Directions on different sides of the original and perturbed frames are rejected. The
//!   wrapper's geometric-side checks use `si.ng` as for every BSDF; in importance mode the
//!   shading-normal correction is made relative to the perturbed normal.

use super::{Bsdf, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{Color, Frame};
use crate::texture::Bitmap;
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct NormalMap {
    pub normalmap: Arc<Bitmap>,
    pub nested: Box<Bsdf>,
}

impl NormalMap {
    pub fn new(normalmap: Arc<Bitmap>, nested: Bsdf) -> NormalMap {
        NormalMap { normalmap, nested: Box::new(nested) }
    }

    pub fn flags(&self) -> BsdfFlags {
        self.nested.flags()
    }

    /// The perturbed frame, expressed in the local coordinates of `si.sh_frame`, and the
    /// interaction the nested BSDF sees.
    #[inline]
    pub fn perturb(&self, si: &SurfaceInteraction) -> (SurfaceInteraction, Frame) {
        let c = self.normalmap.eval(si.uv);
        let tangent_space = Vec3::new(2.0 * c.r - 1.0, 2.0 * c.g - 1.0, 2.0 * c.b - 1.0);
        // Tangent frame from dp_du, in shading-local coordinates (a rotation about z).
        let du = si.to_local(si.dp_du);
        let s_base = Vec3::new(du.x, du.y, 0.0).try_normalize().unwrap_or(Vec3::X);
        let t_base = Vec3::new(-s_base.y, s_base.x, 0.0);
        let mut n = s_base * tangent_space.x + t_base * tangent_space.y + Vec3::Z * tangent_space.z;
        if si.wi.z * si.wi.dot(n) <= 0.0 {
            n = Vec3::new(-n.x, -n.y, n.z);
        }
        let n = n.try_normalize().unwrap_or(Vec3::Z);
        perturbed_frame(si, n, s_base, || Vec3::Y)
    }

    #[inline]
    pub fn eval(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let (psi, frame) = self.perturb(si);
        eval_in_frame(&self.nested, mode, si, &psi, &frame, wo, true)
    }

    #[inline]
    pub fn pdf(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let (psi, frame) = self.perturb(si);
        pdf_in_frame(&self.nested, mode, &psi, &frame, wo)
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let (psi, frame) = self.perturb(si);
        sample_in_frame(&self.nested, mode, si, &psi, &frame, u1, u2, true)
    }
}

/// The perturbed shading frame of a normal or bump map: normal `n` (unit, local to `si`'s
/// shading frame), tangent `s_base` made orthogonal to it by Gram–Schmidt (`fallback` where
/// they are parallel); and `si` with that frame and `wi` in it.
#[inline]
pub(super) fn perturbed_frame(
    si: &SurfaceInteraction,
    n: Vec3,
    s_base: Vec3,
    fallback: impl FnOnce() -> Vec3,
) -> (SurfaceInteraction, Frame) {
    let s = (s_base - n * n.dot(s_base)).try_normalize().unwrap_or_else(fallback);
    let frame = Frame { s, t: n.cross(s), n };
    let mut perturbed = *si;
    perturbed.wi = frame.to_local(si.wi);
    perturbed.sh_frame = Frame { s: si.to_world(frame.s), t: si.to_world(frame.t), n: si.to_world(frame.n) };
    (perturbed, frame)
}

/// The nested BSDF's value for `wo` (local to `si`'s shading frame) in the perturbed `frame`
/// (local coordinates of `si.sh_frame`; `psi` is the interaction in that frame), with the
/// shadow-terminator term when `shadowing` (Mitsuba's `use_shadowing_function`): what
/// `normalmap` and `bumpmap` share.
#[inline]
pub(super) fn eval_in_frame(
    nested: &Bsdf,
    mode: TransportMode,
    si: &SurfaceInteraction,
    psi: &SurfaceInteraction,
    frame: &Frame,
    wo: Vec3,
    shadowing: bool,
) -> Color {
    let wo_p = frame.to_local(wo);
    if wo.z * wo_p.z <= 0.0 {
        return Color::BLACK;
    }
    let f = nested.eval_local(mode, psi, wo_p);
    let g = if shadowing { shadow_terminator(frame.n, wo) } else { 1.0 };
    f * (g * adjoint_ratio(mode, si.wi, wo, psi.wi, wo_p))
}

/// [`eval_in_frame`]'s density.
#[inline]
pub(super) fn pdf_in_frame(
    nested: &Bsdf,
    mode: TransportMode,
    psi: &SurfaceInteraction,
    frame: &Frame,
    wo: Vec3,
) -> f32 {
    let wo_p = frame.to_local(wo);
    if wo.z * wo_p.z <= 0.0 {
        return 0.0;
    }
    nested.pdf_local(mode, psi, wo_p)
}

/// [`eval_in_frame`]'s sampling.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn sample_in_frame(
    nested: &Bsdf,
    mode: TransportMode,
    si: &SurfaceInteraction,
    psi: &SurfaceInteraction,
    frame: &Frame,
    u1: f32,
    u2: Vec2,
    shadowing: bool,
) -> Option<LocalSample> {
    let mut ls = nested.sample_local(mode, psi, u1, u2)?;
    let wo_p = ls.wo;
    let wo = frame.to_world(wo_p);
    if wo.z * wo_p.z <= 0.0 {
        return None;
    }
    let g = if shadowing { shadow_terminator(frame.n, wo) } else { 1.0 };
    ls.weight *= g * adjoint_ratio(mode, si.wi, wo, psi.wi, wo_p);
    ls.wo = wo;
    Some(ls)
}

/// Conty Estevez et al. 2019, eq. 3: G = 2 / (1 + √(1 + α² tan²θo)), α² = min(tan²θn / 8, 1).
#[inline]
fn shadow_terminator(n: Vec3, wo: Vec3) -> f32 {
    let tan2 = |v: Vec3| (1.0 - v.z * v.z).max(0.0) / (v.z * v.z);
    let alpha2 = (0.125 * tan2(n)).min(1.0);
    let g = 2.0 / (1.0 + (1.0 + alpha2 * tan2(wo)).sqrt());
    if g.is_finite() {
        g
    } else {
        0.0
    }
}

/// Extra importance-mode factor that turns the wrapper's shading-normal correction for ns
/// into the one for the perturbed normal (Veach 1997, eq. 5.19).
#[inline]
fn adjoint_ratio(mode: TransportMode, wi: Vec3, wo: Vec3, wi_p: Vec3, wo_p: Vec3) -> f32 {
    match mode {
        TransportMode::Radiance => 1.0,
        TransportMode::Importance => {
            let den = wi.z.abs() * wo_p.z.abs();
            if den > 0.0 {
                wi_p.z.abs() * wo.z.abs() / den
            } else {
                0.0
            }
        }
    }
}
