//! Density-estimation kernels (Jensen 2001, ch. 7), shared by every density estimate over
//! points (photon maps now, beams next).
//!
//! Every kernel is normalised so that its weight integrates to 1 over the disc of radius r
//! (checked numerically by the tests below):
//!
//! | kernel     | w(d) for d < r                                                        |
//! |------------|------------------------------------------------------------------------|
//! | `Constant` | 1 / (π r²)                                                              |
//! | `Cone{k}`  | (1 − d/(k r)) / ((1 − 2/(3k)) π r²), k ≥ 1 (Jensen 2001, ch. 7)           |
//! | `Gaussian` | α [1 − (1 − e^(−β d²/r²)) / (1 − e^(−β))] / r², β = 1.953              |
//!
//! The volumetric estimates (issue 17) need the same kernels over other dimensions: over the
//! ball of radius r (point–point, the volume radiance estimate of Jensen & Christensen 1998:
//! [`Kernel::weight_3d`]) and over the segment [−r, r] (beam × beam, Jarosz et al. 2011:
//! [`Kernel::weight_1d`]); the point × beam estimate (the beam radiance estimate of Jarosz et
//! al. 2008) is the disc kernel [`Kernel::weight`]. Each is normalised over its own domain:
//!
//! | kernel     | 1D: ∫ over [−r, r]                       | 3D: ∫ over the ball                       |
//! |------------|------------------------------------------|--------------------------------------------|
//! | `Constant` | 1 / (2r)                                 | 3 / (4π r³)                                 |
//! | `Cone{k}`  | (1 − d/(kr)) / (2r (1 − 1/(2k)))         | (1 − d/(kr)) / (4π r³ (1/3 − 1/(4k)))       |
//! | `Gaussian` | α₁ g(d²/r²) / r, α₁ = 0.929152           | α₃ g(d²/r²) / r³, α₃ = 0.962584             |
//!
//! with g(u) = 1 − (1 − e^(−βu)) / (1 − e^(−β)) and α₁, α₃ the reciprocals of ∫ g over the
//! unit segment and ball (computed by the midpoint rule to 1e-9 and checked by the tests).
//!
//! Gaussian (Pavicic 1990, as used by Jensen 2001, ch. 7): ∫ over the disc of
//! [1 − (1 − e^(−βu))/(1 − e^(−β))] with u = d²/r² gives π r² (1 − 1/(1 − e^(−β)) + 1/β), so
//! the exact normalisation is α = 1/(π (1 − 1/(1 − e^(−β)) + 1/β)) = 0.918012; Jensen's rounded
//! α = 0.918 integrates to 0.999987. The often-quoted variant with e^(−β d²/(2r²)) integrates
//! to 1.669 and does not vanish at d = r, so it is not used.

use crate::math::INV_PI;
use glam::Vec3;

/// Gaussian kernel β (Jensen 2001, ch. 7).
pub const GAUSSIAN_BETA: f32 = 1.953;
/// 1 − e^(−β).
const GAUSSIAN_ONE_MINUS_EXP_BETA: f32 = 0.858_152_1;
/// Exact α for [`GAUSSIAN_BETA`]: 1/(π (1 − 1/(1 − e^(−β)) + 1/β)).
pub const GAUSSIAN_ALPHA: f32 = 0.918_012_2;
/// 1 / ∫ over [−1, 1] of the Gaussian shape g(x²).
pub const GAUSSIAN_ALPHA_1D: f32 = 0.929_152;
/// 1 / ∫ over the unit ball of the Gaussian shape g(|x|²).
pub const GAUSSIAN_ALPHA_3D: f32 = 0.962_584_4;

/// A density-estimation kernel over the disc of radius r around the query point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Kernel {
    /// Uniform weight (Jensen's plain estimate).
    #[default]
    Constant,
    /// Cone filter, weight falling linearly to 1 − 1/k at d = r (Jensen 2001, ch. 7). Jensen
    /// suggests k ≈ 1.1 for caustics; values below 1 (or NaN) are treated as 1.
    Cone { k: f32 },
    /// Gaussian filter (Jensen 2001, ch. 7), exactly normalised.
    Gaussian,
}

