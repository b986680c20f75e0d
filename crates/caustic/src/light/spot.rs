//! `spot` — Mitsuba 3's spot light (`src/emitters/spot.cpp`): a point light emitting along +z
//! of `to_world` inside a cone, optionally modulated by a texture projected onto the cone.
//!
//! | parameter      | type             | default              | meaning |
//! |----------------|------------------|----------------------|---------|
//! | `intensity`    | spectrum         | 1                    | radiant intensity on the axis (W/sr) |
//! | `texture`      | texture          | none                 | spatially varying factor over the cone (a bitmap) |
//! | `cutoff_angle` | float            | 20                   | half-angle (degrees) where the emission reaches zero |
//! | `beam_width`   | float            | ¾ · `cutoff_angle`   | half-angle of full intensity; linear falloff in angle beyond |
//! | `to_world`     | transform        | identity             | position and orientation |
//!
//! The texture is looked up at uv = ½ + ½ (x, y) / (z · tan(cutoff_angle)) for the direction
//! (x, y, z) in the light's local frame (the inverse of `to_world`'s linear part, so its x and
//! y axes orient the image), as Mitsuba's `direction_to_uv`.

use crate::math::{Color, Frame, Mat3, Transform, PI};
use crate::texture::Texture;
use glam::Vec3;

#[derive(Clone, Debug)]
pub struct SpotLight {
    pub position: Vec3,
    /// Frame around the (normalised) emission axis, for sampling the cone.
    pub frame: Frame,
    pub intensity: Color,
    pub cutoff_angle: f32,
    pub beam_width: f32,
    pub cos_cutoff: f32,
    pub cos_beam: f32,
    /// Mitsuba's `texture` (None: constant 1).
    pub texture: Option<Texture>,
    /// Inverse of `to_world`'s linear part: world direction → the texture's local frame.
    to_local: Mat3,
    /// tan(cutoff_angle): the texture spans the cone's base.
    uv_factor: f32,
}

impl SpotLight {
    pub fn new(to_world: &Transform, intensity: Color, cutoff_deg: f32, beam_deg: f32) -> SpotLight {
        let position = to_world.point(Vec3::ZERO);
        let fwd = to_world.vector(Vec3::Z).normalize();
        let cutoff_angle = cutoff_deg.to_radians();
        let beam_width = beam_deg.to_radians().min(cutoff_angle);
        SpotLight {
            position,
            frame: Frame::from_normal(fwd),
            intensity,
            cutoff_angle,
            beam_width,
            cos_cutoff: cutoff_angle.cos(),
            cos_beam: beam_width.cos(),
            texture: None,
            to_local: Mat3::from_mat4(to_world.inv),
            uv_factor: cutoff_angle.tan(),
        }
    }

    pub fn with_texture(mut self, texture: Texture) -> SpotLight {
        self.texture = Some(texture);
        self
    }

    /// The falloff profile in [0, 1] for a direction in the cone's frame (`frame`).
    #[inline]
    pub fn falloff(&self, local_dir: Vec3) -> f32 {
        let c = local_dir.z;
        if c <= self.cos_cutoff {
            return 0.0;
        }
        if c >= self.cos_beam {
            return 1.0;
        }
        let w = self.cutoff_angle - self.beam_width;
        if w <= 0.0 {
            1.0
        } else {
            ((self.cutoff_angle - c.clamp(-1.0, 1.0).acos()) / w).clamp(0.0, 1.0)
        }
    }

    /// Radiant intensity emitted along the world direction `d` (unit, away from the light):
    /// intensity × falloff × texture.
    #[inline]
    pub fn intensity_towards(&self, d: Vec3) -> Color {
        self.emitted(d, 1.0)
    }

    /// intensity × (falloff / `divisor`) × texture along `d`; the division is folded into the
    /// falloff factor (as the untextured spot always computed it, so its images keep their bits).
    #[inline]
    pub fn emitted(&self, d: Vec3, divisor: f32) -> Color {
        let f = self.falloff(self.frame.to_local(d));
        if !(f > 0.0) {
            return Color::BLACK;
        }
        let c = self.intensity * (f / divisor);
        match &self.texture {
            None => c,
            Some(t) => {
                let l = self.to_local * d;
                if !(l.z > 0.0) {
                    return Color::BLACK;
                }
                let k = 0.5 / (l.z * self.uv_factor);
                c * t.eval(glam::Vec2::new(0.5 + l.x * k, 0.5 + l.y * k))
            }
        }
    }

    /// Total emitted flux ∫ I(ω) dω, integrated numerically over the cone (exact for the
    /// falloff ramp up to the quadrature; the texture is sampled on the same grid).
    pub fn power(&self) -> Color {
        if self.texture.is_none() {
            // ∫ falloff dω: full cone to beam width plus the linear ramp.
            let n = 256;
            let mut sum = 0.0f32;
            for i in 0..n {
                let theta = (i as f32 + 0.5) / n as f32 * self.cutoff_angle;
                let f = self.falloff(Vec3::new(theta.sin(), 0.0, theta.cos()));
                sum += f * theta.sin() * (self.cutoff_angle / n as f32);
            }
            return self.intensity * (2.0 * PI * sum);
        }
        let (nt, np) = (256, 128);
        let mut sum = Color::BLACK;
        for i in 0..nt {
            let theta = (i as f32 + 0.5) / nt as f32 * self.cutoff_angle;
            let (st, ct) = theta.sin_cos();
            let dtheta = self.cutoff_angle / nt as f32;
            for j in 0..np {
                let phi = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                let local = Vec3::new(st * phi.cos(), st * phi.sin(), ct);
                let i_d = self.intensity_towards(self.frame.to_world(local));
                sum += i_d * (st * dtheta * 2.0 * PI / np as f32);
            }
        }
        sum
    }
}
