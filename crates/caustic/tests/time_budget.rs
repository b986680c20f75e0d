//! Time budgets of the per-pixel estimators (issue 14, section 3): a batch is cut at the
//! driver's deadline after the tiles in flight, and what the finished tiles drew stays in the
//! image as a partial batch — so a pass that costs a large share of the budget (ray marching
//! in media) neither overruns the budget nor leaves it unused — while checkpoints hold
//! complete passes only. The assertions are on what was rendered (tiles, sums, the encoded
//! buffer), not on the clock: the deadline is only moved until it falls inside the pass.
//! The wall-clock check of the whole process is
//! `photon_mapper_holds_its_time_budget_in_media` in crates/caustic-cli/tests/cli.rs.

mod common;

use caustic::estimator::{Estimator, PixelEstimator};
use caustic::integrator::photon_map::VolumeEstimate;
use caustic::integrator::{IntegratorSettings, PhotonMapSettings};
use caustic::passes::PassBuffer;
use common::{load, repo};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// The volumetric caustic scene at 64² with ray-marched volume photons: one pass costs
/// about a second on two cores, over 16 tiles; a box filter, so that a pixel's samples are
/// its own tile's.
fn marched_fog() -> common::Loaded {
    let mut l = load(&repo().join("scenes/fog_caustic.xml"), &[("res", "64".into())]);
    l.scene.filter = caustic::film::Filter::Box;
    l.job.integrator = IntegratorSettings::PhotonMap(PhotonMapSettings {
        global_photons: 20_000,
        caustic_photons: 20_000,
        volume_photons: 20_000,
        volume_estimate: VolumeEstimate::RayMarch,
        ..Default::default()
    });
    l
}

#[test]
fn a_cut_batch_keeps_its_finished_tiles_and_checkpoints_leave_them_out() {
    let l = marched_fog();
    let integrator = l.integrator();
    let (w, h) = (l.scene.camera.width, l.scene.camera.height);
    let mut whole = PixelEstimator::new(&l.scene, &integrator, 5, 0);
    assert!(whole.cuts_at_deadline());
    assert_eq!(whole.render_batch_until(1, None, None), 1);
    let full = whole.sums();

    // A deadline inside the pass: doubled from 20 ms until some tiles finish before it.
    let mut e = PixelEstimator::new(&l.scene, &integrator, 5, 0);
    let mut d = Duration::from_millis(20);
    let partial = loop {
        let got = e.render_batch_until(1, None, Some(Instant::now() + d));
        assert_eq!(got, 0, "the pass ended before a {d:?} deadline: make it costlier");
        if let Some(p) = e.partial_sums() {
            break p;
        }
        d *= 2;
        assert!(d < Duration::from_secs(30), "no tile finished in {d:?}");
    };
    assert_eq!(e.passes_done(), 0);
    assert!(e.sums().iter().all(|s| s[3] == 0.0), "a cut pass must not count as a pass");
    let covered = partial.iter().filter(|s| s[3] > 0.0).count();
    assert!(covered > 0 && covered < (w * h) as usize, "{covered} of {} pixels", w * h);
    // The finished tiles hold exactly what the whole pass drew there (box filter: a pixel's
    // samples are its own tile's), the others nothing.
    for (i, (p, f)) in partial.iter().zip(&full).enumerate() {
        assert!(p[3] == 0.0 || p == f, "pixel {i}: partial {p:?}, whole pass {f:?}");
    }

    // The image has them; the encoding (checkpoints, distributed batches) does not.
    let b = PassBuffer::of_estimator("photonmapper", 5, (w, h), 0, &e, 1.0);
    assert_eq!(b.passes(), 0);
    assert!(b.partial.is_some());
    let lit = b.image().iter().filter(|c| c.average() > 0.0).count();
    assert!(lit > 0, "the partial batch is missing from the image");
    let decoded = PassBuffer::from_bytes(&b.to_bytes()).unwrap();
    assert!(decoded.partial.is_none() && decoded.passes() == 0);
    assert!(decoded.image().iter().all(|c| c.average() == 0.0));

    // A merged buffer that holds the pass completely drops the partial one.
    let mut merged = PassBuffer::of_estimator("photonmapper", 5, (w, h), 0, &e, 1.0);
    merged.merge(&PassBuffer::of_estimator("photonmapper", 5, (w, h), 0, &whole, 1.0)).unwrap();
    assert!(merged.partial.is_none());
    assert_eq!(merged.data, full);

    // The next batch clears it and renders the pass whole.
    assert_eq!(e.render_batch_until(1, None, None), 1);
    assert!(e.partial_sums().is_none());
    assert_eq!(e.sums(), full);
}

/// A stop flag set before a batch cuts it before any tile: nothing partial, nothing counted.
#[test]
fn a_stop_before_the_batch_renders_nothing() {
    let l = marched_fog();
    let integrator = l.integrator();
    let mut e = PixelEstimator::new(&l.scene, &integrator, 5, 0);
    let stop = AtomicBool::new(true);
    assert_eq!(e.render_batch_until(1, Some(&stop), None), 0);
    assert!(e.partial_sums().is_none() && e.passes_done() == 0);
}

/// Under a budget shorter than one pass the driver renders the first pass whole (every pixel
/// gets a sample), then no further pass: before this change the first batch held
/// `batch_size` passes (four here, about four times the budget) and always ran to its end.
/// With a pass already rendered, the deadline cuts the next batch after the tiles in flight.
#[test]
fn the_driver_renders_one_pass_and_then_holds_the_budget() {
    let l = marched_fog();
    let integrator = l.integrator();
    let mut e = PixelEstimator::new(&l.scene, &integrator, 5, 0);
    let mut batches = 0;
    let opts = caustic::render::RunOptions { time_limit: Some(Duration::from_millis(100)), ..Default::default() };
    let r = caustic::render::run(&mut e, &opts, &mut |_, _| batches += 1);
    assert!(r.interrupted);
    assert_eq!((r.passes_this_run, batches), (1, 1), "under a 100 ms budget");
    // A second run: the first batch is one pass, cut by the deadline before it ends (whatever
    // tiles finished before it are kept).
    let r = caustic::render::run(&mut e, &opts, &mut |_, _| batches += 1);
    assert_eq!((r.passes_this_run, batches, e.passes_done()), (0, 1, 1));
    if let Some(p) = e.partial_sums() {
        assert!(p.iter().any(|s| s[3] == 0.0));
    }
}
