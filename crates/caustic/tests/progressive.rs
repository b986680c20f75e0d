//! The progressive engine (ppm, sppm, pppm): convergence to Mitsuba 3's path-traced references
//! (`tests/reference/`, 32×32, box filter), an analytic closed-box furnace, determinism across
//! thread counts and resume, the photon pass, and the XML parameters; the same for photon
//! differentials (`kernel = differential`, issue 18).

use caustic::film::Filter;
use caustic::image_io;
use caustic::integrator::IntegratorSettings;
use caustic::math::Color;
use caustic::photon::tracer::{
    trace_photon_pass, trace_photon_pass_into, PhotonPassBuffers, PhotonPassOutput, PhotonPassSettings,
};
use caustic::progressive::{
    PhotonKernel, ProgressiveMethod, ProgressiveRenderer, ProgressiveSettings, ProgressiveState,
};
use caustic::scene::xml::{load_str, LoadOptions};
use caustic::scene::Scene;
use std::path::Path;
use std::time::Instant;

mod common;
use common::{block_error, mean, repo};

const SEED: u64 = 0x5EED_0004;

/// `scenes/NAME` at 32×32 with a box filter.
fn load(name: &str) -> common::Loaded {
    let opts = LoadOptions { defaults: vec![("res".into(), "32".into())] };
    let mut scene = common::load_with(&repo().join("scenes").join(name), &opts);
    scene.filter = Filter::Box;
    scene
}

fn reference(name: &str) -> Vec<Color> {
    let path = repo().join(format!("crates/caustic/tests/reference/{name}.ref.exr"));
    image_io::read_image(&path, true).unwrap().data
}

/// The scene's path-integrator max_depth (the reference's), or -1.
fn scene_max_depth(scene: &common::Loaded) -> i32 {
    match &scene.job.integrator {
        IntegratorSettings::Path(p) => p.max_depth,
        _ => -1,
    }
}

fn settings(method: ProgressiveMethod, photons: usize, radius: f32, max_depth: i32) -> ProgressiveSettings {
    ProgressiveSettings {
        photons_per_pass: photons,
        initial_radius: radius,
        max_depth,
        ..ProgressiveSettings::new(method)
    }
}

/// Zeroes the pixels that see the light, even partially, and their 8 neighbours: with fixed
/// (ppm) or few eye samples the light's coverage of an edge pixel is sampling noise of the
/// eye side that says nothing about the photon estimate (`common::masked` with a margin).
fn mask_light(img: &[Color], reference: &[Color], w: usize, h: usize) -> Vec<Color> {
    let bright = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && reference[y as usize * w + x as usize].average() >= 1.5
    };
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let near = (-1..=1).any(|dy| (-1..=1).any(|dx| bright(x + dx, y + dy)));
            if near {
                Color::BLACK
            } else {
                img[i]
            }
        })
        .collect()
}

/// RMSE over the channels of every pixel.
fn rmse(a: &[Color], b: &[Color]) -> f64 {
    let s: f64 = a.iter().zip(b).map(|(x, y)| (0..3).map(|c| (x[c] as f64 - y[c] as f64).powi(2)).sum::<f64>()).sum();
    (s / (3 * a.len()) as f64).sqrt()
}

/// Least-squares slope of log y against log x.
fn log_slope(points: &[(u32, f64)]) -> f64 {
    let n = points.len() as f64;
    let xs: Vec<f64> = points.iter().map(|p| (p.0 as f64).ln()).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.1.ln()).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

struct Convergence {
    /// (passes, RMSE) at each checkpoint.
    rmse: Vec<(u32, f64)>,
    /// Block error at the last checkpoint.
    block_error: f64,
    slope: f64,
    seconds: f64,
}

/// Renders with checkpoints at `checkpoints` passes of one run and measures the error against
/// the reference (the light's own pixels masked, as in the photon-mapper tests).
fn converge(scene: &Scene, reference: &[Color], settings: ProgressiveSettings, checkpoints: &[u32]) -> Convergence {
    let start = Instant::now();
    let mut r = ProgressiveRenderer::new(scene, settings, SEED);
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    let refd = mask_light(reference, reference, w, h);
    let mut points = Vec::new();
    let mut last = Vec::new();
    for &c in checkpoints {
        while r.state().passes < c {
            r.run_pass(None).expect("no stop flag");
        }
        let img = mask_light(&r.image(), reference, w, h);
        points.push((c, rmse(&img, &refd)));
        last = img;
    }
    Convergence {
        block_error: block_error(&last, &refd, w, h),
        slope: log_slope(&points),
        rmse: points,
        seconds: start.elapsed().as_secs_f64(),
    }
}

fn report(label: &str, c: &Convergence) {
    let pts: Vec<String> = c.rmse.iter().map(|(p, e)| format!("{p}: {e:.4}")).collect();
    eprintln!(
        "{label}: RMSE {} | slope {:.3} | block error {:.2}% | {:.1} s",
        pts.join(", "),
        c.slope,
        100.0 * c.block_error,
        c.seconds
    );
}

/// The convergence criteria of issue #4: log RMSE falls with slope ≤ −0.2 against log passes,
/// and the final 8×8-block mean relative error is below 2 %.
fn assert_converges(label: &str, c: &Convergence) {
    report(label, c);
    assert!(c.slope <= -0.2, "{label}: log RMSE vs log passes has slope {:.3} > -0.2", c.slope);
    assert!(c.block_error < 0.02, "{label}: block error {:.2}% ≥ 2%", 100.0 * c.block_error);
}

const CHECKPOINTS: [u32; 4] = [4, 16, 64, 256];

#[test]
fn sppm_converges_on_cornell_caustic() {
    let scene = load("cornell_caustic.xml");
    let s = settings(ProgressiveMethod::Sppm, 5000, 0.05, scene_max_depth(&scene));
    let c = converge(&scene, &reference("cornell_caustic"), s, &CHECKPOINTS);
    assert_converges("sppm cornell_caustic", &c);
}

