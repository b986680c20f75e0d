//! Mitsuba 3's `checkerboard`: `color0` where the fractional parts of both uv' coordinates are
//! on the same side of 0.5, `color1` elsewhere, with uv' = to_uv · uv (the 2D affine part of a
//! `<transform name="to_uv">`: rows and columns 0 and 1 plus the translation). Defaults 0.4
//! and 0.2. Mitsuba 3.9's scalar lookup (`eval_1`, used for roughness and opacity) swaps the
//! two colours; caustic's does the same, so that scenes render as they do there.

use super::{TexPoint, Texture};
use crate::math::Color;
use glam::Vec2;

#[derive(Clone, Debug)]
pub struct Checkerboard {
    pub color0: Texture,
    pub color1: Texture,
    /// uv' = (m[0] u + m[1] v + m[2], m[3] u + m[4] v + m[5]).
    pub to_uv: [f32; 6],
}

impl Checkerboard {
    #[inline]
    fn same_side(&self, uv: Vec2) -> bool {
        let m = &self.to_uv;
        let u = m[0] * uv.x + m[1] * uv.y + m[2];
        let v = m[3] * uv.x + m[4] * uv.y + m[5];
        (u - u.floor() > 0.5) == (v - v.floor() > 0.5)
    }

    #[inline]
    pub fn eval(&self, at: impl Into<TexPoint>) -> Color {
        let at = at.into();
        if self.same_side(at.uv) {
            self.color0.eval(at)
        } else {
            self.color1.eval(at)
        }
    }

    #[inline]
    pub fn eval_1(&self, at: impl Into<TexPoint>) -> f32 {
        let at = at.into();
        if self.same_side(at.uv) {
            self.color1.eval_1(at)
        } else {
            self.color0.eval_1(at)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkerboard_alternates_and_follows_to_uv() {
        let c = Checkerboard {
            color0: Texture::constant(0.4),
            color1: Texture::constant(0.2),
            to_uv: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        };
        assert_eq!(c.eval(Vec2::new(0.25, 0.25)), Color::splat(0.4));
        assert_eq!(c.eval(Vec2::new(0.75, 0.25)), Color::splat(0.2));
        assert_eq!(c.eval(Vec2::new(0.75, 0.75)), Color::splat(0.4));
        // Four times finer: (0.45, 0.1) lies in a square of the other colour.
        let f = Checkerboard { to_uv: [4.0, 0.0, 0.0, 0.0, 4.0, 0.0], ..c.clone() };
        assert_eq!(f.eval(Vec2::new(0.45, 0.1)), Color::splat(0.2));
        // Mitsuba's scalar lookup swaps the colours.
        assert!((c.eval_1(Vec2::new(0.25, 0.25)) - 0.2).abs() < 1e-6);
    }
}
