//! `phong` — the normalised (energy-conserving) modified Phong model of Lafortune & Willems
//! (1994), as in Mitsuba 0.6's `phong` and SmallVCM: a Lambertian lobe plus a cos^n lobe around
//! the mirror direction,
//!
//! f(wi, wo) = ρd/π + ρs·(n + 2)/(2π)·max(0, cos α)^n,  cos α = wo·reflect(wi),
//!
//! reflection only (zero when wi or wo is below the surface). The (n + 2)/(2π) factor makes the
//! Phong lobe's albedo exactly ρs at normal incidence and less elsewhere, so the BSDF does not
//! gain energy when ρd + ρs ≤ 1.
//!
//! | parameter            | type             | default | meaning |
//! |----------------------|------------------|---------|---------|
//! | diffuse_reflectance  | spectrum/texture | 0.5     | ρd of the diffuse lobe (also `diffuseReflectance`) |
//! | specular_reflectance | spectrum/texture | 0.2     | ρs of the Phong lobe (also `specularReflectance`) |
//! | exponent             | float            | 30      | Phong exponent n, finite and > 0 |
//!
//! Sampling picks the Phong lobe with probability max(ρs)/(max(ρd) + max(ρs)) (largest channel
//! at the shading point, as SmallVCM), else the cosine-weighted diffuse lobe. The Phong lobe is
//! sampled exactly around the mirror direction: cos α = u^(1/(n+1)), density
//! (n + 1)/(2π)·cos^n α; directions below the surface are rejected. `pdf` is the mixture.

