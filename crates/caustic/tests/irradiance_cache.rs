//! The photon mapper's irradiance cache against its own per-sample final gather on the
//! caustic Cornell box: agreement of 8×8 blocks, fewer gather rays, gradients that do not
//! hurt, an image independent of the thread count, and a prepass that obeys stop requests and
//! the time budget and reports its progress.

use caustic::integrator::irradiance_cache::CacheProgress;
use caustic::integrator::photon_map::Preprocess;
use caustic::integrator::{Integrator, IntegratorSettings, PhotonMapSettings, PhotonMapper};
use caustic::math::Color;
use caustic::render::{render, RenderOptions};
use caustic::scene::xml::LoadOptions;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

mod common;
use common::{block_error, masked};

const RES: usize = 32;
const SPP: u32 = 16;
const GATHER: u32 = 16;

fn load(res: usize, settings: PhotonMapSettings) -> common::Loaded {
    common::load_photon_mapped("cornell_caustic.xml", res, settings)
}

fn settings(cache: bool, gradients: bool) -> PhotonMapSettings {
    PhotonMapSettings {
        global_photons: 100_000,
        caustic_photons: 100_000,
        gather_samples: GATHER,
        irradiance_cache: cache,
        irrcache_gradients: gradients,
        ..Default::default()
    }
}

struct Run {
    image: Vec<Color>,
    seconds: f64,
    /// Gather rays: the cache's prepass plus per-sample gathers where no record covered.
    gather_rays: u64,
}

fn run(cache: bool, gradients: bool) -> Run {
    let scene = load(RES, settings(cache, gradients));
    let start = Instant::now();
    let integrator = scene.integrator();
    let image = render(&scene, &integrator, &RenderOptions::new(SPP, 5)).film.image();
    let seconds = start.elapsed().as_secs_f64();
    let Integrator::PhotonMap(pm) = &integrator else { panic!("not a photon mapper") };
    let gather_rays = match pm.irradiance_cache() {
        Some(c) => c.gather_rays + pm.fallback_gathers() * GATHER as u64,
        None => (RES * RES) as u64 * SPP as u64 * GATHER as u64,
    };
    if let Some(c) = pm.irradiance_cache() {
        eprintln!("cache: {} records, {} fallback gathers", c.len(), pm.fallback_gathers());
    }
    Run { image, seconds, gather_rays }
}

fn reference() -> &'static Run {
    static REF: OnceLock<Run> = OnceLock::new();
    REF.get_or_init(|| run(false, true))
}

fn error_against_reference(img: &[Color]) -> f64 {
    let r = &reference().image;
    block_error(&masked(img, r), &masked(r, r), RES, RES)
}

/// The cache agrees with per-sample final gathering, and its prepass costs fewer than half the
/// gather rays that classic per-sample final gathering (64 rays, the default `gather_samples`
/// before issue 14) needs at these 16 spp (the reference run uses 16 gathers per sample to stay
/// fast; the cache's cost does not grow with spp at all).
#[test]
fn cache_matches_final_gather_with_fewer_rays() {
    let off = reference();
    let on = run(true, true);
    let err = error_against_reference(&on.image);
    eprintln!(
        "cache off: {:.3} s, {} gather rays; cache on: {:.3} s, {} gather rays; block error {:.2}%",
        off.seconds,
        off.gather_rays,
        on.seconds,
        on.gather_rays,
        100.0 * err
    );
    assert!(err < 0.03, "8x8 block mean relative error {:.2}%", 100.0 * err);
    let per_sample_default = off.gather_rays / GATHER as u64 * 64;
    assert!(
        on.gather_rays * 2 < per_sample_default,
        "cache traced {} gather rays, per-sample gathering with the default count {}",
        on.gather_rays,
        per_sample_default
    );
}

