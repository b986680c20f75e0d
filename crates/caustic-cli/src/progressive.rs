//! Renders of the progressive integrators (ppm, sppm, pppm): passes, outputs after passes
//! 1, 2, 4, 8, …, checkpoints, the pass log and the --variance batches of pppm.

use super::pass_render::write_variance;
use super::*;

/// Everything written at an output point: image(s), radius image, checkpoint (each atomic).
pub(super) struct ProgressiveOutputs<'a> {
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
pub(super) struct PassLog {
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
pub(super) fn mse(image: &[Color], reference: &[Color]) -> f64 {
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
pub(super) fn si(n: u64) -> String {
    match n {
        0..=9_999 => n.to_string(),
        10_000..=999_999 => format!("{:.1}k", n as f64 / 1e3),
        1_000_000..=999_999_999 => format!("{:.2}M", n as f64 / 1e6),
        _ => format!("{:.2}G", n as f64 / 1e9),
    }
}

pub(super) fn hms(d: Duration) -> String {
    let s = d.as_secs();
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// Renders a progressive integrator pass by pass through the render driver ([`caustic::render::run`]), writing the outputs
/// after passes 1, 2, 4, … (and per `--checkpoint-every`) and at the end.
pub(super) fn progressive_command(
    args: &RenderArgs,
    mut job: Job,
    outputs: Vec<PathBuf>,
    resume: Option<(PathBuf, CheckpointMeta, ProgressiveState)>,
    start: Instant,
) -> anyhow::Result<()> {
    let name = job.render.integrator.name();
    if args.spp.is_some() {
        return Err(input_err(format!(
            "--spp does not apply to the progressive integrator '{name}': use --passes N (each pass traces \
             photons_per_pass photons and one eye sample per pixel) or --time SECONDS"
        )));
    }
    let IntegratorSettings::Progressive(scene_settings) = &job.render.integrator else {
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
        None => args.seed.unwrap_or(job.render.seed),
    };
    job.render.seed = seed;
    let meta = CheckpointMeta {
        scene_path: job.scene_path.as_ref().map(|p| p.to_string_lossy().into_owned()),
        scene_hash: job.scene_hash,
        defines: job.defines.clone(),
        integrator: job.integrator.clone(),
        settings: settings.clone(),
    };
    let resumed_from = resume.as_ref().map(|(p, _, s)| (p.clone(), s.passes));
    let scene = &job.scene;
    // The checks every other entry point makes through `registry::build` (media support:
    // ppm, `estimate = splat` and `kernel = differential` refuse scenes with media).
    caustic::job::registry::check(scene, &caustic::integrator::IntegratorSettings::Progressive(settings.clone()))
        .map_err(input_err)?;
    let renderer = match resume {
        Some((ckpt, _, state)) => ProgressiveRenderer::from_state(scene, settings.clone(), state)
            .map_err(|e| input_err(format!("{}: {e}", ckpt.display())))?,
        None => ProgressiveRenderer::new(scene, settings.clone(), seed),
    };
    // The estimator's sums start at pass 0 (a resumed render holds every pass).
    let mut estimator = ProgressiveEstimator::new(renderer, 0);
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
    let done_before = estimator.renderer.state().passes;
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
    let mut on_pass = |e: &ProgressiveEstimator, batch: &caustic::render::Batch| {
        if write_error.is_some() {
            return;
        }
        let (r, due) = (&e.renderer, batch.output_due);
        let Some(stats) = e.last_stats.as_ref() else { return };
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
    let run_opts = RunOptions { until: max_passes, time_limit, stop: Some(&stop), schedule, ..Default::default() };
    let result = caustic::render::run(&mut estimator, &run_opts, &mut on_pass);
    bar.finish_and_clear();
    if let Some(e) = write_error {
        return Err(e);
    }
    let state = estimator.renderer.state();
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
