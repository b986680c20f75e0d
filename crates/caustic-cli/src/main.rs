//! `caustic` — the command-line renderer.
//!
//! Exit codes: 0 success (also after Ctrl-C or a time budget: the partial image is written),
//! 1 runtime failure (e.g. the output could not be written), 2 bad input (scene errors, bad
//! arguments).

// `!(x > 0.0)` is used on purpose: unlike `x <= 0.0` it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use anyhow::Context;
use caustic::image_io;
use caustic::integrator::irradiance_cache::CacheProgress;
use caustic::integrator::photon_map::preprocess_budget;
use caustic::integrator::photon_map::Preprocess;
use caustic::integrator::{Integrator, IntegratorSettings, PhotonMapper};
use caustic::math::Color;
use caustic::passes::{self, BatchVariance, PassBuffer, PassCheckpoint};
use caustic::photon::TraceProgress;
use caustic::progressive::checkpoint::{self, CheckpointMeta};
use caustic::progressive::driver::{self, OutputSchedule, RunOptions};
use caustic::progressive::{PassStats, ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings, ProgressiveState};
use caustic::render::{self, Progress, RenderOptions};
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::{self, LoadOptions};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Parser, Debug)]
#[command(
    name = "caustic",
    version,
    about = "caustic — a physically based renderer built around photon mapping",
    long_about = "caustic renders Mitsuba 3 XML scenes (shapes: obj, ply, rectangle, disk, sphere, cube, \
shapegroup/instance; the common BSDFs, emitters and sensors) to EXR, PFM and PNG.\n\n\
Run `caustic render` with no scene to render the built-in default scene (a Cornell box with a \
glass sphere lit by a small area light) to caustic.png and caustic.exr."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a scene (the built-in default scene when SCENE is omitted).
    Render(RenderArgs),
}

#[derive(clap::Args, Debug)]
struct RenderArgs {
    /// Mitsuba 3 XML scene file. Omit it to render the built-in default scene.
    scene: Option<PathBuf>,
    /// Output image(s); the format follows the extension: .exr and .pfm (linear HDR), .png
    /// (sRGB, 8 bit). Repeat to write several. Default: NAME.exr and NAME.png, where NAME is
    /// the scene file's stem ("caustic" for the built-in scene).
    #[arg(short = 'o', long = "output")]
    output: Vec<PathBuf>,
    /// Samples per pixel (overrides the scene's sampler `sample_count`).
    #[arg(long)]
    spp: Option<u32>,
    /// Time budget in seconds: the render stops after the pass in which the budget runs out
    /// (without --spp it renders until the budget is used up).
    #[arg(long, value_name = "SECONDS")]
    time: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Integrator to use instead of the scene's `<integrator>`: its default settings, except
    /// `max_depth` and `rr_depth`, which come from the scene's integrator (so that estimators
    /// compared on one scene sample the same paths).
    #[arg(long, value_name = "NAME")]
    integrator: Option<String>,
    /// Set a scene parameter declared with `<default name=... value=...>` (e.g. -D spp=16).
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    define: Vec<String>,
    /// Random seed (overrides the sampler's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Exposure in stops applied to PNG output.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
    /// Progressive integrators (ppm, sppm, pppm): passes to render in total, counting those done
    /// before a --resume; overrides the scene's `passes` (-1: until --time or Ctrl-C).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    passes: Option<i64>,
    /// Checkpoint file. Progressive integrators: rewritten with every output (default: the
    /// --resume file, else NAME.ckpt beside the first output). path, photonmapper and the
    /// bidirectional family: written at the end (also after Ctrl-C or --time) when given, or
    /// when resuming (the --resume file).
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// Also write the image(s) and the checkpoint every N passes, or every N seconds with an
    /// `s` suffix (e.g. 10 or 30s). Progressive integrators always write them after passes
    /// 1, 2, 4, 8, … and at the end (also after Ctrl-C or the time budget); the others need
    /// --checkpoint FILE and then write them after every chunk and at the end.
    #[arg(long, value_name = "N|Ns")]
    checkpoint_every: Option<String>,
    /// Continue a render from its checkpoint. The scene file, -D values, integrator and seed
    /// come from the checkpoint (a scene given too must be the same file, unchanged);
    /// --passes (progressive) or --spp (the others) then counts the passes already done.
    #[arg(long, value_name = "FILE")]
    resume: Option<PathBuf>,
    /// Also write the per-pixel variance of the image's mean (.exr or .pfm), estimated from
    /// independent batches of passes (batch means; at least 2, 32 when the pass count allows).
    /// path, photonmapper (given its maps: its passes share them), pppm and the bidirectional
    /// family; refused for ppm and sppm, whose passes depend on each other.
    #[arg(long, value_name = "FILE")]
    variance: Option<PathBuf>,
    /// Progressive integrators: write the per-pixel lookup radius (.exr or .pfm) with the outputs.
    #[arg(long, value_name = "FILE")]
    radius_image: Option<PathBuf>,
    /// Progressive integrators: write a tab-separated line per pass (pass, seconds,
    /// mean_radius, photons_emitted, photons_stored, and mse with --mse-reference).
    #[arg(long, value_name = "FILE")]
    pass_log: Option<PathBuf>,
    /// Progressive integrators: reference image (.exr, .pfm) for the pass log's mse column.
    #[arg(long, value_name = "REF")]
    mse_reference: Option<PathBuf>,
    /// Render on a Ray cluster at ADDRESS (`local` starts one on this machine, `auto` joins the
    /// running one): batches of independent passes (--spp or --passes of them; path,
    /// photonmapper, pppm and the bidirectional family) run as Ray tasks through the Python
    /// package (`python3 -m caustic.distributed`; CAUSTIC_PYTHON names another interpreter).
    #[arg(long, value_name = "ADDRESS")]
    ray: Option<String>,
    /// With --ray: passes per task (default: passes / (4 × cluster CPUs)).
    #[arg(long, value_name = "N", requires = "ray")]
    ray_batch: Option<u32>,
}

/// An error caused by the user's input (exit code 2).
#[derive(Debug)]
struct InputError(String);
impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for InputError {}

