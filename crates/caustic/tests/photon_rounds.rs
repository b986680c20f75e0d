//! The photon mapper under a time budget renders in rounds of independent photon maps and
//! irradiance caches (`caustic::estimator::RoundsEstimator`, issue 14 section 3): the noise
//! that one set of maps leaves in every sample (the cache's records, the precomputed
//! irradiance, the caustic map's estimates) then averages out over the rounds instead of
//! staying fixed. Checked by what it is for: two renders with different seeds disagree by
//! much less with rounds than in one round at the same budget (by about 1/R), with the same
//! image mean, and every round planned was rendered.

mod common;

use caustic::estimator::{round_seed, Estimator, PixelEstimator, RoundsEstimator};
use caustic::integrator::photon_map::{preprocess_budget, Preprocess};
use caustic::integrator::{Integrator, IntegratorSettings, PhotonMapSettings, PhotonMapper};
use caustic::math::{Color, SamplePattern};
use caustic::render::{run, RunOptions};
use common::{load, repo};
use std::time::{Duration, Instant};

const BUDGET: Duration = Duration::from_secs(3);

fn scene() -> (common::Loaded, PhotonMapSettings) {
    let mut l = load(&repo().join("scenes/cornell_glossy.xml"), &[("res", "32".into())]);
    l.scene.filter = caustic::film::Filter::Box;
    let s = PhotonMapSettings {
        global_photons: 10_000,
        caustic_photons: 10_000,
        irrcache_resolution: 6,
        ..Default::default()
    };
    l.job.integrator = IntegratorSettings::PhotonMap(s.clone());
    (l, s)
}

fn image(e: &dyn Estimator) -> Vec<Color> {
    let mut sums = e.sums();
    if let Some(p) = e.partial_sums() {
        caustic::render::add_sums(&mut sums, &p);
    }
    sums.iter().map(|s| Color::new(s[0] as f32, s[1] as f32, s[2] as f32) / s[3].max(1e-12) as f32).collect()
}

/// A budgeted render of `seed`: in rounds, or with one set of maps for every sample.
fn render(l: &common::Loaded, s: &PhotonMapSettings, seed: u64, rounds: bool) -> (Vec<Color>, u32, u32) {
    let start = Instant::now();
    let pre = Preprocess { time_limit: Some(preprocess_budget(BUDGET)), ..Default::default() };
    let mut e: Box<dyn Estimator> = if rounds {
        Box::new(RoundsEstimator::new(&l.scene, s.clone(), SamplePattern::INDEPENDENT, seed, seed, 0, &pre, BUDGET))
    } else {
        let pm = PhotonMapper::build_with(&l.scene, s.clone(), seed, &pre);
        Box::new(PixelEstimator::new(&l.scene, Box::new(Integrator::PhotonMap(Box::new(pm))), seed, 0))
    };
    let opts = RunOptions { time_limit: Some(BUDGET.saturating_sub(start.elapsed())), ..Default::default() };
    run(&mut e, &opts, &mut |_, _| {});
    let lines = e.report(false).join("; ");
    // "R of N rounds of photon maps; …"
    let (used, planned) = if rounds {
        let mut it = lines.split_whitespace();
        let used = it.next().and_then(|w| w.parse().ok()).unwrap_or(0);
        let planned = it.nth(1).and_then(|w| w.parse().ok()).unwrap_or(0);
        (used, planned)
    } else {
        (1, 1)
    };
    eprintln!("rounds {rounds}, seed {seed}: {} passes, {lines}", e.passes_done());
    (image(&*e), used, planned)
}

fn rel_mse(a: &[Color], b: &[Color]) -> f64 {
    let mut s = 0.0;
    for (x, y) in a.iter().zip(b) {
        for c in 0..3 {
            let (x, y) = (x[c] as f64, y[c] as f64);
            let r = 0.5 * (x + y);
            s += (x - y).powi(2) / (r * r + 1e-2);
        }
    }
    s / (3 * a.len()) as f64
}

fn mean(img: &[Color]) -> f64 {
    img.iter().map(|c| c.average() as f64).sum::<f64>() / img.len() as f64
}

#[test]
fn rounds_average_out_the_noise_of_the_maps() {
    let (l, s) = scene();
    let one = [render(&l, &s, 1, false), render(&l, &s, 2, false)];
    let many = [render(&l, &s, 1, true), render(&l, &s, 2, true)];
    for (_, used, planned) in &many {
        assert!(*planned >= 2, "a 3 s budget of 10 000-photon maps at 32² plans {planned} rounds");
        assert_eq!(used, planned, "every planned round renders");
    }
    let spread_one = rel_mse(&one[0].0, &one[1].0);
    let spread_many = rel_mse(&many[0].0, &many[1].0);
    let (m1, mr) = ((mean(&one[0].0) + mean(&one[1].0)) / 2.0, (mean(&many[0].0) + mean(&many[1].0)) / 2.0);
    eprintln!("seed-to-seed relative MSE: one round {spread_one:.3e}, rounds {spread_many:.3e}; means {m1:.5} {mr:.5}");
    // The maps' share of the spread falls as 1/R; the samples' share (about a fifth here) does
    // not (measured: 4 rounds, 0.33×).
    let planned = many[0].2.min(many[1].2) as f64;
    let limit = 1.0 / planned + 0.25;
    assert!(
        spread_many < limit * spread_one,
        "rounds {spread_many:.3e} against one round {spread_one:.3e} (limit {limit:.2}×)"
    );
    assert!((mr / m1 - 1.0).abs() < 0.02, "image means {mr} (rounds) and {m1} (one round)");
}

#[test]
fn round_seeds_differ() {
    let seeds: Vec<u64> = (0..16).map(|r| round_seed(7, r)).collect();
    assert_eq!(seeds[0], 7);
    for (i, a) in seeds.iter().enumerate() {
        assert!(seeds[i + 1..].iter().all(|b| b != a));
    }
}
