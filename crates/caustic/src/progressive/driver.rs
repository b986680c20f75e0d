//! The pass loop shared by the CLI and library users: passes until a pass count, a time
//! budget or a stop flag, with progressive output after passes 1, 2, 4, 8, … and every K
//! passes or T seconds.
//!
//! A pass always runs to completion: the time budget and the stop flag are looked at between
//! passes, so the state after [`run`] is that of a completed pass, and the last pass is
//! always handed out (`output_due` true) for writing.

use super::engine::{PassStats, ProgressiveRenderer};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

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

/// Runs passes; `on_pass(renderer, stats, output_due)` is called after every completed pass,
/// with `output_due` true where the schedule asks for output and for the last pass of the run.
/// Setting the stop flag from `on_pass` (e.g. after a failed write) ends the run there.
pub fn run(
    renderer: &mut ProgressiveRenderer,
    opts: &RunOptions,
    on_pass: &mut dyn FnMut(&ProgressiveRenderer, &PassStats, bool),
) -> RunResult {
    let start = Instant::now();
    let stopped = || opts.stop.is_some_and(|s| s.load(Ordering::SeqCst));
    let reached = |r: &ProgressiveRenderer| opts.max_passes.is_some_and(|m| r.state().passes >= m);
    let mut last_output = start;
    let mut passes_this_run = 0;
    let mut interrupted = false;
    if reached(renderer) {
        return RunResult { passes_this_run, elapsed: start.elapsed(), interrupted };
    }
    loop {
        if stopped() {
            interrupted = true;
            break;
        }
        // The stop flag is read between passes, never inside one: the pass in flight is
        // finished, so it is the last one and gets written.
        let Some(stats) = renderer.run_pass(None) else {
            interrupted = true;
            break;
        };
        passes_this_run += 1;
        let out_of_time = opts.time_limit.is_some_and(|t| start.elapsed() >= t);
        let stop_now = stopped();
        let done = reached(renderer);
        let last = done || out_of_time || stop_now;
        let due = last || opts.schedule.due(stats.pass, last_output.elapsed());
        on_pass(renderer, &stats, due);
        if due {
            last_output = Instant::now();
        }
        if last {
            interrupted = !done;
            break;
        }
    }
    RunResult { passes_this_run, elapsed: start.elapsed(), interrupted }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_is_due_after_powers_of_two() {
        let s = OutputSchedule::default();
        let due: Vec<u32> = (1..=70).filter(|&p| s.due(p, Duration::ZERO)).collect();
        assert_eq!(due, [1, 2, 4, 8, 16, 32, 64]);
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