fn input_err(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    let result = match cli.command {
        Command::Render(args) => render_command(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn render_command(args: RenderArgs) -> anyhow::Result<()> {
    let mut defaults = Vec::new();
    for d in &args.define {
        let Some((k, v)) = d.split_once('=') else {
            return Err(input_err(format!("-D expects NAME=VALUE, got '{d}'")));
        };
        if k.trim().is_empty() {
            return Err(input_err(format!("-D expects NAME=VALUE, got '{d}'")));
        }
        defaults.push((k.trim().to_string(), v.to_string()));
    }
    if let Some(t) = args.time {
        if !(t > 0.0) || !t.is_finite() {
            return Err(input_err(format!("--time expects a positive number of seconds, got {t}")));
        }
    }
    if args.spp == Some(0) {
        return Err(input_err("--spp must be at least 1"));
    }
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(input_err("--threads must be at least 1"));
        }
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().context("could not start the thread pool")?;
    }
    for o in &args.output {
        let ext = o.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        if !matches!(ext.as_str(), "exr" | "pfm" | "png") {
            return Err(input_err(format!(
                "{}: unsupported output format '{ext}' (expected .exr, .pfm or .png)",
                o.display()
            )));
        }
    }

    if let Some(address) = &args.ray {
        return ray_command(&args, &defaults, address);
    }
    let start = Instant::now();
    if let Some(ckpt) = &args.resume {
        return resume_command(&args, &defaults, ckpt, start);
    }
    let job = load_job(args.scene.as_deref(), &defaults, job_integrator(&args))?;
    let outputs = output_paths(&args, &job.stem);
    if job.scene.integrator.is_progressive() {
        return progressive_command(&args, job, outputs, None, start);
    }
    render_job(&args, job, outputs, None, start)
}

/// A render by one of the non-progressive integrators, fresh or resumed from a pass
/// checkpoint (`resume`: its file and contents).
fn render_job(
    args: &RenderArgs,
    job: Job,
    outputs: Vec<PathBuf>,
    resume: Option<(PathBuf, PassCheckpoint)>,
    start: Instant,
) -> anyhow::Result<()> {
    let name = job.scene.integrator.name();
    let checkpointing = args.checkpoint.is_some() || resume.is_some();
    if checkpointing {
        passes::check_pass_independent(&job.scene.integrator).map_err(input_err)?;
    }
    let schedule = parse_every(args.checkpoint_every.as_deref())?;
    if args.checkpoint_every.is_some() && args.checkpoint.is_none() && resume.is_none() {
        return Err(input_err(format!(
            "--checkpoint-every needs --checkpoint FILE for '{name}' (the progressive integrators default to NAME.ckpt)"
        )));
    }
    for (flag, given) in [
        ("--passes", args.passes.is_some()),
        ("--radius-image", args.radius_image.is_some()),
        ("--pass-log", args.pass_log.is_some()),
        ("--mse-reference", args.mse_reference.is_some()),
    ] {
        if given {
            return Err(input_err(format!(
                "{flag} applies to the progressive integrators (ppm, sppm, pppm); this render uses '{name}'"
            )));
        }
    }
    if args.variance.is_some() && resume.is_some() {
        return Err(input_err(
            "--variance cannot continue a --resume: the checkpoint keeps the passes' sums, not their batches",
        ));
    }
    if let Some(p) = &args.variance {
        check_hdr_extension(p, "variance image")?;
    }
    let job_name = job.scene_path.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| job.stem.clone());
    let checkpoint_meta = (job.scene_path.clone(), job.scene_hash, job.defines.clone(), job.integrator.clone());
    let mut scene = job.scene;
    let load_start = start;

    // A resumed render continues after the passes (samples per pixel, iterations) it holds;
    // --spp is the total, counting those.
    let first = resume.as_ref().map_or(0, |(_, c)| c.buffer.ranges.last().map_or(0, |r| r.1));
    let total = match (args.spp, args.time) {
        (Some(s), _) => s,
        (None, Some(_)) => u32::MAX,
        (None, None) if resume.is_some() => {
            return Err(input_err("--resume needs --spp N (the total, counting the passes already done) or --time"))
        }
        (None, None) => scene.spp.max(1),
    };
    if total <= first {
        return Err(input_err(format!(
            "the checkpoint already holds {first} spp; give --spp larger than that to render more"
        )));
    }
    let spp = total - first;
    if args.variance.is_some() && spp < 2 {
        return Err(input_err(format!(
            "--variance needs at least 2 passes to compare (this render has {spp}); give --spp 2 or more"
        )));
    }
    let seed = match &resume {
        Some((_, c)) => c.buffer.seed,
        None => args.seed.unwrap_or(scene.seed),
    };
    scene.seed = seed;
    let (w, h) = (scene.camera.width, scene.camera.height);
    if !args.quiet {
        eprintln!(
            "caustic: {} shapes, {} lights, {}x{} pixels, integrator '{}', loaded in {:.2}s",
            scene.shapes.len(),
            scene.lights.len(),
            w,
            h,
            scene.integrator.name(),
            load_start.elapsed().as_secs_f64()
        );
    }

    // Ctrl-C: the first stops after the current tile and writes what was computed; a second
    // one exits at once.
    let stop = install_ctrlc_handler();

    // The integrator's preprocess (photon tracing) shows its own progress; Ctrl-C ends it
    // early and the render goes on with the photons traced so far, for one pass (one sample
    // per pixel, so that there is an image; a second Ctrl-C quits at once).
    let integrator = {
        let spinner = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new_spinner() };
        let spinner_ref = &spinner;
        let trace_progress = move |p: TraceProgress| {
            spinner_ref.set_message(format!(
                "tracing photons: global {}/{}, caustic {}/{}, {} paths",
                p.global_stored, p.global_wanted, p.caustic_stored, p.caustic_wanted, p.paths
            ));
            spinner_ref.tick();
        };
        let start = Instant::now();
        // The time budget covers the whole process: the photon mapper's preprocess gets at most
        // its share (photon_map::preprocess_budget), and rendering gets what is left (at least
        // one pass).
        let cache_progress = move |p: CacheProgress| {
            spinner_ref.set_message(format!(
                "irradiance cache: {}/{} sites, {} records, {} gather rays",
                p.sites_done, p.sites_total, p.records, p.gather_rays
            ));
            spinner_ref.tick();
        };
        let time_limit = args.time.map(|t| Duration::from_secs_f64(t).saturating_sub(load_start.elapsed()));
        let integrator = match &scene.integrator {
            // The photon mapper's preprocess also reports its irradiance-cache prepass.
            IntegratorSettings::PhotonMap(s) => Some(Integrator::PhotonMap(Box::new(PhotonMapper::build_with(
                &scene,
                s.clone(),
                scene.seed,
                // With a checkpoint the maps must be the complete ones every resume rebuilds
                // (passes from maps cut short by Ctrl-C or the budget would not merge with
                // them): the preprocess then ignores both (a second Ctrl-C still quits).
                &Preprocess {
                    stop: if checkpointing { None } else { Some(&stop) },
                    trace_progress: Some(&trace_progress),
                    cache_progress: Some(&cache_progress),
                    time_limit: if checkpointing { None } else { time_limit.map(preprocess_budget) },
                },
            )))),
            // The bidirectional family has no preprocess; it renders through vcm::render.
            IntegratorSettings::Bidir(_) => None,
            IntegratorSettings::Path(_) => {
                Some(Integrator::build(&scene, Some(&stop), Some(&trace_progress), time_limit))
            }
            IntegratorSettings::Progressive(_) => {
                anyhow::bail!("internal error: progressive integrator '{name}' reached the per-pixel render path")
            }
        };
        spinner.finish_and_clear();
        if let Some(Integrator::PhotonMap(pm)) = &integrator {
            if !args.quiet {
                let cache = pm
                    .irradiance_cache()
                    .map(|c| format!(", irradiance cache {} records ({} gather rays)", c.len(), c.gather_rays))
                    .unwrap_or_default();
                eprintln!(
                    "caustic: photon maps: {} global, {} caustic photons{cache} in {:.2}s{}",
                    pm.global_map().len(),
                    pm.caustic_map().len(),
                    start.elapsed().as_secs_f64(),
                    if pm.interrupted { " (interrupted)" } else { "" }
                );
            }
        }
        for w in integrator.iter().flat_map(|i| i.warnings()) {
            eprintln!("warning: {w}");
        }
        integrator
    };

    let preprocess_stopped = stop.swap(false, Ordering::SeqCst);
    let spp = if preprocess_stopped {
        if !args.quiet {
            eprintln!("caustic: preprocess interrupted; rendering one pass with what it computed");
        }
        1
    } else {
        spp
    };
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else if spp == u32::MAX {
        let ms = (args.time.unwrap_or(1.0) * 1000.0) as u64;
        let b = ProgressBar::new(ms);
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} time budget {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        let b = ProgressBar::new(spp as u64);
        b.set_style(
            ProgressStyle::with_template("[{elapsed_precise}] {wide_bar} {pos}/{len} spp, ETA {eta} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    let pixels = w as f64 * h as f64;
    let bar_ref = &bar;
    // Passes done in earlier chunks of this run (the bar counts the whole run).
    let base = AtomicU32::new(0);
    let base_ref = &base;
    let run_start = Instant::now();
    let progress = move |p: Progress| {
        let done = base_ref.load(Ordering::Relaxed) + p.spp_done;
        let elapsed = run_start.elapsed();
        let rate = done as f64 * pixels / elapsed.as_secs_f64().max(1e-9);
        if spp == u32::MAX {
            bar_ref.set_position(elapsed.as_millis() as u64);
            bar_ref.set_message(format!("{done} spp, {:.2} M samples/s", rate / 1e6));
        } else {
            bar_ref.set_position(done as u64);
            bar_ref.set_message(format!("{:.2} M samples/s", rate / 1e6));
        }
    };
    let checkpoint_path = args.checkpoint.clone().or_else(|| resume.as_ref().map(|(p, _)| p.clone()));
    let (scene_path, scene_hash, defines, integrator_override) = checkpoint_meta;
    let write_all = |buffer: &PassBuffer| -> anyhow::Result<()> {
        if let Some(path) = &checkpoint_path {
            let ckpt = PassCheckpoint {
                scene_path: scene_path.as_ref().map(|p| p.to_string_lossy().into_owned()),
                scene_hash,
                defines: defines.clone(),
                integrator: integrator_override.clone(),
                buffer: buffer.clone(),
            };
            ckpt.write(path).with_context(|| format!("writing checkpoint {}", path.display()))?;
        }
        let image = buffer.image();
        for out in &outputs {
            image_io::write_image(out, w, h, &image, args.exposure)
                .with_context(|| format!("writing {}", out.display()))?;
        }
        Ok(())
    };
    // With --checkpoint-every the run goes in chunks of N passes or T seconds; the
    // checkpoint and the images are written after each (and at the end).
    // Counted from the process's start (scene loading and the preprocess included).
    let budget = args.time.map(|t| Duration::from_secs_f64(t).saturating_sub(load_start.elapsed()));
    let mut buffer = match &resume {
        Some((_, c)) => c.buffer.clone(),
        None => PassBuffer::empty(scene.integrator.name(), seed, w, h),
    };
    let mut done = 0u32;
    let mut invalid = 0u64;
    // --variance: batches of passes (32 when the pass count allows; a budget is cut in 32).
    let mut variance = args.variance.as_ref().map(|_| BatchVariance::new(w as usize * h as usize));
    let (batch_passes, batch_time) = match (&variance, spp) {
        (None, _) => (0, None),
        (Some(_), u32::MAX) => (0, budget.map(|b| b / VARIANCE_BATCHES)),
        (Some(_), n) => (n.div_ceil(VARIANCE_BATCHES).min(n / 2).max(1), None),
    };
    let chunk_interrupted;
    loop {
        let remaining = spp - done;
        let mut chunk = if schedule.every_passes > 0 { remaining.min(schedule.every_passes) } else { remaining };
        if batch_passes > 0 {
            chunk = chunk.min(batch_passes);
        }
        let mut ropts = RenderOptions::new(chunk, seed);
        ropts.first_sample = first + done;
        let left = budget.map(|b| b.saturating_sub(run_start.elapsed()));
        let every_time = match (schedule.every_time, batch_time) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        ropts.time_limit = match (left, every_time) {
            (Some(l), Some(e)) => Some(l.min(e)),
            (l, e) => l.or(e),
        };
        ropts.stop = Some(&stop);
        ropts.progress = Some(&progress);
        let result = match &integrator {
            Some(integrator) => render::render(&scene, integrator, &ropts),
            None => {
                let IntegratorSettings::Bidir(b) = &scene.integrator else {
                    anyhow::bail!("internal error: integrator '{}' was not built", scene.integrator.name());
                };
                caustic::integrator::vcm::render(&scene, b, &ropts)
                    .map_err(|e| input_err(format!("{job_name}: {e}")))?
            }
        };
        // The passes of this chunk as a buffer, merged with those before.
        let mut part = PassBuffer::empty(scene.integrator.name(), seed, w, h);
        if result.spp_done > 0 {
            part.ranges.push((first + done, first + done + result.spp_done));
            part.data = result.film.data;
        }
        part.invalid_samples = result.invalid_samples;
        part.render_secs = result.elapsed.as_secs_f64();
        if let Some(v) = &mut variance {
            if result.spp_done > 0 {
                v.add_batch(&part.data);
            }
        }
        buffer.merge(&part).map_err(|e| anyhow::anyhow!("internal error: {e}"))?;
        done += result.spp_done;
        invalid += result.invalid_samples;
        base.store(done, Ordering::Relaxed);
        let stopped = stop.load(Ordering::SeqCst);
        let out_of_time = budget.is_some_and(|b| run_start.elapsed() >= b);
        let last = done >= spp || stopped || out_of_time || result.spp_done == 0;
        if last {
            chunk_interrupted = done < spp && (stopped || out_of_time || result.interrupted);
            break;
        }
        if schedule.every_passes > 0 || schedule.every_time.is_some() {
            write_all(&buffer)?;
        }
    }
    bar.finish_and_clear();
    write_all(&buffer)?;
    if let (Some(v), Some(path)) = (&variance, &args.variance) {
        write_variance(path, w, h, v)?;
    }
    if let (Some(Integrator::PhotonMap(pm)), false) = (&integrator, args.quiet) {
        let w = pm.work();
        let per = |n: u64| n as f64 / w.camera_samples.max(1) as f64;
        eprintln!(
            "caustic: per camera sample {:.2} light samples, {:.3} gather rays, {:.4} fallback gathers; \
             cache served {} points",
            per(w.light_samples),
            per(w.gather_rays),
            per(w.fallback_gathers),
            w.cache_served
        );
    }
    let elapsed = run_start.elapsed();
    let status = end_status(stop.load(Ordering::SeqCst) || preprocess_stopped, chunk_interrupted);
    if invalid > 0 {
        eprintln!("warning: {invalid} samples were NaN/Inf/negative and were replaced by black");
    }
    let resumed =
        if first > 0 { format!(" (resumed after {first}: {} in all)", buffer.passes()) } else { String::new() };
    eprintln!(
        "caustic: {status}: {done} spp{resumed} in {:.2}s ({:.3} M samples/s), wrote {}{}",
        elapsed.as_secs_f64(),
        done as f64 * pixels / elapsed.as_secs_f64().max(1e-9) / 1e6,
        outputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "),
        checkpoint_path.map(|p| format!(" and checkpoint {}", p.display())).unwrap_or_default()
    );
    Ok(())
}

/// `--resume FILE` of a pass checkpoint (path, photonmapper, the bidirectional family):
/// rebuilds the job from it, refusing anything that differs, and renders the passes after
/// those it holds.
fn resume_passes_command(
    args: &RenderArgs,
    defines: &[(String, String)],
    ckpt: &Path,
    start: Instant,
) -> anyhow::Result<()> {
    let c = PassCheckpoint::read(ckpt).map_err(input_err)?;
    let name = ckpt.display();
    if !args.define.is_empty() && defines != c.defines.as_slice() {
        return Err(input_err(format!("{name}: -D values come from the checkpoint; leave -D out to resume")));
    }
    if let Some(i) = &args.integrator {
        // Compare canonical names (bpm = vcm:bpm, ptracer = lighttracer).
        let canonical = IntegratorSettings::from_name(i).map(|s| s.name());
        if canonical != Some(c.buffer.integrator.as_str()) {
            return Err(input_err(format!(
                "{name}: the checkpoint is a '{}' render; --integrator {i} cannot resume it",
                c.buffer.integrator
            )));
        }
    }
    if args.seed.is_some_and(|s| s != c.buffer.seed) {
        return Err(input_err(format!("{name}: the checkpoint was rendered with --seed {}", c.buffer.seed)));
    }
    if c.buffer.ranges.len() > 1 || c.buffer.ranges.first().is_some_and(|r| r.0 != 0) {
        return Err(input_err(format!(
            "{name}: the checkpoint holds passes {:?}, not one run from 0; merge such buffers with the Python API",
            c.buffer.ranges
        )));
    }
    let stored = c.scene_path.as_ref().map(PathBuf::from);
    if let Some(given) = &args.scene {
        if !stored.as_ref().is_some_and(|s| given.canonicalize().is_ok_and(|g| g == *s)) {
            return Err(input_err(format!(
                "{}: not the scene of checkpoint {name}; leave the scene out to resume",
                given.display()
            )));
        }
    }
    let job = load_job(stored.as_deref(), &c.defines, c.integrator.as_deref())?;
    if job.scene_hash != c.scene_hash {
        return Err(input_err(format!(
            "the scene changed since checkpoint {name} was written; resuming needs the same scene"
        )));
    }
    if job.scene.integrator.is_progressive() {
        return Err(input_err(format!(
            "{name}: a pass checkpoint of the progressive integrator '{}' (the progressive integrators resume from their own checkpoints)",
            job.scene.integrator.name()
        )));
    }
    if job.scene.integrator.name() != c.buffer.integrator
        || (job.scene.camera.width, job.scene.camera.height) != (c.buffer.width, c.buffer.height)
    {
        return Err(input_err(format!(
            "{name}: the checkpoint is a {}x{} '{}' render; the job is a {}x{} '{}' one",
            c.buffer.width,
            c.buffer.height,
            c.buffer.integrator,
            job.scene.camera.width,
            job.scene.camera.height,
            job.scene.integrator.name()
        )));
    }
    let outputs = output_paths(args, &job.stem);
    render_job(args, job, outputs, Some((ckpt.to_path_buf(), c)), start)
}

/// `--ray ADDRESS`: hands the render to the Python package's Ray driver, which submits
/// batches of passes as tasks, merges them as they arrive and writes the outputs.
fn ray_command(args: &RenderArgs, defaults: &[(String, String)], address: &str) -> anyhow::Result<()> {
    for (flag, given) in [
        ("--resume", args.resume.is_some()),
        ("--checkpoint", args.checkpoint.is_some()),
        ("--checkpoint-every", args.checkpoint_every.is_some()),
        ("--variance", args.variance.is_some()),
        ("--radius-image", args.radius_image.is_some()),
        ("--pass-log", args.pass_log.is_some()),
        ("--mse-reference", args.mse_reference.is_some()),
        ("--threads", args.threads.is_some()),
    ] {
        if given {
            return Err(input_err(format!("{flag} does not apply to a render on Ray (--ray)")));
        }
    }
    if args.spp.is_some() && args.passes.is_some() {
        return Err(input_err("--ray counts passes: give --spp or --passes, not both"));
    }
    let passes = match (args.spp, args.passes) {
        (Some(n), _) => Some(n as i64),
        (None, Some(p)) if p < 1 => return Err(input_err(format!("--passes expects a count ≥ 1 with --ray; got {p}"))),
        (None, p) => p,
    };
    let python = std::env::var("CAUSTIC_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let mut cmd = std::process::Command::new(&python);
    cmd.args(["-m", "caustic.distributed"]);
    if let Some(scene) = &args.scene {
        cmd.arg(scene);
    }
    if address != "local" {
        cmd.args(["--address", address]);
    }
    if let Some(i) = job_integrator(args) {
        cmd.args(["--integrator", i]);
    }
    if let Some(p) = passes {
        cmd.args(["--passes", &p.to_string()]);
    }
    if let Some(t) = args.time {
        cmd.args(["--time", &t.to_string()]);
    }
    if let Some(b) = args.ray_batch {
        cmd.args(["--batch", &b.to_string()]);
    }
    if let Some(s) = args.seed {
        cmd.args(["--seed", &s.to_string()]);
    }
    for (k, v) in defaults {
        cmd.args(["-D", &format!("{k}={v}")]);
    }
    for o in &args.output {
        cmd.arg("-o").arg(o);
    }
    if args.quiet {
        cmd.arg("-q");
    }
    if args.exposure != 0.0 {
        eprintln!("warning: --exposure is not applied by the Ray driver; PNG output uses exposure 0");
    }
    let status = cmd.status().map_err(|e| {
        anyhow::anyhow!("--ray needs Python with the caustic package and ray (`pip install . ray` in the caustic repository): cannot run '{python}': {e}")
    })?;
    match status.code() {
        Some(0) => Ok(()),
        Some(2) => Err(input_err("the Ray render failed on bad input (see above)")),
        Some(c) => Err(anyhow::anyhow!(
            "the Ray render failed (exit {c}; see the messages above — it runs in '{python}', which needs the \
             caustic package and ray: `pip install . ray` in the caustic repository)"
        )),
        None => Err(anyhow::anyhow!("the Ray driver was killed by a signal")),
    }
}

/// A loaded scene and what a checkpoint needs to load it again.
struct Job {
    scene: caustic::scene::Scene,
    /// Names the default outputs.
    stem: String,
    /// The scene file, canonical; `None` for the built-in scene.
    scene_path: Option<PathBuf>,
    /// FNV-1a 64 of the scene file's bytes.
    scene_hash: u64,
    defines: Vec<(String, String)>,
    integrator: Option<String>,
}

/// Loads the scene (the built-in one when `path` is `None`) and applies `--integrator`.
/// The integrator of the built-in job (`caustic render` with no scene): the photon mapper.
/// Measured on the default scene at its 256² on 2 cores (bench/RESULTS.md, "The first image"):
/// in 10 s of wall time it reaches a relative MSE of 1.4e-3 against 2.6e-3 for sppm, 4.1e-3
/// for vcm, 8.0e-3 for bdpt and 1.8e-2 for the path tracer, with the caustic under the glass
/// sphere clean; at the scene's 64 spp it takes about 8 s. The scene file itself keeps Mitsuba's
/// `path`, so Mitsuba 3 loads it unchanged.
const BUILT_IN_JOB_INTEGRATOR: &str = "photonmapper";

/// The integrator the job uses: `--integrator`, else the built-in job's for the built-in
/// scene, else the scene's own (None).
fn job_integrator(args: &RenderArgs) -> Option<&str> {
    match (&args.integrator, &args.scene) {
        (Some(i), _) => Some(i.as_str()),
        (None, None) => Some(BUILT_IN_JOB_INTEGRATOR),
        (None, Some(_)) => None,
    }
}

fn load_job(path: Option<&Path>, defines: &[(String, String)], integrator: Option<&str>) -> anyhow::Result<Job> {
    let opts = LoadOptions { defaults: defines.to_vec() };
    let (loaded, stem, scene_path, scene_hash) = match path {
        Some(path) => {
            let bytes = std::fs::read(path)
                .map_err(|e| input_err(format!("{}: cannot read scene file: {e}", path.display())))?;
            let l = xml::load_file(path, &opts).map_err(|e| input_err(e.to_string()))?;
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("caustic").to_string();
            let canonical = path.canonicalize().map_err(|e| input_err(format!("{}: {e}", path.display())))?;
            (l, stem, Some(canonical), checkpoint::fnv1a64(&bytes))
        }
        None => {
            let l = xml::load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, Path::new("."), &opts)
                .map_err(|e| input_err(e.to_string()))?;
            (l, "caustic".to_string(), None, checkpoint::fnv1a64(DEFAULT_SCENE_XML.as_bytes()))
        }
    };
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let mut scene = loaded.scene;
    if let Some(name) = integrator {
        let chosen = IntegratorSettings::from_name(name).ok_or_else(|| {
            input_err(format!(
                "unknown integrator '{name}' (expected one of: {})",
                IntegratorSettings::NAMES.join(", ")
            ))
        })?;
        // The path space stays the scene's: its max_depth and rr_depth carry over.
        let (max_depth, rr_depth) = scene.integrator.depths();
        scene.integrator = chosen.with_depths(max_depth, rr_depth);
    }
    Ok(Job {
        scene,
        stem,
        scene_path,
        scene_hash,
        defines: defines.to_vec(),
        integrator: integrator.map(str::to_string),
    })
}

fn output_paths(args: &RenderArgs, stem: &str) -> Vec<PathBuf> {
    if args.output.is_empty() {
        vec![PathBuf::from(format!("{stem}.exr")), PathBuf::from(format!("{stem}.png"))]
    } else {
        args.output.clone()
    }
}

/// `--resume FILE`: rebuilds the job from the checkpoint, refusing anything that differs.
fn resume_command(args: &RenderArgs, defines: &[(String, String)], ckpt: &Path, start: Instant) -> anyhow::Result<()> {
    let is_pass = std::fs::File::open(ckpt).ok().and_then(|mut f| {
        let mut head = [0u8; 8];
        std::io::Read::read_exact(&mut f, &mut head).ok().map(|_| PassCheckpoint::is_pass_checkpoint(&head))
    });
    if is_pass == Some(true) {
        return resume_passes_command(args, defines, ckpt, start);
    }
    let (meta, state) = checkpoint::read(ckpt).map_err(input_err)?;
    let c = ckpt.display();
    if !args.define.is_empty() && defines != meta.defines.as_slice() {
        let stored: Vec<String> = meta.defines.iter().map(|(k, v)| format!("-D {k}={v}")).collect();
        return Err(input_err(format!(
            "{c}: -D values come from the checkpoint ({}); leave -D out to resume",
            if stored.is_empty() { "none".to_string() } else { stored.join(" ") }
        )));
    }
    if let Some(name) = &args.integrator {
        if name != meta.settings.method.name() {
            return Err(input_err(format!(
                "{c}: the checkpoint is a '{}' render; --integrator {name} cannot resume it",
                meta.settings.method.name()
            )));
        }
    }
    if let Some(seed) = args.seed {
        if seed != state.seed {
            return Err(input_err(format!("{c}: the checkpoint was rendered with --seed {}, not {seed}", state.seed)));
        }
    }
    let stored = meta.scene_path.as_ref().map(PathBuf::from);
    match (&args.scene, &stored) {
        (Some(given), Some(stored)) => {
            let same = given.canonicalize().is_ok_and(|g| g == *stored);
            if !same {
                return Err(input_err(format!(
                    "{}: not the scene of checkpoint {c} ({}); leave the scene out to resume",
                    given.display(),
                    stored.display()
                )));
            }
        }
        (Some(given), None) => {
            return Err(input_err(format!(
                "{}: checkpoint {c} is a render of the built-in default scene; leave the scene out to resume",
                given.display()
            )));
        }
        _ => {}
    }
    let job = load_job(stored.as_deref(), &meta.defines, meta.integrator.as_deref())?;
    if job.scene_hash != meta.scene_hash {
        let scene = stored.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| DEFAULT_SCENE_NAME.to_string());
        return Err(input_err(format!(
            "{scene}: the scene changed since checkpoint {c} was written (FNV-1a {:016x}, checkpoint {:016x}); \
             resuming needs the same scene",
            job.scene_hash, meta.scene_hash
        )));
    }
    if !job.scene.integrator.is_progressive() {
        return Err(input_err(format!(
            "{c}: the scene's integrator is '{}', not a progressive one",
            job.scene.integrator.name()
        )));
    }
    let outputs = output_paths(args, &job.stem);
    progressive_command(args, job, outputs, Some((ckpt.to_path_buf(), meta, state)), start)
}

/// `--checkpoint-every N` (passes) or `Ns` (seconds).
fn parse_every(value: Option<&str>) -> anyhow::Result<OutputSchedule> {
    let mut schedule = OutputSchedule::default();
    let Some(v) = value else { return Ok(schedule) };
    let bad =
        || input_err(format!("--checkpoint-every expects a pass count N or seconds Ns (e.g. 10 or 30s), got '{v}'"));
    let t = v.trim();
    if let Some(secs) = t.strip_suffix('s') {
        let secs: f64 = secs.trim().parse().map_err(|_| bad())?;
        if !(secs > 0.0) || !secs.is_finite() {
            return Err(bad());
        }
        schedule.every_time = Some(Duration::from_secs_f64(secs));
    } else {
        let n: u32 = t.parse().map_err(|_| bad())?;
        if n == 0 {
            return Err(bad());
        }
        schedule.every_passes = n;
    }
    Ok(schedule)
}

/// Everything written at an output point: image(s), radius image, checkpoint (each atomic).
struct ProgressiveOutputs<'a> {
    images: &'a [PathBuf],
    exposure: f32,
    radius_image: Option<&'a Path>,
    checkpoint: &'a Path,
    meta: &'a CheckpointMeta,
}

