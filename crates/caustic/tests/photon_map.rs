//! Photon map tests: the kd-tree against brute force (random and degenerate point sets), and
//! density estimation on a uniformly lit plane for every kernel.
//!
//! Runs in about a second in release mode. Everything uses fixed seeds, so results are
//! reproducible; the statistical tolerances are checked against the measured standard error.

use caustic::math::{warp, Sampler, INV_PI};
use caustic::photon::{radiance_estimate, EstimateSettings, KdPoint, KdTree, Kernel, KnnHeap, Photon};
use caustic::Color;
use glam::{Vec2, Vec3};

// ---------------------------------------------------------------------------------------------
// kd-tree vs brute force

#[derive(Clone, Debug)]
struct TestPoint {
    p: Vec3,
    id: u32,
    axis: u8,
}

impl KdPoint for TestPoint {
    fn position(&self) -> Vec3 {
        self.p
    }
    fn split_axis(&self) -> usize {
        self.axis as usize
    }
    fn set_split_axis(&mut self, axis: usize) {
        self.axis = axis as u8;
    }
}

fn points(pos: Vec<Vec3>) -> Vec<TestPoint> {
    pos.into_iter().enumerate().map(|(i, p)| TestPoint { p, id: i as u32, axis: 0 }).collect()
}

fn rand3(s: &mut Sampler) -> Vec3 {
    Vec3::new(s.next_1d(), s.next_1d(), s.next_1d())
}

/// Named point sets of size `n`, including degenerate ones.
fn point_sets(n: usize, s: &mut Sampler) -> Vec<(&'static str, Vec<Vec3>)> {
    let pool: Vec<Vec3> = (0..7).map(|_| rand3(s)).collect();
    vec![
        ("uniform", (0..n).map(|_| rand3(s)).collect()),
        ("all equal", vec![Vec3::new(0.3, -0.2, 0.7); n]),
        ("plane z = 0", (0..n).map(|_| Vec3::new(s.next_1d(), s.next_1d(), 0.0)).collect()),
        (
            "tilted plane",
            (0..n)
                .map(|_| {
                    let (x, y) = (s.next_1d(), s.next_1d());
                    Vec3::new(x, y, 1.0 - x - y)
                })
                .collect(),
        ),
        ("line", (0..n).map(|_| Vec3::new(0.0, 2.0 * s.next_1d(), 0.0)).collect()),
        ("7 distinct positions", (0..n).map(|_| pool[(s.next_u32() % 7) as usize]).collect()),
        // Integer lattice: many exactly equal distances.
        ("lattice", (0..n).map(|i| Vec3::new((i % 5) as f32, ((i / 5) % 4) as f32, (i / 20) as f32)).collect()),
        ("clustered", (0..n).map(|i| rand3(s) * if i % 3 == 0 { 1.0 } else { 1e-3 }).collect()),
    ]
}

fn queries(pos: &[Vec3], count: usize, s: &mut Sampler) -> Vec<Vec3> {
    let mut q: Vec<Vec3> = (0..count).map(|_| rand3(s) * 1.4 - Vec3::splat(0.2)).collect();
    // Queries exactly at data points (distance 0, ties).
    q.extend(pos.iter().take(20).copied());
    q.push(Vec3::new(100.0, -50.0, 3.0));
    q
}

