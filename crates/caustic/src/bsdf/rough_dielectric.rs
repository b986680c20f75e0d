//! `rough_dielectric` (work in progress).
#![allow(unused)]
use super::*;
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct RoughDielectric {
    pub distribution: MicrofacetType,
    pub alpha_u: Texture,
    pub alpha_v: Texture,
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
        RoughDielectric { distribution, alpha_u, alpha_v, eta: int_ior / ext_ior, specular_reflectance, specular_transmittance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION | BsdfFlags::GLOSSY_TRANSMISSION
    }

    pub fn eval(&self, _mode: TransportMode, _si: &SurfaceInteraction, _wo: Vec3) -> Color {
        Color::BLACK
    }

    pub fn pdf(&self, _mode: TransportMode, _si: &SurfaceInteraction, _wo: Vec3) -> f32 {
        0.0
    }

    pub fn sample(&self, _mode: TransportMode, _si: &SurfaceInteraction, _u1: f32, _u2: Vec2) -> Option<LocalSample> {
        None
    }
}
