//! The render driver: the one loop over every estimator ([`crate::estimator::Estimator`]).
//! It renders batches of passes until a pass count, a time budget or a stop flag, reports
//! progress after every batch, and hands the estimate out (to be written, checkpointed) after
//! passes 1, 2, 4, 8, … and as an [`OutputSchedule`] asks, and always after the last batch.
//!
//! * **Budget** — counted from the call. Estimators that cut a batch at a deadline (the
//!   per-pixel ones, [`crate::estimator::Estimator::cuts_at_deadline`]) hold it to the tile:
//!   the first batch is one pass, later ones as many passes as fit in what is left by the
//!   costliest pass so far, and the deadline ends the last one after the tiles in flight,
//!   whose samples stay in the image as a partial batch (so a pass that costs a large share of
//!   the budget — ray marching in media — neither overruns it nor leaves it unused). The first
//!   pass of an empty image is never cut by the deadline (only by the stop flag): a budget
//!   shorter than one pass still gives every pixel a sample, and overruns by what is left of
//!   that pass. The others
//!   hold it by prediction: a batch starts only if the longest batch so far fits in what is
//!   left (the first batch always runs), with short batches under a budget
//!   ([`crate::estimator::Estimator::batch_size`]).
//! * **Stop flag** (Ctrl-C, a progress callback, a failed write) — read between batches and
//!   by the per-pixel estimators between tiles: the batch in flight is dropped or, where a
//!   pass cannot be cut (a photon pass), finished. Everything completed is kept.
//! * **Determinism** — pass `i`'s random numbers depend on (seed, i) only, so the image of N
//!   complete passes is the same whatever the budget, the batches or the machine (batch sizes
//!   depend on the job, or under a budget also on the clock; never on the thread count). A
//!   partial batch adds samples of the next pass in the tiles it finished.

use crate::estimator::{Estimator, PixelEstimator};
use crate::film::{ChannelFilm, Film};
use crate::integrator::Integrator;
use crate::scene::Scene;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

pub use crate::estimator::{samples_per_pass, TILE_SIZE};

/// Progress reported after every batch.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Passes (samples per pixel, iterations) done this run.
    pub spp_done: u32,
    pub spp_total: u32,
    pub elapsed: Duration,
}

pub struct RenderOptions<'a> {
    /// Passes to render (`u32::MAX` with a time limit or a stop flag: until those end).
    pub spp: u32,
    pub seed: u64,
    /// Index of the first sample (pass) to render: samples `first_sample..first_sample + spp`
    /// are drawn, so batches rendered apart with the same seed add up to one render
    /// ([`crate::passes`]). 0 for an ordinary render.
    pub first_sample: u32,
    /// Render no longer than this (see the module documentation: per-pixel estimators stop
    /// at it after the tiles in flight, the others start no batch that would end after it).
    pub time_limit: Option<Duration>,
    /// Set from another thread (e.g. Ctrl-C) to stop after the current tile or pass.
    pub stop: Option<&'a AtomicBool>,
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
}

impl<'a> RenderOptions<'a> {
    pub fn new(spp: u32, seed: u64) -> Self {
        RenderOptions { spp, seed, first_sample: 0, time_limit: None, stop: None, progress: None }
    }
}

#[derive(Debug)]
pub struct RenderResult {
    pub film: Film,
    /// Passes (samples per pixel, iterations) completed.
    pub spp_done: u32,
    pub elapsed: Duration,
    /// True when a stop request or the time budget ended the render early.
    pub interrupted: bool,
    /// Samples whose radiance was NaN, infinite or negative (replaced by black).
    pub invalid_samples: u64,
    /// The extra channels (AOVs of `moment`, `aov`), developed; empty for the others.
    pub channels: Vec<crate::film::Channel>,
}

impl RenderResult {
    pub fn samples_per_second(&self) -> f64 {
        let n = self.spp_done as f64 * self.film.width as f64 * self.film.height as f64;
        n / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// When to hand the current image out (write it, checkpoint it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OutputSchedule {
    /// Also after every this many passes (0: off).
    pub every_passes: u32,
    /// Also when this much time passed since the last output (None: off).
    pub every_time: Option<Duration>,
}

impl OutputSchedule {
    /// True after passes 1, 2, 4, 8, … and as `every_passes` / `every_time` ask.
    pub fn due(&self, pass: u32, since_last_output: Duration) -> bool {
        pass.is_power_of_two()
            || (self.every_passes > 0 && pass.is_multiple_of(self.every_passes))
            || self.every_time.is_some_and(|t| since_last_output >= t)
    }

