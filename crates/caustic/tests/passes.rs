//! Passes as units of work (crate::passes): batches of passes rendered apart and merged give
//! the estimate of one render of the same passes; overlapping or foreign buffers are refused;
//! the byte encoding round-trips and rejects damage.

use caustic::integrator::IntegratorSettings;
use caustic::job::render::{render_passes, render_scene};
use caustic::job::{load_file, load_str, Loaded, Overrides};
use caustic::passes::PassBuffer;
use caustic::progressive::{ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings};
use caustic::render::RenderOptions;
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::LoadOptions;
use std::path::Path;

fn default_scene(res: u32, integrator: Option<&str>) -> Loaded {
    let opts = LoadOptions { defaults: vec![("res".into(), res.to_string())] };
    let ov = Overrides { integrator: integrator.map(str::to_string), params: Vec::new() };
    load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, Path::new("."), &opts, &ov).unwrap()
}

fn small_pppm(l: &mut Loaded) {
    let mut p = ProgressiveSettings::new(ProgressiveMethod::Pppm);
    p.photons_per_pass = 2000;
    p.max_depth = 8;
    l.job.integrator = IntegratorSettings::Progressive(p);
}

/// Largest relative difference between two images (absolute below `floor`).
fn max_rel_diff(a: &[caustic::Color], b: &[caustic::Color], floor: f32) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| [(x.r, y.r), (x.g, y.g), (x.b, y.b)])
        .map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(floor))
        .fold(0.0, f32::max)
}

/// Merges batches rendered separately, in a scrambled order.
fn merged(l: &Loaded, batches: &[(u32, u32)]) -> PassBuffer {
    let (w, h) = (l.scene.camera.width, l.scene.camera.height);
    let mut acc = PassBuffer::empty(l.job.integrator.name(), l.job.seed, w, h);
    let mut order: Vec<usize> = (0..batches.len()).collect();
    order.reverse();
    for i in order {
        let (first, count) = batches[i];
        let b = render_passes(&l.scene, &l.job, first, count, None, None).unwrap();
        assert_eq!(b.ranges, vec![(first, first + count)]);
        acc.merge(&b).unwrap();
    }
    acc
}

#[test]
fn path_batches_merge_to_one_render() {
    let scene = default_scene(24, None);
    let whole = render_passes(&scene.scene, &scene.job, 0, 6, None, None).unwrap();
    // One batch is exactly the ordinary render of the same samples.
    let r = render_scene(&scene.scene, &scene.job, &RenderOptions::new(6, scene.job.seed)).unwrap();
    assert_eq!(whole.image(), r.film.image());
    let parts = merged(&scene, &[(0, 1), (1, 3), (4, 2)]);
    assert_eq!(parts.ranges, vec![(0, 6)]);
    assert_eq!(parts.passes(), 6);
    // Only the f64 summation order differs (the f32 image rounds it away almost always).
    let d = max_rel_diff(&whole.image(), &parts.image(), 1e-3);
    assert!(d < 1e-9, "merged batches differ from one render by {d}");
    // The test can fail: dropping one batch changes the estimate far beyond that tolerance.
    let short = merged(&scene, &[(0, 1), (1, 3)]);
    assert!(max_rel_diff(&whole.image(), &short.image(), 1e-3) > 1e-2);
}

