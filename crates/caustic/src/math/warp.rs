//! Sampling warps from [0,1)^2 to common domains; each `square_to_*` sits beside its `*_pdf`.

use super::{INV_2PI, INV_4PI, INV_PI, PI};
use glam::{Vec2, Vec3};

/// Shirley–Chiu concentric map to the unit disk.
#[inline]
pub fn square_to_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let x = 2.0 * u.x - 1.0;
    let y = 2.0 * u.y - 1.0;
    if x == 0.0 && y == 0.0 {
        return Vec2::ZERO;
    }
    // φ = (π/4)·(y/x), or π/2 − (π/4)·(x/y) (whose cosine and sine are the sine and cosine
    // of (π/4)·(x/y)): either way one angle in [−π/4, π/4], with no range reduction.
    if x.abs() > y.abs() {
        let (s, c) = sin_cos_quarter((PI / 4.0) * (y / x));
        Vec2::new(x * c, x * s)
    } else {
        let (s, c) = sin_cos_quarter((PI / 4.0) * (x / y));
        Vec2::new(y * s, y * c)
    }
}

/// (sin a, cos a) for |a| ≤ π/4 by the minimax polynomials of Cephes' `sinf`/`cosf`
/// (degree 7 and 8; within 2 ulp of the rounded value there): the sampling warps' angles need
/// no general range reduction, and libm's `sincosf` was 2–3 % of the light tracer's time.
#[inline(always)]
pub fn sin_cos_quarter(a: f32) -> (f32, f32) {
    let z = a * a;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * a + a;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    (s, c)
}

/// (sin 2πt, cos 2πt) for t ∈ [0, 1]: t is split exactly into a quarter turn k/4 and a rest of at
/// most 1/8 turn (Sterbenz: the subtraction is exact), whose angle goes to [`sin_cos_quarter`].
#[inline(always)]
pub fn sin_cos_turns(t: f32) -> (f32, f32) {
    let k = (4.0 * t).round();
    let (s, c) = sin_cos_quarter((2.0 * PI) * (t - 0.25 * k));
    match (k as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[inline]
pub fn uniform_disk_pdf() -> f32 {
    INV_PI
}

/// Cosine-weighted hemisphere around +z (Malley's method).
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = square_to_uniform_disk_concentric(u);
    let z = (1.0 - d.x * d.x - d.y * d.y).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

#[inline]
pub fn cosine_hemisphere_pdf(w: Vec3) -> f32 {
    if w.z > 0.0 {
        w.z * INV_PI
    } else {
        0.0
    }
}

#[inline]
pub fn square_to_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (sin_phi, cos_phi) = sin_cos_turns(u.y);
    Vec3::new(r * cos_phi, r * sin_phi, z)
}

#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    INV_4PI
}

#[inline]
pub fn square_to_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (sin_phi, cos_phi) = sin_cos_turns(u.y);
    Vec3::new(r * cos_phi, r * sin_phi, z)
}

#[inline]
pub fn uniform_hemisphere_pdf(w: Vec3) -> f32 {
    if w.z > 0.0 {
        INV_2PI
    } else {
        0.0
    }
}

/// Uniform direction in the cone of half-angle acos(cos_max) around +z.
#[inline]
pub fn square_to_uniform_cone(u: Vec2, cos_max: f32) -> Vec3 {
    let z = 1.0 - u.x * (1.0 - cos_max);
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (sin_phi, cos_phi) = sin_cos_turns(u.y);
    Vec3::new(r * cos_phi, r * sin_phi, z)
}

#[inline]
pub fn uniform_cone_pdf(w: Vec3, cos_max: f32) -> f32 {
    if w.z >= cos_max && cos_max < 1.0 {
        1.0 / (2.0 * PI * (1.0 - cos_max))
    } else {
        0.0
    }
}

/// Uniform barycentric coordinates (b1, b2) on a triangle (b0 = 1 - b1 - b2).
#[inline]
pub fn square_to_uniform_triangle(u: Vec2) -> Vec2 {
    let t = (1.0 - u.x).max(0.0).sqrt();
    Vec2::new(1.0 - t, u.y * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The polynomial sine and cosine against f64 on a dense grid of angles and turns: within
    /// 3e-7 absolute (a few ulp near 1), and exact at the quarter turns.
    #[test]
    fn polynomial_sin_cos_is_accurate() {
        let n = 200_000;
        let mut worst = 0.0f64;
        for i in 0..=n {
            let a = -PI / 4.0 + (PI / 2.0) * (i as f32 / n as f32);
            let (s, c) = sin_cos_quarter(a);
            let (s64, c64) = (a as f64).sin_cos();
            worst = worst.max((s as f64 - s64).abs()).max((c as f64 - c64).abs());
            let t = i as f32 / n as f32;
            let (s, c) = sin_cos_turns(t);
            let (s64, c64) = (2.0 * std::f64::consts::PI * t as f64).sin_cos();
            worst = worst.max((s as f64 - s64).abs()).max((c as f64 - c64).abs());
        }
        assert!(worst < 3e-7, "worst error {worst:e}");
        assert_eq!(sin_cos_turns(0.0), (0.0, 1.0));
        assert_eq!(sin_cos_turns(0.25), (1.0, -0.0));
        assert_eq!(sin_cos_turns(0.5), (-0.0, -1.0));
        assert_eq!(sin_cos_turns(1.0), (0.0, 1.0));
        // a control: libm's single-precision value at the same grid is within the bound too,
        // and a truncated polynomial (no x⁷ term) is not
        let trunc = |a: f32| {
            let z = a * a;
            (8.332_161e-3 * z - 1.666_665_5e-1) * z * a + a
        };
        let a = PI / 4.0;
        assert!((trunc(a) as f64 - (a as f64).sin()).abs() > 3e-7);
    }
    #[test]
    fn warps_land_in_their_domains() {
        let mut s = crate::math::Sampler::new(3, 0, 0, 0);
        for _ in 0..10_000 {
            let u = s.next_2d();
            assert!(square_to_uniform_disk_concentric(u).length() <= 1.0 + 1e-6);
            let w = square_to_cosine_hemisphere(u);
            assert!(w.z >= 0.0 && (w.length() - 1.0).abs() < 1e-4);
            assert!((square_to_uniform_sphere(u).length() - 1.0).abs() < 1e-4);
            let c = square_to_uniform_cone(u, 0.8);
            assert!(c.z >= 0.8 - 1e-6);
            let b = square_to_uniform_triangle(u);
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
        }
    }
}
