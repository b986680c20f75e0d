//! The estimator interface: what every integrator family looks like to the one render driver
//! ([`crate::render`]) — a sequence of passes, rendered in batches, whose completed passes
//! add up to per-pixel sums. What a pass is belongs to the estimator:
//!
//! | family | a pass | adapter |
//! |---|---|---|
//! | per-pixel (`path`, `photonmapper`, `direct`, `moment`, `aov`) | one sample per pixel, sample index = pass index | [`PixelEstimator`] |
//! | bidirectional (`lighttracer`, `bdpt`, `vcm`, `bpm`, `vcm:ppm`) | one iteration (a light subpath per pixel, its merge radius) | [`BidirEstimator`] |
//! | progressive (`ppm`, `sppm`, `pppm`) | a photon pass and its eye pass | [`ProgressiveEstimator`] |
//! | progressive photon beams (`ppb`) | a light pass (beams, surface photons) and one camera sample per pixel | [`PpbEstimator`] |
//!
//! Everything else — passes until a count, a time budget or a stop flag, progress, when the
//! image is handed out, the pass-buffer sums that checkpoints and distributed renders merge —
//! is the driver's. A new estimator implements [`Estimator`], gets a row in the registry
//! (`crate::job::registry`) and inherits budgets, Ctrl-C, progress, checkpoints, `--variance`
//! and Ray distribution.

mod bidir;
mod pixel;
mod ppb;
mod progressive;
mod rounds;

pub use bidir::BidirEstimator;
pub use pixel::{samples_per_pass, PixelEstimator, TILE_SIZE};
pub use ppb::PpbEstimator;
pub use progressive::ProgressiveEstimator;
pub use rounds::{round_seed, RoundsEstimator, MAX_ROUNDS};

use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// A renderer of passes. Pass `i`'s random numbers depend on the seed and `i` only, never on
/// the thread count or the batch sizes, so a render is the same image however it is cut.
pub trait Estimator {
    /// The registry name (`path`, `sppm`, `vcm:bpm`, …).
    fn name(&self) -> &'static str;

    /// True when pass `i` depends on nothing but (seed, i): passes rendered apart (other
    /// processes, other machines, a resumed checkpoint) merge into one render. False for
    /// ppm and sppm, whose passes update the statistics the previous pass left.
    fn independent_passes(&self) -> bool;

    /// Passes in a batch of a run of `total` passes (`u32::MAX`: until stopped); the driver
    /// looks at the clock, the stop flag and progress between batches and cuts the last one
    /// to what is left. A pure function of the job (never of the thread count or the clock);
    /// `budgeted` asks for short batches, so that a time budget's prediction misses by little.
    fn batch_size(&self, total: u32, budgeted: bool) -> u32 {
        let _ = (total, budgeted);
        1
    }

    /// Called by the driver before every batch, outside the batch's timing: an estimator may
    /// renew its state there (the photon mapper's rounds under a time budget,
    /// [`RoundsEstimator`]); a set `stop` (the run's) may end that work early. The default
    /// does nothing.
    fn before_batch(&mut self, stop: Option<&AtomicBool>) {
        let _ = stop;
    }
    /// Renders up to `count` further passes. A set `stop` may end the batch early; passes
    /// left unfinished are dropped. Returns the passes completed.
    fn render_batch(&mut self, count: u32, stop: Option<&AtomicBool>) -> u32;

    /// True when [`Estimator::render_batch_until`] honours its deadline: the batch is cut
    /// between tiles when it passes, and what the finished tiles drew is kept as a partial
    /// batch ([`Estimator::partial_sums`]). The driver then holds a time budget to the tile
    /// instead of by prediction. False (the default) for estimators whose passes cannot be cut
    /// (a photon pass, a light-subpath iteration).
    fn cuts_at_deadline(&self) -> bool {
        false
    }