use super::fresnel::reflect_local;
use super::{positive_finite, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{warp, Color, Frame, INV_2PI, INV_PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Phong {
    pub diffuse_reflectance: Texture,
    pub specular_reflectance: Texture,
    /// Phong exponent n (> 0; the scene loader rejects anything else).
    pub exponent: f32,
}

impl Phong {
    pub fn new(diffuse_reflectance: Texture, specular_reflectance: Texture, exponent: f32) -> Phong {
        Phong { diffuse_reflectance, specular_reflectance, exponent }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DIFFUSE_REFLECTION | BsdfFlags::GLOSSY_REFLECTION
    }

    /// The Beckmann roughness whose lobe width matches cos^n (Walter et al. 2007, §5.2:
    /// n = 2/α² − 2), i.e. α = sqrt(2/(n + 2)); 0.147 for n = 90. [`super::Bsdf::roughness`]
    /// reports infinity instead when the diffuse lobe is not black (the largest lobe wins).
    pub fn lobe_roughness(&self) -> f32 {
        (2.0 / (self.exponent + 2.0)).sqrt()
    }

    /// Probability of sampling the Phong lobe at `uv`.
    #[inline]
    fn prob_specular(&self, uv: Vec2) -> f32 {
        let d = self.diffuse_reflectance.eval(uv).max_component().max(0.0);
        let s = self.specular_reflectance.eval(uv).max_component().max(0.0);
        let p = s / (d + s);
        if p.is_finite() {
            p
        } else {
            0.5
        }
    }

    /// cos α between `wo` and the mirror direction of `wi`, clamped to ≥ 0.
    #[inline]
    fn cos_alpha(wi: Vec3, wo: Vec3) -> f32 {
        reflect_local(wi).dot(wo).clamp(0.0, 1.0)
    }

    /// cos^n α of the pair, 0 when the mirror lobe does not reach `wo`. Symmetric in the two
    /// directions bit for bit (reflect(wi)·wo and reflect(wo)·wi multiply the same pairs and
    /// add them in the same order), which [`Phong::eval_pdfs`] relies on.
    #[inline]
    fn lobe(&self, wi: Vec3, wo: Vec3) -> f32 {
        let cos_alpha = Self::cos_alpha(wi, wo);
        if cos_alpha > 0.0 {
            cos_alpha.powf(self.exponent)
        } else {
            0.0
        }
    }

    #[inline]
    fn value(&self, uv: Vec2, wo: Vec3, lobe: f32) -> Color {
        let n = self.exponent;
        let diffuse = self.diffuse_reflectance.eval(uv) * INV_PI;
        let specular =
            if lobe > 0.0 { self.specular_reflectance.eval(uv) * ((n + 2.0) * INV_2PI * lobe) } else { Color::BLACK };
        (diffuse + specular) * wo.z
    }

    /// The mixture density of sampling `wo` for a lobe value `lobe` = cos^n α.
    #[inline]
    fn density(&self, prob_specular: f32, wo: Vec3, lobe: f32) -> f32 {
        let n = self.exponent;
        let specular = if lobe > 0.0 { (n + 1.0) * INV_2PI * lobe } else { 0.0 };
        let p = prob_specular * specular + (1.0 - prob_specular) * warp::cosine_hemisphere_pdf(wo);
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let wi = si.wi;
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return Color::BLACK;
        }
        self.value(si.uv, wo, self.lobe(wi, wo))
    }

    /// Mixture density of both lobes, each weighted by its selection probability.
    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let wi = si.wi;
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return 0.0;
        }
        self.density(self.prob_specular(si.uv), wo, self.lobe(wi, wo))
    }

    /// `eval`, `pdf` of `wo` and the reverse `pdf` (of `si.wi` arriving from `wo`) sharing one
    /// cos^n α: bit-identical to the three calls (the lobe is symmetric, see [`Phong::lobe`]).
    #[inline]
    pub fn eval_pdfs(&self, si: &SurfaceInteraction, wo: Vec3) -> (Color, f32, f32) {
        let wi = si.wi;
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return (Color::BLACK, 0.0, 0.0);
        }
        let lobe = self.lobe(wi, wo);
        let prob_specular = self.prob_specular(si.uv);
        (self.value(si.uv, wo, lobe), self.density(prob_specular, wo, lobe), self.density(prob_specular, wi, lobe))
    }

    #[inline]
    pub fn sample(&self, _mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let wi = si.wi;
        if !(wi.z > 0.0) {
            return None;
        }
        let prob_specular = self.prob_specular(si.uv);
        let (wo, flags) = if u1 < prob_specular {
            // cos^n around the mirror direction: cos α = u^(1/(n+1)).
            let cos_alpha = u2.x.powf(1.0 / (self.exponent + 1.0));
            let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
            let (sin_phi, cos_phi) = warp::sin_cos_turns(u2.y);
            let local = Vec3::new(sin_alpha * cos_phi, sin_alpha * sin_phi, cos_alpha);
            let wo = Frame::from_normal(reflect_local(wi).normalize_or_zero()).to_world(local);
            (wo, BsdfFlags::GLOSSY_REFLECTION)
        } else {
            (warp::square_to_cosine_hemisphere(u2), BsdfFlags::DIFFUSE_REFLECTION)
        };
        if !(wo.z > 0.0) {
            return None;
        }
        // The value and the density share one cos^n α (what `eval` and `pdf` compute).
        let lobe = self.lobe(wi, wo);
        let pdf = self.density(prob_specular, wo, lobe);
        if !positive_finite(pdf) {
            return None;
        }
        let weight = self.value(si.uv, wo, lobe) / pdf;
        Some(LocalSample { wo, pdf, weight, eta: 1.0, flags })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::PI;

    fn phong(d: f32, s: f32, n: f32) -> Phong {
        Phong::new(Texture::constant(d), Texture::constant(s), n)
    }

    #[test]
    fn eval_matches_the_formula() {
        let b = phong(0.3, 0.6, 10.0);
        let wi = Vec3::new(0.3, -0.2, 0.9).normalize();
        let si = SurfaceInteraction::with_local_frame(wi);
        let wo = Vec3::new(-0.1, 0.4, 0.8).normalize();
        let r = Vec3::new(-wi.x, -wi.y, wi.z);
        let expected = (0.3 / PI + 0.6 * 12.0 / (2.0 * PI) * r.dot(wo).powf(10.0)) * wo.z;
        let f = b.eval(TransportMode::Radiance, &si, wo);
        assert!((f.r - expected).abs() < 1e-6 * expected, "{f:?} vs {expected}");
        // Below the surface, or wi below: nothing.
        assert!(b.eval(TransportMode::Radiance, &si, Vec3::new(0.0, 0.6, -0.8)).is_black());
        let below = SurfaceInteraction::with_local_frame(Vec3::new(0.0, 0.6, -0.8));
        assert!(b.eval(TransportMode::Radiance, &below, wo).is_black());
        assert_eq!(b.pdf(TransportMode::Radiance, &below, wo), 0.0);
    }

    /// The shared evaluation is bit-identical to `eval`, `pdf` and the reverse `pdf` on a
    /// copy with the directions swapped (what the generic path computes), for directions on
    /// both sides; a control with the lobe of a different exponent differs.
    #[test]
    fn eval_pdfs_is_the_three_calls() {
        let b = phong(0.3, 0.6, 37.0);
        let mut rng = crate::math::Sampler::new(11, 0, 0, 0);
        let mut dir = || {
            let v = Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, rng.next_1d() - 0.3);
            v.normalize()
        };
        let mode = TransportMode::Radiance;
        let mut nonzero = 0;
        for _ in 0..20_000 {
            let (wi, wo) = (dir(), dir());
            let si = SurfaceInteraction::with_local_frame(wi);
            let rev_si = SurfaceInteraction::with_local_frame(wo);
            let (f, fwd, rev) = b.eval_pdfs(&si, wo);
            let e = b.eval(mode, &si, wo);
            assert_eq!((f.r.to_bits(), f.g.to_bits(), f.b.to_bits()), (e.r.to_bits(), e.g.to_bits(), e.b.to_bits()));
            assert_eq!(fwd.to_bits(), b.pdf(mode, &si, wo).to_bits());
            assert_eq!(rev.to_bits(), b.pdf(mode, &rev_si, wi).to_bits());
            nonzero += (fwd > 0.0) as u32;
        }
        assert!(nonzero > 5000, "{nonzero}");
        let wi = Vec3::new(0.3, -0.2, 0.9).normalize();
        let wo = Vec3::new(-0.28, 0.21, 0.9).normalize();
        let si = SurfaceInteraction::with_local_frame(wi);
        assert_ne!(phong(0.3, 0.6, 36.0).eval_pdfs(&si, wo).1, b.eval_pdfs(&si, wo).1);
    }

    #[test]
    fn lobe_roughness_is_beckmann_equivalent() {
        assert!((phong(0.0, 1.0, 90.0).lobe_roughness() - (2.0f32 / 92.0).sqrt()).abs() < 1e-6);
        assert!(phong(0.0, 1.0, 90.0).lobe_roughness() > 0.1);
    }
}
