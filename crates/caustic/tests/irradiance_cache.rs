//! The photon mapper's irradiance cache against its own per-sample final gather on the
//! caustic Cornell box: agreement of 8×8 blocks, far fewer gather rays, gradients that do not
//! hurt, and an image independent of the thread count.

use caustic::integrator::{Integrator, IntegratorSettings, PhotonMapSettings};
use caustic::math::Color;
use caustic::render::{render, RenderOptions};
use caustic::scene::xml::{load_str, LoadOptions};
use caustic::scene::Scene;
use std::path::Path;
use std::sync::OnceLock;
use std::time::Instant;

mod common;
use common::{block_error, masked};

const RES: usize = 32;
const SPP: u32 = 16;
const GATHER: u32 = 16;

fn load(res: usize, settings: PhotonMapSettings) -> Scene {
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
    let integrator = Integrator::new(&scene);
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

#[test]
fn cache_matches_final_gather_with_far_fewer_rays() {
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
    assert!(
        on.gather_rays * 2 < off.gather_rays,
        "cache traced {} gather rays, per-sample gathering {}",
        on.gather_rays,
        off.gather_rays
    );
}

#[test]
fn gradients_do_not_increase_the_error() {
    let with = error_against_reference(&run(true, true).image);
    let without = error_against_reference(&run(true, false).image);
    eprintln!(
        "block error against the per-sample gather: gradients {:.2}%, none {:.2}%",
        100.0 * with,
        100.0 * without
    );
    assert!(with <= without, "gradients {:.2}% vs none {:.2}%", 100.0 * with, 100.0 * without);
}

#[test]
fn cached_render_is_deterministic_across_thread_counts() {
    let s = PhotonMapSettings { global_photons: 20_000, caustic_photons: 20_000, ..settings(true, true) };
    let scene = load(16, s);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let integrator = Integrator::new(&scene);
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
    load_str(&xml, "inline.xml", Path::new("."), &LoadOptions::default())
        .map(|l| l.scene.integrator)
        .map_err(|e| e.to_string())
}

#[test]
fn loader_reads_and_checks_cache_parameters() {
    let s = load_integrator(
        r#"<boolean name="irradiance_cache" value="true"/><float name="irrcache_quality" value="0.5"/>
           <integer name="irrcache_resolution" value="10"/><boolean name="irrcache_gradients" value="false"/>"#,
    )
    .unwrap();
    let IntegratorSettings::PhotonMap(s) = s else { panic!("not a photon mapper: {s:?}") };
    assert!(s.irradiance_cache && !s.irrcache_gradients);
    assert_eq!((s.irrcache_quality, s.irrcache_resolution), (0.5, 10));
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
