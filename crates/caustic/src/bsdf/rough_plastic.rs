//! `roughplastic` — a rough dielectric coating over a diffuse base (as Mitsuba 3's
//! `roughplastic`): a microfacet reflection (Walter et al. 2007) plus a diffuse lobe scaled by
//! the rough coating's directional transmittance on the way in and out.
//!
//! | parameter            | type             | default              | meaning |
//! |----------------------|------------------|----------------------|---------|
//! | distribution         | string           | beckmann             | `beckmann` or `ggx` |
//! | alpha                | float/texture    | 0.1                  | roughness (isotropic only, as in Mitsuba) |
//! | diffuse_reflectance  | spectrum/texture | 0.5                  | albedo ρ of the base |
//! | specular_reflectance | spectrum/texture | 1.0                  | factor on the coating reflection |
//! | int_ior              | float or name    | 1.49 (polypropylene) | IOR of the coating |
//! | ext_ior              | float or name    | 1.000277 (air)       | IOR outside |
//! | nonlinear            | bool             | false                | colour shift of internal scattering |
//!
//! f·cos θo = F(wi·h) D G / (4 cos θi) · ρ_s + ρ / (1 − R_int [·ρ]) · T(θi) T(θo) cos θo / (π η²).
//! T(μ) = ∫ G1·(1 − F) over the visible normals is tabulated at 64 cosines
//! (`eval_transmittance`), R_int = 2∫ R_{1/η}(μ) μ dμ is the internal diffuse reflectance
//! (`eval_reflectance` with 1/η), both as Mitsuba 3 precomputes them. The tables use the
//! roughness texture's mean value; D and G use the value at the shading point.

