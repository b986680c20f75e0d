//! The photon mapper against analytic answers and against Mitsuba 3's path-traced reference
//! (`tests/reference/`, the same data as `mitsuba_reference.rs`).

use caustic::image_io;
use caustic::integrator::{Integrator, PhotonMapSettings};
use caustic::math::Color;
use caustic::render::{render, RenderOptions};
use caustic::scene::Scene;
use glam::Vec2;

mod common;
use common::{block_error, load_photon_mapped as load, masked, mean, repo};

/// The constant furnace (a diffuse sphere of albedo 0.5 under a uniform sky of radiance 1)
/// has Mitsuba's reference; the photon mapper must reproduce its image mean within 1 %.
#[test]
fn constant_furnace_matches_reference() {
    let settings =
        PhotonMapSettings { global_photons: 100_000, caustic_photons: 0, gather_samples: 16, ..Default::default() };
    let scene = load("constant_furnace.xml", 32, settings);
    let integrator = scene.integrator();
    let img = render(&scene, &integrator, &RenderOptions::new(16, 1)).film.image();
    let reference =
        image_io::read_image(&repo().join("crates/caustic/tests/reference/constant_furnace.ref.exr"), true).unwrap();
    let (m, r) = (mean(&img).average(), mean(&reference.data).average());
    assert!((m - r).abs() < 0.01 * r, "photon mapper {m} vs reference {r}");
}

/// Pixels away from geometric edges: every one of 5 × 5 sub-pixel camera rays of the pixel and
/// of its 8 neighbours hits the same shape with a geometric normal within 18° of the centre's
/// (or all miss). Silhouettes and the box's creases are left out; the sphere's interior (a
/// smooth surface) stays in.
fn away_from_edges(scene: &Scene) -> Vec<bool> {
    let (w, h) = (scene.camera.width as i32, scene.camera.height as i32);
    let smooth: Vec<bool> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let hit = |u: f32, v: f32| {
                let ray = scene.camera.generate_ray(Vec2::new(x as f32 + u, y as f32 + v), Vec2::splat(0.5));
                scene.intersect(&ray).map(|si| (si.shape, si.ng))
            };
            let centre = hit(0.5, 0.5);
            (0..25).all(|k| {
                let h = hit(0.02 + 0.24 * (k % 5) as f32, 0.02 + 0.24 * (k / 5) as f32);
                match (centre, h) {
                    (None, None) => true,
                    (Some((a, na)), Some((b, nb))) => a == b && na.dot(nb) > 0.95,
                    _ => false,
                }
            })
        })
        .collect();
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            (-1..=1).all(|dy| {
                (-1..=1).all(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    u < 0 || v < 0 || u >= w || v >= h || smooth[(v * w + u) as usize]
                })
            })
        })
        .collect()
}

/// The caustic under the glass sphere (sphere at x = 0.25, floor at y = −1) at 32²: the floor
/// rows below the sphere's centre.
fn caustic_energy(img: &[Color]) -> f64 {
    let mut s = 0.0;
    for y in 27..32 {
        for x in 17..23 {
            s += img[y * 32 + x].average() as f64;
        }
    }
    s
}

struct Convergence {
    photons: usize,
    block_error: f64,
    mean_error: f64,
    caustic_error: f64,
}

/// Renders `scene` at 32² with growing photon counts (both maps) and compares it with Mitsuba
/// 3's path-traced reference, away from the light's own pixels and from geometric edges.
fn converge(scene: &str, counts: &[usize], spp: u32) -> Vec<Convergence> {
    let reference = image_io::read_image(&repo().join("crates/caustic/tests/reference").join(scene), true).unwrap();
    let mut rows = Vec::new();
    for &photons in counts {
        let settings = PhotonMapSettings {
            global_photons: photons,
            caustic_photons: photons,
            gather_samples: 16,
            glossy_samples: 16,
            ..Default::default()
        };
        let scene = load(&scene.replace(".ref.exr", ".xml"), 32, settings);
        let keep = away_from_edges(&scene);
        let integrator = scene.integrator();
        let img = render(&scene, &integrator, &RenderOptions::new(spp, 2)).film.image();
        let select = |im: &[Color]| -> Vec<Color> {
            masked(im, &reference.data).iter().zip(&keep).map(|(&c, &k)| if k { c } else { Color::BLACK }).collect()
        };
        let (a, b) = (select(&img), select(&reference.data));
        let (m, r) = (mean(&a).average(), mean(&b).average());
        let (c, cr) = (caustic_energy(&img), caustic_energy(&reference.data));
        rows.push(Convergence {
            photons,
            block_error: block_error(&a, &b, 32, 32),
            mean_error: ((m - r) / r) as f64,
            caustic_error: (c - cr) / cr,
        });
    }
    eprintln!("{scene}: photons per map, 8x8 block error, image mean error, caustic-region energy error");
    for r in &rows {
        eprintln!(
            "{:>8} {:>7.2}% {:>+7.2}% {:>+7.2}%",
            r.photons,
            100.0 * r.block_error,
            100.0 * r.mean_error,
            100.0 * r.caustic_error
        );
    }
    rows
}

