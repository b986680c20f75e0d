//! Rendering a job: a whole render ([`render_scene`]) or a batch of independent passes
//! ([`render_passes`], whose buffers merge: [`crate::passes`]) — the registry builds the
//! estimator, the driver ([`crate::render`]) renders it.

use crate::integrator::photon_map::{preprocess_budget, Preprocess};
use crate::job::{registry, RenderJob};
use crate::passes::PassBuffer;
use crate::render::{self, Progress, RenderOptions, RenderResult, RunOptions};
use crate::scene::Scene;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

pub use crate::job::registry::check_pass_independent;

/// Renders the scene with the job's estimator: `opts.spp` passes (samples per pixel,
/// iterations, photon passes; `u32::MAX` with a time limit or stop flag renders until those
/// end), the job's seed for the photon mapper's maps and `opts.seed` for sampling. The time
/// budget covers the preprocess too (the photon mapper's gets at most
/// [`preprocess_budget`] of it). The film's pixels are Σ w·L / Σ w. Errors are the scene's
/// (unsupported light kinds for the bidirectional family).
pub fn render_scene(scene: &Scene, job: &RenderJob, opts: &RenderOptions) -> Result<RenderResult, String> {
    let start = Instant::now();
    let pre = Preprocess {
        stop: opts.stop,
        trace_progress: None,
        cache_progress: None,
        time_limit: opts.time_limit.map(preprocess_budget),
        // Only a whole render by its budget goes in rounds.
        render_budget: if opts.spp == u32::MAX && opts.first_sample == 0 { opts.time_limit } else { None },
    };
    let spp = if opts.spp == u32::MAX { job.spp } else { opts.spp };
    let pattern = job.sampler.pattern(spp);
    let mut e = registry::build(scene, &job.integrator, pattern, job.seed, opts.seed, opts.first_sample, &pre)?;
    let left = opts.time_limit.map(|t| t.saturating_sub(start.elapsed()));
    let mut r = render::render_estimator(scene, &mut e, &RenderOptions { time_limit: left, ..*opts });
    r.elapsed = start.elapsed();
    Ok(r)
}

/// Renders passes `first..first + count` of the job's estimator with the job's seed (sampler
/// streams and, for the photon mapper, its maps). A stop flag ends the batch early: the
/// buffer then holds the passes completed before it (possibly none), and a caller that needs
/// whole batches checks [`PassBuffer::passes`].
pub fn render_passes(
    scene: &Scene,
    job: &RenderJob,
    first: u32,
    count: u32,
    stop: Option<&AtomicBool>,
    progress: Option<&(dyn Fn(Progress) + Sync)>,
) -> Result<PassBuffer, String> {
    check_pass_independent(&job.integrator)?;
    if first.checked_add(count).is_none() {
        return Err(format!("passes {first}..{first}+{count} exceed the pass index range"));
    }
    let (w, h) = (scene.camera.width, scene.camera.height);
    let buf = PassBuffer::empty(job.integrator.name(), job.seed, w, h);
    if count == 0 {
        // Nothing to render, but the same checks as a render.
        registry::check(scene, &job.integrator)?;
        return Ok(buf);
    }
    let start = Instant::now();
    // Every worker's slice of passes draws from one pattern: sized by the job's spp.
    let pattern = job.sampler.pattern(job.spp);
    let mut e = registry::build(scene, &job.integrator, pattern, job.seed, job.seed, first, &Preprocess::default())?;
    let opts = RunOptions { until: Some(count), stop, progress, ..Default::default() };
    render::run(&mut e, &opts, &mut |_, _| {});
    Ok(PassBuffer::of_estimator(job.integrator.name(), job.seed, (w, h), first, &*e, start.elapsed().as_secs_f64()))
}
