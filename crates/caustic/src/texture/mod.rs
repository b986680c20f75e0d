//! Textures: constant values, bitmaps, Mitsuba's checkerboard and mesh attributes. Closed
//! enum, static dispatch. A lookup takes a [`TexPoint`]: the uv coordinates (a `Vec2` converts)
//! or a whole surface hit (`&SurfaceInteraction` converts), which mesh attributes need.

use crate::math::Color;
use std::sync::Arc;

pub mod bitmap;
pub mod checkerboard;
pub mod mesh_attribute;
pub use bitmap::Bitmap;
pub use checkerboard::Checkerboard;
pub use mesh_attribute::{MeshAttributeTexture, TexPoint};

#[derive(Clone, Debug)]
pub enum Texture {
    Constant(Color),
    Bitmap(Arc<Bitmap>),
    Checkerboard(Arc<Checkerboard>),
    MeshAttribute(Arc<MeshAttributeTexture>),
}

impl Texture {
    #[inline]
    pub fn constant(v: f32) -> Texture {
        Texture::Constant(Color::splat(v))
    }

    #[inline]
    pub fn eval(&self, at: impl Into<TexPoint>) -> Color {
        let at = at.into();
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap(b) => b.eval(at.uv),
            Texture::Checkerboard(c) => c.eval(at),
            Texture::MeshAttribute(m) => m.eval(at.mesh),
        }
    }

    /// Scalar lookup, e.g. for roughness or opacity. As in Mitsuba 3: the channel average of a
    /// constant, the luminance of a bitmap texel (both give v for grey values v).
    #[inline]
    pub fn eval_1(&self, at: impl Into<TexPoint>) -> f32 {
        let at = at.into();
        match self {
            Texture::Constant(c) => c.average(),
            Texture::Bitmap(b) => b.eval(at.uv).luminance(),
            Texture::Checkerboard(c) => c.eval_1(at),
            Texture::MeshAttribute(m) => m.eval_1(at.mesh),
        }
    }

    /// Gradient (∂/∂u, ∂/∂v) of [`Texture::eval_1`] (Mitsuba 3's `eval_1_grad`, for bump
    /// maps): the bilinear interpolant's for bitmaps, zero for constants and for checkerboards
    /// (piecewise constant; Mitsuba's checkerboard has no gradient and fails). Mesh attributes
    /// have none in Mitsuba either: zero here, and the loader refuses them as bump maps.
    #[inline]
    pub fn eval_1_grad(&self, at: impl Into<TexPoint>) -> glam::Vec2 {
        let at = at.into();
        match self {
            Texture::Constant(_) | Texture::Checkerboard(_) | Texture::MeshAttribute(_) => glam::Vec2::ZERO,
            Texture::Bitmap(b) => b.eval_1_grad(at.uv),
        }
    }

    /// Scalar mean over the texture domain, consistent with [`Texture::eval_1`] (Mitsuba 3's
    /// `Texture::mean`, used e.g. for the plastic lobe-selection weights).
    pub fn mean_1(&self) -> f32 {
        match self {
            Texture::Constant(c) => c.average(),
            Texture::Bitmap(b) => b.mean().luminance(),
            Texture::Checkerboard(c) => 0.5 * (c.color0.mean_1() + c.color1.mean_1()),
            Texture::MeshAttribute(m) => m.mean().luminance(),
        }
    }

    /// Whether a lookup depends on the point's uv (everything but a constant; a mesh
    /// attribute reads the mesh point instead, but says yes to stay on the safe side).
    pub fn reads_uv(&self) -> bool {
        !matches!(self, Texture::Constant(_))
    }

    /// Largest value over the texture (for albedo bounds, light power, specular thresholds).
    pub fn max_value(&self) -> f32 {
        match self {
            Texture::Constant(c) => c.max_component(),
            Texture::Bitmap(b) => b.max_value(),
            Texture::Checkerboard(c) => c.color0.max_value().max(c.color1.max_value()),
            Texture::MeshAttribute(m) => m.max_value(),
        }
    }

    /// Mean value over the texture domain.
    pub fn mean(&self) -> Color {
        match self {
            Texture::Constant(c) => *c,
            Texture::Bitmap(b) => b.mean(),
            Texture::Checkerboard(c) => (c.color0.mean() + c.color1.mean()) * 0.5,
            Texture::MeshAttribute(m) => m.mean(),
        }
    }

    pub fn is_constant(&self) -> bool {
        matches!(self, Texture::Constant(_))
    }

    /// The mesh-attribute textures inside this one (itself, or a checkerboard's colours).
    pub fn mesh_attributes(&self) -> Vec<Arc<MeshAttributeTexture>> {
        match self {
            Texture::MeshAttribute(m) => vec![m.clone()],
            Texture::Checkerboard(c) => {
                let mut v = c.color0.mesh_attributes();
                v.extend(c.color1.mesh_attributes());
                v
            }
            _ => Vec::new(),
        }
    }
}
