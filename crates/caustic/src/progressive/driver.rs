//! The pass loop shared by the CLI and library users: passes until a pass count, a time
//! budget or a stop flag, with progressive output after passes 1, 2, 4, 8, … and every K
//! passes or T seconds. (Implementation pending.)

use super::engine::{PassStats, ProgressiveRenderer};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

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
        let _ = (pass, since_last_output);
        unimplemented!()
    }
}

pub struct RunOptions<'a> {
    /// Stop after this many passes in total (counting passes done before a resume); None: no limit.
    pub max_passes: Option<u32>,
    /// Stop after the pass during which this budget (this session's time) runs out.
    pub time_limit: Option<Duration>,
    pub stop: Option<&'a AtomicBool>,
    pub schedule: OutputSchedule,
}

#[derive(Clone, Copy, Debug)]
pub struct RunResult {
    pub passes_this_run: u32,
    pub elapsed: Duration,
    /// True when the budget or the stop flag ended the run (not the pass count).
    pub interrupted: bool,
}

/// Runs passes; `on_pass(renderer, stats, output_due)` is called after every completed pass.
pub fn run(
    renderer: &mut ProgressiveRenderer,
    opts: &RunOptions,
    on_pass: &mut dyn FnMut(&ProgressiveRenderer, &PassStats, bool),
) -> RunResult {
    let _ = (renderer, opts, on_pass);
    unimplemented!()
}
