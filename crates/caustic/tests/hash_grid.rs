//! Hash grid tests: fixed-radius queries against brute force (uniform, clustered and degenerate
//! point sets, radii from 0.1× to 10× the cell), forced hash collisions (no point reported twice),
//! the built order across thread counts, and buffer reuse over many rebuilds.
//!
//! Runs in about a second in release mode; fixed seeds throughout.

use caustic::math::Sampler;
use caustic::photon::Photon;
use caustic::spatial::hashgrid::{HashGrid, PARALLEL_BUILD_THRESHOLD};
use caustic::Color;
use glam::{IVec3, Vec3};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts the allocations made by the current thread (the tests of this file run in parallel).
struct CountingAlloc;
thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.realloc(p, l, new) }
    }
}
#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|a| a.get())
}

fn rand3(s: &mut Sampler) -> Vec3 {
    Vec3::new(s.next_1d(), s.next_1d(), s.next_1d())
}

/// A standard normal triple (Box–Muller).
fn gauss3(s: &mut Sampler) -> Vec3 {
    let mut g = || {
        let (u, v) = (1.0 - s.next_1d(), s.next_1d());
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    };
    Vec3::new(g(), g(), g())
}

/// `n` points in Gaussian blobs of different widths.
fn clustered(n: usize, s: &mut Sampler) -> Vec<Vec3> {
    let blobs: Vec<(Vec3, f32)> = (0..12).map(|i| (rand3(s), 0.002 * (1 + 5 * (i % 4)) as f32)).collect();
    (0..n)
        .map(|_| {
            let (c, sigma) = blobs[(s.next_u32() % blobs.len() as u32) as usize];
            c + sigma * gauss3(s)
        })
        .collect()
}

/// Named point sets with the cell size to build them with.
fn point_sets(n: usize, s: &mut Sampler) -> Vec<(&'static str, Vec<Vec3>, f32)> {
    let uniform: Vec<Vec3> = (0..n).map(|_| rand3(s)).collect();
    let half: Vec<Vec3> = (0..n / 2).map(|_| rand3(s)).collect();
    let huge_base = Vec3::new(1e30, -1e30, 3e29);
    vec![
        ("uniform", uniform, 0.04),
        ("clustered", clustered(n, s), 0.01),
        ("all equal", vec![Vec3::new(0.3, -0.2, 0.7); n], 0.05),
        ("plane z = 0", (0..n).map(|_| Vec3::new(s.next_1d(), s.next_1d(), 0.0)).collect(), 0.02),
        (
            "tilted plane",
            (0..n)
                .map(|_| {
                    let (x, y) = (s.next_1d(), s.next_1d());
                    Vec3::new(x, y, 1.0 - x - y)
                })
                .collect(),
            0.02,
        ),
        ("duplicated", half.iter().chain(&half).copied().collect(), 0.04),
        // Points on the cell boundaries and exactly equal distances.
        (
            "lattice",
            (0..n).map(|i| Vec3::new((i % 40) as f32, ((i / 40) % 40) as f32, (i / 1600) as f32) * 0.25).collect(),
            0.25,
        ),
        ("huge coordinates", (0..n).map(|_| huge_base + 1e25 * rand3(s)).collect(), 1e23),
        // Extent 2e38 (cell coordinates saturate) and one that overflows f32 (max − min = inf).
        ("huge extent", (0..n).map(|_| (2.0 * rand3(s) - 1.0) * 1e38).collect(), 1.0),
        ("overflowing extent", (0..n).map(|_| (2.0 * rand3(s) - 1.0) * 3e38).collect(), 1e30),
    ]
}

/// Every (index, d²) that the grid reports, sorted; panics on a point reported twice.
fn grid_answer(g: &HashGrid, q: Vec3, r: f32) -> Vec<(u32, f32)> {
    let mut found = Vec::new();
    g.for_each_within(q, r, |i, d2| found.push((i, d2)));
    found.sort_by_key(|&(i, _)| i);
    for w in found.windows(2) {
        assert!(w[0].0 != w[1].0, "point {} reported twice (query {q:?}, radius {r})", w[0].0);
    }
    found
}

