//! Photon map benches: kd-tree build time and k-nearest-neighbour queries per second on 10⁶
//! photons, ours against the `kiddo` crate (5.x) in the same groups, plus memory per photon.
//!
//! Photons and queries are uniform on the six faces of the unit cube (a surface distribution,
//! like a real photon map); queries are fresh samples of the same distribution. All queries
//! run on one thread. `cargo bench -p caustic --bench photon_map`; the memory comparison is
//! printed first.

use caustic::math::Sampler;
use caustic::photon::{KdTree, KnnHeap, Photon};
use caustic::Color;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::num::NonZero;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// Counts live heap bytes, to measure what each tree really holds.
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LIVE.fetch_add(l.size(), Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LIVE.fetch_add(new, Ordering::Relaxed);
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { System.realloc(p, l, new) }
    }
}
#[global_allocator]
static ALLOC: Counting = Counting;

const PHOTONS: usize = 1_000_000;
const QUERIES: usize = 10_000;

fn on_cube(s: &mut Sampler) -> Vec3 {
    let face = s.next_u32() % 6;
    let (u, v) = (s.next_1d(), s.next_1d());
    let side = (face & 1) as f32;
    match face / 2 {
        0 => Vec3::new(side, u, v),
        1 => Vec3::new(u, side, v),
        _ => Vec3::new(u, v, side),
    }
}

fn photons(n: usize) -> Vec<Photon> {
    let mut s = Sampler::new(1, 0, 0, 0);
    (0..n)
        .map(|_| {
            let p = on_cube(&mut s);
            Photon::new(p, Vec3::new(0.3, 0.5, 0.8).normalize(), Vec3::Z, Color::splat(1e-6), 1)
        })
        .collect()
}

fn queries() -> Vec<Vec3> {
    let mut s = Sampler::new(2, 0, 0, 0);
    (0..QUERIES).map(|_| on_cube(&mut s)).collect()
}

fn positions(photons: &[Photon]) -> Vec<[f32; 3]> {
    photons.iter().map(|p| p.position.to_array()).collect()
}

/// Live heap bytes added by `f`'s result.
fn bytes_of<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = LIVE.load(Ordering::Relaxed);
    let r = f();
    (r, LIVE.load(Ordering::Relaxed).saturating_sub(before))
}

fn print_memory(photons: &[Photon], points: &[[f32; 3]]) {
    let n = photons.len() as f64;
    let (ours, b_ours) = bytes_of(|| KdTree::build(photons.to_vec()));
    let (kd, b_kd) = bytes_of(|| kiddo::KdTree::<f32, 3>::from(&points.to_vec()));
    let (im, b_im) = bytes_of(|| ImmutableKdTree::<f32, 3>::new_from_slice(points));
    println!("bytes per photon, {} photons:", photons.len());
    println!(
        "  caustic KdTree<Photon>   {:6.2} B (the whole photon map: position, flux, wi, normal, axis)",
        b_ours as f64 / n
    );
    println!(
        "  kiddo KdTree<f32, 3>     {:6.2} B (position + u64 index only; flux etc. stored apart)",
        b_kd as f64 / n
    );
    println!(
        "  kiddo ImmutableKdTree    {:6.2} B (position + u64 index only; flux etc. stored apart)",
        b_im as f64 / n
    );
    black_box((ours.len(), kd.size(), im.size()));
}

fn build(c: &mut Criterion) {
    let photons = photons(PHOTONS);
    let points = positions(&photons);
    print_memory(&photons, &points);
    let mut g = c.benchmark_group("photon_map_build");
    g.sample_size(10).measurement_time(Duration::from_secs(5)).throughput(Throughput::Elements(PHOTONS as u64));
    g.bench_function(BenchmarkId::new("caustic", PHOTONS), |b| {
        b.iter_batched(|| photons.clone(), KdTree::build, BatchSize::LargeInput)
    });
    g.bench_function(BenchmarkId::new("kiddo_kdtree", PHOTONS), |b| b.iter(|| kiddo::KdTree::<f32, 3>::from(&points)));
    g.bench_function(BenchmarkId::new("kiddo_immutable", PHOTONS), |b| {
        b.iter(|| ImmutableKdTree::<f32, 3>::new_from_slice(&points))
    });
    g.finish();
}

/// Best-of-rounds time of each contender, run in alternation so that load from other processes
/// hits all of them alike; prints queries/s and our ratio to each kiddo tree.
fn print_interleaved_ratio(ours: &KdTree<Photon>, kd: &kiddo::KdTree<f32, 3>, im: &ImmutableKdTree<f32, 3>) {
    let queries = queries();
    let qa: Vec<[f32; 3]> = queries.iter().map(|q| q.to_array()).collect();
    for k in [50usize, 100] {
        let mut heap = KnnHeap::new(k);
        let kk = NonZero::new(k).expect("k > 0");
        let mut best = [f64::INFINITY; 3];
        for _ in 0..7 {
            let t = std::time::Instant::now();
            for &q in &queries {
                ours.k_nearest(q, f32::INFINITY, &mut heap);
                black_box(heap.search_radius2());
            }
            best[0] = best[0].min(t.elapsed().as_secs_f64());
            let t = std::time::Instant::now();
            for q in &qa {
                black_box(kd.nearest_n::<SquaredEuclidean>(q, k));
            }
            best[1] = best[1].min(t.elapsed().as_secs_f64());
            let t = std::time::Instant::now();
            for q in &qa {
                black_box(im.nearest_n::<SquaredEuclidean>(q, kk));
            }
            best[2] = best[2].min(t.elapsed().as_secs_f64());
        }
        let qps = best.map(|t| QUERIES as f64 / t / 1e3);
        println!(
            "k = {k}: caustic {:.1} K queries/s, kiddo KdTree {:.1} K/s ({:.2}x), kiddo ImmutableKdTree {:.1} K/s ({:.2}x)",
            qps[0], qps[1], qps[0] / qps[1], qps[2], qps[0] / qps[2]
        );
    }
}

fn knn(c: &mut Criterion) {
    let photons = photons(PHOTONS);
    let points = positions(&photons);
    let ours = KdTree::build(photons);
    let kd = kiddo::KdTree::<f32, 3>::from(&points);
    let im = ImmutableKdTree::<f32, 3>::new_from_slice(&points);
    print_interleaved_ratio(&ours, &kd, &im);
    let queries = queries();
    let qa: Vec<[f32; 3]> = queries.iter().map(|q| q.to_array()).collect();
    let mut g = c.benchmark_group("photon_map_knn_1M");
    g.sample_size(10).measurement_time(Duration::from_secs(5)).throughput(Throughput::Elements(QUERIES as u64));
    for k in [50usize, 100] {
        let mut heap = KnnHeap::new(k);
        g.bench_function(BenchmarkId::new("caustic", k), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for &q in &queries {
                    ours.k_nearest(q, f32::INFINITY, &mut heap);
                    acc += heap.search_radius2();
                }
                acc
            })
        });
        g.bench_function(BenchmarkId::new("kiddo_kdtree", k), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for q in &qa {
                    acc += kd.nearest_n::<SquaredEuclidean>(q, k).last().map_or(0.0, |n| n.distance);
                }
                acc
            })
        });
        let kk = NonZero::new(k).expect("k > 0");
        g.bench_function(BenchmarkId::new("kiddo_immutable", k), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for q in &qa {
                    acc += im.nearest_n::<SquaredEuclidean>(q, kk).last().map_or(0.0, |n| n.distance);
                }
                acc
            })
        });
    }
    g.finish();
}

criterion_group!(benches, build, knn);
criterion_main!(benches);