impl ProgressiveOutputs<'_> {
    fn write(&self, state: &ProgressiveState, image: Option<&[Color]>) -> anyhow::Result<()> {
        let computed;
        let image = match image {
            Some(i) => i,
            None => {
                computed = state.image();
                &computed
            }
        };
        let (w, h) = (state.width, state.height);
        for out in self.images {
            image_io::write_image(out, w, h, image, self.exposure)
                .with_context(|| format!("writing {}", out.display()))?;
        }
        if let Some(path) = self.radius_image {
            let radius: Vec<Color> = state.radius_image().into_iter().map(Color::splat).collect();
            image_io::write_image(path, w, h, &radius, 0.0).with_context(|| format!("writing {}", path.display()))?;
        }
        checkpoint::write(self.checkpoint, self.meta, state)
            .with_context(|| format!("writing checkpoint {}", self.checkpoint.display()))?;
        Ok(())
    }

    fn names(&self) -> String {
        let mut v: Vec<String> = self.images.iter().map(|p| p.display().to_string()).collect();
        if let Some(p) = self.radius_image {
            v.push(p.display().to_string());
        }
        v.push(self.checkpoint.display().to_string());
        v.join(", ")
    }
}

/// The `--pass-log` file: a header, then one tab-separated line per pass, flushed each pass.
struct PassLog {
    file: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
}

