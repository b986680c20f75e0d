//! Bitmap texture (PNG/JPEG/EXR/HDR), bilinear filtered, repeat wrap. 8-bit images are
//! sRGB-decoded to linear unless `raw`.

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

    /// Bilinear lookup; uv (0,0) is the bottom-left of the image as in Mitsuba (v flipped).
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Color {
        if self.data.is_empty() {
            return Color::BLACK;
        }
        let x = uv.x * self.width as f32 - 0.5;
        let y = (1.0 - uv.y) * self.height as f32 - 0.5;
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