#[test]
fn pppm_converges_on_cornell_caustic() {
    let scene = load("cornell_caustic.xml");
    let s = settings(ProgressiveMethod::Pppm, 5000, 0.05, scene_max_depth(&scene));
    let c = converge(&scene, &reference("cornell_caustic"), s, &CHECKPOINTS);
    assert_converges("pppm cornell_caustic", &c);
}

/// Photon differentials (`kernel = differential`): the caustic photons' own elliptical kernels,
/// shrinking with the pass schedule, converge to the reference as the constant kernel does
/// (same criteria). The criteria catch a broken kernel: with every footprint kernel halved
/// (a wrong normalisation) sppm's RMSE levels off at 0.027 after 256 passes (slope −0.17).
#[test]
fn sppm_and_pppm_converge_with_photon_differentials() {
    let scene = load("cornell_caustic.xml");
    let reference = reference("cornell_caustic");
    for method in [ProgressiveMethod::Sppm, ProgressiveMethod::Pppm] {
        let s = ProgressiveSettings {
            kernel: PhotonKernel::Differential,
            ..settings(method, 5000, 0.05, scene_max_depth(&scene))
        };
        let c = converge(&scene, &reference, s, &CHECKPOINTS);
        assert_converges(&format!("{} cornell_caustic, kernel = differential", method.name()), &c);
    }
}

/// A surface rough enough for a BSDF to have a lobe but followed as specular (roughness below
/// `specular_threshold`) shows a point light's highlight only through a light sample at that
/// eye vertex: before the eye path took one (MIS against its BSDF sample, as the path tracer),
/// sppm and pppm rendered this sphere black and Mitsuba's rough-dielectric test scene 8–21 %
/// dark. The image means (the sphere's highlight) agree with the path tracer's, each from 8 192
/// samples per pixel (the small highlight's coverage of its pixels is the noise: ≈ 1 %).
#[test]
fn rough_surfaces_followed_as_specular_show_point_light_highlights() {
    let l = common::load_xml(
        r#"<scene version="3.0.0"><integrator type="path"/>
        <sensor type="perspective"><float name="fov" value="30"/>
            <transform name="to_world"><lookat origin="0,0,-4" target="0,0,0" up="0,1,0"/></transform>
            <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film></sensor>
        <shape type="sphere"><bsdf type="roughconductor"><float name="alpha" value="0.08"/></bsdf></shape>
        <emitter type="point"><point name="position" x="1" y="1" z="-3"/><rgb name="intensity" value="20"/></emitter>
        </scene>"#,
    )
    .unwrap();
    let mut l = l;
    l.scene.filter = Filter::Box; // as render_path samples the pixel
    let path = common::render_path(&l.scene, &l.job.integrator, 8192, 5);
    let n = (path.len() * path[0].len() * 3) as f64;
    let path_mean = path.iter().flatten().flatten().map(|&v| v as f64).sum::<f64>() / n;
    assert!(path_mean > 1e-3, "the scene must show a highlight ({path_mean})");
    for method in [ProgressiveMethod::Sppm, ProgressiveMethod::Pppm] {
        let s = ProgressiveSettings { eye_samples: 32, ..settings(method, 1000, 0.05, -1) };
        let mut r = ProgressiveRenderer::new(&l.scene, s, SEED);
        for _ in 0..256 {
            r.run_pass(None).unwrap();
        }
        let m = mean(&r.image());
        let m = (m.r + m.g + m.b) as f64 / 3.0;
        assert!(
            (m / path_mean - 1.0).abs() < 0.03,
            "{}: image mean {m} against the path tracer's {path_mean}",
            method.name()
        );
    }
}

/// cornell_caustic at 24² with `max_depth`, its Gaussian filter, and the path tracer's image
/// of it at 8 192 spp (the same filtered pixels).
fn gaussian_cornell_24(max_depth: u32) -> (common::Loaded, Vec<Color>) {
    let defaults = [("res", "24".to_string()), ("max_depth", max_depth.to_string())];
    let l = common::load(&repo().join("scenes/cornell_caustic.xml"), &defaults);
    assert!(matches!(l.scene.filter, Filter::Gaussian { .. }), "{:?}", l.scene.filter);
    let path = l.render(&caustic::render::RenderOptions::new(8192, 3)).unwrap().film.image();
    (l, path)
}

/// Per-pixel variance of one render from pairs of renders with different seeds (`renders`
/// taken two by two): the mean over pixels and channels of (a − b)²/2 relative to the path
/// tracer's pixel (+ 0.01, as relative MSE), the light's pixels and their neighbours left out
/// ([`mask_light`]: every estimator resolves its edge by sample coverage).
fn pair_variance(renders: &[Vec<Color>], path: &[Color], w: usize, h: usize) -> f64 {
    let p = mask_light(path, path, w, h);
    let mut sum = 0.0f64;
    for pair in renders.chunks_exact(2) {
        let (x, y) = (mask_light(&pair[0], path, w, h), mask_light(&pair[1], path, w, h));
        for ((x, y), p) in x.iter().zip(&y).zip(&p) {
            for c in 0..3 {
                sum += ((x[c] - y[c]) as f64).powi(2) / 2.0 / ((p[c] as f64).powi(2) + 1e-2);
            }
        }
    }
    sum / (3 * p.len() * (renders.len() / 2)) as f64
}

/// `passes` passes of a fresh render whose state `edit` may change first (e.g. take the shared
/// films out, as a render resumed from an older checkpoint goes on).
fn sppm_from_state(
    scene: &Scene,
    s: &ProgressiveSettings,
    seed: u64,
    passes: u32,
    edit: impl FnOnce(&mut ProgressiveState),
) -> ProgressiveState {
    let mut state = ProgressiveRenderer::new(scene, s.clone(), seed).into_state();
    edit(&mut state);
    let mut r = ProgressiveRenderer::from_state(scene, s.clone(), state).unwrap();
    for _ in 0..passes {
        r.run_pass(None).unwrap();
    }
    r.into_state()
}

