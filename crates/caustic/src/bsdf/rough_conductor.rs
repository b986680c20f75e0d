//! `rough_conductor` (work in progress).
#![allow(unused)]
use super::*;
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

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
    pub fn new(distribution: MicrofacetType, alpha_u: Texture, alpha_v: Texture, eta: Color, k: Color, specular_reflectance: Texture) -> RoughConductor {
        RoughConductor { distribution, alpha_u, alpha_v, eta, k, specular_reflectance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::GLOSSY_REFLECTION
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