    /// [`Estimator::render_batch`] that, where [`Estimator::cuts_at_deadline`], also ends at
    /// `deadline` (and at a set `stop`) after the tiles in flight, keeping the finished tiles'
    /// samples in [`Estimator::partial_sums`]. Returns the passes completed over the whole
    /// image (0 when cut). The default ignores the deadline.
    fn render_batch_until(&mut self, count: u32, stop: Option<&AtomicBool>, deadline: Option<Instant>) -> u32 {
        let _ = deadline;
        self.render_batch(count, stop)
    }

    /// The samples of the last batch if it was cut short (by the deadline or the stop flag)
    /// after some of its tiles finished: (Σ w·r, Σ w·g, Σ w·b, Σ w) per pixel as
    /// [`Estimator::sums`]. They belong to no complete pass, so checkpoints and batch-variance
    /// estimates leave them out while the image includes them (an interrupted render keeps
    /// what it computed; a resumed one renders that pass again, whole). None otherwise; a new
    /// batch clears it.
    fn partial_sums(&self) -> Option<Vec<[f64; 4]>> {
        None
    }

    /// Index of the first pass the sums hold (passes before it were rendered elsewhere).
    fn first_pass(&self) -> u32;

    /// Passes the sums hold (from [`Estimator::first_pass`] on).
    fn passes_done(&self) -> u32;

    /// (Σ w·r, Σ w·g, Σ w·b, Σ w) per pixel, row-major from the top-left, over the passes
    /// done: the estimate is Σ w·L / Σ w ([`crate::film::develop`]). For ppm and sppm, whose
    /// estimate is not a sum of passes, the current image with weight 1.
    fn sums(&self) -> Vec<[f64; 4]>;

    /// Samples whose radiance was NaN, infinite or negative (replaced by black).
    fn invalid_samples(&self) -> u64 {
        0
    }

    /// Names of the extra channels the estimate carries beside RGB (the AOVs of `moment` and
    /// `aov`, named as Mitsuba names them); empty for the others.
    fn channel_names(&self) -> Vec<String> {
        Vec::new()
    }

    /// Σ w·v per pixel and extra channel (`channel_names().len()` values per pixel, row-major
    /// from the top-left) over the passes done, with the weights Σ w of [`Estimator::sums`]:
    /// [`crate::film::develop_channels`] develops them. Empty without extra channels.
    fn channel_sums(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Messages from building the estimator (e.g. a preprocess cut short).
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }

    /// Lines worth printing after the preprocess (`before`) or after the render (photon map
    /// sizes, work counts); empty for estimators without such.
    fn report(&self, before: bool) -> Vec<String> {
        let _ = before;
        Vec::new()
    }
}

impl<E: Estimator + ?Sized> Estimator for Box<E> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn independent_passes(&self) -> bool {
        (**self).independent_passes()
    }
    fn batch_size(&self, total: u32, budgeted: bool) -> u32 {
        (**self).batch_size(total, budgeted)
    }
    fn before_batch(&mut self, stop: Option<&AtomicBool>) {
        (**self).before_batch(stop)
    }
    fn render_batch(&mut self, count: u32, stop: Option<&AtomicBool>) -> u32 {
        (**self).render_batch(count, stop)
    }
    fn cuts_at_deadline(&self) -> bool {
        (**self).cuts_at_deadline()
    }
    fn render_batch_until(&mut self, count: u32, stop: Option<&AtomicBool>, deadline: Option<Instant>) -> u32 {
        (**self).render_batch_until(count, stop, deadline)
    }
    fn partial_sums(&self) -> Option<Vec<[f64; 4]>> {
        (**self).partial_sums()
    }
    fn first_pass(&self) -> u32 {
        (**self).first_pass()
    }
    fn passes_done(&self) -> u32 {
        (**self).passes_done()
    }
    fn sums(&self) -> Vec<[f64; 4]> {
        (**self).sums()
    }
    fn invalid_samples(&self) -> u64 {
        (**self).invalid_samples()
    }
    fn channel_names(&self) -> Vec<String> {
        (**self).channel_names()
    }
    fn channel_sums(&self) -> Vec<f64> {
        (**self).channel_sums()
    }
    fn warnings(&self) -> Vec<String> {
        (**self).warnings()
    }
    fn report(&self, before: bool) -> Vec<String> {
        (**self).report(before)
    }
}
