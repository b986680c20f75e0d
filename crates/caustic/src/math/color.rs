//! The one colour type used everywhere (linear RGB). A spectral mode can later replace the
//! representation without changing signatures that take or return `Color`.

use std::ops::{Add, AddAssign, Div, DivAssign, Index, Mul, MulAssign, Neg, Sub, SubAssign};

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Color {
    pub r: f32,
    pub g: f32,
    pub b: f32,
}

impl Color {
    pub const BLACK: Color = Color { r: 0.0, g: 0.0, b: 0.0 };
    pub const WHITE: Color = Color { r: 1.0, g: 1.0, b: 1.0 };

    #[inline]
    pub const fn new(r: f32, g: f32, b: f32) -> Self {
        Color { r, g, b }
    }
    #[inline]
    pub const fn splat(v: f32) -> Self {
        Color { r: v, g: v, b: v }
    }
    #[inline]
    pub fn is_black(&self) -> bool {
        self.r == 0.0 && self.g == 0.0 && self.b == 0.0
    }
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.r.is_finite() && self.g.is_finite() && self.b.is_finite()
    }
    /// True when every channel is finite and non-negative.
    #[inline]
    pub fn is_valid(&self) -> bool {
        self.is_finite() && self.r >= 0.0 && self.g >= 0.0 && self.b >= 0.0
    }
    #[inline]
    pub fn max_component(&self) -> f32 {
        self.r.max(self.g).max(self.b)
    }
    #[inline]
    pub fn min_component(&self) -> f32 {
        self.r.min(self.g).min(self.b)
    }
    #[inline]
    pub fn average(&self) -> f32 {
        (self.r + self.g + self.b) * (1.0 / 3.0)
    }
    /// Luminance with Rec. 709 / sRGB primaries.
    #[inline]
    pub fn luminance(&self) -> f32 {
        0.212671 * self.r + 0.715160 * self.g + 0.072169 * self.b
    }
    #[inline]
    pub fn map(self, f: impl Fn(f32) -> f32) -> Self {
        Color::new(f(self.r), f(self.g), f(self.b))
    }
    #[inline]
    pub fn sqrt(self) -> Self {
        self.map(|x| x.max(0.0).sqrt())
    }
    #[inline]
    pub fn exp(self) -> Self {
        self.map(f32::exp)
    }
    #[inline]
    pub fn max(self, o: Color) -> Self {
        Color::new(self.r.max(o.r), self.g.max(o.g), self.b.max(o.b))
    }
    #[inline]
    pub fn min(self, o: Color) -> Self {
        Color::new(self.r.min(o.r), self.g.min(o.g), self.b.min(o.b))
    }
    /// Division that maps x/0 to 0 (used for throughput ratios).
    #[inline]
    pub fn safe_div(self, o: Color) -> Self {
        let d = |a: f32, b: f32| if b != 0.0 { a / b } else { 0.0 };
        Color::new(d(self.r, o.r), d(self.g, o.g), d(self.b, o.b))
    }
    /// Replace NaN/Inf channels by 0 and clamp negatives to 0.
    #[inline]
    pub fn sanitized(self) -> Self {
        self.map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 })
    }
    #[inline]
    pub fn to_array(self) -> [f32; 3] {
        [self.r, self.g, self.b]
    }
    #[inline]
    pub fn from_array(a: [f32; 3]) -> Self {
        Color::new(a[0], a[1], a[2])
    }
}

impl Index<usize> for Color {
    type Output = f32;
    #[inline]
    fn index(&self, i: usize) -> &f32 {
        match i {
            0 => &self.r,
            1 => &self.g,
            _ => &self.b,
        }
    }
}

macro_rules! impl_binop {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl $tr for Color {
            type Output = Color;
            #[inline]
            fn $f(self, o: Color) -> Color {
                Color::new(self.r $op o.r, self.g $op o.g, self.b $op o.b)
            }
        }
        impl $tr<f32> for Color {
            type Output = Color;
            #[inline]
            fn $f(self, s: f32) -> Color {
                Color::new(self.r $op s, self.g $op s, self.b $op s)
            }
        }
        impl $tra for Color {
            #[inline]
            fn $fa(&mut self, o: Color) {
                *self = *self $op o;
            }
        }
        impl $tra<f32> for Color {
            #[inline]
            fn $fa(&mut self, s: f32) {
                *self = *self $op s;
            }
        }
    };
}
impl_binop!(Add, add, AddAssign, add_assign, +);
impl_binop!(Sub, sub, SubAssign, sub_assign, -);
impl_binop!(Mul, mul, MulAssign, mul_assign, *);
impl_binop!(Div, div, DivAssign, div_assign, /);

impl Mul<Color> for f32 {
    type Output = Color;
    #[inline]
    fn mul(self, c: Color) -> Color {
        c * self
    }
}

impl Neg for Color {
    type Output = Color;
    #[inline]
    fn neg(self) -> Color {
        Color::new(-self.r, -self.g, -self.b)
    }
}

impl std::iter::Sum for Color {
    fn sum<I: Iterator<Item = Color>>(iter: I) -> Color {
        iter.fold(Color::BLACK, |a, b| a + b)
    }
}

/// sRGB transfer function (linear → encoded).
#[inline]
pub fn linear_to_srgb(x: f32) -> f32 {
    if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB transfer function (encoded → linear).
#[inline]
pub fn srgb_to_linear(x: f32) -> f32 {
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}
