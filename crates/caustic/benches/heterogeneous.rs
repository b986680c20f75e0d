//! Heterogeneous media: cost of delta tracking (free-flight sampling) and ratio tracking
//! (transmittance) per unit optical depth, and the memory of the grid and majorant grid.
//!
//! Media: a 64³ grid of constant density with a majorant twice the density (so ratio
//! tracking takes ∫μ̄ = 2τ steps on average instead of stopping at a zero factor) at optical
//! depths τ = 1, 4, 16, 64 along the ray, and the procedural cloud of `scenes/reference/volumes/cloud.vol`
//! (32 × 24 × 32, `bench/make_vol_cloud.py`) at scale 10 and 40 on random rays through its
//! box. For each: mean optical depth τ = ∫σ_t (midpoint quadrature, 1024 steps), mean
//! majorant depth ∫μ̄ (the expected number of tentative collisions of ratio tracking), and
//! the best of 5 rounds of ns per call (on-CPU time of the thread, `/proc/thread-self/schedstat`,
//! so that other processes on a loaded machine do not count); "ns/τ" is the cost per unit optical depth. One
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
    let n = 1024;
    let h = tmax / n as f32;
    (0..n).map(|i| m.sigma_t(o + d * ((i as f32 + 0.5) * h)).average() as f64 * h as f64).sum()
}

/// Time this thread spent on a CPU (Linux `schedstat`), so that a loaded machine does not
/// inflate the numbers; wall-clock time where the file is missing.
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn best_ns(mut f: impl FnMut() -> f32) -> f64 {
    // Rounds of at least 100 ms of CPU: schedstat advances at scheduler ticks.
    let t = Instant::now();
    black_box(f());
    let reps = (0.1 / t.elapsed().as_secs_f64().max(1e-6)).ceil() as usize;
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let (t, c) = (Instant::now(), cpu_ns());
        for _ in 0..reps {
            black_box(f());
        }
        let ns = match (c, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64,
            _ => t.elapsed().as_secs_f64() * 1e9,
        };
        best = best.min(ns / (reps * RAYS) as f64);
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
        "{name:<20} τ {tau:>6.2}  ∫μ̄ {maj:>6.2}  ratio {ratio:>6.0} ns ({:>5.1} ns/τ, {:>4.1} ns/step)  delta {delta:>5.0} ns ({:>5.1} ns/τ)",
        ratio / tau,
        ratio / maj,
        delta / tau
    );
}

fn main() {
    println!("heterogeneous media, {RAYS} rays per round, best of 5 rounds of on-CPU time, 1 thread");
    let n = 64;
    let uniform = VolumeGrid {
        res: [n, n, n],
        channels: 1,
        bbox_min: Vec3::ZERO,
        bbox_max: Vec3::ONE,
        data: vec![1.0; (n * n * n) as usize],
    };
    for tau in [1.0, 4.0, 16.0, 64.0] {
        // A majorant twice the density: with a tight one, ratio tracking's first factor
        // (1 − σ_t/μ̄) is 0 and both trackers stop at the first step whatever τ is.
        let m = medium(uniform.clone(), tau);
        let loose = m.majorant_grid().clone().scaled(2.0);
        let m = m.with_majorant(loose);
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
