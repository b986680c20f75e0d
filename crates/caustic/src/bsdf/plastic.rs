//! `plastic` — a smooth dielectric coating over a diffuse base: delta specular reflection plus
//! a diffuse lobe for the light that refracts in, scatters (with internal re-reflections)
//! and refracts out (as Mitsuba 3's `plastic`).
//!
//! | parameter            | type             | default               | meaning |
//! |----------------------|------------------|-----------------------|---------|
//! | diffuse_reflectance  | spectrum/texture | 0.5                   | albedo ρ of the base |
//! | specular_reflectance | spectrum/texture | 1.0                   | factor on the coating reflection |
//! | int_ior              | float or name    | 1.49 (polypropylene)  | IOR of the coating |
//! | ext_ior              | float or name    | 1.000277 (air)        | IOR outside |
//! | nonlinear            | bool             | false                 | account for the colour shift of internal scattering |
//!
//! Diffuse part: f·cos θo = ρ / (1 − F̄_int [·ρ if nonlinear]) · (1 − F(θi)) (1 − F(θo)) / η² ·
//! cos θo/π, with F̄_int the diffuse Fresnel reflectance of the inner side. The specular lobe
//! is chosen with probability ∝ F(θi)·w_s against (1 − F(θi))·(1 − w_s), where
//! w_s = mean(specular) / (mean(diffuse) + mean(specular)).

use super::dielectric::relative_ior;
use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance, reflect_local};
use super::{positive_finite, BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{warp, Color, INV_PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Plastic {
    /// Relative IOR int_ior / ext_ior.
    pub eta: f32,
    pub diffuse_reflectance: Texture,
    pub specular_reflectance: Texture,
    pub nonlinear: bool,
    inv_eta_2: f32,
    fdr_int: f32,
    specular_sampling_weight: f32,
}

/// mean(specular) / (mean(diffuse) + mean(specular)), 0.5 when both are black.
pub(crate) fn specular_sampling_weight(diffuse: &Texture, specular: &Texture) -> f32 {
    let (d, s) = (diffuse.mean_1().max(0.0), specular.mean_1().max(0.0));
    let w = s / (d + s);
    if w.is_finite() {
        w
    } else {
        0.5
    }
}

impl Plastic {
    pub fn new(
        int_ior: f32,
        ext_ior: f32,
        diffuse_reflectance: Texture,
        specular_reflectance: Texture,
        nonlinear: bool,
    ) -> Plastic {
        let eta = relative_ior(int_ior, ext_ior);
        Plastic {
            eta,
            inv_eta_2: 1.0 / (eta * eta),
            fdr_int: fresnel_diffuse_reflectance(1.0 / eta),
            specular_sampling_weight: specular_sampling_weight(&diffuse_reflectance, &specular_reflectance),
            diffuse_reflectance,
            specular_reflectance,
            nonlinear,
        }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION | BsdfFlags::DIFFUSE_REFLECTION
    }

    /// Probability of choosing the specular lobe given the Fresnel reflectance `f_i`.
    #[inline]
    fn prob_specular(&self, f_i: f32) -> f32 {
        let ps = f_i * self.specular_sampling_weight;
        let pd = (1.0 - f_i) * (1.0 - self.specular_sampling_weight);
        let p = ps / (ps + pd);
        if p.is_finite() {
            p
        } else {
            0.0
        }
    }

    /// The diffuse albedo after internal scattering, ρ / (1 − F̄_int·[ρ]).
    #[inline]
    fn diffuse_albedo(&self, uv: Vec2) -> Color {
        let rho = self.diffuse_reflectance.eval(uv);
        let denom = if self.nonlinear { Color::WHITE - rho * self.fdr_int } else { Color::splat(1.0 - self.fdr_int) };
        rho.safe_div(denom)
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        let (cos_i, cos_o) = (si.wi.z, wo.z);
        if cos_i <= 0.0 || cos_o <= 0.0 {
            return Color::BLACK;
        }
        let f_i = fresnel_dielectric(cos_i, self.eta).r;
        let f_o = fresnel_dielectric(cos_o, self.eta).r;
        self.diffuse_albedo(si.uv) * (cos_o * INV_PI * self.inv_eta_2 * (1.0 - f_i) * (1.0 - f_o))
    }

    /// Density of the diffuse lobe including its selection probability (the delta lobe has
    /// no density).
    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        let (cos_i, cos_o) = (si.wi.z, wo.z);
        if cos_i <= 0.0 || cos_o <= 0.0 {
            return 0.0;
        }
        let f_i = fresnel_dielectric(cos_i, self.eta).r;
        (1.0 - self.prob_specular(f_i)) * warp::cosine_hemisphere_pdf(wo)
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, u2: Vec2) -> Option<LocalSample> {
        let cos_i = si.wi.z;
        if cos_i <= 0.0 {
            return None;
        }
        let f_i = fresnel_dielectric(cos_i, self.eta).r;
        let prob_specular = self.prob_specular(f_i);
        if u1 < prob_specular {
            let weight = self.specular_reflectance.eval(si.uv) * (f_i / prob_specular);
            return Some(LocalSample {
                wo: reflect_local(si.wi),
                pdf: 1.0,
                weight,
                eta: 1.0,
                flags: BsdfFlags::DELTA_REFLECTION,
            });
        }
        let wo = warp::square_to_cosine_hemisphere(u2);
        let pdf = (1.0 - prob_specular) * warp::cosine_hemisphere_pdf(wo);
        if !positive_finite(pdf) {
            return None;
        }
        let weight = self.eval(mode, si, wo) / pdf;
        Some(LocalSample { wo, pdf, weight, eta: 1.0, flags: BsdfFlags::DIFFUSE_REFLECTION })
    }
}
