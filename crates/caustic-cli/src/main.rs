//! `caustic` — the command-line renderer.
//!
//! Exit codes: 0 success (also after Ctrl-C or a time budget: the partial image is written),
//! 1 runtime failure (e.g. the output could not be written), 2 bad input (scene errors, bad
//! arguments).

// `!(x > 0.0)` is used on purpose: unlike `x <= 0.0` it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use anyhow::Context;
use caustic::image_io;
use caustic::integrator::{Integrator, IntegratorSettings};
use caustic::photon::TraceProgress;
use caustic::render::{self, Progress, RenderOptions};
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::{self, LoadOptions};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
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
    /// Integrator to use instead of the scene's `<integrator>` (with default settings).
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

    let opts = LoadOptions { defaults };
    let load_start = Instant::now();
    let (loaded, stem) = match &args.scene {
        Some(path) => {
            let l = xml::load_file(path, &opts).map_err(|e| input_err(e.to_string()))?;
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("caustic").to_string();
            (l, stem)
        }
        None => {
            let l = xml::load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, Path::new("."), &opts)
                .map_err(|e| input_err(e.to_string()))?;
            (l, "caustic".to_string())
        }
    };
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let mut scene = loaded.scene;
    if let Some(name) = &args.integrator {
        scene.integrator = IntegratorSettings::from_name(name).ok_or_else(|| {
            input_err(format!(
                "unknown integrator '{name}' (expected one of: {})",
                IntegratorSettings::NAMES.join(", ")
            ))
        })?;
    }
    let outputs: Vec<PathBuf> = if args.output.is_empty() {
        vec![PathBuf::from(format!("{stem}.exr")), PathBuf::from(format!("{stem}.png"))]
    } else {
        args.output.clone()
    };

    let spp = match (args.spp, args.time) {
        (Some(s), _) => s,
        (None, Some(_)) => u32::MAX,
        (None, None) => scene.spp.max(1),
    };
    let seed = args.seed.unwrap_or(scene.seed);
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
    let stop = Arc::new(AtomicBool::new(false));
    let presses = Arc::new(AtomicU32::new(0));
    {
        let stop = stop.clone();
        let presses = presses.clone();
        let _ = ctrlc::set_handler(move || {
            if presses.fetch_add(1, Ordering::SeqCst) >= 1 {
                std::process::exit(130);
            }
            stop.store(true, Ordering::SeqCst);
        });
    }

    // The integrator's preprocess (photon tracing) shows its own progress; Ctrl-C ends it
    // early and the render goes on with the photons traced so far.
    let preprocess_start = Instant::now();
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
        // The time budget covers the whole job: photon tracing stops when it runs out, and
        // rendering gets what is left (at least one pass).
        let integrator =
            Integrator::build(&scene, Some(&stop), Some(&trace_progress), args.time.map(Duration::from_secs_f64));
        spinner.finish_and_clear();
        if let Integrator::PhotonMap(pm) = &integrator {
            if !args.quiet {
                eprintln!(
                    "caustic: photon maps: {} global, {} caustic photons in {:.2}s{}",
                    pm.global_map().len(),
                    pm.caustic_map().len(),
                    start.elapsed().as_secs_f64(),
                    if pm.interrupted { " (interrupted)" } else { "" }
                );
            }
        }
        for w in integrator.warnings() {
            eprintln!("warning: {w}");
        }
        integrator
    };

    let preprocess_time = preprocess_start.elapsed();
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
    let progress = move |p: Progress| {
        let rate = p.spp_done as f64 * pixels / p.elapsed.as_secs_f64().max(1e-9);
        if spp == u32::MAX {
            bar_ref.set_position(p.elapsed.as_millis() as u64);
            bar_ref.set_message(format!("{} spp, {:.2} M samples/s", p.spp_done, rate / 1e6));
        } else {
            bar_ref.set_position(p.spp_done as u64);
            bar_ref.set_message(format!("{:.2} M samples/s", rate / 1e6));
        }
    };
    let mut ropts = RenderOptions::new(spp, seed);
    ropts.time_limit = args.time.map(|t| Duration::from_secs_f64(t).saturating_sub(preprocess_time));
    ropts.stop = Some(&stop);
    ropts.progress = Some(&progress);
    let result = render::render(&scene, &integrator, &ropts);
    bar.finish_and_clear();

    let image = result.film.image();
    for out in &outputs {
        image_io::write_image(out, w, h, &image, args.exposure)
            .with_context(|| format!("writing {}", out.display()))?;
    }
    let status = if stop.load(Ordering::SeqCst) {
        "interrupted"
    } else if result.interrupted {
        "time budget reached"
    } else {
        "done"
    };
    if result.invalid_samples > 0 {
        eprintln!("warning: {} samples were NaN/Inf/negative and were replaced by black", result.invalid_samples);
    }
    eprintln!(
        "caustic: {status}: {} spp in {:.2}s ({:.3} M samples/s), wrote {}",
        result.spp_done,
        result.elapsed.as_secs_f64(),
        result.samples_per_second() / 1e6,
        outputs.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    Ok(())
}
