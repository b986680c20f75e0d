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
    use crate::progressive::{ProgressiveMethod, ProgressiveSettings};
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

    fn opts(max_passes: Option<u32>, time_limit: Option<Duration>, stop: Option<&AtomicBool>) -> RunOptions<'_> {
        RunOptions { max_passes, time_limit, stop, schedule: OutputSchedule::default() }
    }

    #[test]
    fn run_counts_total_passes_and_hands_out_the_last_one() {
        let (scene, settings) = tiny();
        let mut r = ProgressiveRenderer::new(&scene, settings, 3);
        let mut seen = Vec::new();
        let res = run(&mut r, &opts(Some(5), None, None), &mut |_, s, due| seen.push((s.pass, due)));
        assert_eq!(seen, [(1, true), (2, true), (3, false), (4, true), (5, true)]);
        assert_eq!((res.passes_this_run, res.interrupted), (5, false));
        // max_passes counts passes done before: a second run to 7 runs 2 more, to 5 none.
        seen.clear();
        let res = run(&mut r, &opts(Some(7), None, None), &mut |_, s, due| seen.push((s.pass, due)));
        assert_eq!(seen, [(6, false), (7, true)]);
        assert_eq!(res.passes_this_run, 2);
        let res = run(&mut r, &opts(Some(5), None, None), &mut |_, _, _| panic!("no pass expected"));
        assert_eq!((res.passes_this_run, res.interrupted), (0, false));
        assert_eq!(r.state().passes, 7);
    }

    #[test]
    fn budget_and_stop_flag_end_the_run_between_passes() {
        let (scene, settings) = tiny();
        let mut r = ProgressiveRenderer::new(&scene, settings, 3);
        // A spent budget still completes the pass in flight, and hands it out.
        let mut seen = Vec::new();
        let res = run(&mut r, &opts(None, Some(Duration::ZERO), None), &mut |_, s, due| seen.push((s.pass, due)));
        assert_eq!(seen, [(1, true)]);
        assert_eq!((res.passes_this_run, res.interrupted), (1, true));
        // A stop flag set before the run: no pass.
        let stop = AtomicBool::new(true);
        let res = run(&mut r, &opts(None, None, Some(&stop)), &mut |_, _, _| panic!("no pass expected"));
        assert_eq!((res.passes_this_run, res.interrupted), (0, true));
        // Set from on_pass (as after a failed write): the run ends after that pass.
        stop.store(false, Ordering::SeqCst);
        let res = run(&mut r, &opts(Some(100), None, Some(&stop)), &mut |_, s, _| {
            if s.pass == 3 {
                stop.store(true, Ordering::SeqCst);
            }
        });
        assert_eq!((res.passes_this_run, res.interrupted, r.state().passes), (2, true, 3));
    }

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
