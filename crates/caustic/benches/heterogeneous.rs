//! Heterogeneous media: cost of delta tracking (free-flight sampling) and ratio tracking
//! (transmittance) per unit optical depth, and the memory of the grid and majorant grid.
//!
//! Media: a 64³ grid of constant density (the DDA and lookups are those of any grid; the
//! majorant is tight, so every tentative collision is "useful") at optical depths τ = 1, 4,
//! 16, 64 along the ray, and the procedural cloud of `scenes/reference/volumes/cloud.vol`
//! (32 × 24 × 32, `bench/make_vol_cloud.py`) at scale 10 and 40 on random rays through its
//! box. For each: mean optical depth τ = ∫σ_t (midpoint quadrature, 4096 steps), mean
//! majorant depth ∫μ̄ (the expected number of tentative collisions of ratio tracking), and
//! the best of 5 rounds of ns per call; "ns/τ" is the cost per unit optical depth. One
//! thread.
//!
//! `cargo bench -p caustic --bench heterogeneous`

use caustic::math::{Color, Sampler, Transform};
use caustic::medium::heterogeneous::Heterogeneous;
use caustic::medium::volume::{FilterType, Volume, VolumeGrid, WrapMode};
use glam::Vec3;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

const RAYS: usize = 4096;

fn medium(grid: VolumeGrid, scale: f32) -> Heterogeneous {
    let st = Volume::grid(grid, FilterType::Trilinear, WrapMode::Clamp, &Transform::IDENTITY, false, None).unwrap();
    Heterogeneous::new(Arc::new(st), Arc::new(Volume::constant(Color::splat(0.9), &Transform::IDENTITY)), scale)
}

/// Rays entering the unit cube through one face, leaving through the other side.
fn rays(straight: bool) -> Vec<(Vec3, Vec3, f32)> {
    let mut s = Sampler::new(1, 0, 0, 0);
    (0..RAYS)
        .map(|_| {
            if straight {
                (Vec3::new(0.0, s.next_1d(), s.next_1d()), Vec3::X, 1.0)
            } else {
                let a = Vec3::new(-0.01, 0.15 + 0.7 * s.next_1d(), 0.15 + 0.7 * s.next_1d());
                let b = Vec3::new(1.01, 0.15 + 0.7 * s.next_1d(), 0.15 + 0.7 * s.next_1d());
                let d = (b - a).normalize();
                (a, d, (b - a).length())
            }
        })
        .collect()
}

fn depth(m: &Heterogeneous, o: Vec3, d: Vec3, tmax: f32) -> f64 {
    let n = 4096;
    let h = tmax / n as f32;
    (0..n).map(|i| m.sigma_t(o + d * ((i as f32 + 0.5) * h)).average() as f64 * h as f64).sum()
}

fn best_ns(mut f: impl FnMut() -> f32) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        black_box(f());
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / RAYS as f64);
    }
    best
}

fn run(name: &str, m: &Heterogeneous, rays: &[(Vec3, Vec3, f32)]) {
    let tau = rays.iter().map(|&(o, d, t)| depth(m, o, d, t)).sum::<f64>() / rays.len() as f64;
    // ∫μ̄ along each ray: the expected number of ratio-tracking steps.
    let mut s = Sampler::new(2, 0, 0, 0);
    let steps = 64;
    let maj: f64 = rays
        .iter()
        .map(|&(o, d, t)| {
            let h = t / steps as f32;
            (0..steps)
                .map(|i| {
                    let p = o + d * ((i as f32 + 0.5) * h);
                    m.majorant_grid().at(p) as f64 * h as f64
                })
                .sum::<f64>()
        })
        .sum::<f64>()
        / rays.len() as f64;
    let ratio = best_ns(|| rays.iter().map(|&(o, d, t)| m.transmittance(o, d, t, &mut s).r).sum());
    let delta = best_ns(|| rays.iter().map(|&(o, d, t)| m.sample_interaction(o, d, t, &mut s).t).sum());
    println!(
        "{name:<22} τ {tau:>6.2}  ∫μ̄ {maj:>6.2}  ratio {ratio:>7.0} ns ({:>5.1} ns/τ)  delta {delta:>7.0} ns ({:>5.1} ns/τ)",
        ratio / tau,
        delta / tau
    );
}

fn main() {
    println!("heterogeneous media, {RAYS} rays per round, best of 5 rounds, 1 thread");
    let n = 64;
    let uniform = VolumeGrid {
        res: [n, n, n],
        channels: 1,
        bbox_min: Vec3::ZERO,
        bbox_max: Vec3::ONE,
        data: vec![1.0; (n * n * n) as usize],
    };
    for tau in [1.0, 4.0, 16.0, 64.0] {
        let m = medium(uniform.clone(), tau);
        run(&format!("uniform 64³ τ={tau}"), &m, &rays(true));
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/reference/volumes/cloud.vol");
    let cloud = VolumeGrid::read(&path).unwrap();
    for scale in [10.0, 40.0] {
        let m = medium(cloud.clone(), scale);
        run(&format!("cloud scale={scale}"), &m, &rays(false));
        if scale == 10.0 {
            let (grid, maj) = m.memory_bytes();
            let voxels = cloud.res.iter().product::<u32>() as usize * cloud.channels as usize;
            println!(
                "cloud memory: grid {grid} B for {voxels} voxel channels ({:.2} B each), majorant grid {maj} B ({:?} cells)",
                grid as f64 / voxels as f64,
                m.majorant_grid().resolution()
            );
        }
    }
}