impl PassLog {
    /// A fresh log, or (resuming) appended to an existing one.
    fn open(path: &Path, append: bool, with_mse: bool) -> anyhow::Result<PassLog> {
        let existing = append && path.metadata().is_ok_and(|m| m.len() > 0);
        let file = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .append(append)
            .truncate(!append)
            .open(path)
            .with_context(|| format!("opening pass log {}", path.display()))?;
        let mut log = PassLog { file: std::io::BufWriter::new(file), path: path.to_path_buf() };
        if !existing {
            let header = "pass\tseconds\tmean_radius\tphotons_emitted\tphotons_stored";
            let r = if with_mse { writeln!(log.file, "{header}\tmse") } else { writeln!(log.file, "{header}") };
            r.and_then(|_| log.file.flush()).with_context(|| format!("writing pass log {}", path.display()))?;
        }
        Ok(log)
    }

    fn line(&mut self, state: &ProgressiveState, stats: &PassStats, mse: Option<f64>) -> anyhow::Result<()> {
        let mut r = write!(
            self.file,
            "{}\t{:.6}\t{:.6e}\t{}\t{}",
            stats.pass, state.elapsed_secs, stats.mean_radius, state.photons_emitted, stats.photons_stored
        );
        if let Some(m) = mse {
            r = r.and_then(|_| write!(self.file, "\t{m:.6e}"));
        }
        r.and_then(|_| writeln!(self.file))
            .and_then(|_| self.file.flush())
            .with_context(|| format!("writing pass log {}", self.path.display()))
    }
}

