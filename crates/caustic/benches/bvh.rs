//! BVH benchmarks on the bumpy sphere r = 1 + 0.05·sin(17θ)·cos(13φ) (the mesh of
//! `bench/gen_bumpy_sphere.py`, built here in Rust).
//!
//! * `bvh_build/{10k,100k,1M}`: `Accel::build` (parallel on the rayon pool), triangles/s.
//! * `bvh_intersect/{incoherent,coherent}`: closest hits on the 1 M-triangle mesh, one thread,
//!   rays/s. Incoherent: origins uniform in [-1.5, 1.5]³, uniform directions; coherent: a
//!   pinhole at (0, 0, 4) looking down −z, 40° field of view, rays in scanline order.
//! * `bvh_occluded/incoherent`: the same incoherent rays as shadow rays.
//!
//! `cargo bench -p caustic --bench bvh` (about two minutes).

use caustic::accel::Accel;
use caustic::geometry::Ray;
use caustic::math::{Sampler, Transform};
use caustic::shape::{Geometry, Shape, TriangleMesh};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::Vec3;
use std::f32::consts::PI;
use std::hint::black_box;
use std::time::Duration;

/// The bumpy sphere on an `n_theta` × `n_phi` grid: single-vertex poles joined to the first
/// and last rings by fans, 2·n_phi·(n_theta − 1) triangles (998 000 for 500 × 1000).
fn bumpy_sphere(n_theta: u32, n_phi: u32) -> Shape {
    let mut positions = vec![Vec3::Z];
    for i in 1..n_theta {
        let theta = PI * i as f32 / n_theta as f32;
        for j in 0..n_phi {
            let phi = 2.0 * PI * j as f32 / n_phi as f32;
            let r = 1.0 + 0.05 * (17.0 * theta).sin() * (13.0 * phi).cos();
            positions.push(r * Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()));
        }
    }
    positions.push(Vec3::new(0.0, 0.0, -(1.0 + 0.05 * (17.0 * PI).sin())));
    let south = positions.len() as u32 - 1;
    let vid = |i: u32, j: u32| 1 + i * n_phi + j % n_phi;
    let mut indices = Vec::with_capacity(2 * (n_phi * (n_theta - 1)) as usize);
    for j in 0..n_phi {
        indices.push([0, vid(0, j), vid(0, j + 1)]);
        indices.push([vid(n_theta - 2, j), south, vid(n_theta - 2, j + 1)]);
    }
    for i in 0..n_theta - 2 {
        for j in 0..n_phi {
            indices.push([vid(i, j), vid(i + 1, j), vid(i, j + 1)]);
            indices.push([vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)]);
        }
    }
    let mesh = TriangleMesh::new(positions, vec![], vec![], indices, &Transform::IDENTITY, true, false)
        .expect("the bumpy sphere is a valid mesh")
        .mesh;
    Shape::new(Geometry::Mesh(mesh), 0, "bumpy_sphere")
}

fn incoherent_rays(n: usize) -> Vec<Ray> {
    let mut rng = Sampler::new(1, 0, 0, 0);
    (0..n)
        .map(|_| {
            let o = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 3.0 - 1.5;
            let z = 1.0 - 2.0 * rng.next_1d();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = 2.0 * PI * rng.next_1d();
            Ray::new(o, Vec3::new(r * phi.cos(), r * phi.sin(), z))
        })
        .collect()
}

fn coherent_rays(side: usize) -> Vec<Ray> {
    let tan = (20.0f32).to_radians().tan();
    let s = |k: usize| (2.0 * (k as f32 + 0.5) / side as f32 - 1.0) * tan;
    (0..side * side)
        .map(|k| Ray::new(Vec3::new(0.0, 0.0, 4.0), Vec3::new(s(k % side), -s(k / side), -1.0).normalize()))
        .collect()
}

fn bench_build(c: &mut Criterion) {
    let mut group = c.benchmark_group("bvh_build");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    for (label, n_theta) in [("10k", 50), ("100k", 158), ("1M", 500)] {
        let shapes = vec![bumpy_sphere(n_theta, 2 * n_theta)];
        group.throughput(Throughput::Elements(shapes[0].primitive_count() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(label), &shapes, |b, shapes| {
            b.iter(|| black_box(Accel::build(shapes)))
        });
    }
    group.finish();
}

fn bench_intersect(c: &mut Criterion) {
    let shapes = vec![bumpy_sphere(500, 1000)];
    let accel = Accel::build(&shapes);
    // The coherent set has the density of `bench/embree_compare.py`'s (1414² rays): how much
    // neighbouring rays share in cache depends on it.
    let sets = [("incoherent", incoherent_rays(1_000_000)), ("coherent", coherent_rays(1414))];
    let mut group = c.benchmark_group("bvh_intersect");
    group.sample_size(10).measurement_time(Duration::from_secs(6));
    for (label, rays) in &sets {
        group.throughput(Throughput::Elements(rays.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(label), rays, |b, rays| {
            b.iter(|| rays.iter().filter(|r| accel.intersect(&shapes, r).is_some()).count())
        });
    }
    group.finish();
    let mut group = c.benchmark_group("bvh_occluded");
    group.sample_size(10).measurement_time(Duration::from_secs(6));
    let rays = &sets[0].1;
    group.throughput(Throughput::Elements(rays.len() as u64));
    group.bench_function("incoherent", |b| b.iter(|| rays.iter().filter(|r| accel.occluded(&shapes, r)).count()));
    group.finish();
}

criterion_group!(benches, bench_build, bench_intersect);
criterion_main!(benches);
