//! `diffuse` — Lambertian reflection.
//!
//! | parameter   | type           | default | meaning |
//! |-------------|----------------|---------|---------|
//! | reflectance | spectrum/texture | 0.5   | albedo ρ, f = ρ/π |

use super::{BsdfFlags, LocalSample, TransportMode};
use crate::geometry::SurfaceInteraction;
use crate::math::{warp, Color, INV_PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Diffuse {
    pub reflectance: Texture,
}

impl Diffuse {
    pub fn new(reflectance: Texture) -> Diffuse {
        Diffuse { reflectance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DIFFUSE_REFLECTION
    }

    #[inline]
    pub fn eval(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> Color {
        if si.wi.z <= 0.0 || wo.z <= 0.0 {
            return Color::BLACK;
        }
        self.reflectance.eval(si.uv) * (INV_PI * wo.z)
    }

    #[inline]
    pub fn pdf(&self, _mode: TransportMode, si: &SurfaceInteraction, wo: Vec3) -> f32 {
        if si.wi.z <= 0.0 {
            return 0.0;
        }
        warp::cosine_hemisphere_pdf(wo)
    }

    #[inline]
    pub fn sample(&self, _mode: TransportMode, si: &SurfaceInteraction, _u1: f32, u2: Vec2) -> Option<LocalSample> {
        if si.wi.z <= 0.0 {
            return None;
        }
        let wo = warp::square_to_cosine_hemisphere(u2);
        let pdf = warp::cosine_hemisphere_pdf(wo);
        if pdf <= 0.0 {
            return None;
        }
        Some(LocalSample {
            wo,
            pdf,
            weight: self.reflectance.eval(si.uv),
            eta: 1.0,
            flags: BsdfFlags::DIFFUSE_REFLECTION,
        })
    }
}