fn brute_force(points: &[Vec3], q: Vec3, r: f32) -> Vec<(u32, f32)> {
    if r.is_nan() || r <= 0.0 || !q.is_finite() {
        return Vec::new();
    }
    points
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            let d2 = (*p - q).length_squared();
            (d2 < r * r).then_some((i as u32, d2))
        })
        .collect()
}

/// Queries on the points themselves, around them and outside their bounds.
fn queries(points: &[Vec3], count: usize, s: &mut Sampler) -> Vec<Vec3> {
    let lo = points.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
    let hi = points.iter().fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
    let (center, half) = (lo * 0.5 + hi * 0.5, (hi * 0.5 - lo * 0.5).max(Vec3::splat(1e-3)));
    (0..count)
        .map(|k| match k % 3 {
            0 => points[(s.next_u32() as usize) % points.len()],
            // Within the bounds grown by 20 %: clamped so that huge extents stay finite.
            _ => (center + half * 1.2 * (2.0 * rand3(s) - 1.0)).clamp(Vec3::splat(-f32::MAX), Vec3::splat(f32::MAX)),
        })
        .collect()
}

fn check_against_brute_force(name: &str, g: &HashGrid, points: &[Vec3], queries: &[Vec3], radii: &[f32]) -> usize {
    let mut total = 0;
    for &r in radii {
        for &q in queries {
            let got = grid_answer(g, q, r);
            let want = brute_force(points, q, r);
            assert!(
                got == want,
                "{name}: query {q:?}, radius {r}: grid {} points, brute force {}",
                got.len(),
                want.len()
            );
            total += got.len();
        }
    }
    total
}

const RADIUS_FACTORS: [f32; 7] = [0.1, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0];

#[test]
fn queries_match_brute_force_on_every_point_set() {
    let mut s = Sampler::new(11, 0, 0, 0);
    // 60 k points: radius 10× the cell still goes through the cell loop (with row culling),
    // not the linear scan; the 500-point sets take the linear scan at large radii.
    for n in [60_000, 500] {
        for (name, points, cell) in point_sets(n, &mut s) {
            let mut g = HashGrid::new();
            g.build(&points, cell);
            assert_eq!(g.len(), points.len());
            let qs = queries(&points, if n > 1000 { 45 } else { 120 }, &mut s);
            let radii: Vec<f32> = RADIUS_FACTORS.iter().map(|f| f * cell).collect();
            let found = check_against_brute_force(name, &g, &points, &qs, &radii);
            assert!(found > 0, "{name}: the queries found nothing, the test would prove nothing");
        }
    }
}

#[test]
fn cells_much_smaller_than_the_spacing_and_much_larger_than_the_set() {
    let mut s = Sampler::new(12, 0, 0, 0);
    let points: Vec<Vec3> = (0..5000).map(|_| rand3(&mut s)).collect();
    let qs = queries(&points, 100, &mut s);
    for cell in [1e-4, 1e-3, 0.3, 10.0, 1e6] {
        let mut g = HashGrid::new();
        g.build(&points, cell);
        check_against_brute_force("cell size sweep", &g, &points, &qs, &[0.003, 0.02, 0.1, 0.5]);
    }
}

#[test]
fn degenerate_inputs_and_arguments() {
    let mut g = HashGrid::new();
    g.build(&[], 0.1);
    assert!(g.is_empty());
    assert!(grid_answer(&g, Vec3::ZERO, 1.0).is_empty());

    let one = [Vec3::new(1.0, 2.0, 3.0)];
    g.build(&one, 0.1);
    assert_eq!(grid_answer(&g, one[0], 1e-10), vec![(0, 0.0)]);
    // r² underflows to 0: nothing is closer than 0, as for brute force.
    assert!(grid_answer(&g, one[0], 1e-30).is_empty());
    assert_eq!(grid_answer(&g, Vec3::ZERO, f32::INFINITY), vec![(0, 14.0)]);
    for r in [0.0, -1.0, f32::NAN, f32::NEG_INFINITY] {
        assert!(grid_answer(&g, one[0], r).is_empty(), "radius {r}");
    }
    assert!(grid_answer(&g, Vec3::new(f32::NAN, 0.0, 0.0), 1.0).is_empty());
    assert!(grid_answer(&g, Vec3::splat(f32::INFINITY), f32::INFINITY).is_empty());

    // Invalid cell sizes put everything in one cell; non-finite points are never reported.
    let mut s = Sampler::new(13, 0, 0, 0);
    let mut points: Vec<Vec3> = (0..2000).map(|_| rand3(&mut s)).collect();
    points[7] = Vec3::new(f32::NAN, 0.5, 0.5);
    points[8] = Vec3::new(0.5, f32::INFINITY, 0.5);
    points[9] = Vec3::splat(f32::NEG_INFINITY);
    let qs = queries(&points[10..], 50, &mut s);
    for cell in [0.0, -1.0, f32::NAN, f32::INFINITY, 1e-40, 0.05] {
        g.build(&points, cell);
        assert_eq!(g.len(), points.len());
        check_against_brute_force("non-finite points", &g, &points, &qs, &[0.01, 0.1, 2.0, f32::INFINITY]);
    }
}

