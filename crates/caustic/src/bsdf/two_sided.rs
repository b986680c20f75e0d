//! `two_sided` (work in progress).
#![allow(unused)]
use super::*;
use crate::geometry::SurfaceInteraction;
use crate::math::Color;
use crate::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct TwoSided {
    pub front: Box<Bsdf>,
    pub back: Box<Bsdf>,
}

impl TwoSided {
    pub fn new(front: Bsdf, back: Bsdf) -> TwoSided {
        TwoSided { front: Box::new(front), back: Box::new(back) }
    }

    pub fn flags(&self) -> BsdfFlags {
        self.front.flags() | self.back.flags()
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
