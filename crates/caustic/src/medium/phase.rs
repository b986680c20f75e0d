//! Phase functions (Mitsuba 3's `isotropic` and `hg`).
//!
//! Conventions (Mitsuba 3's `PhaseFunction`): `wi` points away from the scattering point,
//! back along the direction the light (or the path) came from; `wo` is the new direction.
//! Both are unit vectors in world space. The phase functions here are normalised densities
//! on the sphere and are sampled exactly, so a sample's weight is 1 and eval = pdf.
//!
//! | type      | parameter | default | meaning |
//! |-----------|-----------|---------|---------|
//! | isotropic | (none)    |         | p = 1/(4π) |
//! | hg        | g         | 0.8     | mean cosine, in (−1, 1): g > 0 scatters forward, g < 0 backward |
//!
//! Henyey–Greenstein (Henyey and Greenstein 1941; pbrt-v4 §11.3.1):
//! p(θ) = (1 − g²) / (4π (1 + g² + 2g cos θ')^{3/2}) with cos θ' = wi · wo, i.e. θ' measured
//! from the reversed propagation direction, which is Mitsuba 3's `eval_hg(dot(wo, wi))`
//! (src/phase/hg.cpp): for g > 0 the density peaks at wo = −wi (forward scattering).
//! Sampling inverts its cdf in cos θ (the formula of hg.cpp).

use crate::math::{warp, Frame, PI};
use glam::{Vec2, Vec3};

const INV_FOUR_PI: f32 = 0.25 / PI;

/// A phase function (closed set, static dispatch).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PhaseFunction {
    Isotropic,
    HenyeyGreenstein { g: f32 },
}

/// A sampled direction: `wo`, its density, and the weight eval/pdf (1 for exact sampling).
#[derive(Clone, Copy, Debug)]
pub struct PhaseSample {
    pub wo: Vec3,
    pub pdf: f32,
    pub weight: f32,
}

impl PhaseFunction {
    /// Mitsuba 3's default for `hg`.
    pub const DEFAULT_HG_G: f32 = 0.8;

    /// The phase function's value for the pair (`wi`, `wo`) (also its density of `wo`).
    #[inline]
    pub fn eval(&self, wi: Vec3, wo: Vec3) -> f32 {
        match *self {
            PhaseFunction::Isotropic => INV_FOUR_PI,
            PhaseFunction::HenyeyGreenstein { g } => hg(g, wi.dot(wo)),
        }
    }

    /// Solid-angle density of sampling `wo` from `wi` (equal to `eval`). Symmetric: the
    /// reverse density is the same.
    #[inline]
    pub fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        self.eval(wi, wo)
    }

    /// Samples `wo` from `wi` with the 2D sample `u`.
    #[inline]
    pub fn sample(&self, wi: Vec3, u: Vec2) -> PhaseSample {
        match *self {
            PhaseFunction::Isotropic => {
                let wo = warp::square_to_uniform_sphere(u);
                PhaseSample { wo, pdf: INV_FOUR_PI, weight: 1.0 }
            }
            PhaseFunction::HenyeyGreenstein { g } => {
                // Mitsuba 3 hg.cpp: cos θ about −wi (the propagation direction).
                let cos_theta = if g.abs() < 1e-3 {
                    1.0 - 2.0 * u.x
                } else {
                    let sqr = (1.0 - g * g) / (1.0 - g + 2.0 * g * u.x);
                    (1.0 + g * g - sqr * sqr) / (2.0 * g)
                }
                .clamp(-1.0, 1.0);
                let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
                let (s, c) = warp::sin_cos_turns(u.y);
                let frame = Frame::from_normal(-wi);
                let wo = frame.to_world(Vec3::new(sin_theta * c, sin_theta * s, cos_theta)).normalize();
                PhaseSample { wo, pdf: hg(g, wi.dot(wo)), weight: 1.0 }
            }
        }
    }

    /// True when the phase function does not depend on the directions.
    pub fn is_isotropic(&self) -> bool {
        matches!(self, PhaseFunction::Isotropic)
    }
}

/// Henyey–Greenstein with `cos = wi · wo` (Mitsuba 3's `eval_hg`).
#[inline]
fn hg(g: f32, cos: f32) -> f32 {
    let temp = 1.0 + g * g + 2.0 * g * cos;
    INV_FOUR_PI * (1.0 - g * g) / (temp * temp.max(0.0).sqrt()).max(1e-30)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::chi2::{chi2_sphere, sidak_alpha};

    fn phases() -> Vec<PhaseFunction> {
        let mut v = vec![PhaseFunction::Isotropic];
        for g in [-0.7, -0.3, 0.0005, 0.2, 0.8] {
            v.push(PhaseFunction::HenyeyGreenstein { g });
        }
        v
    }

    #[test]
    fn sampling_matches_density_chi2() {
        let wis = [Vec3::Z, Vec3::new(0.3, -0.5, 0.81).normalize(), Vec3::new(-1.0, 0.2, -0.1).normalize()];
        let tests = phases().len() * wis.len();
        for phase in phases() {
            for &wi in &wis {
                let r = chi2_sphere(
                    20,
                    40,
                    200_000,
                    7,
                    |s| {
                        let ps = phase.sample(wi, s.next_2d());
                        let err = (ps.pdf - phase.pdf(wi, ps.wo)).abs() / ps.pdf;
                        assert!(err < 1e-3, "{phase:?}: sample pdf {} vs pdf {}", ps.pdf, phase.pdf(wi, ps.wo));
                        assert_eq!(ps.weight, 1.0);
                        Some(ps.wo)
                    },
                    |w| phase.pdf(wi, w) as f64,
                );
                assert!(r.passes(sidak_alpha(0.01, tests)), "{phase:?} wi {wi}: {r:?}");
            }
        }
    }

    /// Mitsuba's sign convention: g > 0 scatters forward (wo near −wi, the propagation
    /// direction); the mean cosine between the propagation direction and wo is g.
    #[test]
    fn hg_mean_cosine_is_g() {
        let wi = Vec3::new(0.2, 0.4, -0.9).normalize();
        for g in [-0.6, 0.3, 0.8] {
            let phase = PhaseFunction::HenyeyGreenstein { g };
            let mut s = crate::math::Sampler::new(3, 0, 0, 0);
            let n = 200_000;
            let mean: f64 = (0..n).map(|_| phase.sample(wi, s.next_2d()).wo.dot(-wi) as f64).sum::<f64>() / n as f64;
            assert!((mean - g as f64).abs() < 0.01, "g {g}: mean cosine {mean}");
            assert!(phase.eval(wi, -wi) > phase.eval(wi, wi) || g < 0.0);
        }
    }
}
