//! Agreement with Mitsuba 3: renders each shipped scene that has a committed reference in
//! `tests/reference/` (made by `bench/mitsuba_compare.py reference`, Mitsuba 3's `path`
//! integrator, box filter) and runs a per-pixel z-test against the reference mean and the
//! variance of that mean. caustic's per-pixel variance comes from its own samples (box filter,
//! so pixels are independent), floored by the per-sample variance the reference implies (see
//! `check_reference`). A pixel passes when every channel has |z| < 3.29 (two-sided
//! α = 10⁻³); at least 99 % of the pixels must pass, and the whole-image mean of each channel
//! must agree within 4 standard errors (this catches small global biases that no single pixel
//! can resolve). On failure, the z image is written to
//! `target/reference-failures/`.
//!
//! The media references (`media_*`, issue 16) are Mitsuba 3's `volpath` on the scenes of
//! `scenes/reference/media_*.xml`, rendered by caustic's `volpath` (`"protocol"` in each json
//! says how it is judged).
//!
//! BDPT (`integrator/vcm.rs`) is compared with the references of `cornell_caustic` and
//! `cornell_glossy` by the same test: one camera sample per pixel per iteration, so the
//! iterations are independent samples and give its per-pixel variance (floored as the path
//! tracer's), and the variance of its whole-image mean comes from the per-iteration image
//! means, because light-tracing splats correlate pixels.

use caustic::film::Filter;
use caustic::image_io;
use caustic::integrator::vcm::BidirRenderer;
use caustic::integrator::{BidirMode, BidirSettings, IntegratorSettings};
use caustic::math::chi2::{chi2_survival, sidak_alpha};
use caustic::math::{Color, Sampler};
use caustic::scene::xml::LoadOptions;
use glam::Vec2;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

const Z_CRIT: f64 = 3.290_527; // two-sided α = 1e-3
/// Whole-image mean, per channel (α ≈ 6·10⁻⁵ two-sided).
const Z_IMAGE_CRIT: f64 = 4.0;
const SEED: u64 = 0x5EED_CA05;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Meta {
    scene: String,
    width: u32,
    height: u32,
    test_spp: u32,
    /// Mitsuba samples per pixel behind the reference (spp × runs).
    ref_samples: u32,
    defaults: Vec<(String, String)>,
    max_depth: Option<i32>,
    /// `"protocol": "mitsuba"`: judged by Mitsuba 3's render-test protocol (see `check_reference`).
    mitsuba_protocol: bool,
}

fn json_field<'a>(json: &'a str, key: &str) -> Option<&'a str> {
    let k = format!("\"{key}\"");
    let start = json.find(&k)? + k.len();
    let rest = json[start..].trim_start().strip_prefix(':')?.trim_start();
    if let Some(s) = rest.strip_prefix('"') {
        return s.split('"').next();
    }
    let end = rest.find([',', '}', '\n']).unwrap_or(rest.len());
    Some(rest[..end].trim())
}

fn read_meta(path: &Path) -> Meta {
    let json = std::fs::read_to_string(path).unwrap();
    let num = |k: &str| -> u32 {
        json_field(&json, k).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("{}: no '{k}'", path.display()))
    };
    let mitsuba_protocol = json_field(&json, "protocol") == Some("mitsuba");
    let mut defaults = Vec::new();
    if let Some(start) = json.find("\"defines\"") {
        let body = &json[start..];
        if let (Some(a), Some(b)) = (body.find('{'), body.find('}')) {
            for pair in body[a + 1..b].split(',') {
                let mut kv = pair.splitn(2, ':');
                if let (Some(k), Some(v)) = (kv.next(), kv.next()) {
                    let k = k.trim().trim_matches('"');
                    let v = v.trim().trim_matches('"');
                    if !k.is_empty() {
                        defaults.push((k.to_string(), v.to_string()));
                    }
                }
            }
        }
    }
    Meta {
        scene: json_field(&json, "scene").unwrap_or_else(|| panic!("{}: no 'scene'", path.display())).to_string(),
        width: num("width"),
        height: num("height"),
        ref_samples: num("spp") * num("runs"),
        // Mitsuba 3's render tests take 2·10⁶ samples over the image; the older references 4096 spp.
        test_spp: json_field(&json, "test_spp").and_then(|v| v.parse().ok()).unwrap_or_else(|| {
            if mitsuba_protocol {
                (2_000_000 / (num("width") * num("height")).max(1)).max(1)
            } else {
                4096
            }
        }),
        mitsuba_protocol,
        defaults,
        max_depth: json_field(&json, "max_depth_override").and_then(|v| v.parse().ok()),
    }
}

