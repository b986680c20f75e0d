//! The bidirectional family (`integrator/vcm.rs`: light tracing, BDPT, VCM and its BPM / PPM
//! modes) against the path tracer, which `tests/mitsuba_reference.rs` ties to Mitsuba 3:
//!
//! 1. **Agreement.** Small renders (32×32, box filter instead of the scenes' Gaussian, so
//!    that pixels are independent and splats land in one pixel) of `cornell_caustic` and
//!    `cornell_glossy` by the path tracer, BDPT, VCM and the light tracer, each as K
//!    independent renders (different seeds). A per-pixel z-test as in
//!    `tests/mitsuba_reference.rs`: z = (a − b) / sqrt(var_a + var_b) with the variance of
//!    each per-pixel mean; a comparison passes when ≥ 99 % of the pixels have |z| < 3.29 in
//!    every channel and the whole-image mean of each channel (over the pixels that do not
//!    see the light) agrees within 4 standard errors. The light tracer is compared only on
//!    pixels whose whole footprint sees non-delta, non-emitting, non-transmitting surfaces
//!    (or nothing): it cannot render emitters seen directly or through delta surfaces.
//! 2. **Mitsuba 3 references** for BDPT: in `tests/mitsuba_reference.rs`, beside the path
//!    tracer's.
//! 3. **Convergence** of vcm, bpm and ppm on `cornell_caustic` to the committed Mitsuba 3
//!    reference: the RMSE falls with the iterations, and the final 8×8-block error is small.
//! 4. **Every light and camera** (with `tests/bidir_lights.rs`): each mode renders scenes with area, point, directional,
//!    constant and envmap emitters through perspective, thin-lens and orthographic sensors;
//!    the glass scenes of `scenes/reference/` (a directional, a constant and an envmap
//!    emitter) and a thin lens and an orthographic sensor pass the agreement tests of 1.,
//!    and BDPT, VCM and the light tracer also the z-test against their Mitsuba 3 references.
//! 5. **A point light behind glass** (`scenes/vcm/cornell_point.xml`), where the path tracer
//!    cannot render the caustics: BDPT against VCM and the light tracer, and evidence that
//!    the path tracer misses light there (`point_light_caustic_agrees_without_pt`).
//! 6. **Footprint merge radii** (issue 18): VCM with per-vertex radii agrees with BDPT, and vcm
//!    and bpm with them converge (`footprint_radii_agree_and_converge_on_cornell_caustic`,
//!    ~35 s on 2 idle cores).
//!
//! Variances of the means: every iteration (one camera sample per pixel plus that
//! iteration's light-tracing splats) is an independent sample of a pixel, so the variance of
//! a pixel's mean is estimated from all K·n per-iteration values; the spread of the K render
//! means gives a second estimate (7 degrees of freedom for K = 8), and the larger of the two
//! is used, floored where samples are known to be heavy-tailed by the per-sample variance of
//! the committed Mitsuba 3 reference ([`reference_per_sample`]). The whole-image mean's
//! variance comes from the per-iteration image means, which include the correlation between
//! pixels that light paths and merging create. On failure the z images and both means are
//! written to `target/bidir-failures/`, and the first failing pixels are printed.
//!
//! Runtime: about 30 s on 2 cores (release), most of it the 2 × 4 × 8 agreement renders, plus
//! ~15 s for the point-light test, ~70 s for the agreement tests of issue 14 §6 (five scenes,
//! 8–21 s each on a busy machine) and ~12 s for the merging modes with lights at infinity.
//!
//! `BIDIR_TEST_SEED=N` changes the base seed (to check that the thresholds have margin).

mod common;

use caustic::bsdf::BsdfFlags;
use caustic::film::Filter;
use caustic::image_io;
use caustic::integrator::vcm::BidirRenderer;
use caustic::integrator::{BidirMode, BidirSettings, IntegratorSettings};
use caustic::math::Color;
use caustic::scene::xml::LoadOptions;
use caustic::scene::Scene;
use common::{block_error, render_bidir, render_path, repo, Iterations};
use glam::Vec2;
use std::time::Instant;

const Z_CRIT: f64 = 3.290_527; // two-sided α = 1e-3
/// Whole-image mean, per channel (α ≈ 6·10⁻⁵ two-sided).
const Z_IMAGE_CRIT: f64 = 4.0;
const PASS_FRACTION: f64 = 0.99;
const RES: usize = 32;
/// Independent renders per estimator.
const RENDERS: u32 = 8;

fn base_seed() -> u64 {
    std::env::var("BIDIR_TEST_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0xB1D1_5EED)
}

/// `scenes/NAME` at 32×32 with a box filter.
fn load(name: &str) -> common::Loaded {
    let opts = LoadOptions { defaults: vec![("res".into(), RES.to_string())] };
    let mut scene = common::load_with(&repo().join("scenes").join(name), &opts);
    scene.filter = Filter::Box;
    scene
}

/// The scene's path-integrator max_depth (16 for the shipped scenes), or -1.
fn scene_max_depth(scene: &common::Loaded) -> i32 {
    match &scene.job.integrator {
        IntegratorSettings::Path(p) => p.max_depth,
        _ => -1,
    }
}

/// The bidirectional settings for `mode` with the path tracer's max_depth (both count
/// segments, emitter seen directly = 1).
fn bidir(scene: &common::Loaded, mode: BidirMode) -> BidirSettings {
    BidirSettings { max_depth: scene_max_depth(scene), ..BidirSettings::new(mode) }
}

#[derive(Clone, Debug)]
enum Method {
    Path,
    Bidir(BidirSettings),
}

impl Method {
    fn label(&self) -> &'static str {
        match self {
            Method::Path => "path",
            Method::Bidir(b) => b.mode.name(),
        }
    }
}

