//! The bidirectional family ([`crate::integrator::vcm`]) as an [`Estimator`]: a pass is one
//! iteration (a light subpath per pixel, camera subpaths, connections and merges at that
//! iteration's radius).

use super::Estimator;
use crate::integrator::vcm::BidirRenderer;
use std::sync::atomic::AtomicBool;

pub struct BidirEstimator<'a> {
    pub renderer: BidirRenderer<'a>,
    seed: u64,
    first: u32,
}

impl<'a> BidirEstimator<'a> {
    /// Iterations `first`, `first + 1`, … with streams keyed on `seed`.
    pub fn new(mut renderer: BidirRenderer<'a>, seed: u64, first: u32) -> BidirEstimator<'a> {
        renderer.start_at(first);
        BidirEstimator { renderer, seed, first }
    }
}

impl Estimator for BidirEstimator<'_> {
    fn name(&self) -> &'static str {
        self.renderer.settings.mode.name()
    }

    fn independent_passes(&self) -> bool {
        true
    }

    fn render_batch(&mut self, count: u32, _stop: Option<&AtomicBool>) -> u32 {
        for _ in 0..count {
            self.renderer.iteration(self.seed);
        }
        count
    }

    fn first_pass(&self) -> u32 {
        self.first
    }

    fn passes_done(&self) -> u32 {
        self.renderer.iterations_done()
    }

    fn sums(&self) -> Vec<[f64; 4]> {
        self.renderer.film().data
    }

    fn invalid_samples(&self) -> u64 {
        self.renderer.invalid_samples
    }
}
