//! Textures: constant values, bitmaps and Mitsuba's checkerboard. Closed enum, static dispatch.

use crate::math::Color;
use glam::Vec2;
use std::sync::Arc;

pub mod bitmap;
pub mod checkerboard;
pub use bitmap::Bitmap;
pub use checkerboard::Checkerboard;

#[derive(Clone, Debug)]
pub enum Texture {
    Constant(Color),
    Bitmap(Arc<Bitmap>),
    Checkerboard(Arc<Checkerboard>),
}

impl Texture {
    #[inline]
    pub fn constant(v: f32) -> Texture {
        Texture::Constant(Color::splat(v))
    }

    #[inline]
    pub fn eval(&self, uv: Vec2) -> Color {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap(b) => b.eval(uv),
            Texture::Checkerboard(c) => c.eval(uv),
        }
    }

    /// Scalar lookup, e.g. for roughness or opacity. As in Mitsuba 3: the channel average of a
    /// constant, the luminance of a bitmap texel (both give v for grey values v).
    #[inline]
    pub fn eval_1(&self, uv: Vec2) -> f32 {
        match self {
            Texture::Constant(c) => c.average(),
            Texture::Bitmap(b) => b.eval(uv).luminance(),
            Texture::Checkerboard(c) => c.eval_1(uv),
        }
    }

    /// Scalar mean over the texture domain, consistent with [`Texture::eval_1`] (Mitsuba 3's
    /// `Texture::mean`, used e.g. for the plastic lobe-selection weights).
    pub fn mean_1(&self) -> f32 {
        match self {
            Texture::Constant(c) => c.average(),
            Texture::Bitmap(b) => b.mean().luminance(),
            Texture::Checkerboard(c) => 0.5 * (c.color0.mean_1() + c.color1.mean_1()),
        }
    }

    /// Largest value over the texture (for albedo bounds, light power, specular thresholds).
    pub fn max_value(&self) -> f32 {
        match self {
            Texture::Constant(c) => c.max_component(),
            Texture::Bitmap(b) => b.max_value(),
            Texture::Checkerboard(c) => c.color0.max_value().max(c.color1.max_value()),
        }
    }

    /// Mean value over the texture domain.
    pub fn mean(&self) -> Color {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap(b) => b.mean(),
            Texture::Checkerboard(c) => (c.color0.mean() + c.color1.mean()) * 0.5,
        }
    }

    pub fn is_constant(&self) -> bool {
        matches!(self, Texture::Constant(_))
    }
}