/// K independent renders of one estimator.
struct Renders {
    label: &'static str,
    renders: Vec<Iterations>,
    /// A lower bound on the per-sample variance of each pixel (see [`reference_per_sample`]).
    per_sample_floor: Option<Vec<[f64; 3]>>,
    seconds: f64,
}

fn render_k(scene: &common::Loaded, method: &Method, iterations: u32, stream: u64) -> Renders {
    let start = Instant::now();
    let renders = (0..RENDERS)
        .map(|k| {
            // Distinct seeds per estimator and render: no two renders share random streams.
            let seed = base_seed() ^ (stream << 40) ^ ((k as u64 + 1) << 20);
            match method {
                Method::Path => render_path(scene, &scene.job.integrator, iterations, seed),
                Method::Bidir(b) => render_bidir(scene, b, iterations, seed),
            }
        })
        .collect();
    Renders { label: method.label(), renders, per_sample_floor: None, seconds: start.elapsed().as_secs_f64() }
}

/// The per-sample variance of Mitsuba 3's path tracer in the committed reference (65 536
/// samples per pixel): a floor for the per-sample variance of the estimators, as in
/// `tests/mitsuba_reference.rs`. Where the per-sample distribution is heavy-tailed, a few
/// thousand samples underestimate the variance (by up to ~70×) and, typically, the mean with
/// it:
/// * the path tracer (the same estimator as Mitsuba's: NEE + BSDF sampling with MIS) on
///   surfaces lit by the caustic, e.g. the ceiling above the floor's caustic in
///   cornell_caustic: camera paths rarely find the small light through the glass sphere. Its
///   floor applies to every pixel.
/// * every estimator on pixels that see the light (its edge's coverage, sampled by the
///   camera alike) or a delta surface: behind the glass sphere, BDPT has only the path
///   tracer's technique for L S S D S S E paths (the caustic seen through the sphere: emission
///   found by the camera walk, weight 1), so its samples there are as heavy-tailed (measured
///   at the sphere's top: 512 iterations gave 0.24 ± 0.006 against 0.475 ± 0.014).
fn reference_per_sample(name: &str, mask: Option<&[bool]>) -> Vec<[f64; 3]> {
    let r = common::mitsuba_reference(name);
    r.var
        .iter()
        .enumerate()
        .map(|(p, v)| {
            let on = mask.is_none_or(|m| m[p]);
            [0, 1, 2].map(|c| if on { v[c] as f64 * r.samples as f64 } else { 0.0 })
        })
        .collect()
}

/// Per-pixel means with the variance of each mean, and the whole-image mean over
/// `image_mask` with its variance.
struct Stats {
    mean: Vec<[f64; 3]>,
    var: Vec<[f64; 3]>,
    image_mean: [f64; 3],
    image_var: [f64; 3],
}

/// Sample variance of the mean of `xs`.
fn var_of_mean(xs: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = xs.clone().count() as f64;
    let m = xs.clone().sum::<f64>() / n;
    xs.map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) / n
}

fn stats(r: &Renders, image_mask: &[bool]) -> Stats {
    let n_pix = image_mask.len();
    let all = || r.renders.iter().flat_map(|it| it.iter());
    let total = all().count() as f64;
    let mut mean = vec![[0f64; 3]; n_pix];
    let mut var = vec![[0f64; 3]; n_pix];
    for p in 0..n_pix {
        for c in 0..3 {
            let samples = all().map(|img| img[p][c] as f64);
            mean[p][c] = samples.clone().sum::<f64>() / total;
            let per_render =
                r.renders.iter().map(|it| it.iter().map(|img| img[p][c] as f64).sum::<f64>() / it.len() as f64);
            let floor = r.per_sample_floor.as_ref().map_or(0.0, |f| f[p][c] / total);
            var[p][c] = var_of_mean(samples).max(var_of_mean(per_render)).max(floor);
        }
    }
    let (image_mean, image_var) = region_stats(r, image_mask);
    Stats { mean, var, image_mean, image_var }
}

/// The mean over the pixels of `image_mask`, per channel, and the variance of that mean.
fn region_stats(r: &Renders, image_mask: &[bool]) -> ([f64; 3], [f64; 3]) {
    let all = || r.renders.iter().flat_map(|it| it.iter());
    let total = all().count() as f64;
    let count = image_mask.iter().filter(|&&m| m).count().max(1) as f64;
    let masked_mean = |img: &[[f32; 3]], c: usize| {
        img.iter().zip(image_mask).filter(|(_, &m)| m).map(|(v, _)| v[c] as f64).sum::<f64>() / count
    };
    let mut image_mean = [0f64; 3];
    let mut image_var = [0f64; 3];
    for c in 0..3 {
        let per_iteration = all().map(|img| masked_mean(img, c));
        image_mean[c] = per_iteration.clone().sum::<f64>() / total;
        let per_render =
            r.renders.iter().map(|it| it.iter().map(|img| masked_mean(img, c)).sum::<f64>() / it.len() as f64);
        // The path tracer's pixels are independent: the floor of the image mean is the sum of
        // the pixels' floors.
        let floor = r.per_sample_floor.as_ref().map_or(0.0, |f| {
            f.iter().zip(image_mask).filter(|(_, &m)| m).map(|(v, _)| v[c]).sum::<f64>() / (total * count * count)
        });
        image_var[c] = var_of_mean(per_iteration).max(var_of_mean(per_render)).max(floor);
    }
    (image_mean, image_var)
}

/// The outcome of one z-test between two estimators.
struct Agreement {
    summary: String,
    ok: bool,
}

