//! Renders of pass-independent estimators (path, photonmapper, the bidirectional family):
//! chunks of passes, checkpoints and their resume, and the --variance batches.

use super::*;

/// A render by one of the non-progressive integrators, fresh or resumed from a pass
/// checkpoint (`resume`: its file and contents).
pub(super) fn render_job(
    args: &RenderArgs,
    job: Job,
    outputs: Vec<PathBuf>,
    resume: Option<(PathBuf, PassCheckpoint)>,
    start: Instant,
) -> anyhow::Result<()> {
    let name = job.render.integrator.name();
    let checkpointing = args.checkpoint.is_some() || resume.is_some();
    if checkpointing {
        job::render::check_pass_independent(&job.render.integrator).map_err(input_err)?;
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
    let checkpoint_meta =
        (job.scene_path.clone(), job.scene_hash, job.defines.clone(), job.integrator.clone(), job.params.clone());
    let scene = job.scene;
    let mut render_job = job.render;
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
        (None, None) => render_job.spp.max(1),
    };
    if total <= first {
        return Err(input_err(format!(
            "the checkpoint already holds {first} spp; give --spp larger than that to render more"
        )));
    }
    let spp = total - first;
    // The sampler's pattern is sized by the total to render (the file's spp under a time
    // budget): a resumed render with another total draws its new blocks from another pattern,
    // which keeps every sample uniform (unbiased) but not the old strata.
    let pattern = render_job.sampler.pattern(if total == u32::MAX { render_job.spp } else { total });
    if args.variance.is_some() && spp < 2 {
        return Err(input_err(format!(
            "--variance needs at least 2 passes to compare (this render has {spp}); give --spp 2 or more"
        )));
    }
    let seed = match &resume {
        Some((_, c)) => c.buffer.seed,
        None => args.seed.unwrap_or(render_job.seed),
    };
    render_job.seed = seed;
    let (w, h) = (scene.camera.width, scene.camera.height);
    if !args.quiet {
        eprintln!(
            "caustic: {} shapes, {} lights, {}x{} pixels, integrator '{}', loaded in {:.2}s",
            scene.shapes.len(),
            scene.lights.len(),
            w,
            h,
            render_job.integrator.name(),
            load_start.elapsed().as_secs_f64()
        );
    }

    // Ctrl-C: the first stops after the current tile and writes what was computed; a second
    // one exits at once.
    let stop = install_ctrlc_handler();

    // The integrator's preprocess (photon tracing) shows its own progress; Ctrl-C ends it
    // early and the render goes on with the photons traced so far, for one pass (one sample
    // per pixel, so that there is an image; a second Ctrl-C quits at once).
    let mut estimator = {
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
        let cache_progress = move |p: CacheProgress| {
            spinner_ref.set_message(format!(
                "irradiance cache: {}/{} sites, {} records, {} gather rays",
                p.sites_done, p.sites_total, p.records, p.gather_rays
            ));
            spinner_ref.tick();
        };
        // The time budget covers the whole process: the photon mapper's preprocess gets at most
        // its share (photon_map::preprocess_budget), and rendering gets what is left (at least
        // one pass). With a checkpoint the maps must be the complete ones every resume rebuilds
        // (passes from maps cut short by Ctrl-C or the budget would not merge with them): the
        // preprocess then ignores both (a second Ctrl-C still quits).
        let time_limit = args.time.map(|t| Duration::from_secs_f64(t).saturating_sub(load_start.elapsed()));
        let pre = Preprocess {
            stop: if checkpointing { None } else { Some(&stop) },
            trace_progress: Some(&trace_progress),
            cache_progress: Some(&cache_progress),
            time_limit: if checkpointing { None } else { time_limit.map(preprocess_budget) },
            // A budget without --spp renders in rounds of independent maps
            // (caustic::estimator::RoundsEstimator), except with a checkpoint (every resume
            // rebuilds the same maps) or --variance (its batches assume shared maps).
            render_budget: if checkpointing || args.variance.is_some() || spp != u32::MAX { None } else { time_limit },
        };
        let e = job::registry::build(&scene, &render_job.integrator, pattern, seed, seed, first, &pre)
            .map_err(|e| input_err(format!("{job_name}: {e}")))?;
        spinner.finish_and_clear();
        if !args.quiet {
            for line in e.report(true) {
                eprintln!("caustic: {line} in {:.2}s", start.elapsed().as_secs_f64());
            }
        }
        for w in e.warnings() {
            eprintln!("warning: {w}");
        }
        e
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
    let run_start = Instant::now();
    let progress = move |p: Progress| {
        let done = p.spp_done;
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
    // The film's pixel and component formats (Mitsuba's hdrfilm); alpha is the camera rays'
    // coverage, traced once (at most 64 rays per pixel).
    let film_format = scene.camera.film_format;
    let alpha = film_format.pixel.has_alpha().then(|| {
        let n = if spp == u32::MAX { 64 } else { total.clamp(1, 64) };
        caustic::render::coverage_alpha(&scene, n, seed, render_job.integrator.hides_emitters())
    });
    if film_format != caustic::film::FilmFormat::default() && !args.quiet {
        for out in outputs.iter().filter(|o| !o.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr"))) {
            eprintln!(
                "caustic: warning: {} holds RGB only: the film's pixel_format/component_format apply to .exr outputs",
                out.display()
            );
        }
    }
    let (scene_path, scene_hash, defines, integrator_override, params) = checkpoint_meta;
    let write_all = |buffer: &PassBuffer, channels: &[image_io::Channel]| -> anyhow::Result<()> {
        if let Some(path) = &checkpoint_path {
            let ckpt = PassCheckpoint {
                scene_path: scene_path.as_ref().map(|p| p.to_string_lossy().into_owned()),
                scene_hash,
                defines: defines.clone(),
                integrator: integrator_override.clone(),
                params: params.clone(),
                buffer: buffer.clone(),
            };
            ckpt.write(path).with_context(|| format!("writing checkpoint {}", path.display()))?;
        }
        let image = buffer.image();
        for out in &outputs {
            image_io::write_image_formatted(out, w, h, &image, alpha.as_deref(), channels, film_format, args.exposure)
                .with_context(|| format!("writing {}", out.display()))?;
        }
        Ok(())
    };
    if !estimator.channel_names().is_empty() {
        for out in outputs.iter().filter(|p| !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr"))) {
            eprintln!(
                "warning: {} holds RGB only; the {} extra channels of '{name}' go to .exr outputs only",
                out.display(),
                estimator.channel_names().len()
            );
        }
    }
    // The passes held so far: a resumed checkpoint's and this run's.
    let name = render_job.integrator.name();
    let resumed = resume.as_ref().map(|(_, c)| c.buffer.clone());
    let buffer_of = |e: &dyn Estimator, secs: f64| -> anyhow::Result<PassBuffer> {
        let part = PassBuffer::of_estimator(name, seed, (w, h), first, e, secs);
        match &resumed {
            Some(r) => {
                let mut all = r.clone();
                all.merge(&part).map_err(|e| anyhow::anyhow!("internal error: {e}"))?;
                Ok(all)
            }
            None => Ok(part),
        }
    };
    // Counted from the process's start (scene loading and the preprocess included).
    let budget = args.time.map(|t| Duration::from_secs_f64(t).saturating_sub(load_start.elapsed()));
    // --variance: batches of passes (32 when the pass count allows; a budget is cut in 32).
    // The driver ends its batches at multiples of the batch size, so each variance batch is
    // the difference of the sums at two ends.
    let mut variance = args.variance.as_ref().map(|_| BatchVariance::new(w as usize * h as usize));
    let (batch_passes, batch_time) = match (&variance, spp) {
        (None, _) => (0, None),
        (Some(_), u32::MAX) => (0, budget.map(|b| b / VARIANCE_BATCHES)),
        (Some(_), n) => (n.div_ceil(VARIANCE_BATCHES).min(n / 2).max(1), None),
    };
    let mut previous_sums: Vec<[f64; 4]> = vec![[0.0; 4]; w as usize * h as usize];
    let mut previous_passes = estimator.passes_done();
    let mut last_batch = Instant::now();
    let mut write_error: Option<anyhow::Error> = None;
    // --checkpoint-every: the checkpoint and the images after every N passes or T seconds
    // (only with a checkpoint file); always at the end.
    let periodic = checkpoint_path.is_some() && (schedule.every_passes > 0 || schedule.every_time.is_some());
    let run_opts = RunOptions {
        until: (spp != u32::MAX).then_some(spp),
        time_limit: budget,
        stop: Some(&stop),
        progress: Some(&progress),
        schedule,
        align: if batch_passes > 0 { batch_passes } else { schedule.every_passes },
    };
    let result = caustic::render::run(&mut estimator, &run_opts, &mut |e, batch| {
        if let Some(v) = &mut variance {
            let close = batch.last
                || (batch_passes > 0 && batch.passes.is_multiple_of(batch_passes))
                || batch_time.is_some_and(|t| last_batch.elapsed() >= t);
            if close {
                let sums = e.sums();
                let delta: Vec<[f64; 4]> = sums
                    .iter()
                    .zip(&previous_sums)
                    .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]])
                    .collect();
                v.add_batch(&delta);
                previous_sums = sums;
                previous_passes = e.passes_done();
                last_batch = Instant::now();
            }
        }
        if periodic && batch.output_due && !batch.last && write_error.is_none() {
            let r = buffer_of(e, run_start.elapsed().as_secs_f64()).and_then(|b| write_all(&b, &b.channels()));
            if let Err(err) = r {
                write_error = Some(err);
                stop.store(true, Ordering::SeqCst);
            }
        }
    });
    bar.finish_and_clear();
    if let Some(e) = write_error {
        return Err(e);
    }
    let done = result.passes_this_run;
    if let Some(v) = &mut variance {
        // The passes after the last closed batch, when the budget or Ctrl-C cut the batch
        // that would have closed it (its partial tiles stay out: they are no pass).
        if estimator.passes_done() > previous_passes {
            let delta: Vec<[f64; 4]> = estimator
                .sums()
                .iter()
                .zip(&previous_sums)
                .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]])
                .collect();
            v.add_batch(&delta);
        }
    }
    let invalid = estimator.invalid_samples();
    let buffer = buffer_of(&*estimator, run_start.elapsed().as_secs_f64())?;
    write_all(&buffer, &buffer.channels())?;
    if let (Some(v), Some(path)) = (&variance, &args.variance) {
        write_variance(path, w, h, v)?;
    }
    if !args.quiet {
        for line in estimator.report(false) {
            eprintln!("caustic: {line}");
        }
    }
    let chunk_interrupted = result.interrupted;
    let elapsed = run_start.elapsed();
    let status = end_status(stop.load(Ordering::SeqCst) || preprocess_stopped, chunk_interrupted);
    if invalid > 0 {
        eprintln!("warning: {invalid} samples were NaN/Inf/negative and were replaced by black");
    }
    for w in scene.medium_warnings() {
        eprintln!("warning: {w}");
    }
    let mut resumed =
        if first > 0 { format!(" (resumed after {first}: {} in all)", buffer.passes()) } else { String::new() };
    if let Some(t) = args.time {
        let wall = load_start.elapsed().as_secs_f64();
        if done == 1 && first == 0 && wall > 1.05 * t {
            eprintln!(
                "warning: one pass takes longer than what the --time {t} s budget left for it: the first pass ran whole, so the render took {wall:.1} s"
            );
        }
    }
    if let Some((_, partial)) = &buffer.partial {
        // A batch cut by the budget or Ctrl-C: its finished tiles are in the image.
        let covered = partial.iter().filter(|s| s[3] > 0.0).count() as f64 / pixels.max(1.0);
        resumed.push_str(&format!(" + a partial pass over {:.0} % of the pixels", 100.0 * covered));
        if buffer.passes() == 0 && covered < 1.0 {
            eprintln!(
                "warning: the render ended before one pass covered the image: {:.0} % of the pixels have no sample (give a longer --time)",
                100.0 * (1.0 - covered)
            );
        }
    }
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
pub(super) fn resume_passes_command(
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
        let canonical = job::registry::defaults(i).ok().map(|s| s.name());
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
    if !args.param.is_empty() && args.param != c.params {
        return Err(input_err(format!("{name}: -P values come from the checkpoint; leave -P out to resume")));
    }
    let job = load_job(stored.as_deref(), &c.defines, c.integrator.as_deref(), &c.params)?;
    if job.scene_hash != c.scene_hash {
        return Err(input_err(format!(
            "the scene changed since checkpoint {name} was written; resuming needs the same scene"
        )));
    }
    if job.render.integrator.is_progressive() {
        return Err(input_err(format!(
            "{name}: a pass checkpoint of the progressive integrator '{}' (the progressive integrators resume from their own checkpoints)",
            job.render.integrator.name()
        )));
    }
    if job.render.integrator.name() != c.buffer.integrator
        || (job.scene.camera.width, job.scene.camera.height) != (c.buffer.width, c.buffer.height)
    {
        return Err(input_err(format!(
            "{name}: the checkpoint is a {}x{} '{}' render; the job is a {}x{} '{}' one",
            c.buffer.width,
            c.buffer.height,
            c.buffer.integrator,
            job.scene.camera.width,
            job.scene.camera.height,
            job.render.integrator.name()
        )));
    }
    let outputs = output_paths(args, &job.stem);
    render_job(args, job, outputs, Some((ckpt.to_path_buf(), c)), start)
}

/// Batches of passes that --variance aims for.
const VARIANCE_BATCHES: u32 = 32;

/// Writes the variance of the mean from the batches (a warning when they are few).
pub(super) fn write_variance(path: &Path, w: u32, h: u32, v: &BatchVariance) -> anyhow::Result<()> {
    let batches = v.min_batches();
    if batches < 8 {
        eprintln!(
            "warning: --variance: some pixels have only {batches} batches of passes; the variance is {}",
            if batches < 2 { "0 there (unknown)" } else { "a rough estimate there" }
        );
    }
    image_io::write_image(path, w, h, &v.variance_of_mean(), 0.0).with_context(|| format!("writing {}", path.display()))
}
