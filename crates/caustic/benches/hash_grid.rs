//! Hash grid benches: build time and fixed-radius queries per second on 10⁶ photons, against the
//! photon kd-tree's fixed-radius query (`KdTree::for_each_within`) on the same points, in the
//! same groups.
//!
//! Two distributions: uniform in the unit cube (a volume) and uniform on the six faces of the
//! unit cube (a surface, like a real photon map); queries are fresh samples of the same
//! distribution, with radii that hold ~50 and ~100 photons on average. The grid is built with
//! cells of 2r (SmallVCM's choice: a query visits 2×2×2 cells), r (3×3×3 cells, fewer
//! candidates) and r/2. Every callback reads the photon it is given (its depth byte), as a
//! density estimate would: the kd-tree hands over the node it just tested; the grid either an
//! index into the photon array in its original order, or ("gathered") a slot into a copy of the
//! photons in the grid's order (`HashGrid::gather`, timed with the build). All queries run on
//! one thread; builds use the rayon pool and, in the printed comparison, one thread too.
//!
//! `cargo bench -p caustic --bench hash_grid -- --warm-up-time 1 --measurement-time 3`; the
//! interleaved best-of-rounds ratios printed first are the numbers to read on a loaded machine.

use caustic::math::Sampler;
use caustic::photon::{KdTree, Photon};
use caustic::spatial::HashGrid;
use caustic::Color;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use std::hint::black_box;
use std::time::Instant;

const PHOTONS: usize = 1_000_000;
const QUERIES: usize = 10_000;

#[derive(Clone, Copy)]
enum Layout {
    Cube,
    Faces,
}

impl Layout {
    fn name(self) -> &'static str {
        match self {
            Layout::Cube => "uniform_cube",
            Layout::Faces => "box_faces",
        }
    }

    fn sample(self, s: &mut Sampler) -> Vec3 {
        match self {
            Layout::Cube => Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()),
            Layout::Faces => {
                let face = s.next_u32() % 6;
                let (u, v) = (s.next_1d(), s.next_1d());
                let side = (face & 1) as f32;
                match face / 2 {
                    0 => Vec3::new(side, u, v),
                    1 => Vec3::new(u, side, v),
                    _ => Vec3::new(u, v, side),
                }
            }
        }
    }

    /// Radius holding `k` photons on average away from edges: k = n·(4/3)πr³ in the cube,
    /// k = (n/6)·πr² on the faces.
    fn radius(self, k: usize) -> f32 {
        let (k, n) = (k as f64, PHOTONS as f64);
        match self {
            Layout::Cube => (k * 3.0 / (4.0 * std::f64::consts::PI * n)).cbrt() as f32,
            Layout::Faces => (k * 6.0 / (std::f64::consts::PI * n)).sqrt() as f32,
        }
    }

    fn photons(self) -> Vec<Photon> {
        let mut s = Sampler::new(1, 0, 0, 0);
        (0..PHOTONS)
            .map(|_| {
                Photon::new(self.sample(&mut s), Vec3::new(0.3, 0.5, 0.8).normalize(), Vec3::Z, Color::splat(1e-6), 1)
            })
            .collect()
    }

    fn queries(self) -> Vec<Vec3> {
        let mut s = Sampler::new(2, 0, 0, 0);
        (0..QUERIES).map(|_| self.sample(&mut s)).collect()
    }
}

/// Sum over all queries of d² · (1 + depth): touches every photon found, and cannot be
/// optimised away.
fn run_grid(grid: &HashGrid, photons: &[Photon], queries: &[Vec3], r: f32) -> (f32, usize) {
    let (mut acc, mut count) = (0.0f32, 0usize);
    for &q in queries {
        grid.for_each_within(q, r, |i, d2| {
            acc += d2 * (1 + photons[i as usize].depth()) as f32;
            count += 1;
        });
    }
    (acc, count)
}