/// Photon mapping (final gathering with the irradiance cache, caustic map) converges to the
/// path-traced reference as the photon counts grow (the issue's criterion): on the default
/// caustic Cornell box the 8×8 block error away from geometric edges falls from 25 k to 400 k
/// photons per map and ends below 2 %, and the caustic under the glass sphere carries the
/// reference's energy within 3 %. 256 spp: the caustic is sub-pixel at 32², and at 16 spp
/// pixel coverage alone moves the region's energy by ±3 %. Measured (2 cores, about 10 s):
/// block error 1.26 % → 0.57 % → 0.49 %, image mean −1.0 % → −0.2 %, caustic energy about −1 %
/// at 512 spp (bench/RESULTS.md).
#[test]
fn cornell_caustic_converges_to_reference_as_photons_grow() {
    let rows = converge("cornell_caustic.ref.exr", &[25_000, 100_000, 400_000], 256);
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    assert!(last.block_error < first.block_error, "block error did not fall with more photons");
    assert!(last.block_error < 0.02, "8x8 block error {:.2}% at {} photons", 100.0 * last.block_error, last.photons);
    assert!(last.mean_error.abs() < 0.01, "image mean error {:+.2}%", 100.0 * last.mean_error);
    assert!(last.caustic_error.abs() < 0.03, "caustic energy error {:+.2}%", 100.0 * last.caustic_error);
}

/// The same on the glossy Cornell box (rough glass and rough gold, no specular caustic).
#[test]
fn cornell_glossy_converges_to_reference_as_photons_grow() {
    let rows = converge("cornell_glossy.ref.exr", &[25_000, 100_000, 400_000], 16);
    let (first, last) = (&rows[0], &rows[rows.len() - 1]);
    assert!(last.block_error < first.block_error, "block error did not fall with more photons");
    assert!(last.block_error < 0.02, "8x8 block error {:.2}% at {} photons", 100.0 * last.block_error, last.photons);
    assert!(last.mean_error.abs() < 0.01, "image mean error {:+.2}%", 100.0 * last.mean_error);
}

#[test]
fn direct_visualisation_is_close_but_blotchy() {
    let settings = PhotonMapSettings { global_photons: 100_000, direct_visualization: true, ..Default::default() };
    let scene = load("cornell_caustic.xml", 32, settings);
    let integrator = scene.integrator();
    let img = render(&scene, &integrator, &RenderOptions::new(4, 3)).film.image();
    let reference =
        image_io::read_image(&repo().join("crates/caustic/tests/reference/cornell_caustic.ref.exr"), true).unwrap();
    let (img, refd) = (masked(&img, &reference.data), masked(&reference.data, &reference.data));
    let (m, r) = (mean(&img).average(), mean(&refd).average());
    assert!((m - r).abs() < 0.1 * r, "direct visualisation mean {m} vs reference {r}");
}

#[test]
fn photon_mapper_is_deterministic_across_thread_counts() {
    let settings =
        PhotonMapSettings { global_photons: 20_000, caustic_photons: 20_000, gather_samples: 4, ..Default::default() };
    let scene = load("cornell_caustic.xml", 16, settings);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let integrator = scene.integrator();
            render(&scene, &integrator, &RenderOptions::new(2, 9)).film.image()
        })
    };
    assert!(run(1) == run(2), "photon mapper images differ between 1 and 2 threads");
}

