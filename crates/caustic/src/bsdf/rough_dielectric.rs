//! `roughdielectric` — a rough interface between two dielectrics: the microfacet BSDF of
//! Walter et al. 2007 (reflection and refraction), sampled through the visible normals, the
//! lobe chosen by the Fresnel reflectance of the sampled microfacet (as Mitsuba 3's
//! `roughdielectric` with `sample_visible = true`).
//!
//! | parameter              | type             | default        | meaning |
//! |------------------------|------------------|----------------|---------|
//! | distribution           | string           | beckmann       | `beckmann` or `ggx` |
//! | alpha                  | float/texture    | 0.1            | roughness |
//! | alpha_u, alpha_v       | float/texture    | —              | anisotropic roughness |
//! | int_ior                | float or name    | 1.5046 (bk7)   | IOR inside |
//! | ext_ior                | float or name    | 1.000277 (air) | IOR outside |
//! | specular_reflectance   | spectrum/texture | 1.0            | factor on the reflection |
//! | specular_transmittance | spectrum/texture | 1.0            | factor on the transmission |
//!
//! Reflection: F·D·G / (4 |cos θi|) (Walter et al. eq. 20); refraction:
//! |wi·h| |wo·h| η² (1 − F) D G / (|cos θi| (wi·h + η wo·h)²) (eq. 21, times |cos θo|), with
//! η = η_o/η_i and h = −(wi + η wo) normalised (eq. 16). Radiance mode multiplies the
//! refraction by 1/η² (solid-angle compression; the term Walter et al. leave out).

use super::dielectric::relative_ior;
use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::microfacet::{Microfacet, MicrofacetType};
use super::{positive_finite, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct RoughDielectric {
    pub distribution: MicrofacetType,
    pub alpha_u: Texture,
    pub alpha_v: Texture,
    /// Relative IOR int_ior / ext_ior.
    pub eta: f32,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
}

impl RoughDielectric {
    pub fn new(
        distribution: MicrofacetType,
        alpha_u: Texture,
        alpha_v: Texture,
        int_ior: f32,
        ext_ior: f32,
        specular_reflectance: Texture,
        specular_transmittance: Texture,
    ) -> RoughDielectric {
        RoughDielectric {
            distribution,
            alpha_u,
            alpha_v,
            eta: relative_ior(int_ior, ext_ior),
            specular_reflectance,
            specular_transmittance,
        }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION | BsdfFlags::GLOSSY_TRANSMISSION
    }

    #[inline]
    pub fn distribution_at(&self, uv: Vec2) -> Microfacet {
        Microfacet::new(self.distribution, self.alpha_u.eval_1(uv), self.alpha_v.eval_1(uv))
    }

    /// Relative IOR η_o/η_i for a refraction that starts on the side of `cos_theta_i`.
    #[inline]
    fn eta_for(&self, cos_theta_i: f32) -> f32 {
        if cos_theta_i > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        }
    }

    /// The generalised half vector (Walter et al. 2007, eqs. 13 and 16), on the +z side.
    #[inline]
    fn half_vector(wi: Vec3, wo: Vec3, reflect: bool, eta: f32) -> Vec3 {
        let h = (wi + wo * if reflect { 1.0 } else { eta }).normalize_or_zero();
        if h.z < 0.0 {
            -h
        } else {
            h
        }
    }

    #[inline]
    pub fn eval(&self, mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let wi = si.wi;
        let (cos_i, cos_o) = (wi.z, wo.z);
        if cos_i == 0.0 {
            return Color::BLACK;
        }
        let reflect = cos_i * cos_o > 0.0;
        let eta = self.eta_for(cos_i);
        let h = Self::half_vector(wi, wo, reflect, eta);
        let distr = self.distribution_at(si.uv);
        let d = distr.d(h);
        if d == 0.0 {
            return Color::BLACK;
        }
        let f = fresnel_dielectric(wi.dot(h), self.eta).r;
        let g = distr.g(wi, wo, h);
        if reflect {
            self.specular_reflectance.eval(si.uv) * (f * d * g / (4.0 * cos_i.abs()))
        } else {
            let scale = match mode {
                TransportMode::Radiance => 1.0 / (eta * eta),
                TransportMode::Importance => 1.0,
            };
            let denom = wi.dot(h) + eta * wo.dot(h);
            let value = (scale * (1.0 - f) * d * g * eta * eta * wi.dot(h) * wo.dot(h) / (cos_i * denom * denom)).abs();
            self.specular_transmittance.eval(si.uv) * value
        }
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let wi = si.wi;
        let (cos_i, cos_o) = (wi.z, wo.z);
        if cos_i == 0.0 {
            return 0.0;
        }
        let reflect = cos_i * cos_o > 0.0;
        let eta = self.eta_for(cos_i);
        let h = Self::half_vector(wi, wo, reflect, eta);
        // Side checks that smith_g1 applies in eval and sample.
        if !(wi.dot(h) * cos_i > 0.0 && wo.dot(h) * cos_o > 0.0) {
            return 0.0;
        }
        // Jacobian of the half-vector mapping (Walter et al. 2007, eqs. 14 and 17).
        let dh_dwo = if reflect {
            1.0 / (4.0 * wo.dot(h))
        } else {
            let denom = wi.dot(h) + eta * wo.dot(h);
            eta * eta * wo.dot(h) / (denom * denom)
        };
        let distr = self.distribution_at(si.uv);
        let wi_up = if cos_i < 0.0 { -wi } else { wi };
        let f = fresnel_dielectric(wi.dot(h), self.eta).r;
        let p = distr.pdf_visible(wi_up, h) * if reflect { f } else { 1.0 - f } * dh_dwo.abs();
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let wi = si.wi;
        let cos_i = wi.z;
        if cos_i == 0.0 {
            return None;
        }
        let distr = self.distribution_at(si.uv);
        let wi_up = if cos_i < 0.0 { -wi } else { wi };
        let (m, pdf_m) = distr.sample_visible(wi_up, u2);
        if !positive_finite(pdf_m) {
            return None;
        }
        let f = fresnel_dielectric(wi.dot(m), self.eta);
        let uv = si.uv;
        let (wo, mut weight, eta, flags, lobe_pdf, dh_dwo) = if u1 <= f.r {
            let wo = reflect_about(wi, m);
            (wo, self.specular_reflectance.eval(uv), 1.0, BsdfFlags::GLOSSY_REFLECTION, f.r, 1.0 / (4.0 * wo.dot(m)))
        } else {
            let wo = refract_about(wi, m, f.cos_theta_t, f.eta_ti);
            let factor = match mode {
                TransportMode::Radiance => f.eta_ti * f.eta_ti,
                TransportMode::Importance => 1.0,
            };
            let denom = wi.dot(m) + f.eta_it * wo.dot(m);
            let dh_dwo = f.eta_it * f.eta_it * wo.dot(m) / (denom * denom);
            (
                wo,
                self.specular_transmittance.eval(uv) * factor,
                f.eta_it,
                BsdfFlags::GLOSSY_TRANSMISSION,
                1.0 - f.r,
                dh_dwo,
            )
        };
        // f·|cos θo| / pdf = G1(wo, m) for visible-normal sampling (Heitz & d'Eon 2014, eq. 8):
        // the Fresnel factor cancels against the lobe probability.
        weight *= distr.smith_g1(wo, m);
        let pdf = pdf_m * lobe_pdf * dh_dwo.abs();
        if !positive_finite(pdf) || weight.is_black() {
            return None;
        }
        Some(LocalSample { wo, pdf, weight, eta, flags })
    }
}