#[test]
fn forced_collisions_never_report_a_point_twice() {
    let mut s = Sampler::new(14, 0, 0, 0);
    let points: Vec<Vec3> = (0..8000).map(|_| rand3(&mut s)).collect();
    let qs = queries(&points, 40, &mut s);
    // Tables of 1 to 64 buckets for ~6 000 occupied cells: every bucket is mixed; 4096 buckets
    // are 64 slots of 64-cell bricks: most are.
    for table in [1, 2, 8, 64, 4096] {
        let mut g = HashGrid::with_max_table_len(table);
        g.build(&points, 0.04);
        assert_eq!(g.table_len(), table);
        let (occupied, mixed) = g.bucket_stats();
        assert!(mixed == occupied || (table == 4096 && 2 * mixed > occupied), "table {table}: {mixed} of {occupied}");
        check_against_brute_force("tiny table", &g, &points, &qs, &[0.004, 0.02, 0.04, 0.1]);
    }

    // Adversarial cells with the default table: a checkerboard of occupied cells in a 7×7×7
    // block (172 points, 256 buckets), queried with boxes of 3×3×3 cells, so that occupied cells
    // collide with each other (mixed buckets) and empty cells with occupied ones (pure buckets
    // visited from the wrong cell); check that such collisions do occur.
    let cell = 1.0;
    let block: Vec<Vec3> = (0..343)
        .map(|i| IVec3::new(i % 7, (i / 7) % 7, i / 49))
        .filter(|c| (c.x + c.y + c.z) % 2 == 0)
        .map(|c| c.as_vec3() + 0.5)
        .collect();
    let mut g = HashGrid::new();
    g.build(&block, cell);
    let mut colliding_boxes = 0;
    for q in &block {
        let c = g.cell_of(*q);
        let mut buckets: Vec<usize> = (0..27)
            .map(|k| IVec3::new(k % 3, (k / 3) % 3, k / 9) - 1 + c)
            .filter(|c| c.cmpge(IVec3::ZERO).all() && c.cmple(IVec3::splat(6)).all())
            .map(|c| g.bucket_of(c.as_vec3() + 0.5))
            .collect();
        let cells = buckets.len();
        buckets.sort_unstable();
        buckets.dedup();
        colliding_boxes += (buckets.len() < cells) as usize;
    }
    assert!(colliding_boxes > 50, "only {colliding_boxes} query boxes with colliding cells");
    let qs: Vec<Vec3> = block.iter().flat_map(|&p| [p, p + 0.5, p - Vec3::new(0.3, 0.5, 0.1)]).collect();
    check_against_brute_force("adversarial block", &g, &block, &qs, &[0.5, 1.0, 1.5, 1.99]);
}

#[test]
fn built_order_does_not_depend_on_the_thread_count() {
    let mut s = Sampler::new(15, 0, 0, 0);
    let points = clustered(3 * PARALLEL_BUILD_THRESHOLD, &mut s);
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
        pool.install(|| {
            let mut g = HashGrid::new();
            g.build(&points, 0.005);
            g
        })
    };
    let one = build(1);
    // The order is the stable sort by bucket (then original index), whatever the threads.
    let mut want: Vec<u32> = (0..points.len() as u32).collect();
    want.sort_by_key(|&i| (one.bucket_of(points[i as usize]), i));
    let got: Vec<u32> = one.entries().map(|e| e.index).collect();
    assert!(got == want, "not the stable bucket order");
    assert!(one.entries().all(|e| e.position == points[e.index as usize]));
    for threads in [2, 3] {
        assert!(build(threads).entries().eq(one.entries()), "{threads} threads");
    }
}