/// Rough glass (GGX α = 0.1) and rough gold (α = 0.2) sit at and above the default
/// `specular_threshold` (0.1), so both are non-specular for the photon mapper: photons are
/// stored on them and they are gathered over. Moving the threshold above both makes them
/// specular (no photons, camera paths continue through them). Either way the photon mapper must
/// agree with Mitsuba's path-traced reference: no light may go missing or be counted twice on
/// either side of the threshold.
#[test]
fn rough_glass_and_metal_agree_with_reference_on_both_sides_of_the_threshold() {
    let reference =
        image_io::read_image(&repo().join("crates/caustic/tests/reference/cornell_glossy.ref.exr"), true).unwrap();
    for threshold in [0.1f32, 0.5] {
        let settings = PhotonMapSettings {
            global_photons: 200_000,
            caustic_photons: 100_000,
            gather_samples: 16,
            glossy_samples: 16,
            specular_threshold: threshold,
            ..Default::default()
        };
        let scene = load("cornell_glossy.xml", 32, settings);
        let integrator = scene.integrator();
        let img = render(&scene, &integrator, &RenderOptions::new(16, 4)).film.image();
        let (img, refd) = (masked(&img, &reference.data), masked(&reference.data, &reference.data));
        let (m, r) = (mean(&img).average(), mean(&refd).average());
        let err = block_error(&img, &refd, 32, 32);
        eprintln!("threshold {threshold}: mean {m:.4} vs reference {r:.4}; block error {:.2}%", 100.0 * err);
        assert!((m - r).abs() < 0.03 * r, "threshold {threshold}: image mean {m} vs reference {r}");
        assert!(err < 0.05, "threshold {threshold}: 8x8 block mean relative error {:.2}%", 100.0 * err);
    }
}

/// Issue 14, section 3: the photon mapper spends a time budget on camera samples, not on
/// redoing expensive work per sample. Counted, not timed: per camera sample at most a couple
/// of light samples and final-gather rays (the cache serves `diffuse` points; other
/// non-specular points gather a ray or two per sample, and many samples average them), and
/// each irradiance-cache record serves many camera samples (the prepass's work is reused by
/// every sample of every pass). Both Cornell boxes, 32², default settings but for the photon
/// counts.
#[test]
fn work_per_camera_sample_is_small_and_cache_records_are_reused() {
    let mut failed = Vec::new();
    for name in ["cornell_caustic.xml", "cornell_glossy.xml"] {
        let settings = PhotonMapSettings { global_photons: 50_000, caustic_photons: 50_000, ..Default::default() };
        let scene = load(name, 32, settings);
        let integrator = scene.integrator();
        let spp = 16;
        render(&scene, &integrator, &RenderOptions::new(spp, 3));
        let Integrator::PhotonMap(pm) = &integrator else { panic!("not a photon mapper") };
        let work = pm.work();
        let records = pm.irradiance_cache().map_or(0, |c| c.len()) as f64;
        let samples = work.camera_samples as f64;
        let per_sample = |n: u64| n as f64 / samples;
        eprintln!(
            "{name}: {work:?}, {records} records: per camera sample {:.2} light samples, {:.2} gather rays, \
             {:.4} fallback gathers; {:.1} samples served per record",
            per_sample(work.light_samples),
            per_sample(work.gather_rays),
            per_sample(work.fallback_gathers),
            work.cache_served as f64 / records.max(1.0)
        );
        assert_eq!(work.camera_samples, 32 * 32 * spp as u64, "{name}: every camera sample is counted");
        let ok = per_sample(work.light_samples) <= 2.0
            && per_sample(work.gather_rays) <= 2.0
            && per_sample(work.fallback_gathers) <= 0.01
            && records > 0.0
            && work.cache_served as f64 >= 10.0 * records;
        if !ok {
            failed.push(name);
        }
    }
    assert!(failed.is_empty(), "too much work per camera sample on {failed:?} (numbers above)");
}