/// The z-test of `a` against `b` on the pixels of `mask`, and of the whole-image means over
/// `image_mask`.
fn compare(scene_name: &str, a: &Renders, b: &Renders, mask: &[bool], image_mask: &[bool]) -> Agreement {
    let (sa, sb) = (stats(a, image_mask), stats(b, image_mask));
    let pixels = mask.iter().filter(|&&m| m).count();
    let mut pass = 0usize;
    let mut zimg = vec![Color::BLACK; mask.len()];
    let mut worst = (0usize, 0.0f64);
    let mut failed = Vec::new();
    for p in (0..mask.len()).filter(|&p| mask[p]) {
        let mut ok = true;
        let mut zmax = 0.0f64;
        for c in 0..3 {
            let (x, y) = (sa.mean[p][c], sb.mean[p][c]);
            // Floor for pixels both estimators render exactly (black background: 0 vs 0).
            let v = (sa.var[p][c] + sb.var[p][c]).max((1e-5 * x.abs().max(y.abs())).powi(2) + 1e-14);
            let z = (x - y) / v.sqrt();
            zmax = zmax.max(z.abs());
            ok &= z.abs() < Z_CRIT;
        }
        pass += ok as usize;
        if !ok {
            failed.push(p);
        }
        zimg[p] = Color::splat(zmax as f32);
        if zmax > worst.1 {
            worst = (p, zmax);
        }
    }
    let z_image = [0, 1, 2].map(|c| (sa.image_mean[c] - sb.image_mean[c]) / (sa.image_var[c] + sb.image_var[c]).sqrt());
    let frac = pass as f64 / pixels.max(1) as f64;
    let ok = frac >= PASS_FRACTION && z_image.iter().all(|z| z.abs() < Z_IMAGE_CRIT);
    let label = format!("{scene_name}: {} vs {}", a.label, b.label);
    let summary = format!(
        "{label}: {:.2}% of {pixels} pixels pass (worst |z| {:.2} at ({}, {})), image-mean z {:.2} {:.2} {:.2}, \
         means {:.4} vs {:.4}",
        100.0 * frac,
        worst.1,
        worst.0 % RES,
        worst.0 / RES,
        z_image[0],
        z_image[1],
        z_image[2],
        sa.image_mean.iter().sum::<f64>() / 3.0,
        sb.image_mean.iter().sum::<f64>() / 3.0,
    );
    // The first failing pixels, for the report: (x, y) a ± σ vs b ± σ (channel average).
    let avg = |v: &[f64; 3]| v.iter().sum::<f64>() / 3.0;
    for &p in failed.iter().take(12) {
        eprintln!(
            "  {label} ({}, {}): {:.4} ± {:.4} vs {:.4} ± {:.4}",
            p % RES,
            p / RES,
            avg(&sa.mean[p]),
            avg(&sa.var[p]).sqrt(),
            avg(&sb.mean[p]),
            avg(&sb.var[p]).sqrt()
        );
    }
    if !ok {
        let out = repo().join("target/bidir-failures");
        let _ = std::fs::create_dir_all(&out);
        let stem = format!("{scene_name}.{}-vs-{}", a.label, b.label).replace(':', "_");
        let img =
            |m: &[[f64; 3]]| m.iter().map(|v| Color::new(v[0] as f32, v[1] as f32, v[2] as f32)).collect::<Vec<_>>();
        let (w, h) = (RES as u32, RES as u32);
        let _ = image_io::write_image(&out.join(format!("{stem}.z.exr")), w, h, &zimg, 0.0);
        let _ = image_io::write_image(&out.join(format!("{stem}.a.exr")), w, h, &img(&sa.mean), 0.0);
        let _ = image_io::write_image(&out.join(format!("{stem}.b.exr")), w, h, &img(&sb.mean), 0.0);
    }
    Agreement { summary, ok }
}

/// What a 7×7 grid of camera rays over each pixel sees (box filter: the footprint is the
/// pixel, edges included).
struct Footprints {
    /// Some ray hits an emitter.
    sees_light: Vec<bool>,
    /// Some ray hits a surface whose BSDF has a delta lobe.
    sees_delta: Vec<bool>,
    /// Every ray misses the scene or hits a non-emitting surface whose BSDF has smooth lobes
    /// and no delta lobe: the pixels the light tracer renders completely. Surfaces that
    /// transmit are left out too: seen through the near-specular rough glass of
    /// cornell_glossy (GGX α = 0.1, two interfaces between the last diffuse vertex and the
    /// camera) light tracing is unbiased but so heavy-tailed that a thousand samples
    /// underestimate its variance several-fold (8 × 128 iterations: 0.029 ± 0.008 against
    /// 0.125; with 16× the iterations it agrees with the reference there).
    light_traceable: Vec<bool>,
}

fn footprints(scene: &Scene) -> Footprints {
    let (w, h) = (scene.camera.width, scene.camera.height);
    // A ray that leaves the scene sees the lights at infinity that can be seen.
    let sky = scene.infinite_lights.iter().any(|&l| !scene.lights[l as usize].is_delta());
    // A thin lens blurs: the footprint is the union over lens points.
    let lens: Vec<Vec2> = if scene.camera.needs_lens_sample() {
        (0..25)
            .map(|k| Vec2::new((k % 5) as f32 / 4.0, (k / 5) as f32 / 4.0).clamp(Vec2::ZERO, Vec2::splat(0.999)))
            .collect()
    } else {
        vec![Vec2::splat(0.5)]
    };
    let (mut sees_light, mut sees_delta, mut light_traceable) = (Vec::new(), Vec::new(), Vec::new());
    for pixel in 0..w * h {
        let (x, y) = ((pixel % w) as f32, (pixel / w) as f32);
        let (mut light, mut delta, mut traceable) = (false, false, true);
        let lens = &lens;
        for (j, i, &u) in (0..=6).flat_map(|j| (0..=6).flat_map(move |i| lens.iter().map(move |u| (j, i, u)))) {
            let off = Vec2::new(i as f32 / 6.0, j as f32 / 6.0).clamp(Vec2::splat(1e-3), Vec2::splat(1.0 - 1e-3));
            let ray = scene.camera.generate_ray(Vec2::new(x, y) + off, u);
            let Some(si) = scene.intersect(&ray) else {
                light |= sky;
                traceable &= !sky;
                continue;
            };
            let shape = &scene.shapes[si.shape as usize];
            let flags = scene.bsdfs[shape.bsdf as usize].flags();
            light |= shape.light.is_some();
            delta |= flags.intersects(BsdfFlags::DELTA);
            traceable &= flags.has_smooth()
                && !flags.intersects(BsdfFlags::DELTA)
                && !flags.intersects(BsdfFlags::TRANSMISSION)
                && shape.light.is_none();
        }
        sees_light.push(light);
        sees_delta.push(delta);
        light_traceable.push(traceable);
    }
    Footprints { sees_light, sees_delta, light_traceable }
}

