//! Precomputed irradiance at photon positions (Christensen 1999, "Faster photon map global
//! illumination", JGT 4(3); Jensen 2001, sec. 9.4.2): the irradiance estimate of a photon map
//! is computed once at every `stride`-th photon, and a final-gather ray that ends on a
//! Lambertian surface looks up the *nearest* such point (one neighbour, normal test) instead of
//! running a k-nearest estimate there: L = ρ(y)/π · E(p_nearest).
//!
//! The stored record is a [`Photon`] whose flux field holds the irradiance E (W/m²) at its
//! position; direction, normal and depth are the photon's own. The estimate at a photon uses
//! the same k, maximum radius, kernel and normal test as the estimate at a gather hit would, so
//! the only change is where it is centred: at the nearest stored photon instead of at y (within
//! the photon spacing × √stride, far inside the k-nearest disc it averages over).

use super::estimate::{radiance_estimate, EstimateSettings};
use super::record::Photon;
use crate::math::Color;
use crate::spatial::kdtree::{KdTree, KnnHeap};
use glam::Vec3;
use rayon::prelude::*;

/// Photons per precomputed irradiance point (Christensen 1999 uses every fourth photon).
pub const PRECOMPUTED_STRIDE: usize = 4;

/// The irradiance of `map` at every `stride`-th of its photons (module documentation): the
/// k-nearest estimate E = Σ w(d) Φ over photons within `max_dist2` that pass `settings`'
/// normal test with the photon's own normal, arrive from above it and have at most
/// `max_photon_depth` segments (a bounded `max_depth`; `u32::MAX`: all).
///
/// The estimate at the chosen photons uses only the *other* photons (scaled by
/// N / (N − N/stride)): a lookup picks the chosen photon nearest to a gather hit, which favours
/// chosen photons with few chosen neighbours, i.e. in locally sparse places; an estimate from
/// the same photons would be low there (measured: the glossy Cornell box's ceiling 2 % dark,
/// and +1–6 % with the photon itself counted). Two disjoint samples of the photon
/// distribution make the positions independent of the estimates.
pub fn precompute_irradiance(
    map: &KdTree<Photon>,
    stride: usize,
    k: usize,
    max_dist2: f32,
    settings: &EstimateSettings,
    max_photon_depth: u32,
) -> KdTree<Photon> {
    let photons = map.points();
    let stride = stride.max(2);
    let others: Vec<Photon> = photons.iter().enumerate().filter(|(i, _)| i % stride != 0).map(|(_, p)| *p).collect();
    if others.is_empty() {
        return KdTree::build(Vec::new());
    }
    let scale = photons.len() as f32 / others.len() as f32;
    let others = KdTree::build(others);
    let points: Vec<Photon> = (0..photons.len().div_ceil(stride))
        .into_par_iter()
        .map_init(
            || KnnHeap::new(k.max(1)),
            |found, j| {
                let p = &photons[j * stride];
                let e = irradiance_at(&others, found, p.position, p.normal(), max_dist2, settings, max_photon_depth);
                Photon::new(p.position, p.direction(), p.normal(), e * scale, p.depth())
            },
        )
        .collect();
    KdTree::build(points)
}

/// Irradiance at `position` on a surface with unit normal `normal` (on the lit side) from the
/// k nearest photons of `map` (k: `found`'s) with at most `max_photon_depth` segments, as
/// [`radiance_estimate`] with a Lambertian contribution Φ (photons arriving from below the
/// surface carry nothing).
pub fn irradiance_at(
    map: &KdTree<Photon>,
    found: &mut KnnHeap,
    position: Vec3,
    normal: Vec3,
    max_dist2: f32,
    settings: &EstimateSettings,
    max_photon_depth: u32,
) -> Color {
    map.k_nearest_where(position, max_dist2, found, |q| settings.accepts(q, normal) && q.depth() <= max_photon_depth);
    radiance_estimate(map, found, normal, settings, |q| {
        if q.direction().dot(normal) > 1e-4 {
            q.flux()
        } else {
            Color::BLACK
        }
    })
}

