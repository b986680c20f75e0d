//! `envmap` — a lat-long environment map (STUB: to be completed with importance sampling).

use super::{EmissionSample, LightSample};
use crate::math::{warp, Color, Transform, INV_4PI};
use crate::texture::Bitmap;
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[derive(Clone, Debug)]
pub struct Envmap {
    pub bitmap: Arc<Bitmap>,
    pub scale: f32,
    pub to_world: Transform,
    pub scene_center: Vec3,
    pub scene_radius: f32,
}

impl Envmap {
    pub fn new(bitmap: Arc<Bitmap>, scale: f32, to_world: Transform) -> Envmap {
        Envmap { bitmap, scale, to_world, scene_center: Vec3::ZERO, scene_radius: 1.0 }
    }

    pub fn set_scene_bounds(&mut self, center: Vec3, radius: f32) {
        self.scene_center = center;
        self.scene_radius = radius;
    }

    /// Radiance arriving from direction `-d` for a ray travelling along `d`.
    pub fn radiance(&self, d: Vec3) -> Color {
        let _ = d;
        self.bitmap.mean() * self.scale
    }

    pub fn sample_li(&self, u: Vec2) -> Option<LightSample> {
        let wi = warp::square_to_uniform_sphere(u);
        Some(LightSample { wi, dist: f32::INFINITY, radiance: self.radiance(-wi), pdf: INV_4PI, is_delta: false })
    }

    pub fn pdf_li(&self, _wi: Vec3) -> f32 {
        INV_4PI
    }

    pub fn sample_emission(&self, _u_pos: Vec2, _u_dir: Vec2) -> Option<EmissionSample> {
        None
    }

    pub fn power(&self) -> Color {
        self.bitmap.mean() * self.scale * (4.0 * std::f32::consts::PI * std::f32::consts::PI * self.scene_radius * self.scene_radius)
    }
}
