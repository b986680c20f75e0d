//! The progressive point estimate in media for `pppm` and `sppm` (issue 17, estimator 4;
//! `progressive::volume`): agreement with `volpath` in the mean as the radius shrinks, on a
//! fog box and on a volumetric caustic, and independent passes in media (batches of passes
//! add up to one render).

mod common;

use caustic::integrator::IntegratorSettings;
use caustic::math::Sampler;
use caustic::progressive::{ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings};
use glam::Vec2;
use rayon::prelude::*;

/// volpath's image mean (channel average) and its standard error.
fn volpath_mean(l: &common::Loaded, spp: u32) -> (f64, f64) {
    let integrator = caustic::job::registry::pixel_integrator(&l.scene, &l.job.integrator, 1).unwrap();
    assert!(matches!(l.job.integrator, IntegratorSettings::Path(_)));
    let (w, h) = (l.scene.camera.width, l.scene.camera.height);
    let (s1, s2): (f64, f64) = (0..w * h)
        .into_par_iter()
        .map(|px| {
            let (mut a, mut b) = (0.0f64, 0.0f64);
            for s in 0..spp {
                let mut sampler = Sampler::new(0x5eed, 1, px, s);
                let pos = Vec2::new((px % w) as f32, (px / w) as f32) + sampler.next_2d();
                let ray = l.scene.camera.generate_ray(pos, Vec2::splat(0.5));
                let v = integrator.li(&l.scene, &ray, &mut sampler).average() as f64;
                a += v;
                b += v * v;
            }
            (a, b)
        })
        .reduce(|| (0.0, 0.0), |x, y| (x.0 + y.0, x.1 + y.1));
    let n = (w * h * spp) as f64;
    let mean = s1 / n;
    (mean, ((s2 / n - mean * mean).max(0.0) / (n - 1.0)).sqrt())
}

fn settings(method: ProgressiveMethod, radius: f32, alpha: f32) -> ProgressiveSettings {
    ProgressiveSettings {
        photons_per_pass: 10_000,
        initial_radius: radius,
        alpha,
        eye_samples: 4,
        ..ProgressiveSettings::new(method)
    }
}

/// The image mean after `passes` passes and its standard error from the passes' own spread
/// (the passes are independent estimates).
fn progressive_mean(l: &common::Loaded, settings: ProgressiveSettings, passes: u32, seed: u64) -> (f64, f64) {
    let mut r = ProgressiveRenderer::new(&l.scene, settings, seed);
    let (mut prev, mut s1, mut s2) = (0.0f64, 0.0f64, 0.0f64);
    for i in 1..=passes {
        r.run_pass(None).unwrap();
        let img = r.image();
        assert!(img.iter().all(|c| c.is_valid()));
        let total = common::mean(&img).average() as f64 * i as f64;
        let pass_mean = total - prev;
        prev = total;
        s1 += pass_mean;
        s2 += pass_mean * pass_mean;
    }
    let n = passes as f64;
    let mean = s1 / n;
    (mean, ((s2 / n - mean * mean).max(0.0) / (n - 1.0)).sqrt())
}

/// pppm at a fixed radius per series (α = 1) against volpath: the error falls as r halves
/// (the bias is the kernel reaching out of the fog at its boundary, first order in r), and
/// ends within 2 % + 3 standard errors; sppm at the smallest radius agrees too.
fn converges(glass: bool, what: &str) {
    let l = common::fog_floor(8, glass);
    let (reference, se_ref) = volpath_mean(&l, 4096);
    let radii = [0.4f32, 0.2, 0.1];
    let mut errs = Vec::new();
    let mut se_rel = 0.0;
    for &r in &radii {
        let started = std::time::Instant::now();
        let (m, se) = progressive_mean(&l, settings(ProgressiveMethod::Pppm, r, 1.0), 12, 3);
        let rel = (m - reference) / reference;
        se_rel = (se * se + se_ref * se_ref).sqrt() / reference;
        eprintln!(
            "{what}: pppm r = {r}: {m:.5} ± {se:.5} vs volpath {reference:.5} ± {se_ref:.5}: {:+.2} % ({:.1} s)",
            100.0 * rel,
            started.elapsed().as_secs_f64()
        );
        errs.push(rel);
    }
    let (first, last) = (errs[0].abs(), errs.last().unwrap().abs());
    let slope = (first.max(1e-9) / last.max(1e-9)).log2() / (radii.len() - 1) as f64;
    eprintln!("{what}: errors {errs:?}, slope {slope:.2} per halving of r, se {se_rel:.4}");
    assert!(last < 0.02 + 3.0 * se_rel, "{what}: final error {last} ({errs:?})");
    assert!(slope >= 0.5 || first < 3.0 * se_rel, "{what}: slope {slope:.2} ({errs:?})");
    // sppm: Hachisuka's statistics on the floor, the same volume estimate.
    let (m, se) = progressive_mean(&l, settings(ProgressiveMethod::Sppm, 0.1, 0.9), 8, 4);
    let rel = (m - reference) / reference;
    eprintln!("{what}: sppm r₁ = 0.1: {m:.5} ± {se:.5}: {:+.2} %", 100.0 * rel);
    let se = (se * se + se_ref * se_ref).sqrt() / reference;
    assert!(rel.abs() < 0.03 + 3.0 * se, "{what}: sppm error {rel}");
}

#[test]
fn pppm_and_sppm_agree_with_volpath_in_fog() {
    converges(false, "fog box");
}

#[test]
fn pppm_and_sppm_agree_with_volpath_in_a_volumetric_caustic() {
    converges(true, "volumetric caustic");
}

/// Passes in media stay independent: passes 0–1 and 2–3 rendered apart (`pppm_starting_at`)
/// sum to the render of passes 0–3, and a render is the same for any thread count.
#[test]
fn pppm_passes_in_media_are_independent() {
    let l = common::fog_floor(8, true);
    let s = settings(ProgressiveMethod::Pppm, 0.2, 2.0 / 3.0);
    let mut whole = ProgressiveRenderer::new(&l.scene, s.clone(), 9);
    for _ in 0..4 {
        whole.run_pass(None).unwrap();
    }
    let mut sum = vec![[0.0f64; 3]; whole.state().ld.len()];
    for first in [0u32, 2] {
        let mut part = ProgressiveRenderer::pppm_starting_at(&l.scene, s.clone(), 9, first).unwrap();
        for _ in 0..2 {
            part.run_pass(None).unwrap();
        }
        for (a, b) in sum.iter_mut().zip(&part.state().ld) {
            for c in 0..3 {
                a[c] += b[c];
            }
        }
    }
    for (a, b) in sum.iter().zip(&whole.state().ld) {
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-9 * b[c].abs().max(1e-6), "{a:?} vs {b:?}");
        }
    }
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| {
        let mut r = ProgressiveRenderer::new(&l.scene, s.clone(), 9);
        r.run_pass(None).unwrap();
        r.into_state()
    });
    let mut r = ProgressiveRenderer::new(&l.scene, s, 9);
    r.run_pass(None).unwrap();
    assert_eq!(one.ld, r.state().ld, "a pass in media depends on the thread count");
}