/// Iterations per render (K = 8 renders each) for the path tracer, BDPT, VCM and the light
/// tracer, within the time budget. The light tracer gets 256 in cornell_glossy: seen in the
/// glossy floor (GGX α = 0.1) and the gold sphere, reflections reach the camera only through
/// a near-specular lobe, and with 128 the pass fraction of its comparisons dropped to 99.4 %
/// (99.5–100 % with 256 over five base seeds).
struct Budget {
    path: u32,
    bdpt: u32,
    vcm: u32,
    light: u32,
}

fn agreement(name: &str, budget: Budget) {
    agreement_on(&format!("{name}.xml"), name, budget, Judge::PathTracer);
}

/// The z-test of `a` against the committed Mitsuba 3 reference `name` (its mean and the
/// variance of that mean) on the pixels of `mask`, and of the whole-image means over
/// `image_mask`, with the thresholds of [`compare`].
fn compare_reference(name: &str, a: &Renders, mask: &[bool], image_mask: &[bool]) -> Agreement {
    let r = common::mitsuba_reference(name);
    let sa = stats(a, image_mask);
    let pixels = mask.iter().filter(|&&m| m).count();
    let mut pass = 0usize;
    let mut worst = (0usize, 0.0f64);
    for p in (0..mask.len()).filter(|&p| mask[p]) {
        let zmax = (0..3)
            .map(|c| {
                let (x, y) = (sa.mean[p][c], r.mean[p][c] as f64);
                let v = (sa.var[p][c] + r.var[p][c] as f64).max((1e-5 * x.abs().max(y.abs())).powi(2) + 1e-14);
                ((x - y) / v.sqrt()).abs()
            })
            .fold(0.0, f64::max);
        pass += (zmax < Z_CRIT) as usize;
        if zmax > worst.1 {
            worst = (p, zmax);
        }
    }
    let count = image_mask.iter().filter(|&&m| m).count().max(1) as f64;
    let z_image = [0, 1, 2].map(|c| {
        let (m, v) = image_mask
            .iter()
            .zip(&r.mean)
            .zip(&r.var)
            .filter(|((&on, _), _)| on)
            .fold((0.0, 0.0), |(m, v), ((_, x), var)| (m + x[c] as f64 / count, v + var[c] as f64 / (count * count)));
        (sa.image_mean[c] - m) / (sa.image_var[c] + v).sqrt()
    });
    let frac = pass as f64 / pixels.max(1) as f64;
    let ok = frac >= PASS_FRACTION && z_image.iter().all(|z| z.abs() < Z_IMAGE_CRIT);
    let summary = format!(
        "{name}: {} vs Mitsuba 3: {:.2}% of {pixels} pixels pass (worst |z| {:.2} at ({}, {})), image-mean z {:.2} {:.2} {:.2}",
        a.label,
        100.0 * frac,
        worst.1,
        worst.0 % RES,
        worst.0 / RES,
        z_image[0],
        z_image[1],
        z_image[2],
    );
    Agreement { summary, ok }
}

/// What [`agreement_on`] judges the bidirectional family by.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Judge {
    /// caustic's path tracer (which `tests/mitsuba_reference.rs` ties to Mitsuba 3).
    PathTracer,
    /// The path tracer and the Mitsuba 3 reference directly.
    PathTracerAndMitsuba,
    /// The Mitsuba 3 reference alone, on the light-traceable pixels: the path tracer misses
    /// light in the scene (a delta light seen through a delta surface), and the reference is
    /// Mitsuba's light tracer (complete where caustic's is).
    Mitsuba,
}