#[test]
fn rebuilding_reuses_the_buffers() {
    let largest = 2 * PARALLEL_BUILD_THRESHOLD + 123;
    let mut s = Sampler::new(16, 0, 0, 0);
    let points: Vec<Vec3> = (0..largest).map(|_| rand3(&mut s)).collect();
    let mut g = HashGrid::new();
    g.build(&points, 0.02);
    let peak = g.memory_bytes();
    assert!(peak >= largest * 16, "{peak} bytes for {largest} points");
    for k in 0..100 {
        // Sizes from 0 to the largest, both build paths, cell sizes varying too.
        let n = (s.next_u32() as usize) % (largest + 1);
        g.build(&points[..n], 0.01 + 0.002 * (k % 7) as f32);
        assert_eq!(g.len(), n);
        assert_eq!(g.memory_bytes(), peak, "build {k} of {n} points");
    }
    // Growing one step at a time ends at no more memory than building the largest at once
    // (each growth reserves the headroom of the size reached, never a multiple of it).
    let mut grown = HashGrid::new();
    for n in (0..=largest).step_by(largest / 9) {
        grown.build(&points[..n], 0.02);
    }
    grown.build(&points, 0.02);
    assert!(grown.memory_bytes() <= peak, "grown {} bytes, built at once {peak}", grown.memory_bytes());
    assert!(grown.memory_bytes() >= largest * 16);
}

#[test]
fn queries_and_rebuilds_allocate_nothing() {
    let mut s = Sampler::new(18, 0, 0, 0);
    // Below the parallel threshold the build runs on this thread, so every allocation counts.
    let points = clustered(PARALLEL_BUILD_THRESHOLD / 2, &mut s);
    let qs = queries(&points, 200, &mut s);
    let mut g = HashGrid::new();
    g.build(&points, 0.01);
    let before = allocations();
    let mut found = 0usize;
    for k in 0..20 {
        g.build(&points[..points.len() - 97 * k], 0.01 + 0.001 * k as f32);
        for &q in &qs {
            for r in [0.001, 0.01, 0.05, 0.3] {
                g.for_each_within(q, r, |_, _| found += 1);
            }
        }
    }
    assert!(found > 0);
    assert_eq!(allocations() - before, 0, "allocations during rebuilds and queries");
}

#[test]
fn photons_are_indexed_without_copying_their_positions() {
    let mut s = Sampler::new(17, 0, 0, 0);
    let photons: Vec<Photon> =
        (0..3000).map(|_| Photon::new(rand3(&mut s), Vec3::Z, Vec3::Z, Color::splat(1.0), 1)).collect();
    let positions: Vec<Vec3> = photons.iter().map(|p| p.position).collect();
    let (mut a, mut b) = (HashGrid::new(), HashGrid::new());
    a.build_from(&photons, |p| p.position, 0.05);
    b.build(&positions, 0.05);
    assert!(a.entries().eq(b.entries()));
    let qs = queries(&positions, 50, &mut s);
    check_against_brute_force("photons", &a, &positions, &qs, &[0.01, 0.05, 0.2]);

    // Slots index the photons gathered into bucket order.
    let mut sorted = vec![photons[0]; 7];
    a.gather(&photons, &mut sorted);
    assert_eq!(sorted.len(), photons.len());
    for (slot, e) in a.entries().enumerate() {
        assert_eq!(sorted[slot], photons[e.index as usize]);
    }
    for &q in &qs {
        let mut by_slot: Vec<(u32, f32)> = Vec::new();
        a.for_each_slot_within(q, 0.05, |slot, d2| {
            assert_eq!((sorted[slot as usize].position - q).length_squared(), d2);
            by_slot.push((a.entries().nth(slot as usize).map_or(u32::MAX, |e| e.index), d2));
        });
        by_slot.sort_by_key(|&(i, _)| i);
        assert!(by_slot == grid_answer(&a, q, 0.05));
    }
}