#[test]
fn pppm_passes_are_independent_and_merge_to_one_render() {
    let mut scene = default_scene(16, None);
    small_pppm(&mut scene);
    let IntegratorSettings::Progressive(p) = scene.job.integrator.clone() else { unreachable!() };
    // The sequential renderer over 5 passes.
    let mut seq = ProgressiveRenderer::new(&scene.scene, p.clone(), scene.job.seed);
    for _ in 0..5 {
        seq.run_pass(None).unwrap();
    }
    let parts = merged(&scene, &[(0, 2), (2, 1), (3, 2)]);
    assert_eq!(parts.passes(), 5);
    let d = max_rel_diff(&seq.image(), &parts.image(), 1e-4);
    assert!(d < 1e-9, "pppm batches differ from the sequential render by {d}");
    // Pass i's radius is the recurrence's, bit for bit.
    let mut r = ProgressiveRenderer::pppm_starting_at(&scene.scene, p.clone(), scene.job.seed, 3).unwrap();
    let mut s = ProgressiveRenderer::new(&scene.scene, p.clone(), scene.job.seed);
    for _ in 0..3 {
        s.run_pass(None).unwrap();
    }
    assert_eq!(r.state().radius2, s.state().radius2);
    r.run_pass(None).unwrap();
    assert_eq!(r.state().radius2, {
        s.run_pass(None).unwrap();
        s.state().radius2
    });
    let wrong = merged(&scene, &[(0, 2), (3, 2)]);
    assert!(max_rel_diff(&seq.image(), &wrong.image(), 1e-4) > 1e-2);
}

#[test]
fn vcm_iterations_merge_to_one_render() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/vcm/cornell_area.xml");
    let opts = LoadOptions { defaults: vec![("res".into(), "20".into())] };
    let ov = Overrides { integrator: Some("vcm".into()), params: Vec::new() };
    let scene = load_file(&dir, &opts, &ov).unwrap();
    let one = render_scene(&scene.scene, &scene.job, &RenderOptions::new(4, scene.job.seed)).unwrap();
    let parts = merged(&scene, &[(0, 1), (1, 2), (3, 1)]);
    let dd = max_rel_diff(&one.film.image(), &parts.image(), 1e-4);
    assert!(dd < 1e-9, "vcm batches differ from one render by {dd}");
    let wrong = merged(&scene, &[(0, 1), (1, 2), (4, 1)]);
    assert!(max_rel_diff(&one.film.image(), &wrong.image(), 1e-4) > 1e-2);
}

#[test]
fn overlapping_or_foreign_buffers_are_refused() {
    let scene = default_scene(8, None);
    let a = render_passes(&scene.scene, &scene.job, 0, 2, None, None).unwrap();
    let b = render_passes(&scene.scene, &scene.job, 1, 2, None, None).unwrap();
    let mut acc = a.clone();
    let e = acc.merge(&b).unwrap_err();
    assert!(e.contains("overlap"), "{e}");
    assert_eq!(acc, a, "a refused merge leaves the buffer unchanged");
    let mut other_seed = default_scene(8, None);
    other_seed.job.seed += 1;
    let c = render_passes(&other_seed.scene, &other_seed.job, 2, 1, None, None).unwrap();
    assert!(acc.merge(&c).unwrap_err().contains("seed"));
    let sppm = default_scene(8, Some("sppm"));
    let e = render_passes(&sppm.scene, &sppm.job, 0, 1, None, None).unwrap_err();
    assert!(e.contains("pppm"), "{e}");
}

#[test]
fn bytes_round_trip_and_damage_is_reported() {
    let scene = default_scene(8, None);
    let a = render_passes(&scene.scene, &scene.job, 3, 2, None, None).unwrap();
    let bytes = a.to_bytes();
    assert_eq!(PassBuffer::from_bytes(&bytes).unwrap(), a);
    assert!(PassBuffer::from_bytes(&bytes[..bytes.len() - 1]).unwrap_err().contains("data bytes"));
    assert!(PassBuffer::from_bytes(b"CPASS").unwrap_err().contains("truncated"));
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert!(PassBuffer::from_bytes(&bad).unwrap_err().contains("magic"));
    // Absurd dimensions are an error, not an allocation (width and height follow the magic,
    // the name "path" and the seed).
    assert_eq!(a.integrator, "path");
    let mut huge = bytes.clone();
    huge[24..32].copy_from_slice(&[0xff; 8]);
    assert!(PassBuffer::from_bytes(&huge).is_err());
    let mut nan = bytes.clone();
    let n = nan.len();
    nan[n - 8..].copy_from_slice(&f64::NAN.to_le_bytes());
    assert!(PassBuffer::from_bytes(&nan).unwrap_err().contains("non-finite"));
}

