//! The progressive family ([`crate::progressive`]) as an [`Estimator`]: a pass is a photon
//! pass with its eye pass. A pass always runs to completion (the driver reads the stop flag
//! between passes).

use super::Estimator;
use crate::progressive::{PassStats, ProgressiveMethod, ProgressiveRenderer};
use std::sync::atomic::AtomicBool;

pub struct ProgressiveEstimator<'a> {
    pub renderer: ProgressiveRenderer<'a>,
    /// The state's pass count when this estimator started: pppm batches rendered elsewhere
    /// start at their first pass ([`ProgressiveRenderer::pppm_starting_at`]); a resumed
    /// ppm/sppm render holds every pass (0).
    first: u32,
    /// What the last completed pass did.
    pub last_stats: Option<PassStats>,
}

impl<'a> ProgressiveEstimator<'a> {
    /// `first`: the pass index the renderer's sums start at (its state's passes for a pppm
    /// batch started there; 0 otherwise, also for a resumed render).
    pub fn new(renderer: ProgressiveRenderer<'a>, first: u32) -> ProgressiveEstimator<'a> {
        ProgressiveEstimator { renderer, first, last_stats: None }
    }
}

impl Estimator for ProgressiveEstimator<'_> {
    fn name(&self) -> &'static str {
        self.renderer.state().method.name()
    }

    fn independent_passes(&self) -> bool {
        self.renderer.state().method == ProgressiveMethod::Pppm
    }

    fn render_batch(&mut self, count: u32, _stop: Option<&AtomicBool>) -> u32 {
        let mut done = 0;
        for _ in 0..count {
            match self.renderer.run_pass(None) {
                Some(s) => {
                    self.last_stats = Some(s);
                    done += 1;
                }
                None => break,
            }
        }
        done
    }

    fn first_pass(&self) -> u32 {
        self.first
    }

    fn passes_done(&self) -> u32 {
        self.renderer.state().passes - self.first
    }

    fn sums(&self) -> Vec<[f64; 4]> {
        let state = self.renderer.state();
        if state.method == ProgressiveMethod::Pppm {
            // Σ over passes of each pass's estimate, weight = passes.
            let n = self.passes_done() as f64;
            state.ld.iter().map(|l| [l[0], l[1], l[2], n]).collect()
        } else if state.passes == 0 {
            vec![[0.0; 4]; state.ld.len() / state.slots_per_pixel.max(1) as usize]
        } else {
            self.renderer.image().iter().map(|c| [c.r as f64, c.g as f64, c.b as f64, 1.0]).collect()
        }
    }
}
