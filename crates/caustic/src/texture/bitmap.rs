//! Mitsuba 3's `bitmap` texture (PNG/JPEG/BMP/TGA/EXR/HDR/PFM files).
//!
//! | parameter     | type      | default    | meaning                                              |
//! |---------------|-----------|------------|------------------------------------------------------|
//! | `filename`    | string    | (required) | image file                                           |
//! | `filter_type` | string    | `bilinear` | `bilinear` (interpolate, no filtering) or `nearest`  |
//! | `wrap_mode`   | string    | `repeat`   | `repeat`, `mirror` or `clamp` outside [0, 1]         |
//! | `raw`         | boolean   | false      | no sRGB → linear conversion of 8/16-bit images       |
//! | `to_uv`       | transform | identity   | uv' = to_uv · uv (the 2D affine part of a 4×4)       |
//! | `format`      | string    | `auto`     | storage precision: `auto`, `variant`, `float16` (or `fp16`), `uint8` |
//! | `accel`       | boolean   | true       | CUDA hardware interpolation in Mitsuba; no effect here |
//!
//! 8- and 16-bit images (PNG, JPEG, BMP, TGA) are sRGB-encoded and decoded to linear unless
//! `raw`; EXR, HDR (RGBE) and PFM are linear. Texels are decoded before they are
//! interpolated, as Mitsuba 3.9's 8-bit storage does on each lookup (drjit's
//! `Texture::convert_texel`). `format` only changes the stored precision (see
//! [`StorageFormat`]); caustic stores linear f32 and rounds the values as the chosen storage
//! would.
//!
//! Lookup convention (Mitsuba 3.9.1 / drjit `tex_eval`): texel (x, y), row 0 at the top of
//! the image file, is centred at uv = ((x + ½)/W, (y + ½)/H), i.e. v is *not* flipped (meshes
//! that follow the OBJ convention flip v when they are loaded, as Mitsuba does). Bilinear
//! interpolates the four texels around uv·res − ½; nearest takes texel ⌊uv·res⌋. Wrapping
//! applies to each integer texel coordinate: repeat is the Euclidean modulo, clamp clamps to
//! the edge, mirror reflects every other period.

use crate::math::Color;
use glam::Vec2;

/// `filter_type`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FilterType {
    #[default]
    Bilinear,
    Nearest,
}

/// `wrap_mode`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WrapMode {
    #[default]
    Repeat,
    Mirror,
    Clamp,
}

/// `format`: the stored precision. `Auto` stores 8-bit sources as 8 bits, 16-bit sources as
/// half floats and float sources as f32 (Mitsuba 3.9's `resolve_format`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StorageFormat {
    #[default]
    Auto,
    Variant,
    Float16,
    UInt8,
}

/// What an image file held, for [`Bitmap::stored_as`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SourceDepth {
    /// 8 bits per channel.
    U8,
    /// 16 bits per channel.
    U16,
    /// Floating point (EXR, HDR, PFM).
    Float,
}

/// How a bitmap is looked up: filter, wrap and the uv transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    pub filter: FilterType,
    pub wrap: WrapMode,
    /// uv' = (m[0] u + m[1] v + m[2], m[3] u + m[4] v + m[5]).
    pub to_uv: [f32; 6],
}

impl Default for Sampling {
    fn default() -> Sampling {
        Sampling { filter: FilterType::Bilinear, wrap: WrapMode::Repeat, to_uv: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0] }
    }
}

#[derive(Clone, Debug)]
pub struct Bitmap {
    pub width: usize,
    pub height: usize,
    /// Linear RGB, row-major, row 0 at the top of the image.
    pub data: Vec<Color>,
    pub sampling: Sampling,
    max: f32,
    mean: Color,
}

/// One integer texel coordinate wrapped into [0, res) (drjit's `tex_wrap`).
#[inline]
fn wrap(pos: i64, res: usize, mode: WrapMode) -> usize {
    let res = res as i64;
    let m = match mode {
        WrapMode::Clamp => pos.clamp(0, res - 1),
        WrapMode::Repeat => pos.rem_euclid(res),
        WrapMode::Mirror => {
            let m = pos.rem_euclid(res);
            if pos.div_euclid(res) % 2 == 0 {
                m
            } else {
                res - 1 - m
            }
        }
    };
    m as usize
}

