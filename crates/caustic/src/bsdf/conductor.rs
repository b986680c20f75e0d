//! `conductor` (work in progress).
#![allow(unused)]
use super::*;
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct Conductor {
    pub eta: Color,
    pub k: Color,
    pub specular_reflectance: Texture,
}

impl Conductor {
    pub fn new(eta: Color, k: Color, specular_reflectance: Texture) -> Conductor {
        Conductor { eta, k, specular_reflectance }
    }

    pub fn mirror(specular_reflectance: Texture) -> Conductor {
        Conductor { eta: Color::BLACK, k: Color::WHITE, specular_reflectance }
    }

    pub fn flags(&self) -> BsdfFlags {
        BsdfFlags::DELTA_REFLECTION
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

/// RGB (eta, k) for a Mitsuba material name (stub; filled in below).
pub fn named_conductor(name: &str) -> Option<(Color, Color)> {
    match name {
        "none" => Some((Color::BLACK, Color::WHITE)),
        _ => None,
    }
}