/// sppm with a Gaussian filter shares each camera sample's emission and direct light between
/// the pixels its filter covers (`progressive::eye_film`). Direct light only (max_depth 2: no
/// photon reaches the image), so the image must converge to the path tracer's, whose film
/// splats the same filter, at every pixel — corners and edges too, where fewer pixels' samples
/// overlap — and its per-pixel variance must be a fraction of that of each pixel keeping its
/// own samples (a state without the shared film, as sppm renders begun before checkpoint
/// version 6 go on). Fails with the unnormalised (Campbell) splat, whose variance is 40×
/// higher, and without `film::BorderCorrection` (corner blocks 2–7 % dark: samples drawn
/// outside the image, which Mitsuba's film never has).
#[test]
fn sppm_shares_camera_samples_between_the_pixels_of_a_gaussian_filter() {
    let (l, path) = gaussian_cornell_24(2);
    let s = ProgressiveSettings { eye_samples: 2, ..settings(ProgressiveMethod::Sppm, 1000, 0.05, 2) };
    let passes = 256;
    let run = |seed: u64, shared: bool| {
        sppm_from_state(&l.scene, &s, seed, passes, |state| {
            assert_eq!(state.eye.len(), 24 * 24);
            if !shared {
                state.eye.clear();
                state.eye_photons.clear();
            }
        })
        .image()
    };
    let shared = [run(1, true), run(2, true)];
    let own = [run(1, false), run(2, false)];
    let masked = |img: &[Color]| mask_light(img, &path, 24, 24);
    let (v_shared, v_own) = (pair_variance(&shared, &path, 24, 24), pair_variance(&own, &path, 24, 24));
    assert!(v_shared < 0.5 * v_own, "shared camera samples: variance {v_shared:.3e}, per pixel {v_own:.3e}");
    // Block means (4×4 pixels, the light's pixels masked) within 1 % of the path tracer's,
    // corners and edges included; not the light's blocks (row 0, columns 1–4: little is left
    // unmasked) nor the glass sphere's (3, 3) and (3, 4), where the light's image is a
    // fraction of a pixel that both sides resolve by sample coverage (7 % apart at these
    // counts; per pixel 42 %).
    let skipped = [(1, 0), (2, 0), (3, 0), (4, 0), (3, 3), (3, 4)];
    for (bx, by) in (0..6).flat_map(|y| (0..6).map(move |x| (x, y))).filter(|b| !skipped.contains(b)) {
        let block = |img: &[Color]| {
            let img = masked(img);
            let mut s = 0.0f64;
            for y in by * 4..by * 4 + 4 {
                for x in bx * 4..bx * 4 + 4 {
                    let c = img[y * 24 + x];
                    s += (c.r + c.g + c.b) as f64;
                }
            }
            s
        };
        let want = block(&path);
        // (Each pixel's own samples are the noisier estimate: 2 %.)
        for (label, x, y, tol) in [("shared", &shared[0], &shared[1], 0.01), ("per pixel", &own[0], &own[1], 0.02)] {
            let got = 0.5 * (block(x) + block(y));
            assert!(
                (got / want - 1.0).abs() < tol,
                "{label} camera samples, block ({bx}, {by}): sppm {got}, path tracer {want}"
            );
        }
    }
}

/// sppm with a Gaussian filter also shares each pass's photon estimate Φ_i/(π R_i²) at the
/// first camera sample's visible point with the pixels its filter covers (the state's
/// `eye_photons`): a pixel's τ_N/(π R_N²) is the sum of those per-pass estimates, so the
/// shared film averages the same terms over about three pixels' visible points. Against the
/// photons kept per pixel (a state without `eye_photons`, as sppm renders begun with checkpoint
/// version 6 go on) on a 24² Cornell box with its caustic and indirect light, four seeds of
/// each (a seed gives both the same photons and camera samples): the per-pixel variance must
/// be well below (measured 0.33×), and the 8×8 block means must agree with each other within
/// 1 % (measured 0.2 %) and with the path tracer's within 3 % (the radius's bias: 1.5 %).
/// Fails if the photons are splatted without their samples' weights (blocks at the image's
/// border off by the border share) or counted twice (τ still in the image: +20–40 % wherever
/// photons land).
#[test]
fn sppm_shares_the_photon_estimate_between_the_pixels_of_a_gaussian_filter() {
    let (l, path) = gaussian_cornell_24(5);
    let s = ProgressiveSettings { eye_samples: 2, ..settings(ProgressiveMethod::Sppm, 4000, 0.05, 5) };
    let passes = 256;
    let run = |seed: u64, shared: bool| {
        let state = sppm_from_state(&l.scene, &s, seed, passes, |state| {
            assert_eq!(state.eye_photons.len(), 24 * 24);
            if !shared {
                state.eye_photons.clear();
            }
        });
        if shared {
            assert!(state.eye_photons.iter().all(|e| e[3] > 0.0), "every pixel has photon samples");
        }
        state.image()
    };
    // Four seeds each; the same seed gives both the same photons and camera samples.
    let shared: Vec<Vec<Color>> = (1..=4).map(|seed| run(seed, true)).collect();
    let own: Vec<Vec<Color>> = (1..=4).map(|seed| run(seed, false)).collect();
    let masked = |img: &[Color]| mask_light(img, &path, 24, 24);
    let (v_shared, v_own) = (pair_variance(&shared, &path, 24, 24), pair_variance(&own, &path, 24, 24));
    assert!(v_shared < 0.6 * v_own, "shared photons: variance {v_shared:.3e}, per pixel {v_own:.3e}");
    // 8×8 block means over the four seeds, the light's pixels masked.
    let block = |imgs: &[Vec<Color>], bx: usize, by: usize| {
        let mut s = 0.0f64;
        for img in imgs {
            let img = masked(img);
            for y in by * 8..by * 8 + 8 {
                for x in bx * 8..bx * 8 + 8 {
                    let c = img[y * 24 + x];
                    s += (c.r + c.g + c.b) as f64;
                }
            }
        }
        s / imgs.len() as f64
    };
    let mut worst = (0.0f64, 0.0f64);
    for (bx, by) in (0..3).flat_map(|y| (0..3).map(move |x| (x, y))) {
        let (got, own, want) =
            (block(&shared, bx, by), block(&own, bx, by), block(std::slice::from_ref(&path), bx, by));
        eprintln!("block ({bx}, {by}): shared {:.4} own {:.4} (of the path tracer's)", got / want, own / want);
        worst = (worst.0.max((got / own - 1.0).abs()), worst.1.max((got / want - 1.0).abs()));
        assert!(
            (got / own - 1.0).abs() < 0.01,
            "block ({bx}, {by}): shared photons {got}, per pixel {own} (path tracer {want})"
        );
        assert!((got / want - 1.0).abs() < 0.03, "block ({bx}, {by}): shared photons {got}, path tracer {want}");
    }
    eprintln!("shared photons: variance {v_shared:.3e} (per pixel {v_own:.3e}); worst block {worst:?}");
}