/// The precomputed irradiance nearest to `position` among points whose normal passes
/// `settings`' test against `normal` (the surface normal on the viewer's side), within
/// `max_dist2`; `None` when there is none (`found` must hold k = 1).
#[inline]
pub fn nearest_irradiance(
    precomputed: &KdTree<Photon>,
    found: &mut KnnHeap,
    position: Vec3,
    normal: Vec3,
    max_dist2: f32,
    settings: &EstimateSettings,
) -> Option<Color> {
    precomputed.k_nearest_where(position, max_dist2, found, |q| settings.accepts(q, normal));
    let n = found.neighbors().first()?;
    precomputed.points().get(n.index as usize).map(|p| p.flux())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;
    use crate::spatial::density::Kernel;

    /// Photons of total flux 1 spread uniformly (a Poisson process) over the unit square in
    /// z = 0: irradiance E = 1.
    fn uniform_plane(n: usize, seed: u64) -> KdTree<Photon> {
        let mut s = Sampler::new(seed, 2, 3, 4);
        let flux = 1.0 / n as f32;
        let photons: Vec<Photon> = (0..n)
            .map(|_| {
                let u = s.next_2d();
                Photon::new(Vec3::new(u.x, u.y, 0.0), Vec3::Z, Vec3::Z, Color::splat(flux), 1)
            })
            .collect();
        KdTree::build(photons)
    }

    /// Mean over uniformly placed queries of the nearest precomputed irradiance (what gather
    /// rays see: area-weighted, not photon-weighted), away from the square's edges.
    fn mean_lookup(pre: &KdTree<Photon>, settings: &EstimateSettings) -> f64 {
        let mut s = Sampler::new(9, 8, 7, 6);
        let mut found = KnnHeap::new(1);
        let n = 40_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = s.next_2d() * 0.8 + glam::Vec2::splat(0.1);
            let q = Vec3::new(u.x, u.y, 0.0);
            sum += nearest_irradiance(pre, &mut found, q, Vec3::Z, 0.01, settings).expect("a point nearby").r as f64;
        }
        sum / n as f64
    }

    /// On a uniformly lit plane the lookups average to E within their noise (about 0.3 %
    /// here). Control: the same positions with estimates from *all* photons (the photon itself
    /// left out), the first version of this code, are measurably low, because the nearest
    /// chosen photon to a query tends to lie where photons are sparse — this test tells the
    /// two apart.
    #[test]
    fn precomputed_irradiance_lookups_average_to_the_irradiance() {
        let map = uniform_plane(100_000, 1);
        let settings = EstimateSettings { kernel: Kernel::Cone { k: 1.1 }, ..EstimateSettings::default() };
        let pre = precompute_irradiance(&map, PRECOMPUTED_STRIDE, 40, 0.1 * 0.1, &settings, u32::MAX);
        assert_eq!(pre.len(), 100_000 / PRECOMPUTED_STRIDE);
        let e = mean_lookup(&pre, &settings);

        // The control: estimates from the same photons as the positions.
        let photons = map.points();
        let mut found = KnnHeap::new(40);
        let naive: Vec<Photon> = (0..photons.len() / PRECOMPUTED_STRIDE)
            .map(|j| {
                let p = &photons[j * PRECOMPUTED_STRIDE];
                map.k_nearest_where(p.position, 0.01, &mut found, |q| q.position != p.position);
                let e = radiance_estimate(&map, &found, Vec3::Z, &settings, |q| q.flux());
                Photon::new(p.position, p.direction(), p.normal(), e, 1)
            })
            .collect();
        let naive = mean_lookup(&KdTree::build(naive), &settings);
        eprintln!("mean lookup: disjoint samples {e:.4}, same photons {naive:.4} (E = 1)");
        assert!((e - 1.0).abs() < 0.01, "mean looked-up irradiance {e}");
        assert!(naive < e - 0.01, "the control should be low: {naive} vs {e}");

        // The other side of the plane finds nothing.
        let mut one = KnnHeap::new(1);
        assert!(nearest_irradiance(&pre, &mut one, Vec3::new(0.5, 0.5, 0.0), -Vec3::Z, 0.01, &settings).is_none());
    }

    /// The depth limit keeps photons of longer paths out of the precomputed irradiance.
    #[test]
    fn precomputed_irradiance_respects_the_photon_depth_limit() {
        let map = uniform_plane(20_000, 3); // every photon has depth 1
        let settings = EstimateSettings::default();
        let pre = precompute_irradiance(&map, PRECOMPUTED_STRIDE, 40, 0.1 * 0.1, &settings, 0);
        assert!(pre.points().iter().all(|p| p.flux().is_black()));
    }
}