    /// True when a batch that took the pass count from `start` to `end` crossed a pass the
    /// schedule asks for, or `every_time` has run out.
    fn due_in(&self, start: u32, end: u32, since_last_output: Duration) -> bool {
        self.every_time.is_some_and(|t| since_last_output >= t)
            || (start + 1..=end).any(|p| self.due(p, Duration::ZERO))
    }
}

/// How the driver runs an estimator.
#[derive(Clone, Copy, Default)]
pub struct RunOptions<'a> {
    /// Run until the estimator holds this many passes ([`Estimator::passes_done`], which for
    /// a resumed render counts the passes before it); None: until the budget or the stop flag.
    pub until: Option<u32>,
    /// This run's budget, counted from the call.
    pub time_limit: Option<Duration>,
    pub stop: Option<&'a AtomicBool>,
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    pub schedule: OutputSchedule,
    /// Cut batches so that they end at multiples of this many passes (0: off), e.g. for
    /// batches of passes whose sums a caller keeps apart (`--variance`).
    pub align: u32,
}

/// What a batch handed out: passes done (in all, as [`Estimator::passes_done`] counts),
/// whether the schedule asks for output now, and whether it is the run's last batch.
#[derive(Clone, Copy, Debug)]
pub struct Batch {
    pub passes: u32,
    pub passes_this_run: u32,
    pub output_due: bool,
    pub last: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct RunResult {
    pub passes_this_run: u32,
    pub elapsed: Duration,
    /// True when the budget or the stop flag ended the run (not the pass count).
    pub interrupted: bool,
}

/// Runs batches of passes; `on_batch(estimator, batch)` is called after every completed
/// batch, with `output_due` true where the schedule asks for output and for the last batch.
/// Setting the stop flag from `on_batch` (e.g. after a failed write) ends the run there.
pub fn run<E: Estimator + ?Sized>(e: &mut E, opts: &RunOptions, on_batch: &mut dyn FnMut(&E, &Batch)) -> RunResult {
    let start = Instant::now();
    let stopped = || opts.stop.is_some_and(|s| s.load(Ordering::SeqCst));
    let total = opts.until.unwrap_or(u32::MAX);
    let begin = e.passes_done();
    // Estimators that cut a batch at a deadline hold the budget to the tile; the others by
    // prediction from the longest batch so far.
    let cuts = e.cuts_at_deadline();
    let deadline = opts.time_limit.map(|limit| start + limit);
    let mut longest = Duration::ZERO;
    let mut per_pass = Duration::ZERO;
    let mut last_output = start;
    let mut interrupted = false;
    loop {
        let done = e.passes_done();
        if done >= total {
            break;
        }
        if stopped() {
            interrupted = true;
            break;
        }
        e.before_batch(opts.stop);
        let left = opts.time_limit.map(|limit| limit.saturating_sub(start.elapsed()));
        if let Some(left) = left {
            // The first pass of an empty image always runs whole (an image every pixel of
            // which has a sample, even where one pass costs more than the budget).
            let spent = if cuts { done > 0 && left.is_zero() } else { done > begin && longest > left };
            if spent {
                interrupted = true;
                break;
            }
        }
        let mut n = e.batch_size(total - begin, opts.time_limit.is_some()).clamp(1, total - done);
        if let (true, Some(left)) = (cuts, left) {
            // Batches that fit what is left by the cost of a pass so far (one pass to start
            // with): the deadline then cuts at most the last pass.
            n = if per_pass.is_zero() { 1 } else { n.min((left.as_secs_f64() / per_pass.as_secs_f64()) as u32).max(1) };
        }
        if opts.align > 0 {
            n = n.min(opts.align - done % opts.align);
        }
        let batch_start = Instant::now();
        let got =
            if cuts && done > 0 { e.render_batch_until(n, opts.stop, deadline) } else { e.render_batch(n, opts.stop) };
        if got == 0 {
            interrupted = true;
            break;
        }
        let took = batch_start.elapsed();
        longest = longest.max(took);
        per_pass = per_pass.max(took / got);
        let now = e.passes_done();
        if let Some(p) = opts.progress {
            p(Progress {
                spp_done: now - begin,
                spp_total: opts.until.map_or(u32::MAX, |u| u - begin),
                elapsed: start.elapsed(),
            });
        }
        let out_of_time = opts.time_limit.is_some_and(|limit| {
            let elapsed = start.elapsed();
            if cuts {
                elapsed >= limit
            } else {
                elapsed + longest > limit
            }
        });
        let last = now >= total || stopped() || out_of_time || got < n;
        let output_due = last || opts.schedule.due_in(done, now, last_output.elapsed());
        on_batch(e, &Batch { passes: now, passes_this_run: now - begin, output_due, last });
        if output_due {
            last_output = Instant::now();
        }
        if last {
            interrupted = now < total;
            break;
        }
    }
    RunResult { passes_this_run: e.passes_done() - begin, elapsed: start.elapsed(), interrupted }
}

/// Runs `e` as `opts` asks (passes `opts.spp`, budget, stop, progress) and returns its film.
pub fn render_estimator<E: Estimator + ?Sized>(scene: &Scene, e: &mut E, opts: &RenderOptions) -> RenderResult {
    let start = Instant::now();
    let run_opts = RunOptions {
        until: (opts.spp != u32::MAX).then_some(e.passes_done().saturating_add(opts.spp)),
        time_limit: opts.time_limit,
        stop: opts.stop,
        progress: opts.progress,
        ..Default::default()
    };
    let r = run(e, &run_opts, &mut |_, _| {});
    let mut film = Film::new(scene.camera.width, scene.camera.height, scene.filter);
    film.data = e.sums();
    if let Some(partial) = e.partial_sums() {
        add_sums(&mut film.data, &partial);
    }
    let names = e.channel_names();
    let channels = if names.is_empty() {
        Vec::new()
    } else {
        let (width, height) = (film.width, film.height);
        crate::film::develop_channels(&ChannelFilm { width, height, names, data: e.channel_sums() }, &film.data)
    };
    RenderResult {
        film,
        spp_done: r.passes_this_run,
        elapsed: start.elapsed(),
        interrupted: r.interrupted,
        invalid_samples: e.invalid_samples(),
        channels,
    }
}

/// Adds per-pixel sums (a partial batch onto the complete passes' sums).
pub fn add_sums(data: &mut [[f64; 4]], other: &[[f64; 4]]) {
    for (a, b) in data.iter_mut().zip(other) {
        for c in 0..4 {
            a[c] += b[c];
        }
    }
}

/// Renders `opts.spp` samples per pixel (or until the time budget / stop flag) with a
/// per-pixel integrator.
pub fn render(scene: &Scene, integrator: &Integrator, opts: &RenderOptions) -> RenderResult {
    let mut e = PixelEstimator::new(scene, integrator, opts.seed, opts.first_sample);
    render_estimator(scene, &mut e, opts)
}

/// Mitsuba 3's film alpha (`pixel_format` `rgba`, `luminance_alpha`, `xyza`;
/// [`crate::image_io::format`]): per pixel, the film-filtered fraction of camera rays that are
/// valid — that hit a surface, or every ray when the scene has an environment (`constant`,
/// `envmap`) and the integrator does not hide emitters (Mitsuba's `valid_ray`). Traced apart
/// from the render, `samples_per_pixel` rays per pixel (uniform positions in the pixel, lens
/// samples for the thin lens, keyed on (seed, pixel, sample)), splatted through the scene's
/// filter as the image is, so its expectation is the one Mitsuba's samples estimate.
pub fn coverage_alpha(scene: &Scene, samples_per_pixel: u32, seed: u64, hides_emitters: bool) -> Vec<f32> {
    use crate::light::Light;
    use crate::math::{Color, Sampler};
    use glam::Vec2;
    use rayon::prelude::*;
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let environment =
        !hides_emitters && scene.lights.iter().any(|l| matches!(l, Light::Constant(_) | Light::Envmap(_)));
    if environment {
        return vec![1.0; (w * h) as usize];
    }
    let n = samples_per_pixel.max(1);
    let rows: Vec<crate::film::Block> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut block = crate::film::Block::new(0, y, w, 1, scene.filter);
            for x in 0..w {
                for i in 0..n {
                    let mut s = Sampler::new(seed ^ 0xA1FA, 0, cam.pixel_key(x, y), i);
                    let pos = Vec2::new(x as f32, y as f32) + s.next_2d();
                    let ray = cam.generate_ray(pos, s.next_2d());
                    let valid = if scene.intersect(&ray).is_some() { 1.0 } else { 0.0 };
                    block.put(pos, Color::splat(valid));
                }
            }
            block
        })
        .collect();
    let mut film = Film::new(w, h, scene.filter);
    for b in &rows {
        film.merge(b);
    }
    film.image().iter().map(|c| c.r.clamp(0.0, 1.0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::ProgressiveEstimator;
    use crate::progressive::{ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings};
    use crate::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
    use crate::scene::xml::{load_str, LoadOptions};
    use crate::scene::Scene;
    use std::path::Path;

    fn tiny() -> (Scene, ProgressiveSettings) {
        let opts = LoadOptions { defaults: vec![("res".into(), "8".into())] };
        let scene = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, Path::new("."), &opts).unwrap().scene;
        let mut settings = ProgressiveSettings::new(ProgressiveMethod::Sppm);
        settings.photons_per_pass = 64;
        (scene, settings)
    }

    fn opts(until: Option<u32>, time_limit: Option<Duration>, stop: Option<&AtomicBool>) -> RunOptions<'_> {
        RunOptions { until, time_limit, stop, ..Default::default() }
    }

    #[test]
    fn run_counts_total_passes_and_hands_out_the_last_one() {
        let (scene, settings) = tiny();
        let mut r = ProgressiveEstimator::new(ProgressiveRenderer::new(&scene, settings, 3), 0);
        let mut seen = Vec::new();
        let res = run(&mut r, &opts(Some(5), None, None), &mut |_, b| seen.push((b.passes, b.output_due)));
        assert_eq!(seen, [(1, true), (2, true), (3, false), (4, true), (5, true)]);
        assert_eq!((res.passes_this_run, res.interrupted), (5, false));
        // `until` counts passes done before: a second run to 7 runs 2 more, to 5 none.
        seen.clear();
        let res = run(&mut r, &opts(Some(7), None, None), &mut |_, b| seen.push((b.passes, b.output_due)));
        assert_eq!(seen, [(6, false), (7, true)]);
        assert_eq!(res.passes_this_run, 2);
        let res = run(&mut r, &opts(Some(5), None, None), &mut |_, _| panic!("no pass expected"));
        assert_eq!((res.passes_this_run, res.interrupted), (0, false));
        assert_eq!(r.renderer.state().passes, 7);
    }

    #[test]
    fn budget_and_stop_flag_end_the_run_between_passes() {
        let (scene, settings) = tiny();
        let mut r = ProgressiveEstimator::new(ProgressiveRenderer::new(&scene, settings, 3), 0);
        // A spent budget still completes the pass in flight, and hands it out.
        let mut seen = Vec::new();
        let res = run(&mut r, &opts(None, Some(Duration::ZERO), None), &mut |_, b| seen.push((b.passes, b.output_due)));
        assert_eq!(seen, [(1, true)]);
        assert_eq!((res.passes_this_run, res.interrupted), (1, true));
        // A stop flag set before the run: no pass.
        let stop = AtomicBool::new(true);
        let res = run(&mut r, &opts(None, None, Some(&stop)), &mut |_, _| panic!("no pass expected"));
        assert_eq!((res.passes_this_run, res.interrupted), (0, true));
        // Set from on_pass (as after a failed write): the run ends after that pass.
        stop.store(false, Ordering::SeqCst);
        let res = run(&mut r, &opts(Some(100), None, Some(&stop)), &mut |_, b| {
            if b.passes == 3 {
                stop.store(true, Ordering::SeqCst);
            }
        });
        assert_eq!((res.passes_this_run, res.interrupted, r.renderer.state().passes), (2, true, 3));
    }

    #[test]
    fn output_is_due_after_powers_of_two() {
        let s = OutputSchedule::default();
        let due: Vec<u32> = (1..=70).filter(|&p| s.due(p, Duration::ZERO)).collect();
        assert_eq!(due, [1, 2, 4, 8, 16, 32, 64]);
    }

    /// A per-pixel batch of many passes hands the image out when it crosses a pass the
    /// schedule asks for.
    #[test]
    fn a_batch_that_crosses_a_due_pass_is_due() {
        let s = OutputSchedule { every_passes: 10, every_time: None };
        assert!(s.due_in(0, 64, Duration::ZERO));
        assert!(s.due_in(64, 70, Duration::ZERO));
        assert!(!s.due_in(70, 79, Duration::ZERO));
        assert!(s.due_in(79, 80, Duration::ZERO));
        assert!(!OutputSchedule::default().due_in(65, 127, Duration::ZERO));
        assert!(OutputSchedule::default().due_in(65, 128, Duration::ZERO));
    }

    #[test]
    fn output_is_due_every_k_passes_and_after_t_seconds() {
        let s = OutputSchedule { every_passes: 5, every_time: None };
        let due: Vec<u32> = (1..=20).filter(|&p| s.due(p, Duration::ZERO)).collect();
        assert_eq!(due, [1, 2, 4, 5, 8, 10, 15, 16, 20]);
        let t = OutputSchedule { every_passes: 0, every_time: Some(Duration::from_secs(30)) };
        assert!(!t.due(3, Duration::from_secs(29)));
        assert!(t.due(3, Duration::from_secs(30)));
        assert!(t.due(4, Duration::ZERO));
    }
}