/// A bounded `max_depth` bounds the photon mapper's paths as it bounds the path tracer's
/// (Mitsuba's count: 2 is direct light only, 3 adds one bounce): photon estimates only use
/// photons whose light paths fit in what the camera path leaves, the gather needs two more
/// segments, and each camera depth gets its own irradiance cache. Found on issue 14's
/// sphere-light scene (written for Mitsuba 3, max_depth 2), where the photon mapper rendered
/// all bounces: 22 % brighter than Mitsuba's direct light. Means over the pixels that do not
/// see the light must agree with the path tracer's at the same max_depth within 2 %.
#[test]
fn bounded_max_depth_bounds_the_photon_mappers_paths() {
    use caustic::integrator::{IntegratorSettings, PathSettings};
    use caustic::scene::xml::LoadOptions;
    let path = repo().join("scenes/reference/sphere_light.xml");
    let defaults = [("r", "0.3"), ("L", "15"), ("res", "32")].map(|(k, v)| (k.to_string(), v.to_string())).to_vec();
    for max_depth in [2, 3, 4] {
        let mut scene = common::load_with(&path, &LoadOptions { defaults: defaults.clone() });
        scene.job.integrator = IntegratorSettings::Path(PathSettings { max_depth, ..PathSettings::default() });
        let reference = scene.render(&RenderOptions::new(1024, 3)).unwrap().film.image();
        scene.job.integrator = IntegratorSettings::PhotonMap(PhotonMapSettings {
            max_depth,
            global_photons: 200_000,
            caustic_photons: 20_000,
            ..PhotonMapSettings::default()
        });
        let pm = scene.render(&RenderOptions::new(64, 3)).unwrap().film.image();
        // The light's own pixels are left out (their coverage noise is the same for both).
        let keep: Vec<bool> = reference.iter().map(|c| c.max_component() < 2.0).collect();
        let m =
            |img: &[Color]| img.iter().zip(&keep).filter(|(_, k)| **k).map(|(c, _)| c.average() as f64).sum::<f64>();
        let ratio = m(&pm) / m(&reference);
        eprintln!("max_depth {max_depth}: photon mapper / path tracer = {ratio:.4}");
        assert!((ratio - 1.0).abs() < 0.02, "max_depth {max_depth}: photon mapper / path tracer = {ratio:.4}");
    }
}

/// Gather rays that end on `diffuse` surfaces read the global map's irradiance precomputed at
/// every fourth photon (Christensen 1999) instead of running a 40-photon estimate: the images
/// must keep their block means. The glossy Cornell box at 32², the same photon maps (same
/// seed) with and without, 8×8 block means away from the light: within 1 % (the first version,
/// whose estimates used the photons that also gave the positions, was 2 % dark on the ceiling,
/// lit by indirect light only; with the photon itself counted, 1–6 % bright), and the image mean
/// within 0.5 %.
#[test]
fn precomputed_irradiance_keeps_the_block_means() {
    let run = |precomputed: bool| {
        let settings = PhotonMapSettings {
            global_photons: 100_000,
            caustic_photons: 50_000,
            precomputed_irradiance: precomputed,
            ..Default::default()
        };
        let scene = load("cornell_glossy.xml", 32, settings);
        let integrator = scene.integrator();
        render(&scene, &integrator, &RenderOptions::new(64, 5)).film.image()
    };
    let (with, without) = (run(true), run(false));
    let (a, b) = (masked(&with, &without), masked(&without, &without));
    let err = block_error(&a, &b, 32, 32);
    let (m, r) = (mean(&a).average(), mean(&b).average());
    let mut worst = 0.0f64;
    for by in 0..4 {
        for bx in 0..4 {
            let block = |im: &[Color]| {
                let mut s = 0.0f64;
                for y in 8 * by..8 * by + 8 {
                    for x in 8 * bx..8 * bx + 8 {
                        s += im[y * 32 + x].average() as f64;
                    }
                }
                s
            };
            worst = worst.max((block(&a) / block(&b) - 1.0).abs());
        }
    }
    eprintln!(
        "precomputed irradiance vs 40-photon estimates: image mean {:+.3}%, mean block error {:.2}%, worst 8x8 block {:.2}%",
        100.0 * (m / r - 1.0),
        100.0 * err,
        100.0 * worst
    );
    assert!((m / r - 1.0).abs() < 0.005, "image mean {m} vs {r}");
    assert!(worst < 0.01, "worst 8x8 block mean differs by {:.2}%", 100.0 * worst);
}