/// ppm keeps its eye samples for the whole render, so its per-pixel error cannot fall below
/// their sampling error: on cornell_caustic a pixel whose 1 of `ppm_samples` rays sees the light
/// reflected in the glass sphere stays wrong by ~60/ppm_samples, and the RMSE levels off after a
/// few dozen passes (slope ≈ −0.05). Block averages of 8×8 pixels × 32 samples converge.
#[test]
fn ppm_block_error_on_cornell_caustic() {
    let scene = load("cornell_caustic.xml");
    let s = ProgressiveSettings { ppm_samples: 32, ..settings(ProgressiveMethod::Ppm, 5000, 0.05, 16) };
    let c = converge(&scene, &reference("cornell_caustic"), s, &[8, 32, 128]);
    report("ppm cornell_caustic (32 hit points per pixel)", &c);
    assert!(c.block_error < 0.02, "block error {:.2}% ≥ 2%", 100.0 * c.block_error);
}

/// cornell_glossy has no specular chain in front of the camera at the default
/// `specular_threshold` (its rough glass has α = 0.1, not below 0.1): ppm's per-pixel error
/// converges too. Its visible points lie on rough gold, rough glass and a rough-plastic floor.
#[test]
fn ppm_converges_on_cornell_glossy() {
    let scene = load("cornell_glossy.xml");
    let s = ProgressiveSettings { ppm_samples: 9, ..settings(ProgressiveMethod::Ppm, 5000, 0.05, 16) };
    let c = converge(&scene, &reference("cornell_glossy"), s, &CHECKPOINTS);
    assert_converges("ppm cornell_glossy", &c);
}

/// With `specular_threshold` 0.15 the α = 0.1 rough glass is followed by the eye and photon
/// paths instead of being a visible point: density estimation on such a sharp lobe needs ~4×
/// the photons for the same noise (measured: 2.1 % block error at 256 passes × 5000 photons).
#[test]
fn sppm_and_pppm_converge_on_cornell_glossy() {
    let scene = load("cornell_glossy.xml");
    let reference = reference("cornell_glossy");
    for method in [ProgressiveMethod::Sppm, ProgressiveMethod::Pppm] {
        let s = ProgressiveSettings { specular_threshold: 0.15, ..settings(method, 5000, 0.05, 16) };
        let c = converge(&scene, &reference, s, &CHECKPOINTS);
        assert_converges(&format!("{} cornell_glossy", method.name()), &c);
    }
}

/// The negative control: with α = 1 SPPM never shrinks its radius (N' = N + M, R' = R), so at
/// the automatic radius (5 · scene radius / 32 ≈ 0.27 here) the kernel's bias stays: both
/// criteria fail.
#[test]
fn sppm_without_radius_reduction_stays_biased() {
    let scene = load("cornell_caustic.xml");
    let s = ProgressiveSettings { alpha: 1.0, ..settings(ProgressiveMethod::Sppm, 5000, 0.0, 16) };
    let c = converge(&scene, &reference("cornell_caustic"), s, &[4, 16, 64]);
    report("sppm cornell_caustic, alpha = 1 (negative control)", &c);
    assert!(c.block_error > 0.03, "block error {:.2}%: the criterion does not see the bias", 100.0 * c.block_error);
    assert!(c.slope > -0.2, "slope {:.3}: the criterion does not see the bias", c.slope);
}

/// The convergence numbers for the record: every method on both scenes, 20 000 photons per
/// pass, up to 1024 passes (several minutes). Environment: SCENE, PHOTONS, R0, ALPHA,
/// PPM_SAMPLES, SPEC, CHECKPOINTS, METHODS.
#[test]
#[ignore]
fn convergence_report() {
    let env = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
    let photons: usize = env("PHOTONS", "20000").parse().unwrap();
    let radius: f32 = env("R0", "0.05").parse().unwrap();
    let alpha: f32 = env("ALPHA", "0.6666667").parse().unwrap();
    let k: u32 = env("PPM_SAMPLES", "16").parse().unwrap();
    let spec: f32 = env("SPEC", "0.1").parse().unwrap();
    let checkpoints: Vec<u32> = env("CHECKPOINTS", "4,16,64,256,1024").split(',').map(|v| v.parse().unwrap()).collect();
    for name in env("SCENE", "cornell_caustic,cornell_glossy").split(',') {
        let scene = load(&format!("{name}.xml"));
        let reference = reference(name);
        let md = scene_max_depth(&scene);
        for m in env("METHODS", "sppm,pppm,ppm").split(',') {
            let method = match m {
                "ppm" => ProgressiveMethod::Ppm,
                "sppm" => ProgressiveMethod::Sppm,
                "pppm" => ProgressiveMethod::Pppm,
                other => panic!("unknown method {other}"),
            };
            let s = ProgressiveSettings {
                alpha,
                ppm_samples: k,
                specular_threshold: spec,
                ..settings(method, photons, radius, md)
            };
            let c = converge(&scene, &reference, s, &checkpoints);
            report(&format!("{name} {m} photons {photons} r0 {radius} alpha {alpha} spec {spec}"), &c);
        }
    }
}