#[test]
fn a_stopped_batch_holds_only_completed_passes() {
    let scene = default_scene(8, None);
    let stop = std::sync::atomic::AtomicBool::new(true);
    let b = render_passes(&scene.scene, &scene.job, 0, 4, Some(&stop), None).unwrap();
    assert_eq!(b.passes(), 0);
    assert!(b.ranges.is_empty());
    assert!(b.data.iter().all(|d| *d == [0.0; 4]));
}

#[test]
fn loader_lists_the_files_a_scene_reads() {
    // The built-in scene reads no file.
    let opts = LoadOptions::default();
    let l = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, Path::new("."), &opts, &Overrides::default()).unwrap();
    assert!(l.files.is_empty());
    // A scene with an include and a mesh lists both, resolved.
    let tmp = std::env::temp_dir().join(format!("caustic_files_{}", std::process::id()));
    std::fs::create_dir_all(tmp.join("meshes")).unwrap();
    std::fs::write(tmp.join("meshes/tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(
        tmp.join("part.xml"),
        r#"<scene version="3.0.0"><shape type="obj"><string name="filename" value="meshes/tri.obj"/></shape></scene>"#,
    )
    .unwrap();
    std::fs::write(
        tmp.join("main.xml"),
        r#"<scene version="3.0.0"><include filename="part.xml"/>
           <shape type="sphere"><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape></scene>"#,
    )
    .unwrap();
    let l = load_file(&tmp.join("main.xml"), &opts, &Overrides::default()).unwrap();
    assert_eq!(l.files, vec![tmp.join("part.xml"), tmp.join("meshes/tri.obj")]);
    std::fs::remove_dir_all(&tmp).ok();
}

/// The extra channels of `moment` and `aov` travel with the passes (checkpoints, Ray): batches
/// rendered apart and merged give the one-process render's channels, they survive the byte
/// encoding, and a buffer with other channels does not merge.
#[test]
fn extra_channels_merge_and_round_trip() {
    let xml = DEFAULT_SCENE_XML
        .replace("<integrator type=\"path\">", "<integrator type=\"moment\"><integrator type=\"path\">")
        .replacen("</integrator>", "</integrator></integrator>", 1);
    let opts = LoadOptions { defaults: vec![("res".into(), "12".into())] };
    let l = load_str(&xml, DEFAULT_SCENE_NAME, Path::new("."), &opts, &Overrides::default()).unwrap();
    assert_eq!(l.job.integrator.name(), "moment");
    let whole = render_passes(&l.scene, &l.job, 0, 5, None, None).unwrap();
    assert!(!whole.channel_names.is_empty(), "moment renders extra channels");
    assert_eq!(whole.channel_sums.len(), whole.channel_names.len() * 144);
    let parts = merged(&l, &[(0, 2), (2, 1), (3, 2)]);
    assert_eq!(parts.channel_names, whole.channel_names);
    let (a, b) = (whole.channels(), parts.channels());
    for (ca, cb) in a.iter().zip(&b) {
        for (x, y) in ca.values.iter().zip(&cb.values) {
            assert!((x - y).abs() <= 1e-6 * x.abs().max(y.abs()).max(1e-3), "channel {}: {x} vs {y}", ca.name);
        }
    }
    // Dropping a batch changes the channels (the comparison can fail).
    let short = merged(&l, &[(0, 2), (2, 1)]);
    assert!(short.channels().iter().zip(&a).any(|(s, w)| s.values != w.values));
    // Bytes round-trip, channels included; a truncated channel block is an error.
    let bytes = parts.to_bytes();
    assert_eq!(PassBuffer::from_bytes(&bytes).unwrap(), parts);
    assert!(PassBuffer::from_bytes(&bytes[..bytes.len() - 8]).unwrap_err().contains("extra channels"));
    // A plain path buffer with passes does not merge into one with channels.
    let plain = default_scene(12, Some("path"));
    let mut p = render_passes(&plain.scene, &plain.job, 5, 1, None, None).unwrap();
    p.integrator = parts.integrator.clone();
    let mut acc = parts.clone();
    assert!(acc.merge(&p).unwrap_err().contains("extra channels"));
}