/// Per-pixel mean and variance of the mean from `spp` independent samples (box filter).
fn render_moments(scene: &caustic::Scene, settings: &IntegratorSettings, spp: u32) -> (Vec<Color>, Vec<Color>) {
    let integrator = caustic::job::registry::pixel_integrator(scene, settings, 0).unwrap();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let px: Vec<(Color, Color)> = (0..w * h)
        .into_par_iter()
        .map(|pixel| {
            let (x, y) = (pixel % w, pixel / w);
            let (mut s1, mut s2) = ([0f64; 3], [0f64; 3]);
            for s in 0..spp {
                let mut sampler = Sampler::new(SEED, 0, pixel, s);
                let pos = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                let lens = sampler.next_2d();
                let ray = scene.camera.generate_ray(pos, lens);
                let l = integrator.li(scene, &ray, &mut sampler);
                let l = if l.is_valid() { l } else { Color::BLACK };
                for c in 0..3 {
                    s1[c] += l[c] as f64;
                    s2[c] += (l[c] as f64) * (l[c] as f64);
                }
            }
            let n = spp as f64;
            let mean = s1.map(|v| v / n);
            let var = [0, 1, 2].map(|c| ((s2[c] / n - mean[c] * mean[c]).max(0.0) * n / (n - 1.0)) / n);
            (
                Color::new(mean[0] as f32, mean[1] as f32, mean[2] as f32),
                Color::new(var[0] as f32, var[1] as f32, var[2] as f32),
            )
        })
        .collect();
    px.into_iter().unzip()
}

/// BDPT's per-pixel mean and variance of the mean from `iterations` independent iterations,
/// and the variance of the whole-image mean per channel (from the per-iteration image means).
fn render_moments_bdpt(
    scene: &caustic::Scene,
    settings: &IntegratorSettings,
    iterations: u32,
) -> (Vec<Color>, Vec<Color>, [f64; 3]) {
    let max_depth = match settings {
        IntegratorSettings::Path(p) => p.max_depth,
        _ => -1,
    };
    let settings = BidirSettings { max_depth, ..BidirSettings::new(BidirMode::Bdpt) };
    let mut r = BidirRenderer::new(scene, settings).unwrap();
    let np = (scene.camera.width * scene.camera.height) as usize;
    let (mut prev, mut s1, mut s2) = (vec![[0f64; 3]; np], vec![[0f64; 3]; np], vec![[0f64; 3]; np]);
    let (mut i1, mut i2) = ([0f64; 3], [0f64; 3]);
    for _ in 0..iterations {
        r.iteration(SEED);
        let film = r.film();
        let mut img = [0f64; 3];
        for p in 0..np {
            for c in 0..3 {
                let v = film.data[p][c] - prev[p][c];
                prev[p][c] = film.data[p][c];
                s1[p][c] += v;
                s2[p][c] += v * v;
                img[c] += v / np as f64;
            }
        }
        for c in 0..3 {
            i1[c] += img[c];
            i2[c] += img[c] * img[c];
        }
    }
    let n = iterations as f64;
    let var_of_mean = |a: f64, b: f64| (b / n - (a / n).powi(2)).max(0.0) / (n - 1.0);
    let mean = s1.iter().map(|a| Color::new((a[0] / n) as f32, (a[1] / n) as f32, (a[2] / n) as f32)).collect();
    let var = s1
        .iter()
        .zip(&s2)
        .map(|(a, b)| [0, 1, 2].map(|c| var_of_mean(a[c], b[c]) as f32))
        .map(|v| Color::new(v[0], v[1], v[2]))
        .collect();
    (mean, var, [0, 1, 2].map(|c| var_of_mean(i1[c], i2[c])))
}