/// The same with the photons gathered into the grid's slot order.
fn run_grid_gathered(grid: &HashGrid, sorted: &[Photon], queries: &[Vec3], r: f32) -> (f32, usize) {
    let (mut acc, mut count) = (0.0f32, 0usize);
    for &q in queries {
        grid.for_each_slot_within(q, r, |slot, d2| {
            acc += d2 * (1 + sorted[slot as usize].depth()) as f32;
            count += 1;
        });
    }
    (acc, count)
}

fn run_tree(tree: &KdTree<Photon>, queries: &[Vec3], r: f32) -> (f32, usize) {
    let (mut acc, mut count) = (0.0f32, 0usize);
    // The tree accepts d² ≤ max; the largest float below r² gives the grid's d² < r².
    let max_dist2 = (r * r).next_down();
    for &q in queries {
        tree.for_each_within(q, max_dist2, |p, d2| {
            acc += d2 * (1 + p.depth()) as f32;
            count += 1;
        });
    }
    (acc, count)
}

fn seconds(f: impl FnOnce()) -> f64 {
    let t = Instant::now();
    f();
    t.elapsed().as_secs_f64()
}

/// A grid over `photons` with cells of `cell`, and the photons gathered into its slot order.
fn grid_and_sorted(photons: &[Photon], cell: f32) -> (HashGrid, Vec<Photon>) {
    let mut grid = HashGrid::new();
    grid.build_from(photons, |p| p.position, cell);
    let mut sorted = Vec::new();
    grid.gather(photons, &mut sorted);
    (grid, sorted)
}

/// Contenders run in alternation, best of 5 rounds each, so that load from other processes hits
/// all of them alike; prints build times, queries/s and the grid/tree ratios.
fn print_interleaved(layout: Layout) {
    let photons = layout.photons();
    let queries = layout.queries();
    let r50 = layout.radius(50);
    let mut grid = HashGrid::new();
    let mut sorted = Vec::new();
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("thread pool");
    // [pool, one thread]: grid build, gather, kd-tree build (with the copy of the photons it
    // consumes), the copy alone.
    let mut best = [[f64::INFINITY; 4]; 2];
    for _ in 0..3 {
        for (t, one) in [false, true].into_iter().enumerate() {
            let run = |f: &mut (dyn FnMut() -> f64 + Send)| if one { one_thread.install(f) } else { f() };
            best[t][0] = best[t][0].min(run(&mut || seconds(|| grid.build_from(&photons, |p| p.position, 2.0 * r50))));
            best[t][1] = best[t][1].min(run(&mut || seconds(|| grid.gather(&photons, &mut sorted))));
            best[t][2] = best[t][2].min(run(&mut || seconds(|| drop(black_box(KdTree::build(photons.clone()))))));
            best[t][3] = best[t][3].min(seconds(|| drop(black_box(photons.clone()))));
        }
    }
    for (t, name) in ["rayon pool", "1 thread"].into_iter().enumerate() {
        let [g, gather, tree, copy] = best[t].map(|s| s * 1e3);
        println!(
            "{} build ({name}): hash grid {g:.1} ms (+ gather {gather:.1} ms), kd-tree {:.1} ms (+ photon copy {copy:.1} ms); \
             grid/tree time {:.2} ({:.2} with the gather)",
            layout.name(),
            tree - copy,
            g / (tree - copy),
            (g + gather) / (tree - copy)
        );
    }
    let tree = KdTree::build(photons.clone());
    for k in [50usize, 100] {
        let r = layout.radius(k);
        let (g2, s2) = grid_and_sorted(&photons, 2.0 * r);
        let (g1, s1) = grid_and_sorted(&photons, r);
        let (gh, sh) = grid_and_sorted(&photons, 0.5 * r);
        let (_, found) = run_tree(&tree, &queries, r);
        for (g, s) in [(&g2, &s2), (&g1, &s1), (&gh, &sh)] {
            assert_eq!(run_grid(g, &photons, &queries, r).1, found, "grid and tree disagree");
            assert_eq!(run_grid_gathered(g, s, &queries, r).1, found, "grid and tree disagree");
        }
        let contenders: [(&str, &dyn Fn()); 5] = [
            ("kd-tree", &|| {
                black_box(run_tree(&tree, &queries, r));
            }),
            ("grid 2r, original order", &|| {
                black_box(run_grid(&g2, &photons, &queries, r));
            }),
            ("grid 2r, gathered", &|| {
                black_box(run_grid_gathered(&g2, &s2, &queries, r));
            }),
            ("grid r, gathered", &|| {
                black_box(run_grid_gathered(&g1, &s1, &queries, r));
            }),
            ("grid r/2, gathered", &|| {
                black_box(run_grid_gathered(&gh, &sh, &queries, r));
            }),
        ];
        let mut t = [f64::INFINITY; 5];
        for _ in 0..5 {
            for (i, (_, f)) in contenders.iter().enumerate() {
                t[i] = t[i].min(seconds(f));
            }
        }
        println!(
            "{} k≈{k} (r = {r:.5}, {:.1} found/query), K queries/s (ratio to the kd-tree):",
            layout.name(),
            found as f64 / QUERIES as f64
        );
        for (i, (name, _)) in contenders.iter().enumerate() {
            println!("  {name:26} {:7.1} ({:.2}x)", QUERIES as f64 / t[i] / 1e3, t[0] / t[i]);
        }
        let (occupied, mixed) = g2.bucket_stats();
        println!(
            "  cell 2r: {occupied} occupied buckets of {}, {mixed} mixed; grid memory {:.1} B/photon",
            g2.table_len(),
            g2.memory_bytes() as f64 / PHOTONS as f64
        );
    }
}

