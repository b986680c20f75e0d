//! The progressive engine: eye passes (visible points), photon passes, and the three update
//! rules of [`super::ProgressiveMethod`]. (Implementation pending — see the API below.)

use super::{ProgressiveMethod, ProgressiveSettings};
use crate::math::Color;
use crate::scene::Scene;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Everything a checkpoint holds: resuming from it continues the render exactly. Per-slot
/// arrays have `width · height · slots_per_pixel` entries, slot `s` of pixel `(x, y)` at
/// `(y · width + x) · slots_per_pixel + s`.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgressiveState {
    pub method: ProgressiveMethod,
    pub width: u32,
    pub height: u32,
    /// 1 for sppm/pppm, `ppm_samples` for ppm.
    pub slots_per_pixel: u32,
    pub seed: u64,
    /// Completed passes.
    pub passes: u32,
    /// Photon paths emitted over all completed passes.
    pub photons_emitted: u64,
    /// Wall-clock seconds over all completed passes (summed over resumed sessions).
    pub elapsed_secs: f64,
    /// pppm: the global radius² of the next pass; ppm/sppm: the initial radius² used.
    pub radius2: f64,
    /// ppm/sppm: Σ over passes of direct light + emission seen through specular chains;
    /// pppm: Σ over passes of the whole pass estimate.
    pub ld: Vec<[f64; 3]>,
    /// ppm/sppm: accumulated flux τ (per-pass normalised photon flux × BSDF × throughput).
    pub tau: Vec<[f64; 3]>,
    /// ppm/sppm: the photon count statistic N.
    pub n: Vec<f64>,
    /// ppm/sppm: the current radius² R² of each slot.
    pub r2: Vec<f64>,
}

impl ProgressiveState {
    /// The current estimate, one colour per pixel (row-major, top row first).
    pub fn image(&self) -> Vec<Color> {
        unimplemented!()
    }

    /// The current lookup radius per pixel (mean over the pixel's slots; pppm: the global one).
    pub fn radius_image(&self) -> Vec<f32> {
        unimplemented!()
    }

    /// Mean lookup radius over slots (pppm: the global radius of the last pass).
    pub fn mean_radius(&self) -> f64 {
        unimplemented!()
    }
}

/// What one pass did.
#[derive(Clone, Copy, Debug)]
pub struct PassStats {
    /// 1-based number of the pass just completed.
    pub pass: u32,
    pub pass_time: Duration,
    pub mean_radius: f64,
    /// Photon paths emitted in this pass.
    pub photons_emitted: u64,
    /// Photons stored (at non-specular surfaces) in this pass.
    pub photons_stored: usize,
}

/// Runs passes of one progressive method on a scene, holding the state and the per-pass
/// buffers (reused every pass: memory does not grow with the number of passes).
pub struct ProgressiveRenderer<'s> {
    pub scene: &'s Scene,
    pub settings: ProgressiveSettings,
    state: ProgressiveState,
}

impl<'s> ProgressiveRenderer<'s> {
    /// A fresh render (no pass done yet) with the camera's resolution.
    pub fn new(scene: &'s Scene, settings: ProgressiveSettings, seed: u64) -> ProgressiveRenderer<'s> {
        let _ = (scene, settings, seed);
        unimplemented!()
    }

    /// Continues from a checkpointed state; an error names what does not match (method,
    /// resolution, slots).
    pub fn from_state(
        scene: &'s Scene,
        settings: ProgressiveSettings,
        state: ProgressiveState,
    ) -> Result<ProgressiveRenderer<'s>, String> {
        let _ = (scene, settings, state);
        unimplemented!()
    }

    /// Runs one pass (eye pass where the method needs one, photon pass, update). `stop` may
    /// end photon tracing early; the pass is then discarded and `None` returned (the state is
    /// that of the last completed pass).
    pub fn run_pass(&mut self, stop: Option<&AtomicBool>) -> Option<PassStats> {
        let _ = stop;
        unimplemented!()
    }

    pub fn state(&self) -> &ProgressiveState {
        &self.state
    }

    pub fn into_state(self) -> ProgressiveState {
        self.state
    }

    pub fn image(&self) -> Vec<Color> {
        self.state.image()
    }
}