impl Kernel {
    /// Weight of a photon at squared distance `d2` for a disc of squared radius `r2`,
    /// normalised to integrate to 1 over the disc; 0 outside it or when `r2` is not positive.
    #[inline]
    pub fn weight(&self, d2: f32, r2: f32) -> f32 {
        if !(r2 > 0.0) || !(d2 <= r2) {
            return 0.0;
        }
        match *self {
            Kernel::Constant => INV_PI / r2,
            Kernel::Cone { k } => {
                let k = k.max(1.0);
                // ∫ (1 − d/(kr)) dA = π r² (1 − 2/(3k)).
                (1.0 - (d2 / r2).sqrt() / k) * INV_PI / ((1.0 - 2.0 / (3.0 * k)) * r2)
            }
            Kernel::Gaussian => {
                let u = d2 / r2;
                GAUSSIAN_ALPHA * gaussian_shape(u) / r2
            }
        }
    }

    /// Weight at distance `d` (any sign) from the centre of the segment [−r, r], normalised to
    /// integrate to 1 over it (beam × beam estimates); 0 outside it or when `r` is not positive.
    #[inline]
    pub fn weight_1d(&self, d: f32, r: f32) -> f32 {
        let d = d.abs();
        if !(r > 0.0) || !(d <= r) {
            return 0.0;
        }
        match *self {
            Kernel::Constant => 0.5 / r,
            Kernel::Cone { k } => {
                let k = k.max(1.0);
                (1.0 - d / (k * r)) / (2.0 * r * (1.0 - 0.5 / k))
            }
            Kernel::Gaussian => GAUSSIAN_ALPHA_1D * gaussian_shape(d * d / (r * r)) / r,
        }
    }

    /// Weight at squared distance `d2` from the centre of the ball of squared radius `r2`,
    /// normalised to integrate to 1 over the ball (the volume radiance estimate, ΔV = 4/3 π r³);
    /// 0 outside it or when `r2` is not positive.
    #[inline]
    pub fn weight_3d(&self, d2: f32, r2: f32) -> f32 {
        if !(r2 > 0.0) || !(d2 <= r2) {
            return 0.0;
        }
        let r3 = r2 * r2.sqrt();
        match *self {
            Kernel::Constant => 0.75 * INV_PI / r3,
            Kernel::Cone { k } => {
                let k = k.max(1.0);
                // ∫ 4π d² (1 − d/(kr)) dd over [0, r] = 4π r³ (1/3 − 1/(4k)).
                (1.0 - (d2 / r2).sqrt() / k) * 0.25 * INV_PI / ((1.0 / 3.0 - 0.25 / k) * r3)
            }
            Kernel::Gaussian => GAUSSIAN_ALPHA_3D * gaussian_shape(d2 / r2) / r3,
        }
    }
}

/// The footprint of a photon differential (issue 18; Schjøth et al. 2007, §4): the ellipse
/// {p + α a + β b : α² + β² ≤ 1} spanned by the two position derivatives `a` and `b` (scaled
/// by the estimator's footprint scale), with a kernel over the unit disc in (α, β).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EllipseFootprint {
    pub a: Vec3,
    pub b: Vec3,
    /// The inverse of the Gram matrix [a·a a·b; a·b b·b] (so that (α, β) = G⁻¹ (a·v, b·v)),
    /// and 1 / |a × b|, the area factor.
    g_inv: [f32; 3],
    inv_area: f32,
}

impl EllipseFootprint {
    /// `None` for a degenerate footprint (parallel or zero derivatives).
    pub fn new(a: Vec3, b: Vec3) -> Option<EllipseFootprint> {
        let (aa, ab, bb) = (a.dot(a), a.dot(b), b.dot(b));
        let det = aa * bb - ab * ab;
        if !(det > 1e-30 * (aa * bb).max(1e-30)) || !det.is_finite() {
            return None;
        }
        let cross = a.cross(b).length();
        Some(EllipseFootprint { a, b, g_inv: [bb / det, -ab / det, aa / det], inv_area: 1.0 / cross })
    }