/// Inside a closed cube whose walls all emit Le = 1 and reflect diffusely with albedo ρ = 0.5,
/// radiance is Le/(1 − ρ) = 2 everywhere, in every direction. The camera sees only the middle
/// of one wall (no edges within the lookup radius): emission 1, next-event estimation 0.5,
/// the photons (every bounce after the first) 0.5 — the test of the photon normalisation.
const CLOSED_BOX: &str = r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, -1" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="16"/>
            <integer name="height" value="16"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="cube">
        <boolean name="flip_normals" value="true"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="1"/></emitter>
    </shape>
</scene>"#;

fn load_xml(xml: &str) -> Scene {
    load_str(xml, "test.xml", Path::new("."), &LoadOptions::default()).unwrap().scene
}

#[test]
fn closed_box_furnace_converges_to_le_over_one_minus_albedo() {
    let scene = load_xml(CLOSED_BOX);
    for method in [ProgressiveMethod::Sppm, ProgressiveMethod::Pppm, ProgressiveMethod::Ppm] {
        let s = ProgressiveSettings { ppm_samples: 2, ..settings(method, 10_000, 0.1, -1) };
        let mut r = ProgressiveRenderer::new(&scene, s, SEED);
        for _ in 0..8 {
            r.run_pass(None).unwrap();
        }
        let m = mean(&r.image());
        eprintln!("{}: closed-box furnace mean {m:?} (expected 2)", method.name());
        for c in 0..3 {
            assert!((m[c] - 2.0).abs() < 0.01 * 2.0, "{}: mean {m:?}, expected 2", method.name());
        }
    }
}

/// The constant furnace (a diffuse sphere of albedo 0.5 under a uniform sky of radiance 1):
/// the sphere's pixels are 0.5, the sky 1; no photon is ever stored (the sphere is convex and
/// the first hits belong to NEE), so this checks the eye side, NEE with MIS on an infinite
/// light and emission on escape against Mitsuba's reference.
#[test]
fn constant_furnace_matches_reference() {
    let scene = load("constant_furnace.xml");
    let reference = reference("constant_furnace");
    for method in [ProgressiveMethod::Sppm, ProgressiveMethod::Pppm, ProgressiveMethod::Ppm] {
        let mut r = ProgressiveRenderer::new(&scene, settings(method, 1000, 0.0, -1), SEED);
        for _ in 0..64 {
            r.run_pass(None).unwrap();
        }
        let img = r.image();
        let (m, rm) = (mean(&img).average(), mean(&reference).average());
        let err = block_error(&img, &reference, 32, 32);
        eprintln!(
            "{}: constant furnace mean {m:.4} vs reference {rm:.4}, block error {:.2}%",
            method.name(),
            100.0 * err
        );
        assert!((m - rm).abs() < 0.005 * rm, "{}: mean {m} vs reference {rm}", method.name());
        assert!(err < 0.01, "{}: block error {:.2}%", method.name(), 100.0 * err);
        assert!(r.state().photons_emitted == 64 * 1000);
    }
}

/// pppm's global radius follows Knaus & Zwicker's r²_{i+1} = r²_i (i + α)/(i + 1); sppm's
/// radii only shrink where photons arrived, and ppm/sppm keep the initial radius² in `radius2`.
#[test]
fn radii_follow_their_schedules() {
    let scene = load("cornell_caustic.xml");
    let r0 = 0.05f32 as f64;
    let s = ProgressiveSettings { alpha: 0.7, ..settings(ProgressiveMethod::Pppm, 500, r0 as f32, 16) };
    let mut r = ProgressiveRenderer::new(&scene, s, SEED);
    let mut expected = r0 * r0;
    for i in 1..=5u32 {
        let used = expected;
        r.run_pass(None).unwrap();
        let alpha = 0.7f32 as f64;
        expected *= (i as f64 + alpha) / (i as f64 + 1.0);
        let st = r.state();
        assert!((st.radius2 - expected).abs() < 1e-12 * expected, "pass {i}: r² {} vs {expected}", st.radius2);
        assert!(st.r2.iter().all(|&v| v == used), "pass {i}: the slots hold the radius² of the pass");
        assert!((st.mean_radius() - used.sqrt()).abs() < 1e-9);
    }
    let s = settings(ProgressiveMethod::Sppm, 2000, r0 as f32, 16);
    let mut r = ProgressiveRenderer::new(&scene, s, SEED);
    for _ in 0..4 {
        r.run_pass(None).unwrap();
    }
    let st = r.state();
    assert_eq!(st.radius2, r0 * r0);
    for (r2, n) in st.r2.iter().zip(&st.n) {
        assert!(if *n > 0.0 { *r2 < r0 * r0 } else { *r2 == r0 * r0 }, "r² {r2} with N {n}");
    }
    assert!(st.n.iter().filter(|n| **n > 0.0).count() > 500);
    let radii = st.radius_image();
    assert_eq!(radii.len(), 32 * 32);
    assert!(radii.iter().all(|&r| r > 0.0 && r <= r0 as f32));
}