/// Checks one tree against brute force for every query, k and radius.
fn check_against_brute_force(name: &str, pos: &[Vec3], query_count: usize, s: &mut Sampler) {
    let tree = KdTree::build(points(pos.to_vec()));
    assert_eq!(tree.len(), pos.len(), "{name}");
    let mut heap = KnnHeap::new(1);
    for q in queries(pos, query_count, s) {
        // Brute force: every squared distance, computed the same way, sorted.
        let mut all: Vec<(f32, u32)> =
            pos.iter().enumerate().map(|(i, p)| ((q - *p).length_squared(), i as u32)).collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let median_d2 = if all.is_empty() { 1.0 } else { all[all.len() / 2].0 };
        for max_d2 in [f32::INFINITY, median_d2, 0.01, 0.0] {
            let within: Vec<(f32, u32)> = all.iter().copied().filter(|&(d2, _)| d2 <= max_d2).collect();
            // Fixed-radius query: exactly the same set.
            let mut got: Vec<(f32, u32)> = Vec::new();
            tree.for_each_within(q, max_d2, |p, d2| got.push((d2, p.id)));
            got.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            assert_eq!(got, within, "{name}: range query at {q} r² {max_d2}");
            for k in [1, 2, 3, 8, 50] {
                heap.set_k(k);
                tree.k_nearest(q, max_d2, &mut heap);
                let expected: Vec<f32> = within.iter().take(k).map(|e| e.0).collect();
                assert_eq!(heap.len(), expected.len(), "{name}: k {k} at {q} r² {max_d2}");
                assert_eq!(heap.is_full(), expected.len() == k);
                // The reported distances are those of the points reported, all distinct points.
                let mut ids: Vec<u32> = Vec::new();
                for (p, d2) in tree.found(&heap) {
                    assert_eq!(d2, (q - p.p).length_squared());
                    ids.push(p.id);
                }
                ids.sort_unstable();
                ids.dedup();
                assert_eq!(ids.len(), heap.len(), "{name}: duplicate results");
                // The farthest found bounds the radius.
                let r2 = heap.search_radius2();
                if heap.is_full() {
                    assert_eq!(r2, *expected.last().unwrap_or(&0.0));
                } else {
                    assert_eq!(r2, max_d2);
                }
                heap.sort();
                let d: Vec<f32> = heap.neighbors().iter().map(|n| n.dist2).collect();
                assert_eq!(d, expected, "{name}: k {k} at {q} r² {max_d2}");
            }
        }
    }
}

#[test]
fn kd_tree_matches_brute_force_on_small_and_degenerate_sets() {
    let mut s = Sampler::new(11, 0, 0, 0);
    for n in [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 15, 16, 17, 31, 33, 100, 257, 1000] {
        for (name, pos) in point_sets(n, &mut s) {
            check_against_brute_force(&format!("{name}, n = {n}"), &pos, 30, &mut s);
        }
    }
}

#[test]
fn kd_tree_matches_brute_force_with_a_parallel_build() {
    // Above PARALLEL_BUILD_THRESHOLD, so subtrees are built with rayon::join.
    let mut s = Sampler::new(12, 0, 0, 0);
    for (name, pos) in point_sets(20_000, &mut s).into_iter().take(6) {
        check_against_brute_force(&format!("{name}, n = 20000"), &pos, 15, &mut s);
    }
}

#[test]
fn photon_tree_matches_brute_force() {
    let mut s = Sampler::new(13, 0, 0, 0);
    let photons: Vec<Photon> =
        (0..5000).map(|_| Photon::new(rand3(&mut s), Vec3::Z, Vec3::Z, Color::splat(s.next_1d()), 1)).collect();
    let tree = KdTree::build(photons.clone());
    let mut heap = KnnHeap::new(100);
    for _ in 0..200 {
        let q = rand3(&mut s);
        let mut all: Vec<f32> = photons.iter().map(|p| (q - p.position).length_squared()).collect();
        all.sort_by(f32::total_cmp);
        tree.k_nearest(q, 0.05, &mut heap);
        heap.sort();
        let got: Vec<f32> = heap.neighbors().iter().map(|n| n.dist2).collect();
        let expected: Vec<f32> = all.into_iter().filter(|&d2| d2 <= 0.05).take(100).collect();
        assert_eq!(got, expected);
    }
    // The filtered query equals brute force over the accepted photons.
    let accept = |p: &Photon| p.flux().r > 0.5;
    for _ in 0..100 {
        let q = rand3(&mut s);
        let mut all: Vec<f32> =
            photons.iter().filter(|p| accept(p)).map(|p| (q - p.position).length_squared()).collect();
        all.sort_by(f32::total_cmp);
        tree.k_nearest_where(q, f32::INFINITY, &mut heap, accept);
        assert!(tree.found(&heap).all(|(p, _)| accept(p)));
        heap.sort();
        let got: Vec<f32> = heap.neighbors().iter().map(|n| n.dist2).collect();
        all.truncate(100);
        assert_eq!(got, all);
    }
}

// ---------------------------------------------------------------------------------------------
// Density estimation on a uniformly lit plane