impl Bitmap {
    pub fn new(width: usize, height: usize, data: Vec<Color>) -> Bitmap {
        let max = data.iter().map(|c| c.max_component()).fold(0.0f32, f32::max);
        let n = data.len().max(1) as f32;
        let mean = data.iter().copied().sum::<Color>() / n;
        Bitmap { width, height, data, sampling: Sampling::default(), max, mean }
    }

    /// The same texels looked up with `sampling`.
    pub fn with_sampling(self, sampling: Sampling) -> Bitmap {
        Bitmap { sampling, ..self }
    }

    /// The texels rounded as Mitsuba 3.9 stores them for `format`, given the source's depth
    /// and whether it is sRGB-encoded (8/16-bit and not `raw`). 8-bit storage keeps sRGB
    /// sources encoded (decoded on lookup) and quantises linear ones; half storage holds the
    /// decoded linear values. Returns `self` unchanged where the storage is exact.
    pub fn stored_as(self, format: StorageFormat, depth: SourceDepth, srgb: bool) -> Bitmap {
        use crate::math::color::{linear_to_srgb, srgb_to_linear};
        let format = match (format, depth) {
            (StorageFormat::Auto, SourceDepth::U8) => StorageFormat::UInt8,
            (StorageFormat::Auto, SourceDepth::U16) => StorageFormat::Float16,
            (StorageFormat::Auto, SourceDepth::Float) => StorageFormat::Variant,
            (f, _) => f,
        };
        let round: fn(f32, bool) -> f32 = match (format, depth) {
            (StorageFormat::Variant, _) | (StorageFormat::UInt8, SourceDepth::U8) => return self,
            (StorageFormat::Float16, _) => |v, _| half::f16::from_f32(v).to_f32(),
            _ => |v, srgb| {
                let q = |x: f32| (x.clamp(0.0, 1.0) * 255.0 + 0.5).floor() / 255.0;
                if srgb {
                    srgb_to_linear(q(linear_to_srgb(v)))
                } else {
                    q(v)
                }
            },
        };
        let data = self.data.iter().map(|c| c.map(|v| round(v, srgb))).collect();
        Bitmap::new(self.width, self.height, data).with_sampling(self.sampling)
    }

    #[inline]
    fn texel(&self, x: i64, y: i64) -> Color {
        let wrap_mode = self.sampling.wrap;
        self.data[wrap(y, self.height, wrap_mode) * self.width + wrap(x, self.width, wrap_mode)]
    }

