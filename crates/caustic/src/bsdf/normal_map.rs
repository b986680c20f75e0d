//! `normal_map` (work in progress).
#![allow(unused)]
use super::*;
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct NormalMap {
    pub normalmap: Arc<Bitmap>,
    pub nested: Box<Bsdf>,
}

impl NormalMap {
    pub fn new(normalmap: Arc<Bitmap>, nested: Bsdf) -> NormalMap {
        NormalMap { normalmap, nested: Box::new(nested) }
    }

    pub fn flags(&self) -> BsdfFlags {
        self.nested.flags()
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
