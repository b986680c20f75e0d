//! Density-estimation kernels and the photon-map radiance estimate (Jensen 2001, ch. 7).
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
//! Gaussian (Pavicic 1990, as used by Jensen 2001, ch. 7): ∫ over the disc of
//! [1 − (1 − e^(−βu))/(1 − e^(−β))] with u = d²/r² gives π r² (1 − 1/(1 − e^(−β)) + 1/β), so
//! the exact normalisation is α = 1/(π (1 − 1/(1 − e^(−β)) + 1/β)) = 0.918012; Jensen's rounded
//! α = 0.918 integrates to 0.999987. The often-quoted variant with e^(−β d²/(2r²)) integrates
//! to 1.669 and does not vanish at d = r, so it is not used.

use super::kdtree::{KdTree, KnnHeap};
use super::record::Photon;
use crate::math::{Color, INV_PI};
use glam::Vec3;

/// Gaussian kernel β (Jensen 2001, ch. 7).
pub const GAUSSIAN_BETA: f32 = 1.953;
/// 1 − e^(−β).
const GAUSSIAN_ONE_MINUS_EXP_BETA: f32 = 0.858_152_1;
/// Exact α for [`GAUSSIAN_BETA`]: 1/(π (1 − 1/(1 − e^(−β)) + 1/β)).
pub const GAUSSIAN_ALPHA: f32 = 0.918_012_2;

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
                GAUSSIAN_ALPHA * (1.0 - (1.0 - (-GAUSSIAN_BETA * u).exp()) / GAUSSIAN_ONE_MINUS_EXP_BETA) / r2
            }
        }
    }
}

/// Settings of [`radiance_estimate`]. The defaults suit a global photon map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateSettings {
    pub kernel: Kernel,
    /// Fewer photons found than this gives an estimate of 0 (Jensen's code uses 8): too few
    /// photons make blotches rather than an estimate.
    pub min_photons: usize,
    /// Photons whose stored normal has a cosine with the query normal at or below this are
    /// ignored. 0.5 (60°) rejects photons on the other side of a thin wall (cosine ≈ −1) and
    /// on a perpendicular wall at a corner (≈ 0), and keeps those on curved surfaces whose
    /// normal turns by less than 60° across the search disc — beyond that the disc is too
    /// large for the estimate to mean anything anyway. `f32::NEG_INFINITY` disables the test.
    pub normal_cos_min: f32,
}

impl EstimateSettings {
    /// The normal test: does `photon` belong to the surface whose unit normal (facing the
    /// viewer) is `normal`? Pass it to [`KdTree::k_nearest_where`] so that the search radius
    /// only counts such photons.
    #[inline]
    pub fn accepts(&self, photon: &Photon, normal: Vec3) -> bool {
        photon.normal().dot(normal) > self.normal_cos_min
    }
}

impl Default for EstimateSettings {
    fn default() -> Self {
        EstimateSettings { kernel: Kernel::Constant, min_photons: 8, normal_cos_min: 0.5 }
    }
}

/// Kernel density estimate Σ w(dₚ, r) · contribution(p) over the photons that the last
/// [`KdTree::k_nearest`] query stored in `found` (Jensen 2001, ch. 7, with a kernel w).
///
/// * `contribution(p)` is what one photon carries to the estimate: its `flux()` for
///   irradiance, f(wo, p.direction()) · flux() for reflected radiance (for a Lambertian
///   surface ρ/π · flux()).
/// * r² is [`KnnHeap::search_radius2`]. When the query found k photons, r is the distance to
///   the k-th one, which lies on the boundary of the disc; it is left out and the other k − 1
///   are summed. For uniformly distributed photons (a Poisson process) this makes the estimate
///   unbiased: E[(k − 1)/(π r_k²)] = λ, while summing all k overestimates by k/(k − 1). When
///   fewer than k were found, r is the query's maximum radius and all of them count (the
///   combined estimator is still unbiased, see tests/photon_map.rs); with an infinite maximum
///   radius that estimate is 0.
/// * `normal` is the unit surface normal at the query on the side of the viewer (facing wo);
///   photons failing [`EstimateSettings::accepts`] are skipped. That stops light leaking
///   through thin walls and keeps the estimate unbiased, but the skipped photons took slots of
///   the k, so fewer photons carry it (more noise). Querying with [`KdTree::k_nearest_where`]
///   and the same test avoids that (then nothing is skipped here).
pub fn radiance_estimate(
    map: &KdTree<Photon>,
    found: &KnnHeap,
    normal: Vec3,
    settings: &EstimateSettings,
    mut contribution: impl FnMut(&Photon) -> Color,
) -> Color {
    if found.len() < settings.min_photons.max(1) {
        return Color::BLACK;
    }
    let r2 = found.search_radius2();
    let skip = if found.is_full() { found.farthest_slot() } else { None };
    let photons = map.points();
    let mut sum = Color::BLACK;
    for (slot, n) in found.neighbors().iter().enumerate() {
        if Some(slot) == skip {
            continue;
        }
        let Some(p) = photons.get(n.index as usize) else { continue };
        if !settings.accepts(p, normal) {
            continue;
        }
        let w = settings.kernel.weight(n.dist2, r2);
        if w > 0.0 {
            sum += contribution(p) * w;
        }
    }
    sum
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
