//! Every light and sensor in the bidirectional family (issue 14 §6; `integrator/vcm.rs`):
//! each mode renders each emitter kind through each sensor, and the merging-only modes converge
//! with lights at infinity. The agreement tests of the same section (z-tests against the path
//! tracer and Mitsuba 3 references, thin lens, orthographic) are in `tests/bidir.rs`.
//!
//! `BIDIR_TEST_SEED=N` changes the base seed.

mod common;

use caustic::film::Filter;
use caustic::integrator::vcm::BidirRenderer;
use caustic::integrator::{BidirMode, BidirSettings, IntegratorSettings};
use caustic::scene::xml::{load_str, LoadOptions};
use caustic::scene::Scene;
use common::{block_error, repo};
use std::path::Path;
use std::time::Instant;

const RES: usize = 32;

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

/// The bidirectional settings for `mode` with the scene's path-integrator max_depth.
fn bidir(scene: &common::Loaded, mode: BidirMode) -> BidirSettings {
    let max_depth = match &scene.job.integrator {
        IntegratorSettings::Path(p) => p.max_depth,
        _ => -1,
    };
    BidirSettings { max_depth, ..BidirSettings::new(mode) }
}

/// The merging modes with lights at infinity: bpm and ppm (whose images come from merging
/// alone, photons emitted from the scene's disk) on glass_constant and glass_envmap converge
/// to the Mitsuba 3 references: with `radius_factor` 0.02 (as
/// `tests/bidir.rs`'s `merging_modes_converge_on_cornell_caustic`) the 8×8-block mean relative error
/// (`common::block_error`) falls from 64 to 1 024 iterations by more than half and ends below
/// 3.5 % (measured 7–9 % → 1.8–2.5 %; the radius, 0.09 here, blurs the sphere's edges).
#[test]
fn merging_modes_take_lights_at_infinity() {
    let mut failures = Vec::new();
    for name in ["glass_constant", "glass_envmap"] {
        let scene = load(&format!("reference/{name}.xml"));
        let reference = common::mitsuba_reference(name).mean;
        for mode in [BidirMode::Bpm, BidirMode::Ppm] {
            let start = Instant::now();
            let settings = BidirSettings { radius_factor: 0.02, ..bidir(&scene, mode) };
            let mut r = BidirRenderer::new(&scene, settings).unwrap();
            let mut errors = Vec::new();
            for n in [64, 256, 1024] {
                while r.iterations < n {
                    r.iteration(base_seed() ^ 0x1AF1);
                }
                errors.push(block_error(&r.film().image(), &reference, RES, RES));
            }
            let err = errors[2];
            let line = format!(
                "{name} {}: block error after 64, 256, 1024 iterations {:.2}%, {:.2}%, {:.2}% ({:.1} s)",
                mode.name(),
                100.0 * errors[0],
                100.0 * errors[1],
                100.0 * err,
                start.elapsed().as_secs_f64()
            );
            eprintln!("{line}");
            if !(err < 0.035 && err < 0.5 * errors[0]) {
                failures.push(line);
            }
        }
    }
    assert!(failures.is_empty(), "merging modes disagree with Mitsuba 3:\n{}", failures.join("\n"));
}

/// A small scene for the acceptance test: a diffuse floor under `emitter`, seen by `sensor`.
fn small_scene(sensor: &str, emitter: &str) -> Result<Scene, String> {
    let xml = format!(
        r#"<scene version="3.0.0">
    <sensor type="{sensor}">
        <float name="fov" value="40"/>
        <float name="aperture_radius" value="0.05"/>
        <float name="focus_distance" value="4"/>
        <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
    </sensor>
    <shape type="rectangle"><bsdf type="diffuse"/></shape>
    {emitter}
</scene>"#
    );
    // The perspective sensor has no aperture: leave those two parameters out for it; the
    // orthographic one has no field of view either.
    let xml = if sensor != "thinlens" {
        xml.lines()
            .filter(|l| !l.contains("aperture_radius") && !l.contains("focus_distance"))
            .filter(|l| sensor != "orthographic" || !l.contains("\"fov\""))
            .collect::<Vec<_>>()
            .join("\n")
    } else {
        xml
    };
    load_str(&xml, "small_scene.xml", Path::new("."), &LoadOptions::default())
        .map(|l| l.scene)
        .map_err(|e| e.to_string())
}

const AREA_LIGHT: &str = r#"<shape type="rectangle">
        <transform name="to_world"><scale value="0.2"/><rotate x="1" angle="180"/><translate z="1"/></transform>
        <emitter type="area"><rgb name="radiance" value="10"/></emitter>
    </shape>"#;