/// The caustic estimator compared with a reference.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Estimator {
    /// The path tracer, the reference's `test_spp` samples per pixel.
    Path,
    /// BDPT, `iterations` iterations (one camera sample per pixel each).
    Bdpt { iterations: u32 },
}

fn check_reference(meta_path: &Path, estimator: Estimator) -> Result<String, String> {
    let stem = meta_path.file_name().unwrap().to_string_lossy().trim_end_matches(".json").to_string();
    let name = if estimator == Estimator::Path { stem.clone() } else { format!("{stem} (bdpt)") };
    let dir = meta_path.parent().unwrap();
    let meta = read_meta(meta_path);
    let reference = image_io::read_image(&dir.join(format!("{stem}.ref.exr")), true).map_err(|e| e.to_string())?;
    let ref_var = image_io::read_image(&dir.join(format!("{stem}.var.exr")), true).map_err(|e| e.to_string())?;
    let mut defaults = meta.defaults.clone();
    defaults.retain(|(k, _)| k != "res");
    defaults.push(("res".into(), meta.width.to_string()));
    let loaded = caustic::job::load_file(&repo().join(&meta.scene), &LoadOptions { defaults }, &Default::default())
        .map_err(|e| e.to_string())?;
    let mut scene = loaded.scene;
    let mut settings = loaded.job.integrator;
    scene.filter = Filter::Box;
    if let (Some(d), IntegratorSettings::Path(p)) = (meta.max_depth, &mut settings) {
        p.max_depth = d;
    }
    if (scene.camera.width, scene.camera.height) != (meta.width, meta.height) {
        return Err(format!(
            "{name}: scene renders {}x{}, reference is {}x{}",
            scene.camera.width, scene.camera.height, meta.width, meta.height
        ));
    }
    let (mean, var, samples, image_var) = match estimator {
        Estimator::Path => {
            let (mean, var) = render_moments(&scene, &settings, meta.test_spp);
            (mean, var, meta.test_spp, None)
        }
        Estimator::Bdpt { iterations } => {
            let (mean, var, image_var) = render_moments_bdpt(&scene, &settings, iterations);
            (mean, var, iterations, Some(image_var))
        }
    };
    let n = mean.len();
    // CAUSTIC_REFERENCE_DUMP=dir: caustic's per-pixel mean and variance of the mean, to tell a
    // bias from a variance difference against the reference (bench/RESULTS.md, principled).
    if let Ok(d) = std::env::var("CAUSTIC_REFERENCE_DUMP") {
        let d = Path::new(&d);
        let _ = std::fs::create_dir_all(d);
        let _ = image_io::write_image(&d.join(format!("{stem}.mean.exr")), meta.width, meta.height, &mean, 0.0);
        let _ = image_io::write_image(&d.join(format!("{stem}.var.exr")), meta.width, meta.height, &var, 0.0);
    }
    // Mitsuba 3's render-test protocol (src/render/tests/test_render.py), for the path tracer
    // on references that ask for it: per pixel-channel z = |x − ref|·√(spp / max(var, 10⁻⁴))
    // with var the reference's per-sample variance, Šidák-corrected α = 1 % over all
    // pixel-channels, passing when at least 99.75 % of them pass; the z-test below applies too.
    // The Cornell boxes are not judged by it: their caustics seen by a path tracer are
    // heavy-tailed, the reference's 32 768 samples per pixel miss the rare fireflies that its
    // per-sample variance would need, and 0.4–0.8 % of pixel-channels (the corners, the glass)
    // fail with caustic *brighter* by one firefly's worth; the z-test below floors the variance
    // by caustic's own samples for that reason. (BDPT's per-sample variance is not the path
    // tracer's: it is judged by the z-test below alone.)
    let mitsuba_protocol = if estimator == Estimator::Path && meta.mitsuba_protocol {
        let alpha = sidak_alpha(0.01, 3 * n);
        let mut passed = 0usize;
        let mut worst = Vec::new();
        for (i, ((x, r), v)) in mean.iter().zip(&reference.data).zip(&ref_var.data).enumerate() {
            for c in 0..3 {
                let var = v[c] as f64 * meta.ref_samples as f64;
                let z = (x[c] as f64 - r[c] as f64).abs() * (samples as f64 / var.max(1e-4)).sqrt();
                // Two-sided p-value: P(|Z| > z) = P(χ²₁ > z²).
                let ok = chi2_survival(z * z, 1.0) > alpha;
                passed += ok as usize;
                if !ok {
                    worst.push((z, i, c));
                }
            }
        }
        worst.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(z, i, c) in worst.iter().take(8) {
            eprintln!(
                "  {stem}: pixel ({}, {}) channel {c}: caustic {:.5}, reference {:.5}, per-sample sd {:.4}, z {z:.2}",
                i % meta.width as usize,
                i / meta.width as usize,
                mean[i][c],
                reference.data[i][c],
                (ref_var.data[i][c] as f64 * meta.ref_samples as f64).sqrt()
            );
        }
        Some((passed as f64 / (3 * n) as f64, alpha))
    } else {
        None
    };
    let mut pass = 0usize;
    let mut zimg = Vec::with_capacity(n);
    // Whole-image means per channel: far more sensitive to a small global bias than any pixel.
    let (mut sum_d, mut sum_v) = ([0f64; 3], [0f64; 3]);
    for i in 0..n {
        let mut ok = true;
        let mut zmax = 0.0f64;
        for c in 0..3 {
            let (a, b) = (mean[i][c] as f64, reference.data[i][c] as f64);
            // Per-sample variance: caustic's own estimate, or the one implied by the reference's
            // variance of the mean (32 run means are close to normal even where single
            // samples are heavy-tailed, e.g. caustics seen by a path tracer), whichever is
            // larger. Under the null hypothesis both estimators have the same mean.
            // BDPT too: where it has only the path tracer's technique (emission found by the
            // camera path, weight 1: e.g. the caustic seen through the glass sphere) and at
            // the light's edges (coverage), its samples are as heavy-tailed.
            let ref_per_sample = ref_var.data[i][c] as f64 * meta.ref_samples as f64;
            let own = var[i][c] as f64 * samples as f64;
            // Floor: float rounding differs between renderers (e.g. an envmap seen directly
            // has zero variance, and Mitsuba returns 0.19999807 for a texel of 0.2).
            let floor = (1e-5 * a.abs().max(b.abs())).powi(2) + 1e-14;
            let v = (own.max(ref_per_sample) / samples as f64 + ref_var.data[i][c] as f64).max(floor);
            sum_d[c] += a - b;
            // BDPT's pixels are correlated: its part of the image sum's variance is n² times
            // that of its image mean (added below).
            sum_v[c] += if image_var.is_some() { ref_var.data[i][c] as f64 } else { v };
            let z = (a - b) / v.sqrt();
            zmax = zmax.max(z.abs());
            ok &= z.abs() < Z_CRIT;
        }
        pass += ok as usize;
        zimg.push(Color::splat(zmax as f32));
    }
    // Mean relative error of 8x8 block averages (ε = 1 % of the mean reference value).
    let (w, h) = (meta.width as usize, meta.height as usize);
    let ref_mean: f64 = reference.data.iter().map(|c| c.average() as f64).sum::<f64>() / n as f64;
    let eps = 0.01 * ref_mean;
    let (mut rel, mut blocks) = (0.0, 0);
    for by in (0..h).step_by(8) {
        for bx in (0..w).step_by(8) {
            let (mut a, mut b) = (0.0f64, 0.0f64);
            for y in by..(by + 8).min(h) {
                for x in bx..(bx + 8).min(w) {
                    a += mean[y * w + x].average() as f64;
                    b += reference.data[y * w + x].average() as f64;
                }
            }
            let k = ((by + 8).min(h) - by) * ((bx + 8).min(w) - bx);
            rel += (a - b).abs() / k as f64 / (b / k as f64 + eps);
            blocks += 1;
        }
    }
    if let Some(iv) = image_var {
        for c in 0..3 {
            sum_v[c] += iv[c] * (n * n) as f64;
        }
    }
    let frac = pass as f64 / n as f64;
    let z_image = [0, 1, 2].map(|c| if sum_v[c] > 0.0 { sum_d[c] / sum_v[c].sqrt() } else { 0.0 });
    let z_image_max = z_image.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    let protocol = match mitsuba_protocol {
        Some((f, alpha)) => format!("Mitsuba protocol {:.2}% of pixel-channels pass (p > {alpha:.1e}); ", 100.0 * f),
        None => String::new(),
    };
    let summary = format!(
        "{name} ({samples} spp): {protocol}{:.2}% of pixels pass (|z| < {Z_CRIT:.2}), image-mean z {:.2} {:.2} {:.2}, block mean rel. error {:.2}%, mean {:.4} vs ref {:.4}",
        100.0 * frac,
        z_image[0],
        z_image[1],
        z_image[2],
        100.0 * rel / blocks as f64,
        mean.iter().map(|c| c.average() as f64).sum::<f64>() / n as f64,
        ref_mean
    );
    let protocol_fails = mitsuba_protocol.is_some_and(|(f, _)| f < 0.9975);
    if frac < 0.99 || z_image_max > Z_IMAGE_CRIT || protocol_fails {
        let out = repo().join("target/reference-failures");
        let _ = std::fs::create_dir_all(&out);
        let file = if estimator == Estimator::Path { stem.clone() } else { format!("{stem}.bdpt") };
        let _ = image_io::write_image(&out.join(format!("{file}.z.exr")), meta.width, meta.height, &zimg, 0.0);
        let _ = image_io::write_image(&out.join(format!("{file}.caustic.exr")), meta.width, meta.height, &mean, 0.0);
        return Err(summary);
    }
    Ok(summary)
}

