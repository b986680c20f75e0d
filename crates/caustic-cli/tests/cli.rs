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
    let out = bin().current_dir(&dir).args(["render", "--spp", "2", "-D", "res=32", "--quiet"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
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
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown integrator 'nope'"));
    let out = bin().args(["render", "-D", "novalue"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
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