/// Footprint radii (issue 18): sppm and pppm with per-visible-point initial radii from the
/// camera path's ray differentials still converge to the reference, pppm's first pass
/// gathers with exactly r₀(x) = scale · footprint (in bounds, varying over the image: the
/// walls seen through the glass sphere are magnified), and the renders stay identical for
/// any thread count.
#[test]
fn footprint_radii_converge_and_stay_deterministic() {
    let scene = load("cornell_caustic.xml");
    let reference = reference("cornell_caustic");
    for method in [ProgressiveMethod::Sppm, ProgressiveMethod::Pppm] {
        let s = ProgressiveSettings { footprint_scale: 0.5, ..settings(method, 5000, 0.05, scene_max_depth(&scene)) };
        let c = converge(&scene, &reference, s.clone(), &CHECKPOINTS);
        assert_converges(&format!("{} cornell_caustic, footprint radii", method.name()), &c);
        let one = without_time(run_on(&scene, &s, 2, 1));
        let two = without_time(run_on(&scene, &s, 2, 2));
        assert!(one == two, "{}: 1 and 2 threads differ", method.name());
    }
    let s = ProgressiveSettings { footprint_scale: 0.5, ..settings(ProgressiveMethod::Pppm, 100, 0.05, 16) };
    let st = run_on(&scene, &s, 1, 1);
    let (lo, hi) = (1e-4 * scene.radius as f64, 0.05 * scene.radius as f64);
    let radii: Vec<f64> = st.r2.iter().map(|r2| r2.sqrt()).collect();
    assert!(radii.iter().all(|&r| r >= lo * 0.999 && r <= hi * 1.001), "radii outside the scene-relative bounds");
    // Pixel (12, 10) sees the back wall (z = −1, 4.9 from the camera) nearly head-on: its
    // footprint is one pixel there, 2 · 4.9 · tan(39.3°/2) / 32.
    let wall = radii[10 * 32 + 12];
    let expected = 0.5 * 2.0 * 4.9 * (0.5 * 39.3f64.to_radians()).tan() / 32.0;
    assert!((wall - expected).abs() < 0.1 * expected, "r {wall} vs {expected}");
    let (min, max) = radii.iter().fold((f64::MAX, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    assert!(max > 1.5 * min, "radii do not vary over the image: {min}..{max}");
}

/// Runs `passes` passes on `threads` threads.
fn run_on(scene: &Scene, settings: &ProgressiveSettings, passes: u32, threads: usize) -> ProgressiveState {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut r = ProgressiveRenderer::new(scene, settings.clone(), SEED);
        for _ in 0..passes {
            r.run_pass(None).unwrap();
        }
        r.into_state()
    })
}

/// Everything but the wall-clock time.
fn without_time(mut s: ProgressiveState) -> ProgressiveState {
    s.elapsed_secs = 0.0;
    s
}

#[test]
fn passes_are_identical_for_any_thread_count_and_after_resume() {
    let scene = load("cornell_caustic.xml");
    let differential = |m| ProgressiveSettings { kernel: PhotonKernel::Differential, ..settings(m, 3000, 0.05, 16) };
    for s in [
        settings(ProgressiveMethod::Sppm, 3000, 0.05, 16),
        settings(ProgressiveMethod::Pppm, 3000, 0.05, 16),
        settings(ProgressiveMethod::Ppm, 3000, 0.05, 16),
        differential(ProgressiveMethod::Sppm),
        differential(ProgressiveMethod::Pppm),
    ] {
        let method = s.method;
        let one = without_time(run_on(&scene, &s, 3, 1));
        let two = without_time(run_on(&scene, &s, 3, 2));
        assert!(one == two, "{}: 1 and 2 threads differ", method.name());
        assert_eq!(one.passes, 3);
        assert!(one.tau.iter().any(|t| t[0] > 0.0) || method == ProgressiveMethod::Pppm);
        // Resume: 2 passes, a new renderer from the state, 1 more pass.
        let mut r = ProgressiveRenderer::new(&scene, s.clone(), SEED);
        r.run_pass(None).unwrap();
        r.run_pass(None).unwrap();
        let state = r.into_state();
        let mut r = ProgressiveRenderer::from_state(&scene, s.clone(), state).unwrap();
        r.run_pass(None).unwrap();
        assert!(without_time(r.into_state()) == one, "{}: resumed render differs", method.name());
    }
    // sppm with the Gaussian filter: camera samples splat across strips of rows
    // (`progressive::eye_film`), still bit-identical for any thread count and after resume.
    let mut gauss = load("cornell_caustic.xml");
    gauss.filter = Filter::Gaussian { stddev: 0.5 };
    let s = settings(ProgressiveMethod::Sppm, 3000, 0.05, 16);
    let one = without_time(run_on(&gauss, &s, 3, 1));
    assert_eq!((one.eye.len(), one.eye_photons.len()), (32 * 32, 32 * 32));
    assert!(one.eye.iter().chain(&one.eye_photons).all(|e| e[3] > 0.0));
    let mut short = one.clone();
    short.eye_photons.pop();
    let e = ProgressiveRenderer::from_state(&gauss, s.clone(), short).err().expect("an error");
    assert!(e.contains("'eye_photons' has 1023 entries"), "{e}");
    assert!(without_time(run_on(&gauss, &s, 3, 2)) == one, "gaussian sppm: 1 and 2 threads differ");
    let mut r = ProgressiveRenderer::new(&gauss, s.clone(), SEED);
    r.run_pass(None).unwrap();
    r.run_pass(None).unwrap();
    let mut r = ProgressiveRenderer::from_state(&gauss, s.clone(), r.into_state()).unwrap();
    r.run_pass(None).unwrap();
    assert!(without_time(r.into_state()) == one, "gaussian sppm: resumed render differs");
}

#[test]
fn a_stopped_pass_leaves_the_state_unchanged() {
    let scene = load("cornell_caustic.xml");
    let mut r = ProgressiveRenderer::new(&scene, settings(ProgressiveMethod::Sppm, 1000, 0.05, 16), SEED);
    r.run_pass(None).unwrap();
    let before = r.state().clone();
    let stop = std::sync::atomic::AtomicBool::new(true);
    assert!(r.run_pass(Some(&stop)).is_none());
    assert!(*r.state() == before);
    let stats = r.run_pass(None).unwrap();
    assert_eq!((stats.pass, stats.photons_emitted), (2, 1000));
    assert!(stats.photons_stored > 0 && stats.mean_radius > 0.0 && stats.mean_radius < 0.05);
}