/// Gradients must not make the cache worse. Unbounded, they once extrapolated blotches of
/// several times E along the box's edges; bounded, they lower the block error here (0.52 % →
/// 0.36 %). The test allows 0.1 % for the per-sample reference's own noise.
#[test]
fn gradients_do_not_increase_the_error() {
    let with = error_against_reference(&run(true, true).image);
    let without = error_against_reference(&run(true, false).image);
    eprintln!(
        "block error against the per-sample gather: gradients {:.2}%, none {:.2}%",
        100.0 * with,
        100.0 * without
    );
    assert!(with <= without + 0.001, "gradients {:.2}% vs none {:.2}%", 100.0 * with, 100.0 * without);
}

#[test]
fn cached_render_is_deterministic_across_thread_counts() {
    let s = PhotonMapSettings { global_photons: 20_000, caustic_photons: 20_000, ..settings(true, true) };
    let scene = load(16, s);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let integrator = scene.integrator();
            render(&scene, &integrator, &RenderOptions::new(2, 9)).film.image()
        })
    };
    assert!(run(1) == run(2), "cached photon mapper images differ between 1 and 2 threads");
}

fn load_integrator(params: &str) -> Result<IntegratorSettings, String> {
    let xml = format!(
        r#"<scene version="3.0.0"><integrator type="photonmapper">{params}</integrator>
           <shape type="sphere"><bsdf type="diffuse"/></shape>
           <emitter type="constant"/></scene>"#
    );
    caustic::job::load_str(
        &xml,
        "inline.xml",
        Path::new("."),
        &LoadOptions::default(),
        &caustic::job::Overrides::default(),
    )
    .map(|l| l.job.integrator)
    .map_err(|e| e.to_string())
}

