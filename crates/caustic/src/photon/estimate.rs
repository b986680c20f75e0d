//! The photon-map radiance estimate (Jensen 2001, ch. 7): the k nearest photons weighted by a
//! density kernel ([`crate::spatial::density`]).

use super::record::Photon;
use crate::math::Color;
use crate::spatial::density::Kernel;
use crate::spatial::kdtree::{KdTree, KnnHeap};
use glam::Vec3;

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
        self.accepts_normal(photon.normal(), normal)
    }

    /// [`EstimateSettings::accepts`] with the photon's normal already decoded.
    #[inline]
    pub fn accepts_normal(&self, photon_normal: Vec3, normal: Vec3) -> bool {
        photon_normal.dot(normal) > self.normal_cos_min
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
