//! `projector` — Mitsuba 3's projection light (`src/emitters/projector.cpp`): the reciprocal of
//! a perspective camera, projecting an irradiance image from a point.
//!
//! | parameter      | type             | default   | meaning |
//! |----------------|------------------|-----------|---------|
//! | `irradiance`   | texture/spectrum | 1         | irradiance on the virtual image plane at z = 1 |
//! | `scale`        | float            | 1         | factor on `irradiance` |
//! | `fov`          | float            | from `focal_length` | field of view (degrees), on `fov_axis` |
//! | `fov_axis`     | string           | x         | x, y, diagonal, smaller or larger (aspect from the texture) |
//! | `focal_length` | string           | 50mm      | 35 mm equivalent focal length, when `fov` is not given |
//! | `to_world`     | transform        | identity  | camera-to-world transform (looks along +z) |
//!
//! A point p in the light's local frame (the inverse of `to_world`) maps to the image at
//! uv = (½ − ½ (x/z)/tan_x, ½ − ½ (y/z)/tan_y), with tan_x = tan(fov_x / 2) and
//! tan_y = tan_x · height / width of the texture (Mitsuba's `perspective_projection`, so
//! uv (0, 0) is the top left of the image as seen from behind the projector). The radiant
//! intensity along a direction at angle θ to the axis is I = π · scale · E(uv) / cos³θ, which
//! makes the irradiance on the plane z = 1 equal to π · scale · E (Mitsuba's normalisation).
//! Emission samples uv in proportion to the texels (uniformly for a constant irradiance).

use super::EmissionSample;
use crate::geometry::Ray;
use crate::math::{Color, Distribution2D, Mat3, Transform, PI};
use crate::texture::Texture;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Projector {
    pub position: Vec3,
    /// Normalised optical axis (local +z) in world space.
    pub axis: Vec3,
    pub irradiance: Texture,
    pub scale: f32,
    /// tan of the half field of view along local x and y.
    pub tan_half: Vec2,
    /// Local → world and world → local for directions.
    to_world: Mat3,
    to_local: Mat3,
    /// Area of the image rectangle on the plane z = 1 (Mitsuba's `m_sensor_area`).
    sensor_area: f32,
    /// Sampling density over uv ∈ [0, 1]² for a bitmap irradiance (None: uniform).
    distribution: Option<Distribution2D>,
}

impl Projector {
    /// `x_fov_deg` is the horizontal field of view (Mitsuba's `parse_fov` result).
    pub fn new(to_world: &Transform, irradiance: Texture, scale: f32, x_fov_deg: f32) -> Projector {
        let (w, h) = resolution(&irradiance);
        let tan_x = (0.5 * x_fov_deg.to_radians()).tan();
        let tan_half = Vec2::new(tan_x, tan_x * h as f32 / w as f32);
        let distribution = match &irradiance {
            Texture::Bitmap(b) if b.width > 0 && b.height > 0 && b.data.len() >= b.width * b.height => {
                // A texel cell's weight is the mean luminance of its 3 × 3 neighbourhood: the
                // bilinear lookup inside a cell reads up to those texels, so every uv where the
                // irradiance is non-zero keeps a non-zero density (no bias).
                let (bw, bh) = (b.width as i64, b.height as i64);
                let lum =
                    |x: i64, y: i64| b.data[(y.rem_euclid(bh) * bw + x.rem_euclid(bw)) as usize].luminance().max(0.0);
                let mut weights = Vec::with_capacity(b.width * b.height);
                for y in 0..bh {
                    for x in 0..bw {
                        let mut s = 0.0;
                        for dy in -1..=1 {
                            for dx in -1..=1 {
                                s += lum(x + dx, y + dy);
                            }
                        }
                        weights.push(s / 9.0);
                    }
                }
                Some(Distribution2D::new(&weights, b.width, b.height))
            }
            _ => None,
        };
        let lin = Mat3::from_mat4(to_world.m);
        Projector {
            position: to_world.point(Vec3::ZERO),
            axis: to_world.vector(Vec3::Z).normalize(),
            irradiance,
            scale,
            tan_half,
            to_world: lin,
            to_local: Mat3::from_mat4(to_world.inv),
            sensor_area: 4.0 * tan_half.x * tan_half.y,
            distribution,
        }
    }

    /// The image coordinates of the world direction `d` (away from the light) and cos θ to the
    /// axis, or None outside the frustum.
    #[inline]
    fn uv_of(&self, d: Vec3) -> Option<(Vec2, f32)> {
        let l = self.to_local * d;
        if !(l.z > 0.0) {
            return None;
        }
        let uv = Vec2::new(0.5 - 0.5 * l.x / (l.z * self.tan_half.x), 0.5 - 0.5 * l.y / (l.z * self.tan_half.y));
        if !(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0) {
            return None;
        }
        let cos_theta = l.z / l.length();
        Some((uv, cos_theta))
    }

    /// Radiant intensity along the world direction `d` (unit, away from the light).
    #[inline]
    pub fn intensity_towards(&self, d: Vec3) -> Color {
        match self.uv_of(d) {
            Some((uv, c)) if c > 0.0 => self.irradiance.eval(uv) * (PI * self.scale / (c * c * c)),
            _ => Color::BLACK,
        }
    }

    #[inline]
    fn pdf_uv(&self, uv: Vec2) -> f32 {
        match &self.distribution {
            Some(d) => d.pdf(uv),
            None => 1.0,
        }
    }

    /// Solid-angle density with which [`Projector::sample_emission`] emits along `d`.
    #[inline]
    pub fn pdf_direction(&self, d: Vec3) -> f32 {
        match self.uv_of(d) {
            Some((uv, c)) if c > 0.0 => self.pdf_uv(uv) / (self.sensor_area * c * c * c),
            _ => 0.0,
        }
    }

    /// A ray leaving the projector: uv from the image's density, the direction through that
    /// point of the plane z = 1; weight I / pdf = π · scale · E · area / pdf_uv (Mitsuba's
    /// `sample_ray`).
    pub fn sample_emission(&self, u_dir: Vec2) -> Option<EmissionSample> {
        let (uv, pdf_uv) = match &self.distribution {
            Some(d) => d.sample(u_dir),
            None => (u_dir, 1.0),
        };
        if !(pdf_uv > 0.0) {
            return None;
        }
        let local = Vec3::new((1.0 - 2.0 * uv.x) * self.tan_half.x, (1.0 - 2.0 * uv.y) * self.tan_half.y, 1.0);
        let d = (self.to_world * local).normalize();
        let c = self.axis.dot(d);
        if !(c > 0.0) {
            return None;
        }
        let weight = self.irradiance.eval(uv) * (PI * self.scale * self.sensor_area / pdf_uv);
        Some(EmissionSample {
            ray: Ray::new(self.position, d),
            n: Vec3::ZERO,
            weight,
            pdf_pos: 1.0,
            pdf_dir: pdf_uv / (self.sensor_area * c * c * c),
            delta_pos: true,
            delta_dir: false,
        })
    }

    /// Total flux: ∫ I dω = π · scale · area · mean over uv of E.
    pub fn power(&self) -> Color {
        self.irradiance.mean() * (PI * self.scale * self.sensor_area)
    }
}

/// The texture's resolution for the aspect ratio (Mitsuba's `Texture::resolution`: 1 × 1 for
/// anything but a bitmap).
pub fn resolution(t: &Texture) -> (usize, usize) {
    match t {
        Texture::Bitmap(b) if b.width > 0 && b.height > 0 => (b.width, b.height),
        _ => (1, 1),
    }
}
