//! Rendering a job: the dispatch from a job's settings to the estimator that renders it —
//! a whole render ([`render_scene`]) or a batch of independent passes ([`render_passes`],
//! whose buffers merge: [`crate::passes`]).

use crate::film::Film;
use crate::integrator::{vcm, Integrator, IntegratorSettings};
use crate::job::RenderJob;
use crate::passes::PassBuffer;
use crate::progressive::{driver, OutputSchedule, ProgressiveRenderer, RunOptions};
use crate::render::{self, Progress, RenderOptions, RenderResult};
use crate::scene::Scene;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Renders the scene with whatever its integrator is — the per-pixel estimators through
/// [`render`] (after their preprocess), the progressive family pass by pass, the
/// bidirectional family through [`crate::integrator::vcm::render`] — with the scene's seed
/// for the photon mapper's maps and `opts.seed` for sampling. `opts.spp` counts samples per
/// pixel, passes (progressive) or iterations (bidirectional); `u32::MAX` with a time limit
/// or stop flag renders until those end. The film's pixels are Σ w·L / Σ w as for
/// [`render`]. Errors are the scene's (unsupported light kinds for the bidirectional family).
pub fn render_scene(scene: &Scene, job: &RenderJob, opts: &RenderOptions) -> Result<RenderResult, String> {
    match &job.integrator {
        IntegratorSettings::Path(_) | IntegratorSettings::PhotonMap(_) => {
            let start = Instant::now();
            let integrator = Integrator::build(scene, &job.integrator, job.seed, opts.stop, None, opts.time_limit)?;
            let left = opts.time_limit.map(|t| t.saturating_sub(start.elapsed()));
            let o = RenderOptions { time_limit: left, ..*opts };
            let mut r = render::render(scene, &integrator, &o);
            r.elapsed = start.elapsed();
            Ok(r)
        }
        IntegratorSettings::Bidir(b) => vcm::render(scene, b, opts),
        IntegratorSettings::Progressive(p) => {
            let start = Instant::now();
            let mut r = ProgressiveRenderer::new(scene, p.clone(), opts.seed);
            let run = RunOptions {
                max_passes: (opts.spp != u32::MAX).then_some(opts.spp),
                time_limit: opts.time_limit,
                stop: opts.stop,
                schedule: OutputSchedule::default(),
            };
            let total = opts.spp;
            let res = driver::run(&mut r, &run, &mut |_, stats, _| {
                if let Some(f) = opts.progress {
                    f(Progress { spp_done: stats.pass, spp_total: total, elapsed: start.elapsed() });
                }
            });
            let (w, h) = (scene.camera.width, scene.camera.height);
            let mut film = Film::new(w, h, scene.filter);
            if r.state().passes > 0 {
                for (d, c) in film.data.iter_mut().zip(r.image()) {
                    *d = [c.r as f64, c.g as f64, c.b as f64, 1.0];
                }
            }
            Ok(RenderResult {
                film,
                spp_done: r.state().passes,
                elapsed: start.elapsed(),
                interrupted: res.interrupted,
                invalid_samples: 0,
            })
        }
    }
}

/// Ok when the scene's integrator renders independent passes; otherwise why not.
pub fn check_pass_independent(settings: &IntegratorSettings) -> Result<(), String> {
    match settings {
        IntegratorSettings::Progressive(p) if p.method != crate::progressive::ProgressiveMethod::Pppm => Err(format!(
            "integrator '{}' is not pass-independent (each pass updates the per-pixel statistics of the \
             previous one); use 'pppm', the probabilistic form whose passes are independent",
            p.method.name()
        )),
        _ => Ok(()),
    }
}

/// Renders passes `first..first + count` of the scene's integrator with the scene's seed
/// (`job.seed`: sampler streams and, for the photon mapper, its maps). A stop flag
/// ends the batch early: the buffer then holds the passes completed before it (possibly
/// none), and a caller that needs whole batches checks [`PassBuffer::passes`].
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
    let name = job.integrator.name();
    let seed = job.seed;
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut buf = PassBuffer::empty(name, seed, w, h);
    if count == 0 {
        // Nothing to render, but the same checks as a render (a caller probing the settings
        // learns of unsupported lights or cameras here).
        if let IntegratorSettings::Bidir(b) = &job.integrator {
            vcm::BidirRenderer::new(scene, b.clone())?;
        }
        return Ok(buf);
    }
    let start = Instant::now();
    let mut opts = RenderOptions::new(count, seed);
    opts.first_sample = first;
    opts.stop = stop;
    opts.progress = progress;
    let done = match &job.integrator {
        IntegratorSettings::Path(_) | IntegratorSettings::PhotonMap(_) => {
            let integrator = Integrator::new(scene, &job.integrator, seed)?;
            let r = render::render(scene, &integrator, &opts);
            buf.data = r.film.data;
            buf.invalid_samples = r.invalid_samples;
            r.spp_done
        }
        IntegratorSettings::Bidir(b) => {
            let r = vcm::render(scene, b, &opts)?;
            buf.data = r.film.data;
            buf.invalid_samples = r.invalid_samples;
            r.spp_done
        }
        IntegratorSettings::Progressive(p) => {
            let mut r = ProgressiveRenderer::pppm_starting_at(scene, p.clone(), seed, first)?;
            // The progressive pass loop (a pass runs to completion; the stop flag is read
            // between passes), up to pass first + count in all.
            let run =
                RunOptions { max_passes: Some(first + count), time_limit: None, stop, schedule: Default::default() };
            driver::run(&mut r, &run, &mut |_, stats, _| {
                if let Some(f) = progress {
                    f(Progress { spp_done: stats.pass - first, spp_total: count, elapsed: start.elapsed() });
                }
            });
            let done = r.state().passes - first;
            let n = done as f64;
            for (d, l) in buf.data.iter_mut().zip(&r.state().ld) {
                *d = [l[0], l[1], l[2], n];
            }
            done
        }
    };
    if done > 0 {
        buf.ranges.push((first, first + done));
    } else {
        buf.data.iter_mut().for_each(|d| *d = [0.0; 4]);
    }
    buf.render_secs = start.elapsed().as_secs_f64();
    Ok(buf)
}