use super::dielectric::relative_ior;
use super::fresnel::{fresnel_dielectric, reflect_about};
use super::microfacet::{Microfacet, MicrofacetType, QuadratureRule};
use super::plastic::specular_sampling_weight;
use super::{positive_finite, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{warp, Color, INV_PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// Resolution of the transmittance table (Mitsuba's `MI_ROUGH_TRANSMITTANCE_RES`).
pub const TRANSMITTANCE_RES: usize = 64;

#[derive(Clone, Debug)]
pub struct RoughPlastic {
    pub distribution: MicrofacetType,
    pub alpha: Texture,
    /// Relative IOR int_ior / ext_ior.
    pub eta: f32,
    pub diffuse_reflectance: Texture,
    pub specular_reflectance: Texture,
    pub nonlinear: bool,
    inv_eta_2: f32,
    specular_sampling_weight: f32,
    external_transmittance: Box<[f32; TRANSMITTANCE_RES]>,
    internal_reflectance: f32,
}

impl RoughPlastic {
    pub fn new(
        distribution: MicrofacetType,
        alpha: Texture,
        int_ior: f32,
        ext_ior: f32,
        diffuse_reflectance: Texture,
        specular_reflectance: Texture,
        nonlinear: bool,
    ) -> RoughPlastic {
        let eta = relative_ior(int_ior, ext_ior);
        let distr = Microfacet::new(distribution, alpha.mean_1(), alpha.mean_1());
        let (rule_ext, rule_int) = (QuadratureRule::for_eta(eta), QuadratureRule::for_eta(1.0 / eta));
        // Per table entry: (T(μ), R_{1/η}(μ)·μ), in parallel (a few hundred ms for Beckmann).
        let entries: Vec<(f32, f64)> = (0..TRANSMITTANCE_RES)
            .into_par_iter()
            .map(|i| {
                let mu = (i as f32 / (TRANSMITTANCE_RES - 1) as f32).max(1e-6);
                let wi = Vec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
                (rule_ext.transmittance(&distr, wi, eta), (rule_int.reflectance(&distr, wi, 1.0 / eta) * mu) as f64)
            })
            .collect();
        let mut external_transmittance = Box::new([0.0f32; TRANSMITTANCE_RES]);
        for (t, e) in external_transmittance.iter_mut().zip(&entries) {
            *t = e.0;
        }
        // Mean over the 64 cosines times 2: Mitsuba's estimate of 2∫ R(μ) μ dμ.
        let internal_reflectance = (2.0 * entries.iter().map(|e| e.1).sum::<f64>() / TRANSMITTANCE_RES as f64) as f32;
        RoughPlastic {
            distribution,
            eta,
            inv_eta_2: 1.0 / (eta * eta),
            specular_sampling_weight: specular_sampling_weight(&diffuse_reflectance, &specular_reflectance),
            external_transmittance,
            internal_reflectance,
            alpha,
            diffuse_reflectance,
            specular_reflectance,
            nonlinear,
        }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION | BsdfFlags::DIFFUSE_REFLECTION
    }

    #[inline]
    pub fn distribution_at(&self, uv: Vec2) -> Microfacet {
        let a = self.alpha.eval_1(uv);
        Microfacet::new(self.distribution, a, a)
    }

    /// Linear interpolation in the transmittance table (Mitsuba's `lerp_gather`).
    #[inline]
    fn transmittance(&self, cos_theta: f32) -> f32 {
        let x = cos_theta.clamp(0.0, 1.0) * (TRANSMITTANCE_RES - 1) as f32;
        let i = (x as usize).min(TRANSMITTANCE_RES - 2);
        let w = x - i as f32;
        self.external_transmittance[i] * (1.0 - w) + self.external_transmittance[i + 1] * w
    }

    #[inline]
    fn prob_specular(&self, cos_i: f32) -> f32 {
        let t_i = self.transmittance(cos_i);
        let ps = (1.0 - t_i) * self.specular_sampling_weight;
        let pd = t_i * (1.0 - self.specular_sampling_weight);
        let p = ps / (ps + pd);
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let wi = si.wi;
        let (cos_i, cos_o) = (wi.z, wo.z);
        if cos_i <= 0.0 || cos_o <= 0.0 {
            return Color::BLACK;
        }
        let distr = self.distribution_at(si.uv);
        let h = (wo + wi).normalize_or_zero();
        let d = distr.d(h);
        let f = fresnel_dielectric(wi.dot(h), self.eta).r;
        let g = distr.g(wi, wo, h);
        let specular = self.specular_reflectance.eval(si.uv) * (f * d * g / (4.0 * cos_i));

        let rho = self.diffuse_reflectance.eval(si.uv);
        let denom = if self.nonlinear {
            Color::WHITE - rho * self.internal_reflectance
        } else {
            Color::splat(1.0 - self.internal_reflectance)
        };
        let diffuse = rho.safe_div(denom)
            * (INV_PI * self.inv_eta_2 * cos_o * self.transmittance(cos_i) * self.transmittance(cos_o));
        specular + diffuse
    }

    /// Mixture density of both lobes, each weighted by its selection probability.
    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let wi = si.wi;
        let (cos_i, cos_o) = (wi.z, wo.z);
        if cos_i <= 0.0 || cos_o <= 0.0 {
            return 0.0;
        }
        let prob_specular = self.prob_specular(cos_i);
        let distr = self.distribution_at(si.uv);
        let h = (wo + wi).normalize_or_zero();
        // Visible-normal density times the reflection Jacobian 1/(4 wo·h), wi·h = wo·h.
        let specular = distr.d(h) * distr.smith_g1(wi, h) / (4.0 * cos_i);
        let p = prob_specular * specular + (1.0 - prob_specular) * warp::cosine_hemisphere_pdf(wo);
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    /// The diffuse lobe's factor on the transmittance-weighted irradiance E_T = ∫ T(θ) L cos θ
    /// dω towards `si.wi` (local): L_diffuse = this · E_T, i.e. ρ / (1 − R_int [·ρ]) · T(θi) /
    /// (π η²). Zero seen from below. The photon mapper's irradiance cache stores E_T for this
    /// BSDF ([`RoughPlastic::transmittance_weight`]).
    pub fn diffuse_factor(&self, si: &SurfaceInteraction) -> Color {
        let cos_i = si.wi.z;
        if cos_i <= 0.0 {
            return Color::BLACK;
        }
        let rho = self.diffuse_reflectance.eval(si.uv);
        let denom = if self.nonlinear {
            Color::WHITE - rho * self.internal_reflectance
        } else {
            Color::splat(1.0 - self.internal_reflectance)
        };
        rho.safe_div(denom) * (INV_PI * self.inv_eta_2 * self.transmittance(cos_i))
    }

    /// T(θ) of light arriving at local cosine `cos_theta`: the weight of its radiance in E_T
    /// ([`RoughPlastic::diffuse_factor`]).
    #[inline]
    pub fn transmittance_weight(&self, cos_theta: f32) -> f32 {
        self.transmittance(cos_theta)
    }

    /// Samples the coating's reflection lobe alone (visible normals): the local direction and
    /// f_specular · cos θo / p, with p the lobe's own density. Together with
    /// [`RoughPlastic::diffuse_factor`] this splits `eval` into its two terms.
    pub fn sample_specular(&self, si: &SurfaceInteraction, u2: Vec2) -> Option<(Vec3, f32, Color)> {
        let wi = si.wi;
        if wi.z <= 0.0 {
            return None;
        }
        let distr = self.distribution_at(si.uv);
        let (m, _) = distr.sample_visible(wi, u2);
        let wo = reflect_about(wi, m);
        if wo.z <= 0.0 {
            return None;
        }
        let pdf = distr.d(m) * distr.smith_g1(wi, m) / (4.0 * wi.z);
        if !positive_finite(pdf) {
            return None;
        }
        let f = fresnel_dielectric(wi.dot(m), self.eta).r;
        let spec = self.specular_reflectance.eval(si.uv) * (f * distr.d(m) * distr.g(wi, wo, m) / (4.0 * wi.z));
        let weight = spec / pdf;
        weight.is_valid().then_some((wo, pdf, weight))
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let wi = si.wi;
        if wi.z <= 0.0 {
            return None;
        }
        let prob_specular = self.prob_specular(wi.z);
        let (wo, flags) = if u1 < prob_specular {
            let (m, _) = self.distribution_at(si.uv).sample_visible(wi, u2);
            (reflect_about(wi, m), BsdfFlags::GLOSSY_REFLECTION)
        } else {
            (warp::square_to_cosine_hemisphere(u2), BsdfFlags::DIFFUSE_REFLECTION)
        };
        let pdf = self.pdf(mode, si, wo);
        if !positive_finite(pdf) {
            return None;
        }
        let weight = self.eval(mode, si, wo) / pdf;
        Some(LocalSample { wo, pdf, weight, eta: 1.0, flags })
    }
}