/// Path tracer, BDPT, VCM and the light tracer on `scenes/SCENE_FILE` against each other
/// (module documentation), the per-sample floors from the Mitsuba 3 reference `reference`
/// (a name under `tests/reference/`), and against that reference directly as `judge` says.
fn agreement_on(scene_file: &str, reference: &str, budget: Budget, judge: Judge) {
    let start = Instant::now();
    let scene = load(scene_file);
    let stem = reference;
    let fp = footprints(&scene);
    let light_or_delta: Vec<bool> = fp.sees_light.iter().zip(&fp.sees_delta).map(|(&l, &d)| l || d).collect();
    let with_path = judge != Judge::Mitsuba;
    let mut path = render_k(&scene, &Method::Path, if with_path { budget.path } else { 2 }, 1);
    path.per_sample_floor = Some(reference_per_sample(reference, None));
    let mut bdpt = render_k(&scene, &Method::Bidir(bidir(&scene, BidirMode::Bdpt)), budget.bdpt, 2);
    bdpt.per_sample_floor = Some(reference_per_sample(reference, Some(&light_or_delta)));
    let mut vcm = render_k(&scene, &Method::Bidir(bidir(&scene, BidirMode::Vcm)), budget.vcm, 3);
    vcm.per_sample_floor = bdpt.per_sample_floor.clone();
    let light = render_k(&scene, &Method::Bidir(bidir(&scene, BidirMode::LightTrace)), budget.light, 4);
    for r in [&path, &bdpt, &vcm, &light] {
        eprintln!("{stem}: {} {} × {} iterations in {:.2} s", r.label, RENDERS, r.renders[0].len(), r.seconds);
    }
    let all = vec![true; RES * RES];
    // Whole-image means leave out the pixels that see the light: their variance is the
    // coverage noise of the light's edge, the same for every estimator, and it would hide
    // a global bias of everything else.
    let unlit: Vec<bool> = fp.sees_light.iter().map(|&l| !l).collect();
    let lt = &fp.light_traceable;
    let count = |m: &[bool]| m.iter().filter(|&&b| b).count();
    eprintln!(
        "{stem}: {} pixels see the light, {} light or delta surfaces; the light tracer is compared on {} of {}",
        RES * RES - count(&unlit),
        count(&light_or_delta),
        count(lt),
        RES * RES
    );
    let mut results = vec![compare(stem, &bdpt, &vcm, &all, &unlit), compare(stem, &bdpt, &light, lt, lt)];
    if with_path {
        results.push(compare(stem, &path, &bdpt, &all, &unlit));
        results.push(compare(stem, &path, &vcm, &all, &unlit));
        results.push(compare(stem, &path, &light, lt, lt));
    }
    if judge != Judge::PathTracer {
        // A light-tracer reference is complete on the light-traceable pixels only.
        let (m, im) = if judge == Judge::Mitsuba { (lt, lt) } else { (&all, &unlit) };
        results.push(compare_reference(reference, &bdpt, m, im));
        results.push(compare_reference(reference, &vcm, m, im));
        results.push(compare_reference(reference, &light, lt, lt));
    }
    let mut failures = Vec::new();
    for r in &results {
        eprintln!("{}{}", if r.ok { "" } else { "FAILED " }, r.summary);
        if !r.ok {
            failures.push(r.summary.clone());
        }
    }
    eprintln!("{stem}: {:.1} s", start.elapsed().as_secs_f64());
    assert!(failures.is_empty(), "estimators disagree:\n{}", failures.join("\n"));
}

#[test]
fn estimators_agree_cornell_caustic() {
    agreement("cornell_caustic", Budget { path: 256, bdpt: 64, vcm: 64, light: 128 });
}

#[test]
fn estimators_agree_cornell_glossy() {
    agreement("cornell_glossy", Budget { path: 256, bdpt: 64, vcm: 64, light: 256 });
}

/// Lights at infinity and a directional light (issue 14 §6), each seen through a glass
/// sphere (`scenes/reference/glass_*.xml`): the bidirectional family emits from the disk that
/// covers the scene's bounding sphere, connects to them by next-event estimation, and camera
/// paths that leave the scene find the constant and envmap lights, with SmallVCM's MIS
/// quantities for background lights. Against the path tracer and Mitsuba 3's references.
#[test]
fn estimators_agree_glass_constant() {
    agreement_on("reference/glass_constant.xml", "glass_constant", GLASS_BUDGET, Judge::PathTracerAndMitsuba);
}

#[test]
fn estimators_agree_glass_envmap() {
    agreement_on("reference/glass_envmap.xml", "glass_envmap", GLASS_BUDGET, Judge::PathTracerAndMitsuba);
}

/// The directional light's caustic (the glass sphere focuses it on the floor) is L S S D E:
/// caustic's and Mitsuba's path tracers miss it (1.7 % of the image mean here), so the judge
/// is Mitsuba 3's light tracer (`scenes/reference/glass_directional_ptracer.xml`).
#[test]
fn estimators_agree_glass_directional() {
    agreement_on("reference/glass_directional.xml", "bidir/glass_directional_ptracer", GLASS_BUDGET, Judge::Mitsuba);
}

/// A thin lens (`scenes/reference/glass_thinlens.xml`: glass_area through a lens of radius
/// 0.12 focused on the sphere): light subpaths connect to a lens point and land where their
/// ray crosses the focal plane.
#[test]
fn estimators_agree_thin_lens() {
    agreement_on("reference/glass_thinlens.xml", "glass_thinlens", GLASS_BUDGET, Judge::PathTracerAndMitsuba);
}

/// An orthographic sensor (`scenes/reference/plugins_ortho.xml`, scaled, with clip planes):
/// light subpaths connect along the view direction to their projection on the sensor.
#[test]
fn estimators_agree_orthographic() {
    agreement_on("reference/plugins_ortho.xml", "plugins_ortho", GLASS_BUDGET, Judge::PathTracerAndMitsuba);
}

/// Iterations per render in the glass scenes (K = 8 renders each).
const GLASS_BUDGET: Budget = Budget { path: 128, bdpt: 64, vcm: 64, light: 128 };

