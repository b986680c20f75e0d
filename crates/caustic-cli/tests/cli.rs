//! End-to-end tests of the `caustic` binary: default render, outputs, time budget, Ctrl-C,
//! and the bad-input corpus (`scenes/broken/`): each case exits with code 2, prints a clear
//! error and writes no image.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_caustic"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn default_scene_renders_png_and_exr() {
    let dir = tmpdir("default");
    let out = bin().current_dir(&dir).args(["render", "--spp", "2", "-D", "res=32"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The built-in job renders with the photon mapper (the scene file says `path`).
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("integrator 'photonmapper'"), "{stderr}");
    for f in ["caustic.png", "caustic.exr"] {
        let p = dir.join(f);
        assert!(p.metadata().map(|m| m.len() > 0).unwrap_or(false), "{f} missing");
    }
    let img = caustic::image_io::read_image(&dir.join("caustic.exr"), false).unwrap();
    assert_eq!((img.width, img.height), (32, 32));
    let mean = img.mean();
    assert!(mean.average() > 0.01 && mean.is_valid(), "default render is black or invalid: {mean:?}");
}

#[test]
fn output_format_follows_extension() {
    let dir = tmpdir("formats");
    let pfm = dir.join("x.pfm");
    let out = bin().args(["render", "--spp", "1", "-D", "res=16", "--quiet", "-o"]).arg(&pfm).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(&pfm).unwrap().starts_with(b"PF\n16 16"));
    let bad = bin().args(["render", "--spp", "1", "-o"]).arg(dir.join("x.bmp")).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn time_budget_stops_cleanly_and_writes_the_image() {
    let dir = tmpdir("time");
    let exr = dir.join("t.exr");
    let start = std::time::Instant::now();
    let out = bin().args(["render", "--time", "1", "-D", "res=64", "--quiet", "-o"]).arg(&exr).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(start.elapsed().as_secs_f64() < 20.0);
    assert!(String::from_utf8_lossy(&out.stderr).contains("time budget reached"));
    assert!(exr.exists());
}

#[cfg(unix)]
#[test]
fn interrupt_writes_the_image_computed_so_far() {
    let dir = tmpdir("sigint");
    let exr = dir.join("i.exr");
    let child = bin()
        .args(["render", "--spp", "1000000", "-D", "res=16", "--quiet", "-o"])
        .arg(&exr)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(2500));
    let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("interrupted: "), "{stderr}");
    // "interrupted: N spp in ..." — every completed pass is in the image.
    let spp: u32 =
        stderr.split("interrupted: ").nth(1).and_then(|s| s.split(' ').next()).and_then(|n| n.parse().ok()).unwrap();
    let img = caustic::image_io::read_image(&exr, false).unwrap();
    assert_eq!((img.width, img.height), (16, 16));
    if spp > 0 {
        assert!(img.mean().average() > 0.0);
    }
}

