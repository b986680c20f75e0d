//! `thindielectric` — an infinitely thin dielectric slab (a window pane): delta reflection with
//! the multiply-scattered reflectance R' = 2R/(1 + R) and straight transmission without
//! refraction (as Mitsuba 3's `thindielectric`).
//!
//! | parameter              | type             | default          | meaning |
//! |------------------------|------------------|------------------|---------|
//! | int_ior                | float or name    | 1.5046 (bk7)     | IOR of the slab |
//! | ext_ior                | float or name    | 1.000277 (air)   | IOR around it |
//! | specular_reflectance   | spectrum/texture | 1.0              | factor on the reflection |
//! | specular_transmittance | spectrum/texture | 1.0              | factor on the transmission |
//!
//! Mitsuba flags the transmitted lobe `Null`; here it is `DELTA_TRANSMISSION` (a scattering
//! event that keeps the direction) because its weight is not 1 and a shadow ray cannot pass
//! through it unweighted.

use super::dielectric::relative_ior;
use super::fresnel::{fresnel_dielectric, reflect_local};
use super::{BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct ThinDielectric {
    /// Relative IOR int_ior / ext_ior.
    pub eta: f32,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
}

impl ThinDielectric {
    pub fn new(
        int_ior: f32,
        ext_ior: f32,
        specular_reflectance: Texture,
        specular_transmittance: Texture,
    ) -> ThinDielectric {
        ThinDielectric { eta: relative_ior(int_ior, ext_ior), specular_reflectance, specular_transmittance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION | BsdfFlags::DELTA_TRANSMISSION
    }

    /// Total reflectance of the slab including inter-reflections: R + T²R + T²R³ + … = 2R/(1+R).
    #[inline]
    pub fn reflectance(&self, cos_theta_i: f32) -> f32 {
        let r = fresnel_dielectric(cos_theta_i.abs(), self.eta).r;
        r * 2.0 / (1.0 + r)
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
    pub fn sample(&self, _mode: TransportMode, si: &SurfaceInteraction, u1: f32, _u2: Vec2) -> Option<LocalSample> {
        let r = self.reflectance(si.wi.z);
        if u1 <= r {
            let weight = self.specular_reflectance.eval(si.uv);
            Some(LocalSample {
                wo: reflect_local(si.wi),
                pdf: 1.0,
                weight,
                eta: 1.0,
                flags: BsdfFlags::DELTA_REFLECTION,
            })
        } else {
            // No net refraction: the two interfaces are parallel; no η² factor either.
            let weight = self.specular_transmittance.eval(si.uv);
            Some(LocalSample { wo: -si.wi, pdf: 1.0, weight, eta: 1.0, flags: BsdfFlags::DELTA_TRANSMISSION })
        }
    }
}
