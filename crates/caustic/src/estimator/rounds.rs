//! `photonmapper` under a time budget: **rounds** of independent photon maps and irradiance
//! caches (issue 14, section 3). The photon maps and the cache are the same in every camera
//! sample of a render, so their noise — blotches of the cache's records, of the precomputed
//! irradiance and of the caustic map's k nearest photons — does not average out with samples:
//! on the glossy Cornell box at 256² and 128 spp it was 1.3e-4 of relative MSE, more than half
//! of the error, against 0.3e-4 of bias (two map seeds compared, bench/RESULTS.md). A render in
//! R rounds builds R sets of maps and caches from different seeds, each serving the samples of
//! its share of the budget, and the image is the mean of every sample as always; that noise
//! falls as 1/R, the bias stays. So the photon mapper converges with its budget like the
//! progressive family instead of stopping at the error of one preprocess.
//!
//! * R = ⌊[`PREPROCESS_SHARE`] · budget / P⌋ (at most [`MAX_ROUNDS`]), P the first round's
//!   preprocess time: the preprocesses together take about the share of the budget one
//!   preprocess was allowed before. A budget too short for two rounds renders in one, as before.
//! * Round r renders the samples of the r-th of R equal slices of the budget (counted from
//!   the start of the first preprocess); the next round's preprocess runs between two
//!   batches, outside the batches' timing ([`Estimator::before_batch`]), so the driver's
//!   prediction of a pass's cost is not thrown off.
//! * Round r's maps come from the seed [`round_seed`]`(seed, r)`; round 0 is the render of
//!   one round. Camera samples keep their pass indices, so rounds share no sample.
//! * The samples of a budgeted render already depended on the clock (how many passes fit);
//!   now which of them each set of maps serves does too. Renders by spp, checkpointed renders
//!   and `--variance` (whose batch means assume passes that share their maps) stay in one
//!   round and are unchanged.

use super::{Estimator, PixelEstimator};
use crate::integrator::photon_map::{Preprocess, WorkCounts, PREPROCESS_SHARE};
use crate::integrator::{Integrator, PhotonMapSettings, PhotonMapper};
use crate::math::SamplePattern;
use crate::scene::Scene;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The most rounds of a render.
pub const MAX_ROUNDS: u32 = 16;

/// The seed of round `round`'s photon maps and cache (round 0: `seed` itself).
pub fn round_seed(seed: u64, round: u32) -> u64 {
    seed.wrapping_add((round as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// The photon mapper rendering a time budget in rounds (module documentation).
pub struct RoundsEstimator<'a> {
    inner: PixelEstimator<'a, Box<Integrator>>,
    scene: &'a Scene,
    settings: PhotonMapSettings,
    seed: u64,
    start: Instant,
    budget: Duration,
    rounds: u32,
    round: u32,
    /// Work of the rounds before the current one.
    work: WorkCounts,
    warnings: Vec<String>,
}

impl<'a> RoundsEstimator<'a> {
    /// Builds round 0's maps (within `pre`'s preprocess limit) for a render of `budget` from
    /// now, and decides the number of rounds from how long that took.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scene: &'a Scene,
        settings: PhotonMapSettings,
        pattern: SamplePattern,
        map_seed: u64,
        seed: u64,
        first: u32,
        pre: &Preprocess,
        budget: Duration,
    ) -> RoundsEstimator<'a> {
        let start = Instant::now();
        let mapper = PhotonMapper::build_with(scene, settings.clone(), map_seed, pre);
        let took = start.elapsed().as_secs_f64().max(1e-3);
        let fit = (PREPROCESS_SHARE * budget.as_secs_f64() / took).floor();
        let rounds = if mapper.interrupted { 1 } else { (fit as u32).clamp(1, MAX_ROUNDS) };
        let warnings = mapper.warnings.clone();
        let inner = PixelEstimator::new(scene, Box::new(Integrator::PhotonMap(Box::new(mapper))), seed, first)
            .with_pattern(pattern);
        RoundsEstimator {
            inner,
            scene,
            settings,
            seed: map_seed,
            start,
            budget,
            rounds,
            round: 0,
            work: WorkCounts::default(),
            warnings,
        }
    }

    /// Rounds this render is planned in.
    pub fn rounds(&self) -> u32 {
        self.rounds
    }

    /// The round whose maps serve the samples now.
    pub fn round(&self) -> u32 {
        self.round
    }

    fn mapper(&self) -> &PhotonMapper {
        match &*self.inner.integrator {
            Integrator::PhotonMap(pm) => pm,
            _ => unreachable!("a rounds estimator holds a photon mapper"),
        }
    }
}

impl Estimator for RoundsEstimator<'_> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn independent_passes(&self) -> bool {
        // Which maps a pass used depends on the clock.
        false
    }

    fn batch_size(&self, total: u32, budgeted: bool) -> u32 {
        self.inner.batch_size(total, budgeted)
    }

    fn before_batch(&mut self, stop: Option<&AtomicBool>) {
        let next = self.round + 1;
        if next >= self.rounds || stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
            return;
        }
        let slice = self.budget / self.rounds;
        if self.start.elapsed() < slice * next {
            return;
        }
        // The next round's maps: at most half its slice of the budget (the first one took
        // about a quarter).
        let pre = Preprocess { stop, time_limit: Some(slice / 2), ..Default::default() };
        let mapper = PhotonMapper::build_with(self.scene, self.settings.clone(), round_seed(self.seed, next), &pre);
        self.mapper().flush_counters();
        let w = self.mapper().work();
        self.work.add(&w);
        *self.inner.integrator = Integrator::PhotonMap(Box::new(mapper));
        self.round = next;
    }

    fn render_batch(&mut self, count: u32, stop: Option<&AtomicBool>) -> u32 {
        self.inner.render_batch(count, stop)
    }

    fn cuts_at_deadline(&self) -> bool {
        true
    }

    fn render_batch_until(&mut self, count: u32, stop: Option<&AtomicBool>, deadline: Option<Instant>) -> u32 {
        self.inner.render_batch_until(count, stop, deadline)
    }

    fn partial_sums(&self) -> Option<Vec<[f64; 4]>> {
        self.inner.partial_sums()
    }

    fn first_pass(&self) -> u32 {
        self.inner.first_pass()
    }

    fn passes_done(&self) -> u32 {
        self.inner.passes_done()
    }

    fn sums(&self) -> Vec<[f64; 4]> {
        self.inner.sums()
    }

    fn invalid_samples(&self) -> u64 {
        self.inner.invalid_samples()
    }

    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    fn report(&self, before: bool) -> Vec<String> {
        let mut lines = self.inner.report(before);
        if before {
            if self.rounds > 1 {
                lines.push(format!(
                    "time budget: {} rounds of photon maps and irradiance cache, the first",
                    self.rounds
                ));
            }
            return lines;
        }
        let mut w = self.work;
        w.add(&self.mapper().work());
        let per = |n: u64| n as f64 / w.camera_samples.max(1) as f64;
        vec![format!(
            "{} of {} rounds of photon maps; per camera sample {:.2} light samples, {:.3} gather rays, {:.4} fallback gathers; cache served {} points",
            self.round + 1,
            self.rounds,
            per(w.light_samples),
            per(w.gather_rays),
            per(w.fallback_gathers),
            w.cache_served
        )]
    }
}
