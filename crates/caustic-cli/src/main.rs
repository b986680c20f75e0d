//! `caustic` — the command-line renderer.
//!
//! Exit codes: 0 success (also after Ctrl-C or a time budget: the partial image is written),
//! 1 runtime failure (e.g. the output could not be written), 2 bad input (scene errors, bad
//! arguments).

// `!(x > 0.0)` is used on purpose: unlike `x <= 0.0` it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use anyhow::Context;
use caustic::estimator::{Estimator, ProgressiveEstimator};
use caustic::image_io;
use caustic::integrator::irradiance_cache::CacheProgress;
use caustic::integrator::photon_map::preprocess_budget;
use caustic::integrator::photon_map::Preprocess;
use caustic::integrator::IntegratorSettings;
use caustic::job::{self, Overrides, RenderJob};
use caustic::math::Color;
use caustic::passes::{BatchVariance, PassBuffer, PassCheckpoint};
use caustic::photon::TraceProgress;
use caustic::progressive::checkpoint::{self, CheckpointMeta};
use caustic::progressive::{PassStats, ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings, ProgressiveState};
use caustic::render::Progress;
use caustic::render::{OutputSchedule, RunOptions};
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::LoadOptions;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

mod pass_render;
mod progressive;
mod ray;

use pass_render::{render_job, resume_passes_command};
use progressive::progressive_command;
use ray::ray_command;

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
    /// Time budget in seconds for the whole process (without --spp it renders until the budget is used up): per-pixel integrators stop at it after the tiles in flight and keep the finished tiles of the unfinished pass in the image; the progressive and bidirectional ones start no pass that would end after it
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
    /// Set an integrator parameter (e.g. -P max_depth=8 -P photons_per_pass=20000), with the
    /// names and checks of the scene file's `<integrator>`: over the scene's own parameters,
    /// or over --integrator's defaults.
    #[arg(short = 'P', value_name = "NAME=VALUE")]
    param: Vec<String>,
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
    let job = load_job(args.scene.as_deref(), &defaults, job_integrator(&args), &args.param)?;
    let outputs = output_paths(&args, &job.stem);
    if job.render.integrator.is_progressive() {
        return progressive_command(&args, job, outputs, None, start);
    }
    render_job(&args, job, outputs, None, start)
}

/// A loaded scene and what a checkpoint needs to load it again.
struct Job {
    scene: caustic::scene::Scene,
    /// Integrator settings, spp and seed (the file's, with --integrator and -P applied).
    render: RenderJob,
    /// Names the default outputs.
    stem: String,
    /// The scene file, canonical; `None` for the built-in scene.
    scene_path: Option<PathBuf>,
    /// FNV-1a 64 of the scene file's bytes.
    scene_hash: u64,
    defines: Vec<(String, String)>,
    integrator: Option<String>,
    /// `-P NAME=VALUE` arguments, as given.
    params: Vec<String>,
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

fn load_job(
    path: Option<&Path>,
    defines: &[(String, String)],
    integrator: Option<&str>,
    params: &[String],
) -> anyhow::Result<Job> {
    let opts = LoadOptions { defaults: defines.to_vec() };
    let ov = Overrides::with_cli_params(integrator, params).map_err(|e| input_err(e.to_string()))?;
    let (loaded, stem, scene_path, scene_hash) = match path {
        Some(path) => {
            let bytes = std::fs::read(path)
                .map_err(|e| input_err(format!("{}: cannot read scene file: {e}", path.display())))?;
            let l = job::load_file(path, &opts, &ov).map_err(|e| input_err(e.to_string()))?;
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("caustic").to_string();
            let canonical = path.canonicalize().map_err(|e| input_err(format!("{}: {e}", path.display())))?;
            (l, stem, Some(canonical), checkpoint::fnv1a64(&bytes))
        }
        None => {
            let l = job::load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, Path::new("."), &opts, &ov)
                .map_err(|e| input_err(e.to_string()))?;
            (l, "caustic".to_string(), None, checkpoint::fnv1a64(DEFAULT_SCENE_XML.as_bytes()))
        }
    };
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    Ok(Job {
        scene: loaded.scene,
        render: loaded.job,
        stem,
        scene_path,
        scene_hash,
        defines: defines.to_vec(),
        integrator: integrator.map(str::to_string),
        params: params.to_vec(),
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
    if !args.param.is_empty() {
        return Err(input_err(format!(
            "{c}: the integrator's settings come from the checkpoint; leave -P out to resume"
        )));
    }
    let job = load_job(stored.as_deref(), &meta.defines, meta.integrator.as_deref(), &[])?;
    if job.scene_hash != meta.scene_hash {
        let scene = stored.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| DEFAULT_SCENE_NAME.to_string());
        return Err(input_err(format!(
            "{scene}: the scene changed since checkpoint {c} was written (FNV-1a {:016x}, checkpoint {:016x}); \
             resuming needs the same scene",
            job.scene_hash, meta.scene_hash
        )));
    }
    if !job.render.integrator.is_progressive() {
        return Err(input_err(format!(
            "{c}: the scene's integrator is '{}', not a progressive one",
            job.render.integrator.name()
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

/// An HDR output (.exr or .pfm) or an input error naming it.
fn check_hdr_extension(p: &Path, what: &str) -> anyhow::Result<()> {
    let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if !matches!(ext.as_str(), "exr" | "pfm") {
        return Err(input_err(format!("{}: unsupported {what} format '{ext}' (expected .exr or .pfm)", p.display())));
    }
    Ok(())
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