#[test]
fn unknown_integrator_and_bad_define_exit_2() {
    let out = bin().args(["render", "--integrator", "nope", "--spp", "1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--integrator nope: unknown integrator type 'nope'"), "{stderr}");
    let out = bin().args(["render", "-D", "novalue"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// `-P NAME=VALUE` sets integrator parameters with the scene file's names and checks: a bad
/// value or an unknown name is an input error naming the argument; a good one changes the
/// render (max_depth 1 leaves only the emitter seen directly).
#[test]
fn integrator_parameters_from_the_command_line() {
    for (args, want) in [
        (["--integrator", "sppm", "-P", "alpha=2"], "-P alpha=2: parameter 'alpha'"),
        (["--integrator", "path", "-P", "photons=5"], "-P photons=5: unknown parameter 'photons'"),
        (["--integrator", "path", "-P", "max_depth"], "-P max_depth: expected NAME=VALUE"),
    ] {
        let out = bin().args(["render", "--spp", "1", "-D", "res=8", "--quiet"]).args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
    }
    let dir = tmpdir("param");
    let mean = |extra: &[&str], name: &str| {
        let exr = dir.join(name);
        let out = bin()
            .args(["render", "--integrator", "path", "--spp", "4", "-D", "res=16", "--quiet", "-o"])
            .arg(&exr)
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        caustic::image_io::read_image(&exr, false).unwrap().mean().average()
    };
    let (full, direct_only) = (mean(&[], "full.exr"), mean(&["-P", "max_depth=1"], "depth1.exr"));
    assert!(direct_only > 0.0 && direct_only < 0.7 * full, "max_depth=1 gives {direct_only}, the full render {full}");
}

#[test]
fn help_explains_the_render_command() {
    let out = bin().args(["render", "--help"]).output().unwrap();
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for flag in ["--spp", "--time", "--threads", "--integrator", "--seed", "-o", "-D"] {
        assert!(s.contains(flag), "help lacks {flag}");
    }
}

/// Every file in `scenes/broken/` (except helpers it includes, listed in its README as
/// "helper") must fail with exit code 2, an `error:` line naming the file, and no image.
#[test]
fn broken_scenes_exit_2_with_a_clear_error_and_no_image() {
    let broken = repo().join("scenes/broken");
    let mut cases: Vec<PathBuf> = std::fs::read_dir(&broken)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .filter(|p| !p.file_stem().unwrap().to_string_lossy().ends_with("_helper"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 9, "expected the bad-input corpus, found {} cases", cases.len());
    let dir = tmpdir("broken");
    for case in cases {
        let out_img = dir.join("never.exr");
        let out = bin().arg("render").arg(&case).args(["--quiet", "-o"]).arg(&out_img).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: expected exit 2, got {:?}: {stderr}", case.display(), out.status);
        assert!(stderr.contains("error:"), "{}: {stderr}", case.display());
        assert!(!stderr.contains("panicked"), "{}: {stderr}", case.display());
        assert!(!out_img.exists(), "{}: an image was written", case.display());
    }
}

#[test]
fn photon_mapper_runs_within_a_time_budget() {
    let dir = tmpdir("pm");
    let exr = dir.join("pm.exr");
    let start = std::time::Instant::now();
    let out = bin()
        .args(["render", "--integrator", "photonmapper", "--time", "2", "-D", "res=16", "-o"])
        .arg(&exr)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("photon maps:"), "{stderr}");
    assert!(start.elapsed().as_secs_f64() < 30.0);
    let img = caustic::image_io::read_image(&exr, false).unwrap();
    assert!(img.mean().average() > 0.01);
}

/// Renders `scene` with `args` and a 3 s `--time` budget into a fresh directory; returns the
/// wall time of the whole process (asserted within 1.3× the budget), stderr and the image.
fn render_in_budget(name: &str, scene: &str, args: &[&str]) -> (f64, String, caustic::texture::Bitmap) {
    let dir = tmpdir(name);
    let out_img = dir.join("out.pfm");
    let budget = 3.0;
    let start = std::time::Instant::now();
    let out = bin()
        .arg("render")
        .arg(repo().join(scene))
        .args(args)
        .args(["--time", "3", "-o"])
        .arg(&out_img)
        .output()
        .unwrap();
    let wall = start.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{stderr}");
    eprintln!("{stderr}\nwall {wall:.2} s for a {budget} s budget");
    assert!(wall <= 1.3 * budget, "a {budget} s budget took {wall:.2} s: {stderr}");
    assert!(stderr.contains("time budget reached"), "{stderr}");
    (wall, stderr, caustic::image_io::read_image(&out_img, false).unwrap())
}

/// Issue 14, section 3: a photon-mapper budget holds for the whole process, preprocess
/// included (the preprocess gets at most a quarter of it; the driver cuts the last pass at the
/// deadline). A wall-clock test on shared machines, so only a loose bound (1.3x) is
/// asserted; `work_per_camera_sample_is_small_and_cache_records_are_reused` in
/// crates/caustic/tests/photon_mapper.rs and crates/caustic/tests/time_budget.rs are the
/// exact ones.
#[test]
fn photon_mapper_holds_its_time_budget_preprocess_included() {
    render_in_budget("pm_budget", "scenes/cornell_caustic.xml", &["--integrator", "photonmapper", "-D", "res=48"]);
}

/// Issue 14, section 3, in media: a ray-marched pass of the volumetric caustic costs about a
/// second at 64², so a budget of 3 s used to end only after the first batch of several passes
/// (twice the budget and more). The driver now cuts the pass at the deadline and keeps its
/// finished tiles (`crates/caustic/tests/time_budget.rs` checks what is kept, exactly).
/// Loose wall-clock bounds on both sides, as above.
#[test]
fn photon_mapper_holds_its_time_budget_in_media() {
    let args = ["--integrator", "photonmapper", "-P", "volume_estimate=raymarch", "-D", "res=64", "--threads", "2"];
    let (wall, stderr, img) = render_in_budget("pm_budget_media", "scenes/fog_caustic.xml", &args);
    assert!(wall >= 0.8 * 3.0, "a 3 s budget was left unused ({wall:.2} s): {stderr}");
    assert!(img.mean().average() > 0.0);
}

// ---- progressive integrators (ppm, sppm, pppm): passes, checkpoints, resume ----

/// The default scene with `<integrator type=METHOD>` and few photons per pass, so that a pass
/// at 16x16 pixels takes milliseconds.
fn progressive_scene(dir: &Path, method: &str, photons: u32) -> PathBuf {
    let xml = std::fs::read_to_string(repo().join("scenes/cornell_caustic.xml")).unwrap();
    let a = xml.find("<integrator").unwrap();
    let b = xml.find("</integrator>").unwrap() + "</integrator>".len();
    let xml = format!(
        "{}<integrator type=\"{method}\"><integer name=\"photons_per_pass\" value=\"{photons}\"/></integrator>{}",
        &xml[..a],
        &xml[b..]
    );
    let path = dir.join(format!("{method}.xml"));
    std::fs::write(&path, xml).unwrap();
    path
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{cmd:?} failed: {stderr}");
    stderr
}

fn run_input_error(cmd: &mut Command, expected: &str) {
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{cmd:?}: expected exit 2: {stderr}");
    assert!(stderr.contains(expected), "{cmd:?}: expected '{expected}' in: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// A child process killed (SIGKILL) when dropped, so that a failing assertion never leaves a
/// render running (and holding the test's pipes open).
struct KillOnDrop(Option<std::process::Child>);

impl KillOnDrop {
    fn child(&mut self) -> &mut std::process::Child {
        self.0.as_mut().expect("child still owned")
    }
    fn into_inner(mut self) -> std::process::Child {
        self.0.take().expect("child still owned")
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if let Some(c) = &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[test]
fn progressive_flags_are_checked_before_rendering() {
    let dir = tmpdir("pflags");
    let scene = progressive_scene(&dir, "sppm", 500);
    let out = dir.join("never.pfm");
    let sppm = || {
        let mut c = bin();
        c.arg("render").arg(&scene).args(["-D", "res=16", "--quiet", "-o"]).arg(&out);
        c
    };
    run_input_error(sppm().args(["--spp", "4"]), "--spp does not apply to the progressive integrator 'sppm'");
    run_input_error(bin().args(["render", "--integrator", "pppm", "--spp", "1"]), "use --passes N");
    run_input_error(sppm().args(["--passes", "0"]), "--passes expects a pass count ≥ 1");
    run_input_error(sppm().args(["--checkpoint-every", "often"]), "--checkpoint-every expects");
    run_input_error(sppm().args(["--checkpoint-every", "0s"]), "--checkpoint-every expects");
    run_input_error(sppm().args(["--radius-image"]).arg(dir.join("r.png")), "unsupported radius image format");
    // A reference of the wrong size is an input error, found before the first pass.
    let small = dir.join("ref8.pfm");
    caustic::image_io::write_pfm(&small, 8, 8, &vec![caustic::math::Color::splat(0.5); 64]).unwrap();
    run_input_error(sppm().arg("--mse-reference").arg(&small), "the reference is 8x8 but the render is 16x16");
    run_input_error(sppm().arg("--mse-reference").arg(dir.join("nope.exr")), "nope.exr");
    // Progressive-only flags with a non-progressive integrator.
    run_input_error(
        bin().args(["render", "--spp", "1", "-D", "res=16", "--passes", "2"]),
        "applies to the progressive",
    );
    run_input_error(
        bin().args(["render", "--spp", "1", "-D", "res=16", "--checkpoint-every", "2"]),
        "--checkpoint-every needs --checkpoint FILE",
    );
    // The media checks of the other entry points (`job::registry::check`): before this, the
    // CLI's progressive driver rendered these.
    let fog = repo().join("scenes/fog_caustic.xml");
    let in_fog = |integrator: &str, param: &str| {
        let mut c = bin();
        c.arg("render").arg(&fog).args(["-D", "res=16", "--quiet", "--passes", "1", "--integrator", integrator]);
        c.args(["-P", param, "-o"]).arg(&out);
        c
    };
    run_input_error(
        &mut in_fog("sppm", "estimate=splat"),
        "with estimate = splat does not support participating media",
    );
    run_input_error(&mut in_fog("pppm", "kernel=differential"), "with kernel = differential does not support");
    run_input_error(&mut in_fog("ppm", "alpha=0.7"), "integrator 'ppm' does not support participating media");
    assert!(!out.exists(), "an image was written");
    let help = bin().args(["render", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    for flag in [
        "--passes",
        "--checkpoint ",
        "--checkpoint-every",
        "--resume",
        "--radius-image",
        "--pass-log",
        "--mse-reference",
    ] {
        assert!(help.contains(flag), "help lacks {flag}");
    }
}

#[test]
fn resume_refuses_a_changed_scene_and_foreign_files() {
    use caustic::progressive::checkpoint::{self, CheckpointMeta};
    use caustic::progressive::{ProgressiveMethod, ProgressiveSettings, ProgressiveState};
    let dir = tmpdir("presume-refuse");
    let scene = progressive_scene(&dir, "sppm", 500);
    let original = std::fs::read(&scene).unwrap();
    // A hand-made checkpoint of that scene (no engine needed to test the refusals).
    let meta = CheckpointMeta {
        scene_path: Some(scene.canonicalize().unwrap().to_string_lossy().into_owned()),
        scene_hash: checkpoint::fnv1a64(&original),
        defines: vec![("res".into(), "16".into())],
        integrator: None,
        settings: ProgressiveSettings::new(ProgressiveMethod::Sppm),
    };
    let state = ProgressiveState {
        method: ProgressiveMethod::Sppm,
        width: 16,
        height: 16,
        slots_per_pixel: 1,
        seed: 0,
        passes: 2,
        photons_emitted: 1000,
        elapsed_secs: 0.1,
        radius2: 0.01,
        ld: vec![[0.0; 3]; 256],
        tau: vec![[0.0; 3]; 256],
        n: vec![0.0; 256],
        r2: vec![0.01; 256],
        eye: vec![],
        eye_photons: vec![],
    };
    let ckpt = dir.join("hand.ckpt");
    checkpoint::write(&ckpt, &meta, &state).unwrap();
    let out = dir.join("never.pfm");
    let resume = || {
        let mut c = bin();
        c.args(["render", "--quiet", "--passes", "4", "-o"]).arg(&out).arg("--resume").arg(&ckpt);
        c
    };
    // Another scene file given with --resume, other -D values, another integrator or seed.
    let other = dir.join("other.xml");
    std::fs::write(&other, &original).unwrap();
    run_input_error(resume().arg(&other), "not the scene of checkpoint");
    run_input_error(resume().args(["-D", "res=32"]), "-D values come from the checkpoint (-D res=16)");
    run_input_error(resume().args(["--integrator", "ppm"]), "is a 'sppm' render");
    run_input_error(resume().args(["--seed", "9"]), "rendered with --seed 0");
    run_input_error(resume().args(["--spp", "9"]), "--spp does not apply");
    // The scene file edited after the checkpoint: refused, naming the scene file.
    let mut edited = original.clone();
    edited.extend_from_slice(b"\n<!-- edited -->\n");
    std::fs::write(&scene, &edited).unwrap();
    let name = scene.canonicalize().unwrap().display().to_string();
    run_input_error(&mut resume(), &format!("{name}: the scene changed since checkpoint"));
    run_input_error(resume().arg(&scene), "the scene changed since checkpoint");
    // Not a checkpoint, a damaged one, a missing one.
    run_input_error(
        bin().args(["render", "--resume"]).arg(&scene),
        &format!("{}: not a caustic checkpoint", scene.display()),
    );
    let mut bytes = std::fs::read(&ckpt).unwrap();
    bytes.truncate(bytes.len() - 100);
    let cut = dir.join("cut.ckpt");
    std::fs::write(&cut, &bytes).unwrap();
    run_input_error(bin().args(["render", "--resume"]).arg(&cut), "truncated at byte");
    run_input_error(bin().args(["render", "--resume"]).arg(dir.join("missing.ckpt")), "missing.ckpt");
    assert!(!out.exists(), "an image was written");
}

/// `--passes 6` in one go and `--passes 3` + `--resume --passes 6` give the same bytes, at one
/// thread and across thread counts.
#[test]
fn resumed_render_is_bit_identical_to_an_uninterrupted_one() {
    let dir = tmpdir("presume");
    let scene = progressive_scene(&dir, "sppm", 300);
    let render = |threads: &str, out: &str| {
        let mut c = bin();
        c.arg("render").arg(&scene).args(["-D", "res=16", "--seed", "5", "--quiet", "--threads", threads, "-o"]);
        c.arg(dir.join(out));
        c
    };
    run_ok(render("1", "full.pfm").args(["--passes", "6"]));
    run_ok(render("1", "half.pfm").args(["--passes", "3"]));
    let half_ckpt = dir.join("half.ckpt");
    assert!(half_ckpt.exists(), "no default checkpoint beside the first output");
    std::fs::copy(&half_ckpt, dir.join("half-copy.ckpt")).unwrap();
    let resumed = |threads: &str, out: &str, ckpt: &str| {
        let mut c = bin();
        c.args(["render", "--quiet", "--passes", "6", "--threads", threads, "--resume"]).arg(dir.join(ckpt));
        c.arg("-o").arg(dir.join(out));
        c
    };
    let stderr = run_ok(&mut resumed("1", "resumed1.pfm", "half.ckpt"));
    assert!(stderr.contains("6 passes (3 this run)"), "{stderr}");
    let full = std::fs::read(dir.join("full.pfm")).unwrap();
    assert_eq!(full, std::fs::read(dir.join("resumed1.pfm")).unwrap(), "resume at 1 thread differs");
    // The resumed run updated its checkpoint; its per-pixel state equals the one-go run's.
    let (_, a) = caustic::progressive::checkpoint::read(&dir.join("full.ckpt")).unwrap();
    let (_, b) = caustic::progressive::checkpoint::read(&half_ckpt).unwrap();
    assert_eq!((a.passes, a.photons_emitted), (b.passes, b.photons_emitted));
    let bits = |s: &caustic::progressive::ProgressiveState| {
        let mut v: Vec<u64> = s.ld.iter().chain(&s.tau).flatten().map(|x| x.to_bits()).collect();
        v.extend(s.n.iter().chain(&s.r2).map(|x| x.to_bits()));
        v
    };
    assert!(bits(&a) == bits(&b), "checkpointed states differ");
    // Two threads resuming a one-thread checkpoint, and two threads in one go.
    run_ok(&mut resumed("2", "resumed2.pfm", "half-copy.ckpt"));
    assert_eq!(full, std::fs::read(dir.join("resumed2.pfm")).unwrap(), "resume at 2 threads differs");
    run_ok(render("2", "full2.pfm").args(["--passes", "6"]));
    assert_eq!(full, std::fs::read(dir.join("full2.pfm")).unwrap(), "2 threads differ from 1");
    // Nothing left to do: the checkpoint already has 6 passes.
    let stderr = run_ok(&mut resumed("1", "again.pfm", "half.ckpt"));
    assert!(stderr.contains("already has 6 of 6 passes"), "{stderr}");
    assert_eq!(full, std::fs::read(dir.join("again.pfm")).unwrap());
}

fn log_rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split('\t').map(str::to_string).collect();
    let rows = lines.map(|l| l.split('\t').map(|v| v.parse::<f64>().unwrap()).collect::<Vec<f64>>()).collect();
    (header, rows)
}

#[test]
fn pass_log_radius_image_and_mse_column() {
    let dir = tmpdir("plog");
    let scene = progressive_scene(&dir, "sppm", 1000);
    // Reference: a long render of the same scene with another seed.
    let reference = dir.join("ref.pfm");
    run_ok(
        bin()
            .arg("render")
            .arg(&scene)
            .args(["-D", "res=16", "--quiet", "--passes", "64", "--seed", "99", "-o"])
            .arg(&reference),
    );
    let log = dir.join("passes.tsv");
    let radius = dir.join("radius.pfm");
    let out = dir.join("img.exr");
    run_ok(
        bin()
            .arg("render")
            .arg(&scene)
            .args(["-D", "res=16", "--quiet", "--passes", "16", "-o"])
            .arg(&out)
            .arg("--pass-log")
            .arg(&log)
            .arg("--radius-image")
            .arg(&radius)
            .arg("--mse-reference")
            .arg(&reference),
    );
    let (header, rows) = log_rows(&log);
    assert_eq!(header, ["pass", "seconds", "mean_radius", "photons_emitted", "photons_stored", "mse"]);
    assert_eq!(rows.len(), 16, "one line per pass");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 6);
        assert_eq!(r[0], (i + 1) as f64);
        assert_eq!(r[3], 1000.0 * (i + 1) as f64, "photons emitted in total");
        assert!(r[2] > 0.0 && r[5].is_finite() && r[5] >= 0.0, "{r:?}");
        if i > 0 {
            assert!(r[1] >= rows[i - 1][1], "seconds must not decrease");
            assert!(r[2] <= rows[i - 1][2] * (1.0 + 1e-9), "the mean radius must not grow");
        }
    }
    let first: f64 = rows[..4].iter().map(|r| r[5]).sum();
    let last: f64 = rows[12..].iter().map(|r| r[5]).sum();
    assert!(last < first, "MSE does not fall: first passes {first}, last passes {last}");
    let r = caustic::image_io::read_image(&radius, false).unwrap();
    assert_eq!((r.width, r.height), (16, 16));
    assert!(r.data.iter().all(|c| c.r > 0.0 && c.r.is_finite()));
    assert!((r.mean().r as f64 - rows[15][2]).abs() <= 0.05 * rows[15][2], "radius image mean vs log");
    // Without a reference, no mse column.
    run_ok(
        bin()
            .arg("render")
            .arg(&scene)
            .args(["-D", "res=16", "--quiet", "--passes", "2", "-o"])
            .arg(&out)
            .arg("--pass-log")
            .arg(&log),
    );
    let (header, rows) = log_rows(&log);
    assert_eq!(header.len(), 5);
    assert_eq!(rows.len(), 2);
}

/// SIGKILL at random moments of a render that writes every pass: what is on disk is either
/// absent or a complete, valid image and checkpoint. While the render runs, the files are also
/// read in a loop: a reader never sees a partly written file either (rename is atomic).
#[cfg(unix)]
#[test]
fn killing_a_render_never_leaves_a_corrupt_image_or_checkpoint() {
    let dir = tmpdir("pkill");
    let scene = progressive_scene(&dir, "sppm", 200);
    let (pfm, exr, ckpt) = (dir.join("k.pfm"), dir.join("k.exr"), dir.join("k.ckpt"));
    // Returns how many files were present (each one checked complete and valid).
    let check = |when: &str| -> usize {
        let mut present = 0;
        for img in [&pfm, &exr] {
            if img.exists() {
                let b = caustic::image_io::read_image(img, false).unwrap_or_else(|e| panic!("{when}: {e}"));
                assert_eq!((b.width, b.height), (64, 64), "{when}");
                present += 1;
            }
        }
        if ckpt.exists() {
            let (_, s) = caustic::progressive::checkpoint::read(&ckpt).unwrap_or_else(|e| panic!("{when}: {e}"));
            assert_eq!((s.width, s.height), (64, 64), "{when}");
            assert!(s.passes >= 1, "{when}");
            present += 1;
        }
        present
    };
    let mut rng = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos() as u64 | 1;
    let (mut seen_running, mut seen_killed) = (0, 0);
    for round in 0..6 {
        let child = bin()
            .arg("render")
            .arg(&scene)
            .args(["-D", "res=64", "--quiet", "--checkpoint-every", "1", "-o"])
            .arg(&pfm)
            .arg("-o")
            .arg(&exr)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let mut child = KillOnDrop(Some(child));
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let ms = 40 + rng % 200;
        let deadline = std::time::Instant::now() + std::time::Duration::from_millis(ms);
        while std::time::Instant::now() < deadline {
            seen_running += check(&format!("round {round}, while rendering"));
        }
        child.child().kill().unwrap(); // SIGKILL
        child.child().wait().unwrap();
        seen_killed += check(&format!("round {round}, killed after {ms} ms"));
    }
    assert!(seen_running > 0 && seen_killed > 0, "no output was ever written: nothing was tested");
}

#[cfg(unix)]
#[test]
fn interrupting_a_progressive_render_writes_the_last_pass() {
    let dir = tmpdir("pint");
    let scene = progressive_scene(&dir, "sppm", 500);
    let pfm = dir.join("i.pfm");
    let child = bin()
        .arg("render")
        .arg(&scene)
        .args(["-D", "res=16", "--quiet", "-o"])
        .arg(&pfm)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Killed if the test fails before SIGINT ends it.
    let mut guard = KillOnDrop(Some(child));
    std::thread::sleep(std::time::Duration::from_millis(700));
    let _ = Command::new("kill").args(["-INT", &guard.child().id().to_string()]).status();
    let out = guard.into_inner().wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("rendering until Ctrl-C"), "{stderr}");
    // "interrupted: N passes (N this run) ..."; the checkpoint holds exactly those N passes.
    let passes: u32 = stderr
        .split("interrupted: ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{stderr}"));
    let (_, state) = caustic::progressive::checkpoint::read(&dir.join("i.ckpt")).unwrap();
    assert_eq!(state.passes, passes);
    let img = caustic::image_io::read_image(&pfm, false).unwrap();
    assert_eq!((img.width, img.height), (16, 16));
}

#[test]
fn progressive_time_budget_ends_after_the_current_pass() {
    let dir = tmpdir("ptime");
    let scene = progressive_scene(&dir, "pppm", 500);
    let start = std::time::Instant::now();
    let stderr =
        run_ok(bin().arg("render").arg(&scene).args(["-D", "res=16", "--time", "0.5", "-o"]).arg(dir.join("t.pfm")));
    assert!(start.elapsed().as_secs_f64() < 10.0);
    assert!(stderr.contains("time budget reached"), "{stderr}");
    assert!(dir.join("t.pfm").exists() && dir.join("t.ckpt").exists());
}

/// Non-progressive renders (path, the bidirectional family) keep a pass checkpoint with
/// --checkpoint; --resume with a larger --spp renders the passes after it, and the result is
/// the uninterrupted render's (up to f64 summation order: bit-identical here).
#[test]
fn pass_checkpoints_resume_path_and_vcm_renders() {
    let dir = tmpdir("passckpt");
    for integrator in ["path", "vcm"] {
        let full = dir.join(format!("{integrator}_full.exr"));
        let part = dir.join(format!("{integrator}_part.exr"));
        let ckpt = dir.join(format!("{integrator}.ck"));
        let base = || {
            let mut c = bin();
            c.args(["render", "-D", "res=24", "--seed", "4", "--integrator", integrator, "--quiet"]);
            c
        };
        run_ok(base().args(["--spp", "6", "-o"]).arg(&full));
        run_ok(base().args(["--spp", "2", "-o"]).arg(&part).arg("--checkpoint").arg(&ckpt));
        let log = run_ok(bin().args(["render", "--quiet", "--spp", "6", "--resume"]).arg(&ckpt).arg("-o").arg(&part));
        assert!(log.contains("resumed after 2: 6 in all"), "{log}");
        let a = caustic::image_io::read_image(&full, false).unwrap();
        let b = caustic::image_io::read_image(&part, false).unwrap();
        let worst =
            a.data.iter().zip(&b.data).map(|(x, y)| (x.r - y.r).abs().max((x.g - y.g).abs())).fold(0.0, f32::max);
        assert!(worst <= 1e-6 * a.mean().average().max(1.0), "{integrator}: resumed differs by {worst}");
        // The checkpoint now holds all 6; asking for no more is an input error.
        run_input_error(bin().args(["render", "--quiet", "--spp", "6", "--resume"]).arg(&ckpt), "already holds 6 spp");
        // And the check can fail: a resume from a checkpoint of another seed differs.
        let other = dir.join(format!("{integrator}_other.ck"));
        run_ok(
            bin()
                .args(["render", "-D", "res=24", "--seed", "5", "--integrator", integrator, "--quiet", "--spp", "2"])
                .arg("-o")
                .arg(dir.join("o.exr"))
                .arg("--checkpoint")
                .arg(&other),
        );
        run_ok(bin().args(["render", "--quiet", "--spp", "6", "--resume"]).arg(&other).arg("-o").arg(&part));
        let c = caustic::image_io::read_image(&part, false).unwrap();
        assert!(a.data.iter().zip(&c.data).any(|(x, y)| (x.r - y.r).abs() > 1e-3));
    }
    // Damage is detected; sppm (not pass-independent) keeps its own checkpoint kind.
    let ckpt = dir.join("path.ck");
    let mut bytes = std::fs::read(&ckpt).unwrap();
    let n = bytes.len();
    bytes[n / 2] ^= 0xff;
    std::fs::write(&ckpt, &bytes).unwrap();
    run_input_error(bin().args(["render", "--spp", "9", "--resume"]).arg(&ckpt), "damaged");
    run_input_error(
        bin()
            .args(["render", "-D", "res=8", "--integrator", "sppm", "--passes", "1", "--quiet", "--checkpoint"])
            .arg(dir.join("s.ck"))
            .arg("--ray")
            .arg("local"),
        "--checkpoint does not apply to a render on Ray",
    );
}

/// Ctrl-C during the photon mapper's photon tracing ends the tracing and still renders one
/// pass with the photons traced so far (it used to stop the render too: a black image).
#[test]
fn interrupting_photon_tracing_still_renders_an_image() {
    let dir = tmpdir("sigint_pm");
    let exr = dir.join("pm.exr");
    let child = bin()
        .args(["render", "--integrator", "photonmapper", "--spp", "64", "-D", "res=16", "-o"])
        .arg(&exr)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut child = KillOnDrop(Some(child));
    // The default photon counts take far longer than this to trace at 2 cores... unless
    // the machine is fast: then the render may already be done, which the test accepts.
    std::thread::sleep(std::time::Duration::from_millis(400));
    let _ = Command::new("kill").args(["-INT", &child.child().id().to_string()]).status();
    let out = child.into_inner().wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let img = caustic::image_io::read_image(&exr, false).unwrap();
    assert!(img.mean().average() > 0.01, "black image after Ctrl-C during photon tracing: {stderr}");
    if stderr.contains("preprocess interrupted") {
        assert!(stderr.contains("interrupted: 1 spp"), "{stderr}");
    }
}

/// --checkpoint-every with a non-progressive render writes the checkpoint as it goes: a
/// render killed (SIGKILL) after some chunks resumes from the last one, and the result is
/// the uninterrupted render's.
#[test]
fn periodic_pass_checkpoints_survive_a_kill() {
    let dir = tmpdir("passevery");
    let ckpt = dir.join("p.ck");
    let part = dir.join("p.exr");
    let full = dir.join("full.exr");
    let base = || {
        let mut c = bin();
        c.args(["render", "-D", "res=64", "--seed", "9", "--quiet"]);
        c
    };
    run_ok(base().args(["--spp", "200", "-o"]).arg(&full));
    // Chunks of 2 spp; killed once the checkpoint exists and has grown.
    let child = base()
        .args(["--spp", "100000", "--checkpoint-every", "2", "--checkpoint"])
        .arg(&ckpt)
        .arg("-o")
        .arg(&part)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut child = KillOnDrop(Some(child));
    let t0 = std::time::Instant::now();
    while !ckpt.exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.child().kill();
    let _ = child.into_inner().wait();
    let held = caustic::passes::PassCheckpoint::read(&ckpt).unwrap();
    let n = held.buffer.passes();
    assert!(n >= 2 && n.is_multiple_of(2) && n < 200, "the checkpoint holds {n} spp");
    let log = run_ok(bin().args(["render", "--quiet", "--spp", "200", "--resume"]).arg(&ckpt).arg("-o").arg(&part));
    assert!(log.contains(&format!("resumed after {n}: 200 in all")), "{log}");
    let a = caustic::image_io::read_image(&full, false).unwrap();
    let b = caustic::image_io::read_image(&part, false).unwrap();
    let worst = a.data.iter().zip(&b.data).map(|(x, y)| (x.r - y.r).abs().max((x.b - y.b).abs())).fold(0.0, f32::max);
    assert!(worst <= 1e-6, "resumed after a kill differs by {worst}");
}

/// `--variance FILE`: the batch-means variance of a render's mean agrees with the variance of
/// that mean measured over independent renders (different seeds); refused where passes are not
/// independent, and where it cannot be estimated.
#[test]
fn variance_image_matches_the_spread_of_independent_renders() {
    let dir = tmpdir("variance");
    let render = |seed: u32, variance: Option<&Path>| {
        let out = dir.join(format!("r{seed}.exr"));
        let mut cmd = bin();
        // Direct light from a large sphere light: per-pixel distributions without heavy tails
        // (the fireflies of a caustic would make both variance estimates erratic).
        cmd.arg("render").arg(repo().join("scenes/reference/sphere_light.xml"));
        cmd.args(["-D", "r=0.3", "-D", "L=15", "--spp", "64", "-D", "res=16", "--quiet", "--seed", &seed.to_string()]);
        cmd.arg("-o").arg(&out);
        if let Some(v) = variance {
            cmd.arg("--variance").arg(v);
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        caustic::image_io::read_image(&out, false).unwrap().data
    };
    let var_path = dir.join("var.exr");
    let with_variance = render(1, Some(&var_path));
    // Batching changes the work split, never the samples: the same image as without --variance.
    assert_eq!(with_variance, render(1, None), "--variance changed the image");
    let estimated = caustic::image_io::read_image(&var_path, false).unwrap().data;
    let runs: Vec<Vec<caustic::math::Color>> = (100..124).map(|s| render(s, None)).collect();
    let n = runs.len() as f64;
    let mut ratios = Vec::new();
    for p in 0..estimated.len() {
        let vals: Vec<f64> = runs.iter().map(|r| r[p].average() as f64).collect();
        let mean = vals.iter().sum::<f64>() / n;
        let empirical = vals.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
        if empirical > 1e-12 {
            ratios.push(estimated[p].average() as f64 / empirical);
        }
    }
    assert!(ratios.len() > 200, "only {} pixels vary", ratios.len());
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    // Ratio of two variance estimates with 31 and 23 degrees of freedom: median ≈ 1.
    assert!((0.75..1.33).contains(&median), "median estimated / empirical variance {median:.3}");

    // Refusals: dependent passes, too few passes, a resume, a non-HDR file.
    let scene = progressive_scene(&dir, "sppm", 200);
    run_input_error(
        bin().arg("render").arg(&scene).args(["--passes", "4", "--variance"]).arg(&var_path),
        "independent passes",
    );
    run_input_error(
        bin().args(["render", "--spp", "1", "-D", "res=8", "--variance"]).arg(&var_path),
        "at least 2 passes",
    );
    run_input_error(
        bin().args(["render", "--spp", "4", "-D", "res=8", "--variance"]).arg(dir.join("v.png")),
        "expected .exr or .pfm",
    );
    // pppm: every pass a batch.
    let scene = progressive_scene(&dir, "pppm", 200);
    let v2 = dir.join("pppm_var.pfm");
    run_ok(
        bin()
            .arg("render")
            .arg(&scene)
            .args(["--passes", "12", "--quiet", "-o"])
            .arg(dir.join("p.exr"))
            .arg("--variance")
            .arg(&v2),
    );
    let pv = caustic::image_io::read_image(&v2, false).unwrap();
    assert!(pv.data.iter().all(|c| c.is_valid()) && pv.mean().average() > 0.0, "pppm variance {:?}", pv.mean());
}

/// `moment` and `aov` write their channels into the EXR beside R, G, B (Mitsuba's names), a
/// PNG output gets the image with a warning, and checkpoints keep them.
#[test]
fn moment_and_aov_channels_go_into_the_exr() {
    let dir = tmpdir("channels");
    let scene = dir.join("m.xml");
    std::fs::write(
        &scene,
        r#"<scene version="3.0.0">
             <integrator type="moment"><integrator type="aov" name="a"><string name="aovs" value="d:depth"/>
               <integrator type="path"/></integrator></integrator>
             <sensor type="perspective"><transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
               <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film></sensor>
             <shape type="sphere"><bsdf type="diffuse"/></shape><emitter type="constant"/></scene>"#,
    )
    .unwrap();
    let (exr, png) = (dir.join("m.exr"), dir.join("m.png"));
    let out = bin().args(["render", "--spp", "4", "-o"]).arg(&exr).arg("-o").arg(&png).arg(&scene).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("RGB only"));
    let (w, h, channels) = caustic::image_io::read_exr_channels(&exr).unwrap();
    assert_eq!((w, h), (8, 6));
    let mut names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
    names.sort();
    let mut want = vec!["R", "G", "B"];
    let first = ["a._arg_0.R", "a._arg_0.G", "a._arg_0.B", "a._arg_0.A", "a.d.T", "a.X", "a.Y", "a.Z"];
    let squares: Vec<String> = first.iter().map(|n| format!("m2_{n}")).collect();
    want.extend(first);
    want.extend(squares.iter().map(String::as_str));
    want.sort();
    assert_eq!(names, want);
    // A checkpoint keeps the channels: 2 spp, resumed to 4, gives the 4 spp render's channels
    // (up to f64 summation order), and a resume from another seed's checkpoint differs.
    let (ckpt, resumed) = (dir.join("c.ckpt"), dir.join("r.exr"));
    run_ok(
        bin().args(["render", "--quiet", "--spp", "2", "--checkpoint"]).arg(&ckpt).arg("-o").arg(&resumed).arg(&scene),
    );
    run_ok(bin().args(["render", "--quiet", "--spp", "4", "--resume"]).arg(&ckpt).arg("-o").arg(&resumed));
    let (_, _, again) = caustic::image_io::read_exr_channels(&resumed).unwrap();
    let by_name = |cs: &[caustic::image_io::Channel], n: &str| cs.iter().find(|c| c.name == n).unwrap().values.clone();
    for n in &names {
        let (a, b) = (by_name(&channels, n), by_name(&again, n));
        let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs() / x.abs().max(1e-3)).fold(0.0, f32::max);
        assert!(worst < 1e-5, "channel {n}: resumed render differs by {worst}");
    }
    run_ok(bin().args(["render", "--quiet", "--spp", "2", "--seed", "9", "--checkpoint"]).arg(&ckpt).arg(&scene));
    run_ok(bin().args(["render", "--quiet", "--spp", "4", "--resume"]).arg(&ckpt).arg("-o").arg(&resumed));
    let (_, _, other) = caustic::image_io::read_exr_channels(&resumed).unwrap();
    assert!(by_name(&channels, "m2_a._arg_0.R") != by_name(&other, "m2_a._arg_0.R"));
}