#[test]
fn renders_agree_with_mitsuba3_references() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference");
    let mut metas: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|e| e == "json")).collect()
        })
        .unwrap_or_default();
    metas.sort();
    assert!(metas.len() >= 4, "expected at least 4 committed references in {}", dir.display());
    // CAUSTIC_REFERENCE_FILTER=name: only the references whose file name contains `name`.
    let filter = std::env::var("CAUSTIC_REFERENCE_FILTER").unwrap_or_default();
    let mut failures = Vec::new();
    // (The file name only: the checkout's path may contain the filter too.)
    for m in metas.iter().filter(|m| m.file_name().is_some_and(|f| f.to_string_lossy().contains(filter.as_str()))) {
        match check_reference(m, Estimator::Path) {
            Ok(s) => eprintln!("{s}"),
            Err(s) => {
                eprintln!("FAILED {s}");
                failures.push(s);
            }
        }
    }
    assert!(failures.is_empty(), "reference mismatches:\n{}", failures.join("\n"));
}

/// BDPT against the references of the two Cornell boxes, of the projector and textured spot
/// (emitted from and connected to by the light subpaths) and of the bump maps (an area light
/// beside a constant sky: next-event selection by count, emission by power, so the MIS weights
/// must take each density with its own selection probability); 512 iterations each, a few
/// seconds.
#[test]
fn bdpt_agrees_with_mitsuba3_references() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference");
    let mut failures = Vec::new();
    for name in ["cornell_caustic", "cornell_glossy", "projector", "spot_texture", "bumpmap"] {
        match check_reference(&dir.join(format!("{name}.json")), Estimator::Bdpt { iterations: 512 }) {
            Ok(s) => eprintln!("{s}"),
            Err(s) => {
                eprintln!("FAILED {s}");
                failures.push(s);
            }
        }
    }
    assert!(failures.is_empty(), "reference mismatches:\n{}", failures.join("\n"));
}
