//! `thin_dielectric` (work in progress).
#![allow(unused)]
use super::*;
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct ThinDielectric {
    pub eta: f32,
    pub specular_reflectance: Texture,
    pub specular_transmittance: Texture,
}

impl ThinDielectric {
    pub fn new(int_ior: f32, ext_ior: f32, specular_reflectance: Texture, specular_transmittance: Texture) -> ThinDielectric {
        ThinDielectric { eta: int_ior / ext_ior, specular_reflectance, specular_transmittance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION | BsdfFlags::DELTA_TRANSMISSION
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