/// Every light and sensor caustic has renders with every mode of the family (issue 14 §6):
/// the renderer accepts the scene, and one iteration gives a finite image with light in it
/// (the light tracer's too: the floor is lit and seen directly).
#[test]
fn bidir_takes_every_light_and_camera() {
    let modes = [BidirMode::LightTrace, BidirMode::Bdpt, BidirMode::Vcm, BidirMode::Bpm, BidirMode::Ppm];
    let sky = repo().join("scenes/textures/sky.exr");
    let envmap = format!(r#"<emitter type="envmap"><string name="filename" value="{}"/></emitter>"#, sky.display());
    let emitters = [
        AREA_LIGHT.to_string(),
        r#"<emitter type="point"><point name="position" value="0, 0, 1"/></emitter>"#.to_string(),
        r#"<emitter type="directional"><vector name="direction" value="0.2, 0, -1"/></emitter>"#.to_string(),
        r#"<emitter type="constant"><rgb name="radiance" value="1"/></emitter>"#.to_string(),
        envmap,
    ];
    for sensor in ["perspective", "thinlens", "orthographic"] {
        for emitter in &emitters {
            let scene = small_scene(sensor, emitter).unwrap_or_else(|e| panic!("{sensor}, {emitter}: {e}"));
            for mode in modes {
                let what = format!("{}: {sensor}, {emitter}", mode.name());
                let mut r =
                    BidirRenderer::new(&scene, BidirSettings { radius_factor: 0.05, ..BidirSettings::new(mode) })
                        .unwrap_or_else(|e| panic!("{what}: {e}"));
                for _ in 0..4 {
                    r.iteration(base_seed());
                }
                let img = r.film().image();
                assert!(img.iter().all(|c| c.is_valid()), "{what}: invalid pixels");
                assert!(img.iter().any(|c| !c.is_black()), "{what}: black image");
            }
        }
    }
}

/// Mean and standard error of the image mean over `runs` independent renders of `iterations`
/// iterations each.
fn image_mean(scene: &Scene, mode: BidirMode, runs: u64, iterations: u32) -> (f64, f64) {
    let means: Vec<f64> = (0..runs)
        .map(|k| {
            let mut r = BidirRenderer::new(scene, BidirSettings { max_depth: 2, ..BidirSettings::new(mode) }).unwrap();
            for _ in 0..iterations {
                r.iteration(base_seed() ^ (k + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            }
            let img = r.film().image();
            img.iter().map(|c| c.average() as f64).sum::<f64>() / img.len() as f64
        })
        .collect();
    let n = means.len() as f64;
    let m = means.iter().sum::<f64>() / n;
    let var = means.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// BDPT's camera rays start on the near-clip plane, but their density is the pinhole's (or the
/// lens point's): the first hit's area density must count the distance from there, as the
/// light tracer's connections to the camera do, or next-event estimation and light tracing
/// weigh the same path with densities that disagree and the weights no longer sum to one.
/// With the near plane at 1.5 of the 4 to the floor and a spot light (whose narrow cone
/// gives light tracing a large share of direct light) BDPT was 33 % too bright; it must
/// agree with the light tracer (weight 1, no densities), for a pinhole and a thin lens.
/// (Found as a 0.2 % excess with Mitsuba's default near_clip 0.01, `spot_texture`.)
#[test]
fn bdpt_measures_the_first_segment_from_the_pinhole() {
    let spot = r#"<emitter type="spot"><rgb name="intensity" value="20"/><float name="cutoff_angle" value="25"/>
        <transform name="to_world"><lookat origin="0.5, 0.3, 2" target="0, 0, 0" up="0, 1, 0"/></transform></emitter>"#;
    for sensor in ["perspective", "thinlens"] {
        let scene = small_scene(sensor, spot).unwrap();
        let mut scene = scene;
        scene.camera.near_clip = 1.5;
        let (bdpt, se_b) = image_mean(&scene, BidirMode::Bdpt, 16, 48);
        let (lt, se_l) = image_mean(&scene, BidirMode::LightTrace, 16, 48);
        let z = (bdpt - lt) / (se_b * se_b + se_l * se_l).sqrt();
        assert!(
            z.abs() < 4.0,
            "{sensor}: BDPT image mean {bdpt:.5} ± {se_b:.5}, light tracer {lt:.5} ± {se_l:.5} (z = {z:.2})"
        );
    }
}
