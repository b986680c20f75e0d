//! `dielectric` — a smooth interface between two dielectrics (glass, water): a delta
//! reflection and a delta refraction, chosen in proportion to the exact unpolarised Fresnel
//! reflectance (as Mitsuba 3's `dielectric`).
//!
//! | parameter              | type             | default          | meaning |
//! |------------------------|------------------|------------------|---------|
//! | int_ior                | float or name    | 1.5046 (bk7)     | IOR inside (the side the normal points away from) |
//! | ext_ior                | float or name    | 1.000277 (air)   | IOR outside |
//! | specular_reflectance   | spectrum/texture | 1.0              | factor on the reflection (not physical) |
//! | specular_transmittance | spectrum/texture | 1.0              | factor on the refraction (not physical) |
//!
//! Refraction scales the weight by (η_i/η_t)² in [`TransportMode::Radiance`] only.

use super::fresnel::{fresnel_dielectric, reflect_local, refract_local};
use super::{BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Dielectric {
    /// Relative IOR int_ior / ext_ior.
    pub eta: f32,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
}

impl Dielectric {
    pub fn new(
        int_ior: f32,
        ext_ior: f32,
        specular_reflectance: Texture,
        specular_transmittance: Texture,
    ) -> Dielectric {
        Dielectric { eta: relative_ior(int_ior, ext_ior), specular_reflectance, specular_transmittance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION | BsdfFlags::DELTA_TRANSMISSION
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, _si: &SurfaceInteraction, _wo: Vec3) -> Color {
        Color::BLACK
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, _si: &SurfaceInteraction, _wo: Vec3) -> f32 {
        0.0
    }

    #[inline]
    pub fn sample(&self, mode: TransportMode, si: &SurfaceInteraction, u1: f32, _u2: Vec2) -> Option<LocalSample> {
        let wi = si.wi;
        let f = fresnel_dielectric(wi.z, self.eta);
        if u1 <= f.r {
            // Weight F·ρ / F.
            let weight = self.specular_reflectance.eval(si.uv);
            Some(LocalSample { wo: reflect_local(wi), pdf: 1.0, weight, eta: 1.0, flags: BsdfFlags::DELTA_REFLECTION })
        } else {
            // Radiance is compressed by (η_i/η_t)² when crossing (Veach 1997, eq. 5.13).
            let factor = match mode {
                TransportMode::Radiance => f.eta_ti * f.eta_ti,
                TransportMode::Importance => 1.0,
            };
            let weight = self.specular_transmittance.eval(si.uv) * factor;
            let wo = refract_local(wi, f.cos_theta_t, f.eta_ti);
            Some(LocalSample { wo, pdf: 1.0, weight, eta: f.eta_it, flags: BsdfFlags::DELTA_TRANSMISSION })
        }
    }
}

/// int_ior / ext_ior, with non-positive or non-finite inputs replaced by an index-matched 1
/// (the loader reports such values; this keeps the BSDF NaN-free).
#[inline]
pub(crate) fn relative_ior(int_ior: f32, ext_ior: f32) -> f32 {
    let eta = int_ior / ext_ior;
    if eta.is_finite() && eta > 0.0 {
        eta
    } else {
        1.0
    }
}