/// Bounds given by the caller (VCM knows them from storing its light vertices): with the true
/// bounds, or any box containing the points, the answers are brute force's; a box that leaves
/// points out (against the contract) loses some (the control).
#[test]
fn caller_given_bounds_keep_the_answers() {
    let mut s = Sampler::new(23, 0, 0, 0);
    let points: Vec<Vec3> = clustered(90_000, &mut s);
    let (lo, hi) = points.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| (a.min(*p), b.max(*p)));
    let cell = 0.004;
    let qs = queries(&points, 200, &mut s);
    let radii = [0.5 * cell, cell];
    for bounds in [(lo, hi), (lo - 0.3, hi + 0.7)] {
        let mut g = HashGrid::new();
        g.build_from_in_bounds(&points, |p| *p, cell, bounds);
        assert!(check_against_brute_force("given bounds", &g, &points, &qs, &radii) > 0);
    }
    // Control: bounds that cut off the points beyond the middle in x.
    let mid = 0.5 * (lo.x + hi.x);
    let mut g = HashGrid::new();
    g.build(&points, cell);
    let cut = (lo, Vec3::new(mid, hi.y, hi.z));
    let mut bad = HashGrid::new();
    if cfg!(debug_assertions) {
        // Debug builds check the contract instead.
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            bad.build_from_in_bounds(&points, |p| *p, cell, cut)
        }));
        assert!(r.is_err(), "debug builds must reject bounds that leave points out");
        return;
    }
    bad.build_from_in_bounds(&points, |p| *p, cell, cut);
    let far: Vec<Vec3> = points.iter().filter(|p| p.x > mid + 2.0 * cell).take(200).copied().collect();
    let missed = far.iter().filter(|&&q| grid_answer(&bad, q, cell) != grid_answer(&g, q, cell)).count();
    assert!(missed > 0, "points outside the given bounds were all still found: the control proves nothing");
}

/// The hinted slot query reports what the plain one reports, and has named, before each point
/// it reports, the first slot of that point's bucket (the prefetch hint is not silently lost).
#[test]
fn hinted_slot_queries_name_each_bucket_before_its_points() {
    let mut s = Sampler::new(29, 0, 0, 0);
    let points = clustered(80_000, &mut s);
    let cell = 0.004;
    let mut g = HashGrid::new();
    g.build(&points, cell);
    let mut reported = 0;
    for q in queries(&points, 300, &mut s) {
        for r in [0.5 * cell, 2.0 * cell] {
            let mut plain = Vec::new();
            g.for_each_slot_within(q, r, |slot, d2| plain.push((slot, d2.to_bits())));
            let (mut hinted, mut starts) = (Vec::new(), Vec::new());
            let starts_cell = std::cell::RefCell::new(&mut starts);
            g.for_each_slot_within_hinted(
                q,
                r,
                |first| starts_cell.borrow_mut().push(first as u32),
                |slot, d2| {
                    let named = starts_cell.borrow().iter().any(|&f| f <= slot);
                    assert!(named, "slot {slot} reported before any bucket hint at or below it");
                    hinted.push((slot, d2.to_bits()));
                },
            );
            assert_eq!(plain, hinted);
            reported += plain.len();
        }
    }
    assert!(reported > 0, "the queries found nothing");
}

/// A rebuild over other, fewer points answers for those points only: nothing of the previous
/// build's arrays (which the rebuild does not clear) is reported. The queries sit on the old
/// points, so a stale slot would be found.
#[test]
fn a_rebuild_over_fewer_points_forgets_the_old_ones() {
    let mut s = Sampler::new(31, 0, 0, 0);
    let old: Vec<Vec3> = (0..150_000).map(|_| rand3(&mut s)).collect();
    let new: Vec<Vec3> = clustered(70_000, &mut s);
    let cell = 0.01;
    let mut g = HashGrid::new();
    g.build(&old, cell);
    g.build(&new, cell);
    let mut qs: Vec<Vec3> = old.iter().step_by(997).copied().collect();
    qs.extend(queries(&new, 100, &mut s));
    let found = check_against_brute_force("rebuilt", &g, &new, &qs, &[0.5 * cell, cell]);
    assert!(found > 0, "the queries found nothing");
    // Control: the old points are still there for a grid built over them.
    let mut o = HashGrid::new();
    o.build(&old, cell);
    assert!(qs[..10].iter().all(|&q| !grid_answer(&o, q, 0.5 * cell).is_empty()));
}
