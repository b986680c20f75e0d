//! Bitmap texture (PNG/JPEG/EXR/HDR), bilinear filtered, repeat wrap. 8-bit images are
//! sRGB-decoded to linear unless `raw`.
//!
//! Lookup convention (checked against Mitsuba 3.9.1's `bitmap`): texel (x, y) with row 0 at the
//! top of the image file is centred at uv = ((x + ½)/W, (y + ½)/H), i.e. v is *not* flipped;
//! meshes that follow the OBJ convention flip v when they are loaded, as Mitsuba does.

use crate::math::Color;
use glam::Vec2;

#[derive(Clone, Debug)]
pub struct Bitmap {
    pub width: usize,
    pub height: usize,
    /// Linear RGB, row-major, row 0 at the top of the image.
    pub data: Vec<Color>,
    max: f32,
    mean: Color,
}

impl Bitmap {
    pub fn new(width: usize, height: usize, data: Vec<Color>) -> Bitmap {
        let max = data.iter().map(|c| c.max_component()).fold(0.0f32, f32::max);
        let n = data.len().max(1) as f32;
        let mean = data.iter().copied().sum::<Color>() / n;
        Bitmap { width, height, data, max, mean }
    }

    #[inline]
    fn texel(&self, x: i64, y: i64) -> Color {
        let x = x.rem_euclid(self.width as i64) as usize;
        let y = y.rem_euclid(self.height as i64) as usize;
        self.data[y * self.width + x]
    }

    /// Bilinear lookup with repeat wrapping; uv (0, 0) is the top-left corner of the image
    /// (row 0), as in Mitsuba 3.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Color {
        if self.data.is_empty() || self.width == 0 || self.height == 0 || self.data.len() < self.width * self.height {
            return Color::BLACK;
        }
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        if !x.is_finite() || !y.is_finite() {
            return self.data[0];
        }
        let x0 = x.floor();
        let y0 = y.floor();
        let fx = x - x0;
        let fy = y - y0;
        let (xi, yi) = (x0 as i64, y0 as i64);
        let a = self.texel(xi, yi) * (1.0 - fx) + self.texel(xi + 1, yi) * fx;
        let b = self.texel(xi, yi + 1) * (1.0 - fx) + self.texel(xi + 1, yi + 1) * fx;
        a * (1.0 - fy) + b * fy
    }

    pub fn max_value(&self) -> f32 {
        self.max
    }

    pub fn mean(&self) -> Color {
        self.mean
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values produced by Mitsuba 3.9.1 (`bitmap`, raw, bilinear, repeat) for this 2×2 image.
    #[test]
    fn lookup_matches_mitsuba() {
        let (r, g, b, w) =
            (Color::new(1.0, 0.0, 0.0), Color::new(0.0, 1.0, 0.0), Color::new(0.0, 0.0, 1.0), Color::WHITE);
        let bm = Bitmap::new(2, 2, vec![r, g, b, w]);
        let close = |a: Color, e: Color| (a - e).max_component().abs() < 1e-5 && (e - a).max_component().abs() < 1e-5;
        assert!(close(bm.eval(Vec2::new(0.25, 0.25)), r));
        assert!(close(bm.eval(Vec2::new(0.75, 0.25)), g));
        assert!(close(bm.eval(Vec2::new(0.25, 0.75)), b));
        assert!(close(bm.eval(Vec2::new(0.5, 0.5)), Color::splat(0.5)));
        assert!(close(bm.eval(Vec2::new(0.0, 0.0)), Color::splat(0.5)));
        assert!(close(bm.eval(Vec2::new(0.1, 0.9)), Color::new(0.42, 0.3, 0.7)), "{:?}", bm.eval(Vec2::new(0.1, 0.9)));
        assert!(Bitmap::new(0, 0, vec![]).eval(Vec2::ZERO).is_black());
    }
}
