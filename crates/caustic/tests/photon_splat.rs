//! Photon splatting (`estimate = splat`, `caustic::progressive::splat`): the same image as
//! gathering on the same photons, visible points, radii and kernel (to float summation order:
//! the per-slot photon counts, radii and direct light are bit-identical, the flux sums agree
//! to a tight relative tolerance), deterministic for any thread count and across a resume,
//! checkpointed, and parsed from the scene.

use caustic::film::Filter;
use caustic::integrator::IntegratorSettings;
use caustic::progressive::{
    PhotonEstimate, ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings, ProgressiveState,
};
use caustic::scene::xml::LoadOptions;
use caustic::scene::Scene;
use std::path::Path;

mod common;
use common::repo;

const SEED: u64 = 0x5EED_0018;

fn load(name: &str) -> common::Loaded {
    let opts = LoadOptions { defaults: vec![("res".into(), "32".into())] };
    let mut scene = common::load_with(&repo().join("scenes").join(name), &opts);
    scene.filter = Filter::Box;
    scene
}

fn settings(method: ProgressiveMethod, estimate: PhotonEstimate, footprint_scale: f32) -> ProgressiveSettings {
    ProgressiveSettings {
        photons_per_pass: 4000,
        initial_radius: 0.05,
        max_depth: 16,
        ppm_samples: 2,
        footprint_scale,
        estimate,
        ..ProgressiveSettings::new(method)
    }
}

fn run_on(scene: &Scene, settings: &ProgressiveSettings, passes: u32, threads: usize) -> ProgressiveState {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut r = ProgressiveRenderer::new(scene, settings.clone(), SEED);
        for _ in 0..passes {
            r.run_pass(None).unwrap();
        }
        let mut s = r.into_state();
        s.elapsed_secs = 0.0;
        s
    })
}

/// Largest |a − b| / max(|a|, |b|, floor) over the channels of two per-slot sums.
fn max_rel_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let floor = 1e-9 * a.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max).max(1e-30);
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(floor))
        .fold(0.0, f64::max)
}

/// The splat gives the gather's state: every slot's photon count N and radius² bit-identical
/// (so each visible point received exactly the same photons in every pass), the eye side
/// bit-identical, and the flux sums within 2 · 10⁻⁶ relative (measured: ≤ 2.2 · 10⁻⁷) (the f32 sums of a slot's photons
/// in another order), for the three methods, with one global radius and with footprint radii
/// (radii that vary over the image).
#[test]
fn splatting_gives_the_gathered_image() {
    let scene = load("cornell_caustic.xml");
    for footprint_scale in [0.0, 0.5] {
        for method in [ProgressiveMethod::Sppm, ProgressiveMethod::Pppm, ProgressiveMethod::Ppm] {
            let label = format!("{} footprint_scale {footprint_scale}", method.name());
            let g = run_on(&scene, &settings(method, PhotonEstimate::Gather, footprint_scale), 3, 2);
            let s = run_on(&scene, &settings(method, PhotonEstimate::Splat, footprint_scale), 3, 2);
            assert!(g.n == s.n, "{label}: photon counts differ");
            assert!(g.r2 == s.r2, "{label}: radii differ");
            if method == ProgressiveMethod::Pppm {
                // pppm's ld holds the whole pass estimate, photons included; N is unused
                // there, so check that photons arrived at all.
                assert!(g.ld.iter().any(|l| l[0] > 0.0));
                let d = max_rel_diff(&g.ld, &s.ld);
                eprintln!("{label}: pass estimates differ by at most {d:e} relative");
                assert!(d < 2e-6, "{label}: pass estimates differ by {d:e} relative");
            } else {
                assert!(g.ld == s.ld, "{label}: direct light differs");
                assert!(g.n.iter().filter(|&&n| n > 0.0).count() > 100, "{label}: too few slots got photons");
                let d = max_rel_diff(&g.tau, &s.tau);
                eprintln!("{label}: flux sums differ by at most {d:e} relative");
                assert!(d < 2e-6, "{label}: flux sums differ by {d:e} relative");
            }
            // The images agree as closely.
            let (a, b) = (g.image(), s.image());
            let mean = |img: &[caustic::math::Color]| img.iter().map(|c| c.average() as f64).sum::<f64>();
            assert!((mean(&a) - mean(&b)).abs() <= 2e-6 * mean(&a), "{label}: image means differ");
        }
    }
}