/// RMSE over the channels of the pixels of `mask`.
fn rmse(a: &[Color], b: &[Color], mask: &[bool]) -> f64 {
    let n = mask.iter().filter(|&&m| m).count().max(1);
    let s: f64 = (0..a.len())
        .filter(|&p| mask[p])
        .map(|p| (0..3).map(|c| (a[p][c] as f64 - b[p][c] as f64).powi(2)).sum::<f64>())
        .sum();
    (s / (3 * n) as f64).sqrt()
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

/// Convergence of the merging modes: vcm, bpm and ppm render `cornell_caustic` at 32×32
/// with `radius_factor` = 0.02 (r_1 ≈ 0.035, about half a pixel's footprint on the back wall,
/// instead of the default 0.003: with one light subpath per pixel, 1 024 per iteration, the
/// default radius gathers ~0.01 photons per lookup), checked against the committed Mitsuba 3
/// reference (same scene, size and box filter; 65 536 spp, its noise is negligible here) at
/// 4, 16, 64, … iterations:
/// * the RMSE falls: least-squares log-log slope ≤ −0.2 (theory for α = 0.75: variance
///   ∝ 1/(N r²) ∝ n^−α, RMSE slope ≈ −0.375; measured −0.30 … −0.38);
/// * the final 8×8-block mean relative error (`common::block_error`) is below 3 %. It is
///   noise-limited (≈ RMSE / 8 relative to the mean, bias from radii of a fraction of a
///   pixel is far smaller), so bpm and ppm, whose whole image comes from merging, run to
///   1 024 iterations (measured 1.0–1.6 % over four base seeds); vcm, whose connections
///   carry most of the image, stops at 256 (measured 0.5–0.7 %). 3 % is about twice the worst
///   measured; a 1.1× error in the merging estimate alone moves bpm/ppm by 10 %.
#[test]
fn merging_modes_converge_on_cornell_caustic() {
    let scene = load("cornell_caustic.xml");
    let reference = common::mitsuba_reference("cornell_caustic").mean;
    // The light's own pixels are left out: their error is the coverage noise of the light's
    // edge (box filter), the same for every estimator.
    let mask: Vec<bool> = footprints(&scene).sees_light.iter().map(|&l| !l).collect();
    let refd: Vec<Color> = reference.iter().zip(&mask).map(|(&c, &m)| if m { c } else { Color::BLACK }).collect();
    let radius_factor = 0.02;
    let mut failures = Vec::new();
    for (mode, last) in [(BidirMode::Vcm, 256), (BidirMode::Bpm, 1024), (BidirMode::Ppm, 1024)] {
        let settings = BidirSettings { radius_factor, ..bidir(&scene, mode) };
        if let Err(line) = converges(&scene, settings, last, &mask, &refd) {
            failures.push(line);
        }
    }
    assert!(failures.is_empty(), "merging modes do not converge:\n{}", failures.join("\n"));
}

/// The RMSE against `refd` on `mask` at 4, 16, 64, … ≤ `last` iterations: its log-log slope
/// must be ≤ −0.2 and the final 8×8-block error below 3 % ([`merging_modes_converge_on_cornell_caustic`]).
fn converges(
    scene: &common::Loaded,
    settings: BidirSettings,
    last: u32,
    mask: &[bool],
    refd: &[Color],
) -> Result<String, String> {
    let masked = |img: &[Color]| -> Vec<Color> {
        img.iter().zip(mask).map(|(&c, &m)| if m { c } else { Color::BLACK }).collect()
    };
    let checkpoints: Vec<u32> = (1..).map(|k| 4u32.pow(k)).take_while(|&c| c <= last).collect();
    let start = Instant::now();
    let footprints = settings.footprint_scale > 0.0;
    let mode = settings.mode;
    let mut r = BidirRenderer::new(scene, settings).unwrap();
    let mut points = Vec::new();
    let mut img = Vec::new();
    for &c in &checkpoints {
        while r.iterations < c {
            r.iteration(base_seed() ^ 0xC0_4E46);
        }
        img = masked(&r.film().image());
        points.push((c, rmse(&img, refd, mask)));
    }
    let slope = log_slope(&points);
    let err = block_error(&img, refd, RES, RES);
    let pts: Vec<String> = points.iter().map(|(p, e)| format!("{p}: {e:.4}")).collect();
    let line = format!(
        "{}{}: RMSE {} | slope {slope:.3} | block error {:.2}% | {:.1} s",
        mode.name(),
        if footprints { " (footprint radii)" } else { "" },
        pts.join(", "),
        100.0 * err,
        start.elapsed().as_secs_f64()
    );
    eprintln!("{line}");
    // (NaN fails too.)
    if slope <= -0.2 && err < 0.03 {
        Ok(line)
    } else {
        Err(line)
    }
}

/// Footprint merge radii (issue 18, `footprint_scale`; the per-vertex MIS of
/// `transport::mis`): on `cornell_caustic` (32², box filter), whose glass sphere gives the
/// walls seen through it radii from ray differentials through two refractions,
/// * VCM with `footprint_scale` 0.5 (about half a pixel's footprint, r ≈ 0.03 on the back
///   wall, the radius the test above gives globally) agrees with BDPT by the z-test of
///   [`compare`] (8 renders × 64 iterations each), and
/// * vcm and bpm with those radii converge to the Mitsuba 3 reference as the radii shrink
///   ([`converges`]: RMSE slope ≤ −0.2, final block error < 3 %).
///
/// A merge weighed with the global η while gathering within its own radius (the kernel
/// changed, not the MIS) fails the z-test.
#[test]
fn footprint_radii_agree_and_converge_on_cornell_caustic() {
    let scene = load("cornell_caustic.xml");
    let fp = footprints(&scene);
    let light_or_delta: Vec<bool> = fp.sees_light.iter().zip(&fp.sees_delta).map(|(&l, &d)| l || d).collect();
    let unlit: Vec<bool> = fp.sees_light.iter().map(|&l| !l).collect();
    let all = vec![true; RES * RES];
    let scale = 0.5;
    let mut bdpt = render_k(&scene, &Method::Bidir(bidir(&scene, BidirMode::Bdpt)), 64, 2);
    bdpt.per_sample_floor = Some(reference_per_sample("cornell_caustic", Some(&light_or_delta)));
    let settings = BidirSettings { footprint_scale: scale, ..bidir(&scene, BidirMode::Vcm) };
    let mut vcm = render_k(&scene, &Method::Bidir(settings), 64, 6);
    vcm.per_sample_floor = bdpt.per_sample_floor.clone();
    for r in [&bdpt, &vcm] {
        eprintln!("cornell_caustic: {} {} × {} iterations in {:.2} s", r.label, RENDERS, r.renders[0].len(), r.seconds);
    }
    let agreement = compare("cornell_caustic.footprint", &bdpt, &vcm, &all, &unlit);
    eprintln!("{}{}", if agreement.ok { "" } else { "FAILED " }, agreement.summary);
    let mut failures = Vec::new();
    if !agreement.ok {
        failures.push(agreement.summary);
    }
    let reference = common::mitsuba_reference("cornell_caustic").mean;
    let refd: Vec<Color> = reference.iter().zip(&unlit).map(|(&c, &m)| if m { c } else { Color::BLACK }).collect();
    for (mode, last) in [(BidirMode::Vcm, 256), (BidirMode::Bpm, 1024)] {
        let settings = BidirSettings { footprint_scale: scale, ..bidir(&scene, mode) };
        if let Err(line) = converges(&scene, settings, last, &unlit, &refd) {
            failures.push(line);
        }
    }
    assert!(failures.is_empty(), "footprint radii:\n{}", failures.join("\n"));
}

/// Iterations per render (K = 8 renders each) in [`point_light_caustic_agrees_without_pt`].
/// The light tracer gets 512: seen in the Phong floor (exponent 90) near the camera, light
/// reflected by the walls reaches the camera only through the narrow lobe, and with 256 the
/// pass fraction of its comparison fell to 99.2 % for one of seven base seeds (99.3–100 %
/// with 512).
const POINT_BUDGET: Budget = Budget { path: 512, bdpt: 128, vcm: 64, light: 512 };
/// Part 3 of [`point_light_caustic_agrees_without_pt`]: the z of the path tracer's deficit,
/// and the side of the blocks it is also looked for in.
const MISSED_Z: f64 = 5.0;
const MISSED_BLOCK: usize = 8;

/// A point light behind glass: `scenes/vcm/cornell_point.xml` (SmallVCM's variant B: point
/// light, glass and mirror spheres, Phong floor; its max_depth 10 and rr_depth 1, which the
/// bidirectional renders use too), where the path tracer cannot render the caustics
/// (L S+ D … E: a point light is found neither by BSDF sampling nor, through a delta surface,
/// by a shadow ray). So:
/// 1. BDPT against VCM, on the pixels that see no delta surface;
/// 2. the light tracer against BDPT, on the light-traceable pixels ([`Footprints`]);
/// 3. the path tracer against BDPT, as evidence that the scene has caustics that the path
///    tracer misses: the pixels, and the 8×8 blocks of pixels that see no delta surface, where
///    BDPT's mean is above the path tracer's by more than 5 standard errors in every channel
///    must cover ≥ 1 % of the image, and over them BDPT's channel-average mean must be above
///    the path tracer's by more than 5 standard errors too. A block's variance comes from the
///    per-iteration block means ([`region_stats`]), which include the correlation that
///    BDPT's splats create between pixels.
///
/// Where the caustics are: the glass sphere focuses its light to a spot on the floor just
/// behind it, hidden from the camera by the sphere itself (seen through it only: see below).
/// On the surfaces seen directly, the path tracer misses the light that the mirror sphere
/// (and the glass sphere's surface) throws over the whole room: BDPT is above it by 2–6 % in
/// every block (most on the ceiling), plus a streak on the red wall right of the glass sphere
/// (~1.5×, under a pixel wide at 32²). Per pixel that is only 1–2σ at this budget (0–3
/// pixels pass 5σ); per 8×8 block it is 1–11σ, and the region is 30–42 % of the image at
/// 17–22σ (seven base seeds). Without such paths the blocks' z would be N(0, 1).
///
/// Pixels that see the glass or the mirror sphere are left out of 1.: through them the camera
/// sees the floor's caustic (L S S D S S E, or L S S D S E in the mirror), which no BDPT
/// technique samples (every edge touches a delta vertex) and VCM renders by merging, so the
/// two differ in expectation there. The difference shows only as rare fireflies: in renders of
/// 4 096 iterations, VCM was above BDPT over those 175 pixels by 0.7 % and 1.8 % (two seeds),
/// from single pixels 10–100 % brighter, different ones for each seed. At the test's budget,
/// all pixels would pass too (99.6–100 %, five base seeds), but only because few merges land.
#[test]
fn point_light_caustic_agrees_without_pt() {
    let start = Instant::now();
    let stem = "cornell_point";
    let scene = load("vcm/cornell_point.xml");
    let rr_depth = match &scene.job.integrator {
        IntegratorSettings::Path(p) => p.rr_depth,
        _ => 5,
    };
    let settings = |mode| Method::Bidir(BidirSettings { rr_depth, ..bidir(&scene, mode) });
    let fp = footprints(&scene);
    let b = POINT_BUDGET;
    let path = render_k(&scene, &Method::Path, b.path, 5);
    let bdpt = render_k(&scene, &settings(BidirMode::Bdpt), b.bdpt, 6);
    let vcm = render_k(&scene, &settings(BidirMode::Vcm), b.vcm, 7);
    let light = render_k(&scene, &settings(BidirMode::LightTrace), b.light, 8);
    for r in [&path, &bdpt, &vcm, &light] {
        eprintln!("{stem}: {} {} × {} iterations in {:.2} s", r.label, RENDERS, r.renders[0].len(), r.seconds);
    }
    let all = vec![true; RES * RES];
    let no_delta: Vec<bool> = fp.sees_delta.iter().map(|&d| !d).collect();
    let lt = &fp.light_traceable;
    let count = |m: &[bool]| m.iter().filter(|&&b| b).count();
    assert_eq!(count(&fp.sees_light), 0, "a point light cannot be seen");
    eprintln!(
        "{stem}: {} pixels see a delta surface; the light tracer is compared on {} of {}",
        count(&fp.sees_delta),
        count(lt),
        RES * RES
    );
    let results = [compare(stem, &bdpt, &vcm, &no_delta, &no_delta), compare(stem, &light, &bdpt, lt, lt)];
    let mut failures = Vec::new();
    for r in &results {
        eprintln!("{}{}", if r.ok { "" } else { "FAILED " }, r.summary);
        if !r.ok {
            failures.push(r.summary.clone());
        }
    }
    // 3. What the path tracer misses: pixels, and 8×8 blocks of the pixels that see no delta
    // surface, where BDPT's mean is above the path tracer's by > 5σ in every channel.
    let (sp, sb) = (stats(&path, &all), stats(&bdpt, &all));
    let above = |b: &[f64; 3], vb: &[f64; 3], p: &[f64; 3], vp: &[f64; 3]| {
        (0..3).all(|c| b[c] - p[c] > MISSED_Z * (vb[c] + vp[c]).sqrt())
    };
    let pixels: Vec<bool> = (0..RES * RES).map(|p| above(&sb.mean[p], &sb.var[p], &sp.mean[p], &sp.var[p])).collect();
    let mut region = pixels.clone();
    let mut blocks = Vec::new();
    for (bx, by) in (0..RES / MISSED_BLOCK).flat_map(|y| (0..RES / MISSED_BLOCK).map(move |x| (x, y))) {
        let m: Vec<bool> = (0..RES * RES)
            .map(|p| p % RES / MISSED_BLOCK == bx && p / RES / MISSED_BLOCK == by && no_delta[p])
            .collect();
        let ((b, vb), (p, vp)) = (region_stats(&bdpt, &m), region_stats(&path, &m));
        let z = (0..3).map(|c| (b[c] - p[c]) / (vb[c] + vp[c]).sqrt()).fold(f64::INFINITY, f64::min);
        blocks.push(format!("{z:.1}"));
        if count(&m) > 0 && above(&b, &vb, &p, &vp) {
            region.iter_mut().zip(&m).for_each(|(r, &m)| *r |= m);
        }
    }
    // Over the region: the channel average, with the standard error of each channel's mean
    // averaged (an upper bound of the average's, whatever the channels' correlation).
    let ((b, vb), (p, vp)) = (region_stats(&bdpt, &region), region_stats(&path, &region));
    let avg = |v: [f64; 3]| v.iter().sum::<f64>() / 3.0;
    let sd = |v: [f64; 3]| avg(v.map(f64::sqrt));
    let z_region = (avg(b) - avg(p)) / (sd(vb).powi(2) + sd(vp).powi(2)).sqrt();
    let line = format!(
        "{stem}: bdpt above path by > {MISSED_Z}σ on {} pixels; min-channel z of the {MISSED_BLOCK}×{MISSED_BLOCK} \
         blocks (rows top down): [{}]; over the {} pixels ({:.1}%) of both: {:.4} vs {:.4} (z {z_region:.1}); whole \
         image {:.4} vs {:.4}",
        count(&pixels),
        blocks.join(" "),
        count(&region),
        100.0 * count(&region) as f64 / (RES * RES) as f64,
        avg(b),
        avg(p),
        avg(sb.image_mean),
        avg(sp.image_mean),
    );
    let pt_misses = count(&region) as f64 >= 0.01 * (RES * RES) as f64 && z_region > MISSED_Z;
    eprintln!("{}{line}", if pt_misses { "" } else { "FAILED " });
    if !pt_misses {
        failures.push(format!("no caustic that the path tracer misses: {line}"));
    }
    eprintln!("{stem}: {:.1} s", start.elapsed().as_secs_f64());
    assert!(failures.is_empty(), "estimators disagree:\n{}", failures.join("\n"));
}

/// With Mitsuba's default Gaussian filter the light tracer's splats and bdpt's
/// filter-sampled camera paths measure the image's border pixels as the path tracer's film
/// does (samples inside the image only, `film::BorderCorrection`): every 4×4 block of a 24²
/// Cornell box, corners and edges included, within 1.5 % of the path tracer's (direct light
/// only, max_depth 2, so all three estimate the same pixels quickly). Without the correction
/// the border blocks are 2–7 % dark (0.93–0.97), with it 0.99–1.01.
#[test]
fn border_pixels_match_the_path_tracer_with_a_gaussian_filter() {
    let defaults = [("res", "24".to_string()), ("max_depth", "2".to_string())];
    let mut l = common::load(&repo().join("scenes/cornell_caustic.xml"), &defaults);
    assert!(matches!(l.scene.filter, Filter::Gaussian { .. }));
    let path = l.render(&caustic::render::RenderOptions::new(8192, 3)).unwrap().film.image();
    for (mode, iterations) in [(BidirMode::LightTrace, 32768), (BidirMode::Bdpt, 4096)] {
        l.job.integrator = IntegratorSettings::Bidir(BidirSettings { max_depth: 2, ..BidirSettings::new(mode) });
        let img = l.render(&caustic::render::RenderOptions::new(iterations, 5)).unwrap().film.image();
        // Blocks away from the light (rows 0–1, columns 1–4) and from the glass sphere's
        // image of it ((3, 3), (3, 4)): those pixels are resolved by sample coverage.
        let skipped = [(1, 0), (2, 0), (3, 0), (4, 0), (1, 1), (2, 1), (3, 1), (4, 1), (3, 3), (3, 4)];
        for (bx, by) in (0..6).flat_map(|y| (0..6).map(move |x| (x, y))).filter(|b| !skipped.contains(b)) {
            let block = |img: &[Color]| -> f64 {
                (by * 4..by * 4 + 4)
                    .flat_map(|y| (bx * 4..bx * 4 + 4).map(move |x| y * 24 + x))
                    .map(|i| (img[i].r + img[i].g + img[i].b) as f64)
                    .sum()
            };
            let (got, want) = (block(&img), block(&path));
            assert!(
                (got / want - 1.0).abs() < 0.015,
                "{mode:?}, block ({bx}, {by}): {got} against the path tracer's {want}"
            );
        }
    }
}
