//! `ppb` ([`crate::integrator::ppb`]) as an [`Estimator`]: a pass is one light pass (beams and
//! surface photons at that pass's radii) and one camera sample per pixel; passes are
//! independent.

use super::Estimator;
use crate::integrator::ppb::PpbRenderer;
use std::sync::atomic::AtomicBool;

pub struct PpbEstimator<'a> {
    pub renderer: PpbRenderer<'a>,
    seed: u64,
}

impl<'a> PpbEstimator<'a> {
    /// Passes `first`, `first + 1`, … with streams keyed on `seed`.
    pub fn new(mut renderer: PpbRenderer<'a>, seed: u64, first: u32) -> PpbEstimator<'a> {
        renderer.start_at(first);
        PpbEstimator { renderer, seed }
    }
}

impl Estimator for PpbEstimator<'_> {
    fn name(&self) -> &'static str {
        "ppb"
    }

    fn independent_passes(&self) -> bool {
        true
    }

    fn render_batch(&mut self, count: u32, _stop: Option<&AtomicBool>) -> u32 {
        for _ in 0..count {
            self.renderer.pass(self.seed);
        }
        count
    }

    fn first_pass(&self) -> u32 {
        self.renderer.first_pass()
    }

    fn passes_done(&self) -> u32 {
        self.renderer.passes_done()
    }

    fn sums(&self) -> Vec<[f64; 4]> {
        self.renderer.sums().to_vec()
    }

    fn report(&self, before: bool) -> Vec<String> {
        if before {
            return Vec::new();
        }
        let r = &self.renderer;
        vec![format!(
            "ppb: {} passes, {} beams stored ({:.1} per pass), last pass's beams and BVHs {:.1} MB",
            r.passes_done(),
            r.beams_stored,
            r.beams_stored as f64 / r.passes_done().max(1) as f64,
            r.beam_bytes as f64 / 1e6
        )]
    }
}