fn build(c: &mut Criterion) {
    for layout in [Layout::Cube, Layout::Faces] {
        print_interleaved(layout);
        let photons = layout.photons();
        let cell = 2.0 * layout.radius(50);
        let mut g = c.benchmark_group(format!("hash_grid_build_1M/{}", layout.name()));
        g.sample_size(10).throughput(Throughput::Elements(PHOTONS as u64));
        let mut grid = HashGrid::new();
        g.bench_function("hash_grid_rebuild", |b| b.iter(|| grid.build_from(&photons, |p| p.position, cell)));
        g.bench_function("kdtree", |b| b.iter_batched(|| photons.clone(), KdTree::build, BatchSize::LargeInput));
        g.finish();
    }
}

fn query(c: &mut Criterion) {
    for layout in [Layout::Cube, Layout::Faces] {
        let photons = layout.photons();
        let queries = layout.queries();
        let tree = KdTree::build(photons.clone());
        let mut g = c.benchmark_group(format!("hash_grid_query_1M/{}", layout.name()));
        g.sample_size(10).throughput(Throughput::Elements(QUERIES as u64));
        for k in [50usize, 100] {
            let r = layout.radius(k);
            let (g2, s2) = grid_and_sorted(&photons, 2.0 * r);
            let (g1, s1) = grid_and_sorted(&photons, r);
            g.bench_function(BenchmarkId::new("kdtree", k), |b| b.iter(|| run_tree(&tree, &queries, r)));
            g.bench_function(BenchmarkId::new("hash_grid_cell_2r", k), |b| {
                b.iter(|| run_grid(&g2, &photons, &queries, r))
            });
            g.bench_function(BenchmarkId::new("hash_grid_cell_2r_gathered", k), |b| {
                b.iter(|| run_grid_gathered(&g2, &s2, &queries, r))
            });
            g.bench_function(BenchmarkId::new("hash_grid_cell_r_gathered", k), |b| {
                b.iter(|| run_grid_gathered(&g1, &s1, &queries, r))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, build, query);
criterion_main!(benches);