/// Mean over pixels and channels of the squared difference.
fn mse(image: &[Color], reference: &[Color]) -> f64 {
    let sum: f64 = image
        .iter()
        .zip(reference)
        .map(|(a, b)| {
            let (dr, dg, db) = ((a.r - b.r) as f64, (a.g - b.g) as f64, (a.b - b.b) as f64);
            dr * dr + dg * dg + db * db
        })
        .sum();
    sum / (3.0 * image.len().max(1) as f64)
}

/// 1234567 → "1.23M".
fn si(n: u64) -> String {
    match n {
        0..=9_999 => n.to_string(),
        10_000..=999_999 => format!("{:.1}k", n as f64 / 1e3),
        1_000_000..=999_999_999 => format!("{:.2}M", n as f64 / 1e6),
        _ => format!("{:.2}G", n as f64 / 1e9),
    }
}

fn hms(d: Duration) -> String {
    let s = d.as_secs();
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// Renders a progressive integrator pass by pass through [`driver::run`], writing the outputs
/// after passes 1, 2, 4, … (and per `--checkpoint-every`) and at the end.
fn progressive_command(
    args: &RenderArgs,
    mut job: Job,
    outputs: Vec<PathBuf>,
    resume: Option<(PathBuf, CheckpointMeta, ProgressiveState)>,
    start: Instant,
) -> anyhow::Result<()> {
    let name = job.scene.integrator.name();
    if args.spp.is_some() {
        return Err(input_err(format!(
            "--spp does not apply to the progressive integrator '{name}': use --passes N (each pass traces \
             photons_per_pass photons and one eye sample per pixel) or --time SECONDS"
        )));
    }
    let IntegratorSettings::Progressive(scene_settings) = &job.scene.integrator else {
        return Err(anyhow::anyhow!("internal error: '{name}' is not progressive"));
    };
    // A resume continues with the stored settings (bit-identical passes), --passes aside.
    let mut settings: ProgressiveSettings = match &resume {
        Some((_, meta, _)) => meta.settings.clone(),
        None => scene_settings.clone(),
    };
    if let Some(p) = args.passes {
        if p == 0 || p < -1 {
            return Err(input_err(format!("--passes expects a pass count ≥ 1, or -1 for no limit; got {p}")));
        }
        settings.passes = p;
    }
    let max_passes = if settings.passes < 0 { None } else { Some(u32::try_from(settings.passes).unwrap_or(u32::MAX)) };
    if max_passes == Some(0) {
        return Err(input_err("the scene asks for passes = 0: nothing to render (use --passes N)"));
    }
    let schedule = parse_every(args.checkpoint_every.as_deref())?;
    if let Some(p) = &args.variance {
        if settings.method != ProgressiveMethod::Pppm {
            return Err(input_err(format!(
                "--variance needs independent passes; '{name}' passes are not (each one updates the per-pixel \
                 statistics the previous one left): use pppm, whose passes are independent"
            )));
        }
        if resume.is_some() {
            return Err(input_err(
                "--variance cannot continue a --resume: the checkpoint keeps the passes' sums, not their batches",
            ));
        }
        check_hdr_extension(p, "variance image")?;
    }
    if let Some(p) = &args.radius_image {
        check_hdr_extension(p, "radius image")?;
    }
    let (w, h) = (job.scene.camera.width, job.scene.camera.height);
    let reference = match &args.mse_reference {
        Some(p) => {
            let img = image_io::read_image(p, false).map_err(|e| input_err(e.to_string()))?;
            if (img.width, img.height) != (w as usize, h as usize) {
                return Err(input_err(format!(
                    "{}: the reference is {}x{} but the render is {w}x{h}",
                    p.display(),
                    img.width,
                    img.height
                )));
            }
            Some(img.data)
        }
        None => None,
    };
    let checkpoint_path = match (&args.checkpoint, &resume) {
        (Some(p), _) => p.clone(),
        (None, Some((p, _, _))) => p.clone(),
        (None, None) => outputs[0].with_extension("ckpt"),
    };
    let seed = match &resume {
        Some((_, _, state)) => state.seed,
        None => args.seed.unwrap_or(job.scene.seed),
    };
    job.scene.seed = seed;
    let meta = CheckpointMeta {
        scene_path: job.scene_path.as_ref().map(|p| p.to_string_lossy().into_owned()),
        scene_hash: job.scene_hash,
        defines: job.defines.clone(),
        integrator: job.integrator.clone(),
        settings: settings.clone(),
    };
    let resumed_from = resume.as_ref().map(|(p, _, s)| (p.clone(), s.passes));
    let scene = &job.scene;
    let mut renderer = match resume {
        Some((ckpt, _, state)) => ProgressiveRenderer::from_state(scene, settings.clone(), state)
            .map_err(|e| input_err(format!("{}: {e}", ckpt.display())))?,
        None => ProgressiveRenderer::new(scene, settings.clone(), seed),
    };
    let mut log = match &args.pass_log {
        Some(p) => Some(PassLog::open(p, resumed_from.is_some(), reference.is_some())?),
        None => None,
    };

    if !args.quiet {
        eprintln!(
            "caustic: {} shapes, {} lights, {w}x{h} pixels, integrator '{name}', {} photons per pass, loaded in {:.2}s",
            scene.shapes.len(),
            scene.lights.len(),
            si(settings.photons_per_pass as u64),
            start.elapsed().as_secs_f64()
        );
    }
    if let Some((p, done)) = &resumed_from {
        eprintln!("caustic: resuming {} at pass {done}", p.display());
    }
    let done_before = renderer.state().passes;
    if let Some(m) = max_passes.filter(|&m| done_before >= m) {
        eprintln!("caustic: the checkpoint already has {done_before} of {m} passes; use --passes N to render more");
    }
    if max_passes.is_none() && args.time.is_none() {
        eprintln!(
            "caustic: no pass count (--passes) or time budget (--time): rendering until Ctrl-C; the image and \
             checkpoint are written after passes 1, 2, 4, 8, … and at the end"
        );
    }

    // Ctrl-C: the first stops after the current pass and writes everything; a second one
    // exits at once.
    let stop = install_ctrlc_handler();

    let time_limit = args.time.map(|t| Duration::from_secs_f64(t).saturating_sub(start.elapsed()));
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else if let Some(m) = max_passes {
        let b = ProgressBar::new(m as u64);
        b.set_position(done_before as u64);
        b.set_style(
            ProgressStyle::with_template("[{elapsed_precise}] {wide_bar} {pos}/{len} passes, {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else if let Some(t) = time_limit {
        let b = ProgressBar::new(t.as_millis().max(1) as u64);
        b.set_style(
            ProgressStyle::with_template("[{elapsed_precise}] {wide_bar} time budget, {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    } else {
        let b = ProgressBar::new_spinner();
        b.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg} (until Ctrl-C)")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        b
    };
    bar.set_message("first pass…");
    bar.tick();

    let outs = ProgressiveOutputs {
        images: &outputs,
        exposure: args.exposure,
        radius_image: args.radius_image.as_deref(),
        checkpoint: &checkpoint_path,
        meta: &meta,
    };
    let session_start = Instant::now();
    let mut write_error: Option<anyhow::Error> = None;
    let mut written_pass: Option<u32> = None;
    // --variance (pppm): every pass is a batch; its image is n·mean_n − (n − 1)·mean_{n−1}.
    let mut variance = args.variance.as_ref().map(|_| (BatchVariance::new(w as usize * h as usize), Vec::new()));
    let mut on_pass = |r: &ProgressiveRenderer, stats: &PassStats, due: bool| {
        if write_error.is_some() {
            return;
        }
        let state = r.state();
        let image = if due || reference.is_some() || variance.is_some() { Some(r.image()) } else { None };
        if let (Some((v, previous)), Some(img)) = (&mut variance, &image) {
            let n = state.passes as f32;
            let pass: Vec<Color> = if previous.is_empty() {
                img.clone()
            } else {
                img.iter().zip(previous.iter()).map(|(&a, &b): (&Color, &Color)| a * n - b * (n - 1.0)).collect()
            };
            v.add_image(&pass, 1.0);
            *previous = img.clone();
        }
        let mut result = Ok(());
        if let Some(log) = &mut log {
            let mse = reference.as_deref().zip(image.as_deref()).map(|(rf, img)| mse(img, rf));
            result = log.line(state, stats, mse);
        }
        let elapsed = session_start.elapsed();
        let per_pass = elapsed.as_secs_f64() / (state.passes - done_before).max(1) as f64;
        let eta_passes = max_passes.map(|m| Duration::from_secs_f64(per_pass * m.saturating_sub(state.passes) as f64));
        let eta_time = time_limit.map(|t| t.saturating_sub(elapsed));
        let eta = match (eta_passes, eta_time) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        match (max_passes, time_limit) {
            (Some(_), _) => bar.set_position(state.passes as u64),
            (None, Some(_)) => bar.set_position(elapsed.as_millis() as u64),
            _ => {}
        }
        bar.set_message(format!(
            "{}{} photons, mean radius {:.3e}{}",
            if max_passes.is_none() { format!("pass {}, ", state.passes) } else { String::new() },
            si(state.photons_emitted),
            stats.mean_radius,
            eta.map(|e| format!(", ETA {}", hms(e))).unwrap_or_default()
        ));
        if due && result.is_ok() {
            result = outs.write(state, image.as_deref());
            if result.is_ok() {
                written_pass = Some(state.passes);
            }
        }
        if let Err(e) = result {
            write_error = Some(e);
            stop.store(true, Ordering::SeqCst);
        }
    };
    let run_opts = RunOptions { max_passes, time_limit, stop: Some(&stop), schedule };
    let result = driver::run(&mut renderer, &run_opts, &mut on_pass);
    bar.finish_and_clear();
    if let Some(e) = write_error {
        return Err(e);
    }
    let state = renderer.state();
    // Zero passes this run (already complete, or stopped before the first): write anyway.
    if written_pass != Some(state.passes) {
        outs.write(state, None)?;
    }
    if let (Some((v, _)), Some(path)) = (&variance, &args.variance) {
        write_variance(path, w, h, v)?;
    }
    let status = end_status(stop.load(Ordering::SeqCst), result.interrupted);
    eprintln!(
        "caustic: {status}: {} passes ({} this run) in {:.2}s, {} photons, mean radius {:.4e}, wrote {}",
        state.passes,
        result.passes_this_run,
        result.elapsed.as_secs_f64(),
        si(state.photons_emitted),
        state.mean_radius(),
        outs.names()
    );
    Ok(())
}

/// Batches of passes that --variance aims for.
const VARIANCE_BATCHES: u32 = 32;

/// An HDR output (.exr or .pfm) or an input error naming it.
fn check_hdr_extension(p: &Path, what: &str) -> anyhow::Result<()> {
    let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if !matches!(ext.as_str(), "exr" | "pfm") {
        return Err(input_err(format!("{}: unsupported {what} format '{ext}' (expected .exr or .pfm)", p.display())));
    }
    Ok(())
}

/// Writes the variance of the mean from the batches (a warning when they are few).
fn write_variance(path: &Path, w: u32, h: u32, v: &BatchVariance) -> anyhow::Result<()> {
    let batches = v.min_batches();
    if batches < 8 {
        eprintln!(
            "warning: --variance: some pixels have only {batches} batches of passes; the variance is {}",
            if batches < 2 { "0 there (unknown)" } else { "a rough estimate there" }
        );
    }
    image_io::write_image(path, w, h, &v.variance_of_mean(), 0.0).with_context(|| format!("writing {}", path.display()))
}

/// Ctrl-C: the first press sets the returned flag (the render stops at its next check and
/// writes what it computed); a second one exits at once with status 130.
fn install_ctrlc_handler() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let presses = Arc::new(AtomicU32::new(0));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if presses.fetch_add(1, Ordering::SeqCst) >= 1 {
                std::process::exit(130);
            }
            stop.store(true, Ordering::SeqCst);
        });
    }
    stop
}

/// How a render ended, for the final message: Ctrl-C, the time budget, or completion.
fn end_status(stopped: bool, interrupted: bool) -> &'static str {
    if stopped {
        "interrupted"
    } else if interrupted {
        "time budget reached"
    } else {
        "done"
    }
}
