//! Math building blocks: colour, frames, transforms, random numbers and sampling warps.

pub mod chi2;
pub mod color;
pub mod distribution;
pub mod frame;
pub mod rng;
pub mod sequence;
pub mod spectrum;
pub mod transform;
pub mod warp;

pub use color::Color;
pub use distribution::{Distribution1D, Distribution2D};
pub use frame::Frame;
pub use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
pub use rng::Sampler;
pub use sequence::{SamplePattern, SamplerKind, SamplerSpec};
pub use spectrum::{Spectrum, SpectrumRole};
pub use transform::Transform;

pub const PI: f32 = std::f32::consts::PI;
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
pub const INV_2PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
pub const INV_4PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// Power heuristic with exponent 2 (Veach 1997, eq. 9.13), for one sample from each strategy.
#[inline]
pub fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    let a = pdf_a * pdf_a;
    let b = pdf_b * pdf_b;
    if a + b > 0.0 && a.is_finite() {
        a / (a + b)
    } else if !a.is_finite() {
        1.0
    } else {
        0.0
    }
}

/// Asks the cache for the line holding the byte at `p`: a hint with no architectural effect
/// that never faults, whatever the address (so callers may pass one past an array's end).
#[inline(always)]
pub fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetching has no architectural effect and does not fault, whatever the address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// The capacity to give a buffer that must grow to `len` elements, when its length follows a
/// random count that changes from pass to pass (photons stored, light vertices, points in a
/// grid). The headroom is 1/16 of `len` plus 16·√len + 256: a pass's count fluctuates by a
/// few √N around its mean (N photons from independent paths), so once sized on the first pass
/// a buffer is not grown again by the passes after it (a new largest count would otherwise
/// reallocate now and then, and the peak heap would creep up with the number of passes).
/// Capacities then depend on the settings (paths per pass, resolution), not on luck.
#[inline]
pub fn capacity_with_headroom(len: usize) -> usize {
    len + len / 16 + 16 * (len as f64).sqrt() as usize + 256
}

#[inline]
pub fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

#[inline]
pub fn sqr(x: f32) -> f32 {
    x * x
}

#[inline]
pub fn lerp(t: f32, a: f32, b: f32) -> f32 {
    a + t * (b - a)
}

/// Reflect `wi` about the normal `n` (both pointing away from the surface).
#[inline]
pub fn reflect(wi: Vec3, n: Vec3) -> Vec3 {
    2.0 * wi.dot(n) * n - wi
}
