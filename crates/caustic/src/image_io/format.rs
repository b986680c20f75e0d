//! What an `hdrfilm` writes (Mitsuba 3's `pixel_format` and `component_format`,
//! src/films/hdrfilm.cpp): the channels of the output image and their storage.
//!
//! | parameter        | values | default | meaning |
//! |------------------|--------|---------|---------|
//! | pixel_format     | `rgb`, `rgba`, `luminance`, `luminance_alpha`, `xyz`, `xyza` | `rgb` | channels R G B, + A; Y; Y A; X Y Z, + A |
//! | component_format | `float16`, `float32` | `float32` (Mitsuba: `float16`) | EXR sample type |
//!
//! * Luminance is CIE Y of the linear sRGB (Rec. 709) image (0.212671 R + 0.715160 G +
//!   0.072169 B) and XYZ its CIE 1931 tristimulus values, as Mitsuba converts.
//! * Alpha is Mitsuba's: the film-filtered fraction of camera rays that are "valid" — that
//!   hit a surface, or any ray when the scene has an environment (`constant`, `envmap`)
//!   that the integrator does not hide ([`crate::render::coverage_alpha`]).
//! * caustic's default component format is `float32` where Mitsuba's is `float16`: caustic's
//!   EXR outputs serve as references and test inputs, and half floats hold 11 bits. A scene
//!   that asks for `float16` gets it. `uint32` is refused (an error naming it).
//! * The formats apply to `.exr` outputs; PNG and PFM hold RGB (PFM `luminance` as Mitsuba's
//!   PFM writer allows is not offered: callers warn).

/// The output's channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PixelFormat {
    #[default]
    Rgb,
    Rgba,
    Luminance,
    LuminanceAlpha,
    Xyz,
    Xyza,
}

impl PixelFormat {
    pub const NAMES: &'static str = "rgb, rgba, luminance, luminance_alpha, xyz, xyza";

    pub fn parse(s: &str) -> Option<PixelFormat> {
        Some(match s.to_ascii_lowercase().as_str() {
            "rgb" => PixelFormat::Rgb,
            "rgba" => PixelFormat::Rgba,
            "luminance" => PixelFormat::Luminance,
            "luminance_alpha" => PixelFormat::LuminanceAlpha,
            "xyz" => PixelFormat::Xyz,
            "xyza" => PixelFormat::Xyza,
            _ => return None,
        })
    }

    pub fn has_alpha(self) -> bool {
        matches!(self, PixelFormat::Rgba | PixelFormat::LuminanceAlpha | PixelFormat::Xyza)
    }

    /// The colour channels' names, in Mitsuba's order.
    pub fn color_channels(self) -> &'static [&'static str] {
        match self {
            PixelFormat::Rgb | PixelFormat::Rgba => &["R", "G", "B"],
            PixelFormat::Luminance | PixelFormat::LuminanceAlpha => &["Y"],
            PixelFormat::Xyz | PixelFormat::Xyza => &["X", "Y", "Z"],
        }
    }
}

/// The EXR sample type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ComponentFormat {
    Float16,
    #[default]
    Float32,
}

impl ComponentFormat {
    pub fn parse(s: &str) -> Option<ComponentFormat> {
        match s.to_ascii_lowercase().as_str() {
            "float16" => Some(ComponentFormat::Float16),
            "float32" => Some(ComponentFormat::Float32),
            _ => None,
        }
    }
}

/// The film's output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct FilmFormat {
    pub pixel: PixelFormat,
    pub component: ComponentFormat,
}

/// CIE 1931 XYZ of a linear sRGB (Rec. 709, D65) colour (Mitsuba's `srgb_to_xyz`).
#[inline]
pub fn srgb_to_xyz(c: crate::math::Color) -> [f32; 3] {
    [
        0.412453 * c.r + 0.357580 * c.g + 0.180423 * c.b,
        0.212671 * c.r + 0.715160 * c.g + 0.072169 * c.b,
        0.019334 * c.r + 0.119193 * c.g + 0.950227 * c.b,
    ]
}