#[test]
fn loader_reads_and_checks_cache_parameters() {
    let s = load_integrator(
        r#"<boolean name="irradiance_cache" value="true"/><float name="irrcache_quality" value="0.25"/>
           <integer name="irrcache_resolution" value="10"/><boolean name="irrcache_gradients" value="false"/>"#,
    )
    .unwrap();
    let IntegratorSettings::PhotonMap(s) = s else { panic!("not a photon mapper: {s:?}") };
    assert!(s.irradiance_cache && !s.irrcache_gradients);
    assert_eq!((s.irrcache_quality, s.irrcache_resolution), (0.25, 10));
    for (bad, what) in [
        (r#"<float name="irrcache_quality" value="0"/>"#, "irrcache_quality"),
        (r#"<float name="irrcache_quality" value="-1"/>"#, "irrcache_quality"),
        (r#"<integer name="irrcache_resolution" value="0"/>"#, "irrcache_resolution"),
        (r#"<string name="irradiance_cache" value="maybe"/>"#, "irradiance_cache"),
    ] {
        let err = load_integrator(bad).expect_err(bad);
        assert!(err.contains(what), "{bad}: {err}");
    }
}

fn prepass_scene() -> common::Loaded {
    let s = PhotonMapSettings { global_photons: 20_000, caustic_photons: 20_000, ..settings(true, true) };
    load(16, s)
}

fn settings_of(scene: &common::Loaded) -> PhotonMapSettings {
    match &scene.job.integrator {
        IntegratorSettings::PhotonMap(s) => s.clone(),
        other => panic!("not a photon mapper: {other:?}"),
    }
}

/// Progress arrives after every wave with growing counts; a stop request after the first wave
/// ends the prepass there (the cache keeps that wave's records, the mapper says it was
/// interrupted) and rendering falls back to per-sample gathers where no record covers.
#[test]
fn prepass_reports_progress_and_stops_on_request() {
    let scene = prepass_scene();
    let reports: Mutex<Vec<CacheProgress>> = Mutex::new(Vec::new());
    let report = |p: CacheProgress| reports.lock().unwrap().push(p);
    let full = PhotonMapper::build_with(
        &scene,
        settings_of(&scene),
        3,
        &Preprocess { cache_progress: Some(&report), ..Default::default() },
    );
    let all = std::mem::take(&mut *reports.lock().unwrap());
    let total = all.last().expect("progress reports").sites_total;
    assert!(all.len() > 2, "{} reports", all.len());
    assert!(all.windows(2).all(|w| w[0].sites_done < w[1].sites_done && w[0].records <= w[1].records));
    assert_eq!(all.last().unwrap().sites_done, total);
    assert_eq!(all.last().unwrap().records, full.irradiance_cache().unwrap().len());
    assert!(!full.interrupted);

    let stop = AtomicBool::new(false);
    let stop_after_first = |p: CacheProgress| {
        reports.lock().unwrap().push(p);
        stop.store(true, Ordering::Relaxed);
    };
    let control = Preprocess { stop: Some(&stop), cache_progress: Some(&stop_after_first), ..Default::default() };
    let stopped = PhotonMapper::build_with(&scene, settings_of(&scene), 3, &control);
    let seen = reports.lock().unwrap().clone();
    assert_eq!(seen.len(), 1, "{seen:?}");
    assert!(seen[0].sites_done < total);
    let cache = stopped.irradiance_cache().unwrap();
    assert_eq!(cache.len(), seen[0].records);
    assert!(!cache.is_empty() && cache.len() < full.irradiance_cache().unwrap().len());
    assert!(stopped.interrupted);
    // Rendering with the partial cache: per-sample gathers where it has no records.
    let integrator = Integrator::PhotonMap(Box::new(stopped));
    let image = render(&scene, &integrator, &RenderOptions::new(1, 1)).film.image();
    assert!(image.iter().all(|c| c.is_valid()));
    let Integrator::PhotonMap(pm) = &integrator else { unreachable!() };
    assert!(pm.fallback_gathers() > 0);
}

/// A time budget that has run out when photon tracing ends stops the prepass before its first
/// wave, and the render still completes (per-sample gathers everywhere).
#[test]
fn prepass_obeys_the_time_budget() {
    let scene = prepass_scene();
    let control = Preprocess { time_limit: Some(Duration::ZERO), ..Default::default() };
    let pm = PhotonMapper::build_with(&scene, settings_of(&scene), 3, &control);
    assert!(pm.interrupted);
    assert!(pm.irradiance_cache().unwrap().is_empty());
    let integrator = Integrator::PhotonMap(Box::new(pm));
    let image = render(&scene, &integrator, &RenderOptions::new(1, 1)).film.image();
    assert!(image.iter().all(|c| c.is_valid()) && image.iter().any(|c| !c.is_black()));
}

/// The evaluation behind bench/RESULTS.md ("Irradiance cache on the shipped scenes"), run by
/// `bench/irradiance_cache_eval.sh`: every shipped scene with a Mitsuba reference, 32², box
/// filter, 16 spp, default photon maps, one thread; per-sample final gathering (64 rays) against
/// the cache with and without gradients. Prints a Markdown table of the time (preprocess +
/// render) and the error against the reference (8×8 blocks, RMSE; the light's own pixels left
/// out) and against the cache-off image. About 2 minutes.
#[test]
#[ignore = "about 2 minutes: bench/irradiance_cache_eval.sh"]
fn irradiance_cache_on_shipped_scenes() {
    const EVAL_SPP: u32 = 16;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let scenes = ["cornell_caustic", "cornell_glossy", "envmap_spheres", "constant_furnace", "textured"];
    println!(
        "| scene | indirect at diffuse x | preprocess (s) | render (s) | records | block error vs reference | RMSE vs reference | block difference vs cache off |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for name in scenes {
        let reference = caustic::image_io::read_image(
            &common::repo().join(format!("crates/caustic/tests/reference/{name}.ref.exr")),
            true,
        )
        .unwrap()
        .data;
        let mut off_image: Option<Vec<Color>> = None;
        for (label, cache, gradients) in [
            ("per-sample, 64 rays", false, false),
            ("cache, gradients", true, true),
            ("cache, no gradients", true, false),
        ] {
            let s = PhotonMapSettings { irradiance_cache: cache, irrcache_gradients: gradients, ..Default::default() };
            let scene = common::load_photon_mapped(&format!("{name}.xml"), RES, s);
            let (image, preprocess, render_time, records) = pool.install(|| {
                let start = Instant::now();
                let integrator = scene.integrator();
                let preprocess = start.elapsed().as_secs_f64();
                let image = render(&scene, &integrator, &RenderOptions::new(EVAL_SPP, 5)).film.image();
                let records = match &integrator {
                    Integrator::PhotonMap(pm) => pm.irradiance_cache().map_or(0, |c| c.len()),
                    _ => 0,
                };
                (image, preprocess, start.elapsed().as_secs_f64() - preprocess, records)
            });
            let (a, b) = (masked(&image, &reference), masked(&reference, &reference));
            let err = block_error(&a, &b, RES, RES);
            let rmse = (a.iter().zip(&b).map(|(x, y)| ((*x - *y).average() as f64).powi(2)).sum::<f64>()
                / a.len() as f64)
                .sqrt();
            let vs_off = match &off_image {
                Some(off) => format!("{:.2} %", 100.0 * block_error(&a, &masked(off, &reference), RES, RES)),
                None => "—".to_string(),
            };
            println!(
                "| {name} | {label} | {preprocess:.2} | {render_time:.2} | {records} | {:.2} % | {rmse:.4} | {vs_off} |",
                100.0 * err
            );
            if !cache {
                off_image = Some(image);
            }
        }
    }
}

/// A light panel 1 cm under the ceiling (the Cornell box's own arrangement) shades the strip
/// of ceiling above it, which the camera sees through the gap as a row or two of pixels. Records
/// beside the panel cannot see it (it lies within 10° of their tangent plane, and their radius
/// is at least the smallest record radius, four pixel footprints at 256²): they covered the
/// strip with the bright ceiling's irradiance (cornell_glossy 256²: the pixel row there +17 %).
/// A record's reach is now bounded by the clearance along the lookup point's normal. The strip
/// must match the per-sample final gather (no cache) within 30 %; before, it was 6–200× as
/// bright.
#[test]
fn cache_does_not_leak_under_a_panel_close_to_the_ceiling() {
    const RES: usize = 256;
    let xml = format!(
        r#"<scene version="3.0.0">
    <integrator type="photonmapper"/>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0.6, 1.4" target="0, 1, 0.2" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="{RES}"/><integer name="height" value="{RES}"/><rfilter type="box"/></film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.7"/></bsdf>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><translate y="-1"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><translate y="1"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><translate z="-1"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><rotate y="1" angle="90"/><translate x="-1"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><rotate y="1" angle="-90"/><translate x="1"/></transform><ref id="white"/></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.4"/><rotate x="1" angle="90"/><translate y="0.99"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="10"/></emitter>
    </shape>
</scene>"#
    );
    let mut scene = common::load_xml(&xml).unwrap();
    // Pixels whose centre sees the ceiling above the panel.
    let mut strip = Vec::new();
    for y in 0..RES {
        for x in 0..RES {
            let ray =
                scene.camera.generate_ray(glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5), glam::Vec2::splat(0.5));
            if let Some(si) = scene.intersect(&ray) {
                if si.p.y > 0.999 && si.p.x.abs() < 0.38 && si.p.z.abs() < 0.4 {
                    strip.push(y * RES + x);
                }
            }
        }
    }
    assert!(strip.len() > 100, "{} strip pixels", strip.len());
    let mut mean_over = |cache: bool, spp: u32| {
        let s = PhotonMapSettings {
            global_photons: 50_000,
            caustic_photons: 10_000,
            gather_samples: if cache { 1 } else { 8 },
            irradiance_cache: cache,
            ..Default::default()
        };
        scene.job.integrator = IntegratorSettings::PhotonMap(s);
        let integrator = scene.integrator();
        let image = render(&scene, &integrator, &RenderOptions::new(spp, 7)).film.image();
        strip.iter().map(|&i| image[i].average() as f64).sum::<f64>() / strip.len() as f64
    };
    let cached = mean_over(true, 8);
    let gathered = mean_over(false, 4);
    eprintln!("strip over the panel ({} pixels): cache {cached:.4}, per-sample gather {gathered:.4}", strip.len());
    assert!(gathered > 0.0);
    assert!((cached / gathered - 1.0).abs() < 0.3, "cache {cached} against the final gather {gathered}");
}