#[test]
fn from_state_rejects_mismatched_checkpoints() {
    let scene = load("cornell_caustic.xml");
    let s = settings(ProgressiveMethod::Ppm, 1000, 0.05, 16);
    let state = ProgressiveRenderer::new(&scene, s.clone(), SEED).into_state();
    assert_eq!(state.slots_per_pixel, 4);
    assert_eq!(state.r2.len(), 32 * 32 * 4);
    let err = |st: ProgressiveState, s: &ProgressiveSettings| {
        ProgressiveRenderer::from_state(&scene, s.clone(), st).err().expect("an error")
    };
    let sppm = ProgressiveSettings { method: ProgressiveMethod::Sppm, ..s.clone() };
    assert!(err(state.clone(), &sppm).contains("ppm"));
    let more = ProgressiveSettings { ppm_samples: 9, ..s.clone() };
    assert!(err(state.clone(), &more).contains("slots"));
    let wide = ProgressiveState { width: 64, ..state.clone() };
    assert!(err(wide, &s).contains("64x32"));
    let mut short = state.clone();
    short.tau.pop();
    assert!(err(short, &s).contains("tau"));
    let mut nan = state.clone();
    nan.r2[7] = f64::NAN;
    assert!(err(nan, &s).contains("radii"));
    // A shared camera-sample film where the scene's box filter keeps samples in their pixel,
    // or of the wrong size.
    let sppm_state = ProgressiveRenderer::new(&scene, sppm.clone(), SEED).into_state();
    assert!(sppm_state.eye.is_empty(), "box filter: nothing shared");
    let shared = ProgressiveState { eye: vec![[0.0; 4]; 32 * 32], ..sppm_state.clone() };
    assert!(err(shared, &sppm).contains("shared between pixels"));
    let short = ProgressiveState { eye: vec![[0.0; 4]; 5], ..sppm_state };
    assert!(err(short, &sppm).contains("'eye' has 5 entries"));
    assert!(ProgressiveRenderer::from_state(&scene, s, state).is_ok());
}

#[test]
fn photon_pass_is_deterministic_and_leaves_direct_light_to_nee() {
    let scene = load("cornell_caustic.xml");
    let base = PhotonPassSettings { paths: 5000, max_depth: 15, seed: 3, ..PhotonPassSettings::default() };
    let trace = |s: &PhotonPassSettings, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let (mut out, mut buf) = (Vec::new(), PhotonPassBuffers::new());
            let stats = trace_photon_pass(&scene, s, 7, &mut out, &mut buf, None).unwrap();
            (out, stats)
        })
    };
    let (a, stats) = trace(&base, 1);
    let (b, _) = trace(&PhotonPassSettings { batch_paths: 1000, ..base.clone() }, 2);
    assert!(a == b, "photons differ between batch sizes / thread counts");
    assert_eq!(stats.paths, 5000);
    assert!(!a.is_empty());
    // No photon at the first hit from the light, none beyond max_depth.
    assert!(a.iter().all(|p| (2..=15).contains(&p.depth())), "depths {:?}", a.iter().map(|p| p.depth()).min());
    // Another pass reuses the output's allocation.
    let (mut out, mut buf) = (Vec::with_capacity(4 * a.len()), PhotonPassBuffers::new());
    let cap = out.capacity();
    trace_photon_pass(&scene, &base, 8, &mut out, &mut buf, None).unwrap();
    assert_eq!(out.capacity(), cap);
    let stop = std::sync::atomic::AtomicBool::new(true);
    assert!(trace_photon_pass(&scene, &base, 9, &mut out, &mut buf, Some(&stop)).is_none());
}

/// With footprints the pass traces the same paths (photon differentials draw no random
/// numbers) and splits the same photons: the caustic paths' photons (depth ≥ 2, all with a
/// finite footprint on the box's flat walls) go to `footprints`, the rest stay in `surface`,
/// fluxes and all, for any thread count.
#[test]
fn photon_pass_with_footprints_splits_the_same_photons() {
    let scene = load("cornell_caustic.xml");
    let s = PhotonPassSettings { paths: 20_000, max_depth: 15, seed: 3, ..PhotonPassSettings::default() };
    let (mut plain, mut buf) = (Vec::new(), PhotonPassBuffers::new());
    trace_photon_pass(&scene, &s, 4, &mut plain, &mut buf, None).unwrap();
    let split = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let (mut surface, mut footprints, mut buf) = (Vec::new(), Vec::new(), PhotonPassBuffers::new());
            let out = PhotonPassOutput { surface: &mut surface, volume: None, footprints: Some(&mut footprints) };
            trace_photon_pass_into(&scene, &s, 4, out, &mut buf, None).unwrap();
            (surface, footprints)
        })
    };
    let (surface, footprints) = split(1);
    let (surface2, footprints2) = split(2);
    assert!(surface == surface2 && footprints == footprints2, "thread counts differ");
    assert!(footprints.len() > 50, "few caustic photons: {}", footprints.len());
    assert_eq!(surface.len() + footprints.len(), plain.len());
    let key = |p: &caustic::photon::Photon| format!("{:?}", (p.position, p.depth(), p.flux()));
    let mut a: Vec<String> = plain.iter().map(key).collect();
    let mut b: Vec<String> = surface.iter().chain(footprints.iter().map(|f| &f.photon)).map(key).collect();
    a.sort();
    b.sort();
    assert!(a == b, "the split photons are not the plain pass's photons");
    for f in &footprints {
        let (ma, mi) = f.semi_axes();
        assert!(f.photon.depth() >= 2 && ma.is_finite() && mi > 0.0 && ma >= mi, "{f:?}");
    }
}