    /// The ellipse's coordinates (α, β) of the offset `v` from its centre (projected onto its
    /// plane).
    #[inline]
    pub fn coordinates(&self, v: Vec3) -> (f32, f32) {
        let (av, bv) = (self.a.dot(v), self.b.dot(v));
        (self.g_inv[0] * av + self.g_inv[1] * bv, self.g_inv[1] * av + self.g_inv[2] * bv)
    }

    /// Weight at the offset `v` (in the ellipse's plane), normalised so that it integrates to 1
    /// over the ellipse: the disc kernel at (α, β) on the unit disc, divided by the ellipse's
    /// area factor |a × b|.
    #[inline]
    pub fn weight(&self, kernel: Kernel, v: Vec3) -> f32 {
        let (al, be) = self.coordinates(v);
        kernel.weight(al * al + be * be, 1.0) * self.inv_area
    }

    /// Largest extent from the centre (for bounding boxes): |a| + |b| bounds every point.
    pub fn bounding_radius(&self) -> f32 {
        self.a.length() + self.b.length()
    }
}

/// Pavicic's Gaussian shape g(u) = 1 − (1 − e^(−βu)) / (1 − e^(−β)), u = d²/r² ∈ [0, 1].
#[inline]
fn gaussian_shape(u: f32) -> f32 {
    1.0 - (1.0 - (-GAUSSIAN_BETA * u).exp()) / GAUSSIAN_ONE_MINUS_EXP_BETA
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ over the unit-radius disc of w, by the midpoint rule in d (exact in the angle).
    fn integrate(kernel: Kernel, r: f32) -> f64 {
        let steps = 200_000;
        let h = r as f64 / steps as f64;
        (0..steps)
            .map(|i| {
                let d = (i as f64 + 0.5) * h;
                kernel.weight((d * d) as f32, r * r) as f64 * 2.0 * std::f64::consts::PI * d * h
            })
            .sum()
    }

    #[test]
    fn kernels_integrate_to_one_over_the_disc() {
        for kernel in [
            Kernel::Constant,
            Kernel::Cone { k: 1.0 },
            Kernel::Cone { k: 1.1 },
            Kernel::Cone { k: 3.0 },
            Kernel::Gaussian,
        ] {
            for r in [0.01, 1.0, 37.0] {
                let i = integrate(kernel, r);
                assert!((i - 1.0).abs() < 1e-3, "{kernel:?}, r = {r}: ∫w = {i}");
            }
        }
        // k below 1 is clamped to 1 (otherwise the weight would turn negative inside the disc).
        assert_eq!(Kernel::Cone { k: 0.5 }.weight(0.25, 1.0), Kernel::Cone { k: 1.0 }.weight(0.25, 1.0));
        assert_eq!(Kernel::Cone { k: f32::NAN }.weight(0.25, 1.0), Kernel::Cone { k: 1.0 }.weight(0.25, 1.0));
    }

    const KERNELS: [Kernel; 5] =
        [Kernel::Constant, Kernel::Cone { k: 1.0 }, Kernel::Cone { k: 1.1 }, Kernel::Cone { k: 3.0 }, Kernel::Gaussian];

    #[test]
    fn kernels_integrate_to_one_over_the_segment_and_the_ball() {
        let steps = 200_000;
        for kernel in KERNELS {
            for r in [0.01f32, 1.0, 37.0] {
                let h = r as f64 / steps as f64;
                let (mut i1, mut i3) = (0.0f64, 0.0f64);
                for i in 0..steps {
                    let d = (i as f64 + 0.5) * h;
                    i1 += 2.0 * kernel.weight_1d(d as f32, r) as f64 * h;
                    i3 += kernel.weight_3d((d * d) as f32, r * r) as f64 * 4.0 * std::f64::consts::PI * d * d * h;
                }
                assert!((i1 - 1.0).abs() < 1e-3, "{kernel:?}, r = {r}: 1D ∫w = {i1}");
                assert!((i3 - 1.0).abs() < 1e-3, "{kernel:?}, r = {r}: 3D ∫w = {i3}");
            }
            assert_eq!(kernel.weight_1d(1.01, 1.0), 0.0);
            assert_eq!(kernel.weight_1d(-0.5, 1.0), kernel.weight_1d(0.5, 1.0));
            assert_eq!(kernel.weight_1d(0.0, 0.0), 0.0);
            assert_eq!(kernel.weight_3d(1.01, 1.0), 0.0);
            assert_eq!(kernel.weight_3d(0.0, f32::NAN), 0.0);
        }
    }

    /// ∫ over the footprint's plane of its weight is 1, for round, stretched and sheared
    /// ellipses (midpoint rule over a grid covering the ellipse).
    #[test]
    fn elliptical_footprints_integrate_to_one() {
        let u = Vec3::new(1.0, 0.0, 0.0);
        let w = Vec3::new(0.0, 0.6, 0.8);
        for (a, b) in [(u * 0.1, w * 0.1), (u * 0.3, w * 0.02), (u * 0.2, (u * 0.15 + w * 0.05))] {
            let f = EllipseFootprint::new(a, b).unwrap();
            let ext = f.bounding_radius();
            for kernel in [Kernel::Constant, Kernel::Cone { k: 1.1 }, Kernel::Gaussian] {
                let steps = 1200;
                let h = 2.0 * ext / steps as f32;
                let mut sum = 0.0f64;
                for i in 0..steps {
                    for j in 0..steps {
                        let v = u * (-ext + (i as f32 + 0.5) * h) + w * (-ext + (j as f32 + 0.5) * h);
                        sum += f.weight(kernel, v) as f64;
                    }
                }
                let integral = sum * (h * h) as f64;
                assert!((integral - 1.0).abs() < 5e-3, "{kernel:?} a {a:?} b {b:?}: {integral}");
            }
            // The centre and a point just outside along a.
            assert!(f.weight(Kernel::Constant, Vec3::ZERO) > 0.0);
            assert_eq!(f.weight(Kernel::Constant, a * 1.01), 0.0);
        }
        assert!(EllipseFootprint::new(u, u * 2.0).is_none());
        assert!(EllipseFootprint::new(Vec3::ZERO, u).is_none());
    }

    #[test]
    fn gaussian_constants_are_exact_and_jensens_variant_is_not_normalised() {
        let beta = GAUSSIAN_BETA as f64;
        let one_minus = 1.0 - (-beta).exp();
        assert!((one_minus - GAUSSIAN_ONE_MINUS_EXP_BETA as f64).abs() < 1e-7);
        let shape_integral = 1.0 - 1.0 / one_minus + 1.0 / beta;
        let alpha = 1.0 / (std::f64::consts::PI * shape_integral);
        assert!((alpha - GAUSSIAN_ALPHA as f64).abs() < 1e-7, "exact alpha {alpha}");
        // Jensen's rounded α = 0.918 with d²/r² is within 2e-5 of 1 …
        assert!((0.918 * std::f64::consts::PI * shape_integral - 1.0).abs() < 2e-5);
        // … while the d²/(2r²) variant integrates to about 1.67.
        let half = 1.0 - (1.0 - 2.0 * (1.0 - (-beta / 2.0).exp()) / beta) / one_minus;
        assert!((0.918 * std::f64::consts::PI * half - 1.669).abs() < 1e-3);
        // The weight vanishes on the boundary.
        assert!(Kernel::Gaussian.weight(1.0, 1.0).abs() < 1e-6);
    }

    #[test]
    fn weights_vanish_outside_and_for_degenerate_radii() {
        for kernel in [Kernel::Constant, Kernel::Cone { k: 1.1 }, Kernel::Gaussian] {
            assert_eq!(kernel.weight(1.01, 1.0), 0.0);
            assert_eq!(kernel.weight(0.0, 0.0), 0.0);
            assert_eq!(kernel.weight(0.0, -1.0), 0.0);
            assert_eq!(kernel.weight(0.0, f32::NAN), 0.0);
            assert_eq!(kernel.weight(f32::NAN, 1.0), 0.0);
            assert!(kernel.weight(0.5, 1.0) > 0.0);
        }
    }
}