/// The splat pass is the same for 1 and 2 threads (fixed photon chunks, ordered reduction)
/// and a resumed render continues it exactly, with footprint radii on.
#[test]
fn splatting_is_deterministic_across_threads_and_resume() {
    let scene = load("cornell_caustic.xml");
    for method in [ProgressiveMethod::Sppm, ProgressiveMethod::Pppm, ProgressiveMethod::Ppm] {
        let s = settings(method, PhotonEstimate::Splat, 0.5);
        let one = run_on(&scene, &s, 3, 1);
        let two = run_on(&scene, &s, 3, 2);
        assert!(one == two, "{}: 1 and 2 threads differ", method.name());
        let mut r = ProgressiveRenderer::new(&scene, s.clone(), SEED);
        r.run_pass(None).unwrap();
        r.run_pass(None).unwrap();
        let mut r = ProgressiveRenderer::from_state(&scene, s.clone(), r.into_state()).unwrap();
        r.run_pass(None).unwrap();
        let mut resumed = r.into_state();
        resumed.elapsed_secs = 0.0;
        assert!(resumed == one, "{}: resumed render differs", method.name());
    }
}

/// A checkpoint written by a splatting render resumes as one (the estimate is part of the
/// settings it stores).
#[test]
fn checkpoints_keep_the_estimate() {
    use caustic::progressive::checkpoint::{self, CheckpointMeta};
    let scene = load("cornell_caustic.xml");
    let s =
        ProgressiveSettings { photons_per_pass: 500, ..settings(ProgressiveMethod::Sppm, PhotonEstimate::Splat, 0.0) };
    let state = run_on(&scene, &s, 1, 1);
    let meta =
        CheckpointMeta { scene_path: None, scene_hash: 1, defines: vec![], integrator: None, settings: s.clone() };
    let dir = std::env::temp_dir().join(format!("caustic-splat-ckpt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("splat.ckpt");
    checkpoint::write(&path, &meta, &state).unwrap();
    let (m2, s2) = checkpoint::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(m2.settings.estimate, PhotonEstimate::Splat);
    assert_eq!(m2, meta);
    assert!(s2 == state);
}

fn parse_integrator(body: &str) -> Result<IntegratorSettings, String> {
    let xml = format!(
        r#"<scene version="3.0.0">{body}<sensor type="perspective"><film type="hdrfilm">
        <integer name="width" value="8"/><integer name="height" value="8"/></film></sensor></scene>"#
    );
    caustic::job::load_str(
        &xml,
        "test.xml",
        Path::new("."),
        &LoadOptions::default(),
        &caustic::job::Overrides::default(),
    )
    .map(|l| l.job.integrator)
    .map_err(|e| e.to_string())
}

#[test]
fn estimate_parses_and_rejects_unknown_values() {
    for ty in ["sppm", "pppm", "ppm"] {
        let p = parse_integrator(&format!(
            r#"<integrator type="{ty}"><string name="estimate" value="splat"/></integrator>"#
        ));
        let Ok(IntegratorSettings::Progressive(p)) = p else { panic!("{ty}: {p:?}") };
        assert_eq!(p.estimate, PhotonEstimate::Splat);
        let Ok(IntegratorSettings::Progressive(p)) = parse_integrator(&format!(r#"<integrator type="{ty}"/>"#)) else {
            panic!("{ty}")
        };
        assert_eq!(p.estimate, PhotonEstimate::Gather);
    }
    let e = parse_integrator(r#"<integrator type="sppm"><string name="estimate" value="scatter"/></integrator>"#)
        .unwrap_err();
    assert!(e.contains("estimate") && e.contains("scatter") && e.contains("'gather' or 'splat'"), "{e}");
}