/// Photon differentials are not traced through media: sppm/pppm refuse `kernel = differential`
/// and the photon mapper `caustic_kernel = differential` in a scene with media, by name.
#[test]
fn differential_kernel_is_refused_in_media() {
    let fog = common::fog_floor(8, true);
    let s = IntegratorSettings::Progressive(ProgressiveSettings {
        kernel: PhotonKernel::Differential,
        ..ProgressiveSettings::new(ProgressiveMethod::Sppm)
    });
    let e = caustic::job::registry::check_media(&fog.scene, &s).expect_err("media with kernel = differential");
    assert!(e.contains("kernel = differential") && e.contains("kernel = constant"), "{e}");
    let constant = IntegratorSettings::Progressive(ProgressiveSettings::new(ProgressiveMethod::Sppm));
    assert!(caustic::job::registry::check_media(&fog.scene, &constant).is_ok());
    // The photon mapper's caustic map alike.
    let pm = |k| {
        IntegratorSettings::PhotonMap(caustic::integrator::PhotonMapSettings {
            caustic_kernel: k,
            ..Default::default()
        })
    };
    use caustic::integrator::photon_map::CausticKernel;
    let e =
        caustic::job::registry::check_media(&fog.scene, &pm(CausticKernel::Differential)).expect_err("photonmapper");
    assert!(e.contains("caustic_kernel = differential") && e.contains("caustic_kernel = knn"), "{e}");
    assert!(caustic::job::registry::check_media(&fog.scene, &pm(CausticKernel::Knn)).is_ok());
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
fn xml_parameters_parse_and_validate() {
    let snake = parse_integrator(
        r#"<integrator type="sppm">
            <integer name="photons_per_pass" value="5000"/>
            <float name="initial_radius" value="0.02"/>
            <float name="alpha" value="0.7"/>
            <integer name="max_depth" value="12"/>
            <integer name="rr_depth" value="3"/>
            <integer name="passes" value="64"/>
            <float name="specular_threshold" value="0.2"/>
        </integrator>"#,
    )
    .unwrap();
    let expected = ProgressiveSettings {
        photons_per_pass: 5000,
        initial_radius: 0.02,
        alpha: 0.7,
        max_depth: 12,
        rr_depth: 3,
        passes: 64,
        specular_threshold: 0.2,
        ..ProgressiveSettings::new(ProgressiveMethod::Sppm)
    };
    assert_eq!(snake, IntegratorSettings::Progressive(expected.clone()));
    let camel = parse_integrator(
        r#"<integrator type="sppm">
            <integer name="photonCount" value="5000"/>
            <float name="initialRadius" value="0.02"/>
            <float name="alpha" value="0.7"/>
            <integer name="maxDepth" value="12"/>
            <integer name="rrDepth" value="3"/>
            <integer name="maxPasses" value="64"/>
            <float name="specularThreshold" value="0.2"/>
        </integrator>"#,
    )
    .unwrap();
    assert_eq!(camel, IntegratorSettings::Progressive(expected));
    let ppm = parse_integrator(r#"<integrator type="ppm"><integer name="ppm_samples" value="9"/></integrator>"#);
    let IntegratorSettings::Progressive(p) = ppm.unwrap() else { panic!("not progressive") };
    assert_eq!((p.method, p.ppm_samples, p.passes), (ProgressiveMethod::Ppm, 9, -1));
    let IntegratorSettings::Progressive(p) = parse_integrator(r#"<integrator type="pppm"/>"#).unwrap() else {
        panic!("not progressive")
    };
    assert_eq!(p, ProgressiveSettings::new(ProgressiveMethod::Pppm));
    let IntegratorSettings::Progressive(p) = parse_integrator(
        r#"<integrator type="sppm"><string name="kernel" value="differential"/>
            <float name="differential_scale" value="2"/><float name="differential_min_radius" value="0.001"/>
            <float name="differential_max_radius" value="0.01"/></integrator>"#,
    )
    .unwrap() else {
        panic!("not progressive")
    };
    assert_eq!(
        (p.kernel, p.differential_scale, p.differential_min_radius, p.differential_max_radius),
        (PhotonKernel::Differential, 2.0, 0.001, 0.01)
    );
    let e = parse_integrator(r#"<integrator type="pppm"><string name="kernel" value="cone"/></integrator>"#)
        .expect_err("unknown kernel");
    assert!(e.contains("'kernel'") && e.contains("'constant' or 'differential'"), "{e}");
    let e = parse_integrator(
        r#"<integrator type="sppm"><float name="differential_min_radius" value="0.1"/>
            <float name="differential_max_radius" value="0.01"/></integrator>"#,
    )
    .expect_err("max below min");
    assert!(e.contains("'differential_max_radius'"), "{e}");

    for (ty, param, value, name) in [
        ("sppm", "float", "0", "alpha"),
        ("sppm", "float", "1", "alpha"),
        ("pppm", "float", "-0.5", "alpha"),
        ("ppm", "float", "1.5", "alpha"),
        ("sppm", "integer", "0", "photons_per_pass"),
        ("sppm", "integer", "-5", "photonCount"),
        ("sppm", "float", "-1", "initial_radius"),
        ("pppm", "float", "-0.1", "initialRadius"),
        ("sppm", "integer", "0", "passes"),
        ("sppm", "integer", "-2", "passes"),
        ("ppm", "integer", "0", "maxPasses"),
        ("ppm", "integer", "0", "ppm_samples"),
        ("sppm", "integer", "-2", "max_depth"),
        ("sppm", "integer", "0", "rr_depth"),
        ("sppm", "float", "-1", "specular_threshold"),
        ("sppm", "float", "0", "differential_scale"),
        ("pppm", "float", "-1", "differential_min_radius"),
        ("sppm", "integer", "4", "ppm_samples"), // ppm only
        ("pppm", "integer", "4", "lookup_size"), // unknown
    ] {
        let body = format!(r#"<integrator type="{ty}"><{param} name="{name}" value="{value}"/></integrator>"#);
        let e = parse_integrator(&body).expect_err(&body);
        assert!(e.contains(&format!("'{name}'")), "{body}: error does not name the parameter: {e}");
    }
}