    /// Lookup at `uv` after `to_uv`, with the bitmap's filter and wrap mode; uv (0, 0) is the
    /// top-left corner of the image (row 0), as in Mitsuba 3.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Color {
        if self.data.is_empty() || self.width == 0 || self.height == 0 || self.data.len() < self.width * self.height {
            return Color::BLACK;
        }
        let m = &self.sampling.to_uv;
        let (u, v) = (m[0] * uv.x + m[1] * uv.y + m[2], m[3] * uv.x + m[4] * uv.y + m[5]);
        let (x, y) = (u * self.width as f32, v * self.height as f32);
        if !x.is_finite() || !y.is_finite() {
            return self.data[0];
        }
        if self.sampling.filter == FilterType::Nearest {
            return self.texel(x.floor() as i64, y.floor() as i64);
        }
        let (x, y) = (x - 0.5, y - 0.5);
        let x0 = x.floor();
        let y0 = y.floor();
        let fx = x - x0;
        let fy = y - y0;
        let (xi, yi) = (x0 as i64, y0 as i64);
        let a = self.texel(xi, yi) * (1.0 - fx) + self.texel(xi + 1, yi) * fx;
        let b = self.texel(xi, yi + 1) * (1.0 - fx) + self.texel(xi + 1, yi + 1) * fx;
        a * (1.0 - fy) + b * fy
    }

    /// Gradient (∂/∂u, ∂/∂v) of the scalar lookup (the texel luminance, as
    /// [`crate::texture::Texture::eval_1`]) at `uv`: Mitsuba 3's `BitmapTexture::eval_1_grad`,
    /// the derivative of the bilinear interpolant of the four texels around `uv` (with the wrap
    /// mode), zero for the `nearest` filter. As Mitsuba, the chain rule through `to_uv` is its
    /// transpose times the resolution, (W·(m₀₀ ∂x + m₁₀ ∂y), H·(m₀₁ ∂x + m₁₁ ∂y)) — exact for
    /// diagonal transforms and square images.
    #[inline]
    pub fn eval_1_grad(&self, uv: Vec2) -> Vec2 {
        if self.data.is_empty() || self.width == 0 || self.height == 0 || self.data.len() < self.width * self.height {
            return Vec2::ZERO;
        }
        if self.sampling.filter == FilterType::Nearest {
            return Vec2::ZERO;
        }
        let m = &self.sampling.to_uv;
        let (u, v) = (m[0] * uv.x + m[1] * uv.y + m[2], m[3] * uv.x + m[4] * uv.y + m[5]);
        let (x, y) = (u * self.width as f32 - 0.5, v * self.height as f32 - 0.5);
        if !x.is_finite() || !y.is_finite() {
            return Vec2::ZERO;
        }
        let (x0, y0) = (x.floor(), y.floor());
        let (w1x, w1y) = (x - x0, y - y0);
        let (w0x, w0y) = (1.0 - w1x, 1.0 - w1y);
        let (xi, yi) = (x0 as i64, y0 as i64);
        let f = |dx: i64, dy: i64| self.texel(xi + dx, yi + dy).luminance();
        let (f00, f10, f01, f11) = (f(0, 0), f(1, 0), f(0, 1), f(1, 1));
        let dfx = w0y * (f10 - f00) + w1y * (f11 - f01);
        let dfy = w0x * (f01 - f00) + w1x * (f11 - f10);
        Vec2::new(self.width as f32 * (m[0] * dfx + m[3] * dfy), self.height as f32 * (m[1] * dfx + m[4] * dfy))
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

    fn close(a: Color, e: Color) -> bool {
        (a - e).max_component().abs() < 1e-5 && (e - a).max_component().abs() < 1e-5
    }

    fn rgbw() -> Bitmap {
        let (r, g, b, w) =
            (Color::new(1.0, 0.0, 0.0), Color::new(0.0, 1.0, 0.0), Color::new(0.0, 0.0, 1.0), Color::WHITE);
        Bitmap::new(2, 2, vec![r, g, b, w])
    }

    /// Values produced by Mitsuba 3.9.1 (`bitmap`, raw, bilinear, repeat) for this 2×2 image.
    #[test]
    fn lookup_matches_mitsuba() {
        let bm = rgbw();
        let (r, g, b) = (bm.data[0], bm.data[1], bm.data[2]);
        assert!(close(bm.eval(Vec2::new(0.25, 0.25)), r));
        assert!(close(bm.eval(Vec2::new(0.75, 0.25)), g));
        assert!(close(bm.eval(Vec2::new(0.25, 0.75)), b));
        assert!(close(bm.eval(Vec2::new(0.5, 0.5)), Color::splat(0.5)));
        assert!(close(bm.eval(Vec2::new(0.0, 0.0)), Color::splat(0.5)));
        assert!(close(bm.eval(Vec2::new(0.1, 0.9)), Color::new(0.42, 0.3, 0.7)), "{:?}", bm.eval(Vec2::new(0.1, 0.9)));
        assert!(Bitmap::new(0, 0, vec![]).eval(Vec2::ZERO).is_black());
    }

    /// Values produced by Mitsuba 3.9.1 (scalar_rgb, `bitmap` with raw = true) on a 3×2 image
    /// whose texel i is (i, 10 i, 100 i)/600, for each filter and wrap mode, at uv outside
    /// and inside [0, 1]².
    #[test]
    fn filter_and_wrap_modes_match_mitsuba() {
        let data = (0..6).map(|i| Color::new(i as f32, 10.0 * i as f32, 100.0 * i as f32) / 600.0).collect();
        let base = Bitmap::new(3, 2, data);
        // (filter, wrap, u, v, expected first channel · 600); from Mitsuba 3.9.1:
        //   t = mi.load_dict({'type': 'bitmap', 'bitmap': mi.Bitmap(img), 'raw': True,
        //                     'filter_type': f, 'wrap_mode': w}); si.uv = [u, v]; t.eval(si)
        let cases: &[(FilterType, WrapMode, f32, f32, f32)] = &[
            (FilterType::Nearest, WrapMode::Repeat, -0.1, 0.2, 2.0),
            (FilterType::Nearest, WrapMode::Mirror, -0.1, 0.2, 0.0),
            (FilterType::Nearest, WrapMode::Clamp, -0.1, 0.2, 0.0),
            (FilterType::Nearest, WrapMode::Repeat, 1.4, 1.7, 4.0),
            (FilterType::Nearest, WrapMode::Mirror, 1.4, 1.7, 1.0),
            (FilterType::Nearest, WrapMode::Clamp, 1.4, 1.7, 5.0),
            (FilterType::Bilinear, WrapMode::Repeat, 0.05, 0.5, 2.2),
            (FilterType::Bilinear, WrapMode::Mirror, 0.05, 0.5, 1.5),
            (FilterType::Bilinear, WrapMode::Clamp, 0.05, 0.5, 1.5),
            (FilterType::Bilinear, WrapMode::Repeat, -0.3, 1.1, 2.5),
            (FilterType::Bilinear, WrapMode::Mirror, -0.3, 1.1, 3.4),
            (FilterType::Bilinear, WrapMode::Clamp, -0.3, 1.1, 3.0),
            (FilterType::Bilinear, WrapMode::Mirror, 2.2, -0.9, 3.1),
            (FilterType::Nearest, WrapMode::Mirror, -1.2, -0.3, 2.0),
            (FilterType::Bilinear, WrapMode::Mirror, -1.2, -0.3, 2.2),
        ];
        for &(filter, wrap, u, v, want) in cases {
            let b = base.clone().with_sampling(Sampling { filter, wrap, ..Sampling::default() });
            let got = b.eval(Vec2::new(u, v)).r * 600.0;
            assert!((got - want).abs() < 1e-3, "{filter:?} {wrap:?} ({u}, {v}): {got}, expected {want}");
        }
    }

    #[test]
    fn to_uv_is_applied_before_the_lookup() {
        // uv' = 2 uv − 0.5 (Mitsuba's texture_interp test scene): uv (0.375, 0.375) → (0.25, 0.25).
        let b = rgbw().with_sampling(Sampling { to_uv: [2.0, 0.0, -0.5, 0.0, 2.0, -0.5], ..Sampling::default() });
        assert!(close(b.eval(Vec2::new(0.375, 0.375)), Color::new(1.0, 0.0, 0.0)));
        assert!(close(b.eval(Vec2::new(0.625, 0.375)), Color::new(0.0, 1.0, 0.0)));
    }

    #[test]
    fn storage_format_rounds_as_mitsuba_stores() {
        let b = Bitmap::new(1, 1, vec![Color::new(0.1, 0.5, 2.0)]);
        let h = b.clone().stored_as(StorageFormat::Auto, SourceDepth::U16, true).data[0];
        assert_eq!(h.r, half::f16::from_f32(0.1).to_f32());
        let q = b.clone().stored_as(StorageFormat::UInt8, SourceDepth::Float, false).data[0];
        assert_eq!((q.r * 255.0).round(), 26.0);
        assert_eq!(q.b, 1.0);
        let same = b.clone().stored_as(StorageFormat::Auto, SourceDepth::Float, false).data[0];
        assert_eq!(same.b, 2.0);
    }
}
