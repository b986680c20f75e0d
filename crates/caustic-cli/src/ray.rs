//! `--ray ADDRESS`: the render handed to the Python package's Ray driver.

use super::*;

/// `--ray ADDRESS`: hands the render to the Python package's Ray driver, which submits
/// batches of passes as tasks, merges them as they arrive and writes the outputs.
pub(super) fn ray_command(args: &RenderArgs, defaults: &[(String, String)], address: &str) -> anyhow::Result<()> {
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