/// Total flux on the unit square [0, 1]² (z = 0), so the irradiance is E = Φ / 1 m².
const PHI: Color = Color::new(3.0, 2.0, 1.0);
const PLANE_PHOTONS: usize = 400_000;

/// `n` photons uniform on the unit square, arriving from above with normal `normal`.
fn lit_plane(n: usize, total: Color, normal: Vec3, seed: u64) -> Vec<Photon> {
    let mut s = Sampler::new(seed, 0, 0, 0);
    (0..n)
        .map(|_| {
            let p = s.next_2d();
            let wi = warp::square_to_cosine_hemisphere(s.next_2d());
            let wi = if normal.z < 0.0 { -wi } else { wi };
            Photon::new(Vec3::new(p.x, p.y, 0.0), wi, normal, total / n as f32, 1)
        })
        .collect()
}

/// Query points away from the border by more than any search radius used here.
fn interior_queries(count: usize, seed: u64) -> Vec<Vec3> {
    let mut s = Sampler::new(seed, 0, 0, 0);
    (0..count)
        .map(|_| {
            let p = Vec2::splat(0.1) + 0.8 * s.next_2d();
            Vec3::new(p.x, p.y, 0.0)
        })
        .collect()
}

/// Mean and standard error over queries of `estimate(query)` (one colour channel at a time).
fn mean_and_stderr(values: &[Color]) -> (Color, Color) {
    let n = values.len() as f32;
    let mean = values.iter().copied().sum::<Color>() / n;
    let var = values.iter().map(|v| (*v - mean) * (*v - mean)).sum::<Color>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Asserts |mean / expected − 1| < tol in every channel, and that the test resolves tol:
/// the standard error is below tol / 3.
fn assert_mean_close(what: &str, values: &[Color], expected: Color, tol: f32) {
    let (mean, se) = mean_and_stderr(values);
    for c in 0..3 {
        let rel = mean[c] / expected[c] - 1.0;
        let rel_se = se[c] / expected[c];
        assert!(
            rel.abs() < tol,
            "{what}: channel {c}: mean {} vs {} ({:+.3} %, s.e. {:.3} %)",
            mean[c],
            expected[c],
            100.0 * rel,
            100.0 * rel_se
        );
        assert!(rel_se < tol / 3.0, "{what}: standard error {:.3} % too large for a {tol} test", 100.0 * rel_se);
    }
}

const KERNELS: [Kernel; 3] = [Kernel::Constant, Kernel::Cone { k: 1.1 }, Kernel::Gaussian];

#[test]
fn irradiance_and_lambertian_radiance_of_a_uniformly_lit_plane() {
    let map = KdTree::build(lit_plane(PLANE_PHOTONS, PHI, Vec3::Z, 21));
    let e = PHI; // over 1 m²
    let albedo = Color::new(0.8, 0.5, 0.2);
    let queries = interior_queries(6000, 22);
    let mut found = KnnHeap::new(1);
    for kernel in KERNELS {
        let settings = EstimateSettings { kernel, ..EstimateSettings::default() };
        for k in [50, 100, 200] {
            found.set_k(k);
            let (mut irradiance, mut radiance) = (Vec::new(), Vec::new());
            for &q in &queries {
                map.k_nearest(q, 0.1 * 0.1, &mut found);
                assert!(found.is_full());
                irradiance.push(radiance_estimate(&map, &found, Vec3::Z, &settings, |p| p.flux()));
                radiance.push(radiance_estimate(&map, &found, Vec3::Z, &settings, |p| albedo * INV_PI * p.flux()));
            }
            assert_mean_close(&format!("E, {kernel:?}, k = {k}"), &irradiance, e, 0.01);
            assert_mean_close(&format!("L, {kernel:?}, k = {k}"), &radiance, albedo * e * INV_PI, 0.01);
        }
    }
}

#[test]
fn summing_all_k_photons_overestimates_by_k_over_k_minus_1() {
    let map = KdTree::build(lit_plane(PLANE_PHOTONS, PHI, Vec3::Z, 23));
    let k = 20;
    let mut found = KnnHeap::new(k);
    let (mut naive, mut ours) = (Vec::new(), Vec::new());
    for q in interior_queries(6000, 24) {
        map.k_nearest(q, 1.0, &mut found);
        let r2 = found.search_radius2();
        naive.push(map.found(&found).map(|(p, _)| p.flux()).sum::<Color>() * (INV_PI / r2));
        ours.push(radiance_estimate(&map, &found, Vec3::Z, &EstimateSettings::default(), |p| p.flux()));
    }
    let bias = k as f32 / (k as f32 - 1.0);
    assert_mean_close("all k photons", &naive, PHI * bias, 0.01);
    assert_mean_close("k - 1 photons", &ours, PHI, 0.01);
}

#[test]
fn estimates_limited_by_the_maximum_radius_stay_unbiased() {
    let map = KdTree::build(lit_plane(PLANE_PHOTONS, PHI, Vec3::Z, 25));
    let queries = interior_queries(6000, 26);
    let k = 100;
    let mut found = KnnHeap::new(k);
    // r² at which the disc holds k photons on average: about half the queries fill the heap,
    // the others stop at the maximum radius; and a radius at which none fills it.
    let r2_k = k as f32 / (std::f32::consts::PI * PLANE_PHOTONS as f32);
    for (max_d2, expect_full) in [(r2_k, None), (0.4 * r2_k, Some(false))] {
        let mut values = Vec::new();
        let mut full = 0;
        for &q in &queries {
            map.k_nearest(q, max_d2, &mut found);
            full += found.is_full() as usize;
            values.push(radiance_estimate(&map, &found, Vec3::Z, &EstimateSettings::default(), |p| p.flux()));
        }
        match expect_full {
            Some(false) => assert_eq!(full, 0),
            _ => assert!(full > queries.len() / 4 && full < 3 * queries.len() / 4, "{full} full"),
        }
        assert_mean_close(&format!("max r² = {max_d2}"), &values, PHI, 0.01);
    }
    // Below the minimum photon count the estimate is 0.
    map.k_nearest(Vec3::new(0.5, 0.5, 0.0), 1e-7, &mut found);
    assert!(found.len() < 8);
    assert_eq!(radiance_estimate(&map, &found, Vec3::Z, &EstimateSettings::default(), |p| p.flux()), Color::BLACK);
}

#[test]
fn normal_filter_stops_leaks_through_a_thin_wall() {
    // The front side (normal +z) is lit with Φ; the back side of the same zero-thickness wall
    // (normal −z) carries 10 Φ at the same density.
    let mut photons = lit_plane(PLANE_PHOTONS / 2, PHI, Vec3::Z, 27);
    photons.extend(lit_plane(PLANE_PHOTONS / 2, PHI * 10.0, -Vec3::Z, 28));
    let map = KdTree::build(photons);
    let settings = EstimateSettings::default();
    let mut found = KnnHeap::new(100);
    let (mut filtered_query, mut filtered_sum, mut unfiltered) = (Vec::new(), Vec::new(), Vec::new());
    let no_filter = EstimateSettings { normal_cos_min: f32::NEG_INFINITY, ..settings };
    for q in interior_queries(6000, 29) {
        // The radius counts only photons on the query's side: the estimate is exact.
        map.k_nearest_where(q, 0.01, &mut found, |p| settings.accepts(p, Vec3::Z));
        filtered_query.push(radiance_estimate(&map, &found, Vec3::Z, &settings, |p| p.flux()));
        // Back-side photons found by a plain query are skipped: still unbiased (the front
        // photons inside any disc chosen by the merged set are a fair sample), but noisier.
        map.k_nearest(q, 0.01, &mut found);
        filtered_sum.push(radiance_estimate(&map, &found, Vec3::Z, &settings, |p| p.flux()));
        unfiltered.push(radiance_estimate(&map, &found, Vec3::Z, &no_filter, |p| p.flux()));
    }
    assert_mean_close("filtered query", &filtered_query, PHI, 0.01);
    assert_mean_close("plain query, filtered sum", &filtered_sum, PHI, 0.015);
    let (se_query, se_sum) = (mean_and_stderr(&filtered_query).1, mean_and_stderr(&filtered_sum).1);
    assert!(se_sum.r > 1.2 * se_query.r, "filtering in the query should lower the noise");
    assert_mean_close("no filter: the back leaks through", &unfiltered, PHI * 11.0, 0.015);
}
