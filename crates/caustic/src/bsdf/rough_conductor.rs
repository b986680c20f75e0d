//! `roughconductor` — a rough metal: the Torrance–Sparrow microfacet BRDF of Walter et al. 2007
//! with the complex conductor Fresnel term, sampled through the visible normals (as Mitsuba 3's
//! `roughconductor` with `sample_visible = true`).
//!
//! | parameter            | type             | default  | meaning |
//! |----------------------|------------------|----------|---------|
//! | distribution         | string           | beckmann | `beckmann` or `ggx` |
//! | alpha                | float/texture    | 0.1      | roughness (both directions) |
//! | alpha_u, alpha_v     | float/texture    | —        | anisotropic roughness along the tangent / bitangent |
//! | material             | string           | none     | preset name (see [`super::named_conductor`]) |
//! | eta, k               | spectrum         | from `material` | complex relative IOR |
//! | specular_reflectance | spectrum/texture | 1.0      | factor on the reflection |
//!
//! f(wi, wo)·cos θo = F(wi·h)·D(h)·G(wi, wo, h) / (4 cos θi), h = (wi + wo)/|wi + wo|
//! (Walter et al. 2007, eq. 20).

use super::fresnel::{fresnel_conductor, reflect_about};
use super::microfacet::{Microfacet, MicrofacetType};
use super::{positive_finite, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct RoughConductor {
    pub distribution: MicrofacetType,
    pub alpha_u: Texture,
    pub alpha_v: Texture,
    pub eta: Color,
    pub k: Color,
    pub specular_reflectance: Texture,
}

impl RoughConductor {
    pub fn new(
        distribution: MicrofacetType,
        alpha_u: Texture,
        alpha_v: Texture,
        eta: Color,
        k: Color,
        specular_reflectance: Texture,
    ) -> RoughConductor {
        RoughConductor { distribution, alpha_u, alpha_v, eta: eta.sanitized(), k: k.sanitized(), specular_reflectance }
    }

    /// Material `none`: a rough perfect mirror (η = 0, k = 1, so F = 1).
    pub fn mirror(
        distribution: MicrofacetType,
        alpha_u: Texture,
        alpha_v: Texture,
        specular_reflectance: Texture,
    ) -> RoughConductor {
        RoughConductor::new(distribution, alpha_u, alpha_v, Color::BLACK, Color::WHITE, specular_reflectance)
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION
    }

    /// The distribution at the shading point's texture coordinates.
    #[inline]
    pub fn distribution_at(&self, uv: Vec2) -> Microfacet {
        Microfacet::new(self.distribution, self.alpha_u.eval_1(uv), self.alpha_v.eval_1(uv))
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let wi = si.wi;
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Color::BLACK;
        }
        let h = (wi + wo).normalize_or_zero();
        let distr = self.distribution_at(si.uv);
        let d = distr.d(h);
        if d == 0.0 {
            return Color::BLACK;
        }
        let value = d * distr.g(wi, wo, h) / (4.0 * wi.z);
        fresnel_conductor(wi.dot(h), self.eta, self.k) * self.specular_reflectance.eval(si.uv) * value
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let wi = si.wi;
        let h = (wi + wo).normalize_or_zero();
        if wi.z <= 0.0 || wo.z <= 0.0 || wi.dot(h) <= 0.0 || wo.dot(h) <= 0.0 {
            return 0.0;
        }
        let distr = self.distribution_at(si.uv);
        // Visible-normal density D·G1(wi)·(wi·h)/cos θi times the reflection Jacobian
        // 1/(4 wo·h) (Walter et al. 2007, eq. 14), with wi·h = wo·h.
        distr.d(h) * distr.smith_g1(wi, h) / (4.0 * wi.z)
    }

    #[inline]
    pub fn sample(&self, _mode: TransportMode, si: &SurfaceInteraction, _u1: f32, u2: Vec2) -> Option<LocalSample> {
        let wi = si.wi;
        if wi.z <= 0.0 {
            return None;
        }
        let distr = self.distribution_at(si.uv);
        let (m, pdf_m) = distr.sample_visible(wi, u2);
        let wo = reflect_about(wi, m);
        if !positive_finite(pdf_m) || wo.z <= 0.0 {
            return None;
        }
        let pdf = pdf_m / (4.0 * wo.dot(m));
        // f·cos θo / pdf = F·G1(wo, m) for visible-normal sampling (Heitz & d'Eon 2014, eq. 8).
        let weight = fresnel_conductor(wi.dot(m), self.eta, self.k)
            * self.specular_reflectance.eval(si.uv)
            * distr.smith_g1(wo, m);
        Some(LocalSample { wo, pdf, weight, eta: 1.0, flags: BsdfFlags::GLOSSY_REFLECTION })
    }
}
