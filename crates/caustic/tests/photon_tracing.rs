//! Photon emission and tracing: flux accounting (emitted flux = light power, emitted =
//! absorbed + escaped, furnace stored flux = Φ·Σ ρ^k), caustic classification, determinism
//! and interruption, and projection maps (unbiased against the unprojected tracer, far fewer
//! emitted paths). Scenes are built directly with `SceneParts`, except the built-in default
//! scene. Each test takes about a second or less in release mode.

use caustic::bsdf::{Bsdf, Dielectric, Diffuse};
use caustic::camera::{Camera, FovAxis};
use caustic::film::Filter;
use caustic::light::{AreaLight, DirectionalLight, Light, PointLight, SpotLight};
use caustic::math::{Color, Transform, PI};
use caustic::photon::{trace_photons, Photon, PhotonMaps, PhotonTraceSettings};
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::{load_str, LoadOptions};
use caustic::scene::{Scene, SceneParts};
use caustic::shape::{Geometry, Shape, Sphere, TriangleMesh};
use caustic::texture::Texture;
use glam::Vec3;
use std::sync::atomic::{AtomicBool, Ordering};

fn scene(shapes: Vec<Shape>, bsdfs: Vec<Bsdf>, lights: Vec<Light>) -> Scene {
    let t = Transform::look_at(Vec3::new(0.0, -4.0, 2.0), Vec3::ZERO, Vec3::Z).unwrap();
    Scene::new(SceneParts {
        shapes,
        bsdfs,
        lights,
        camera: Camera::new(t, 40.0, FovAxis::X, 8, 8, 0.01, 1e4, 0.0, 1.0),
        filter: Filter::Box,
        instancing: Default::default(),
        media: Vec::new(),
        camera_medium: None,
    })
    .unwrap()
}

fn diffuse(albedo: f32) -> Bsdf {
    Bsdf::Diffuse(Diffuse::new(Texture::constant(albedo)))
}

fn glass() -> Bsdf {
    Bsdf::Dielectric(Dielectric::new(1.5, 1.0, Texture::constant(1.0), Texture::constant(1.0)))
}

/// A diffuse floor quad [−s, s]² at z = 0 facing +z.
fn floor(s: f32, bsdf: u32) -> Shape {
    Shape::new(
        Geometry::Mesh(TriangleMesh::rectangle(&Transform::scale(Vec3::splat(s)).unwrap(), false)),
        bsdf,
        "floor",
    )
}

fn settings(global: usize, caustic: usize) -> PhotonTraceSettings {
    PhotonTraceSettings {
        global_photons: global,
        caustic_photons: caustic,
        batch_paths: 8192,
        seed: 5,
        ..PhotonTraceSettings::default()
    }
}

fn total_power(scene: &Scene) -> Color {
    scene.lights.iter().map(|l| l.power(&scene.shapes)).sum()
}

fn map_flux(photons: &[caustic::photon::Photon]) -> Color {
    // f64 sum: 10⁵ photons.
    let mut s = [0f64; 3];
    for p in photons {
        let f = p.flux();
        s[0] += f.r as f64;
        s[1] += f.g as f64;
        s[2] += f.b as f64;
    }
    Color::new(s[0] as f32, s[1] as f32, s[2] as f32)
}

fn rel(a: f32, b: f32) -> f32 {
    (a - b).abs() / b.abs().max(1e-12)
}

fn assert_identity(maps: &PhotonMaps) {
    assert_stats_identity(&maps.stats);
    assert_stats_identity(&maps.projected_stats);
}

fn assert_stats_identity(s: &caustic::photon::TraceStats) {
    let sum = s.absorbed_flux + s.escaped_flux + s.truncated_flux;
    for i in 0..3 {
        assert!(
            rel(sum[i], s.emitted_flux[i]) < 1e-4,
            "emitted {:?} != absorbed + escaped + truncated {sum:?}",
            s.emitted_flux
        );
    }
}

/// Area, point, spot and directional lights together: Σ Φ₀ / N over emitted paths = Σ power.
#[test]
fn emitted_flux_equals_light_power() {
    let emitter = TriangleMesh::rectangle(
        &Transform::translate(Vec3::new(0.0, 0.0, 2.0)).after(&Transform::scale(Vec3::splat(0.3)).unwrap()),
        true,
    );
    let mut area = Shape::new(Geometry::Mesh(emitter), 0, "emitter");
    area.light = Some(0);
    let spot_to_world = Transform::look_at(Vec3::new(1.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 0.0), Vec3::Y).unwrap();
    let lights = vec![
        Light::Area(AreaLight { shape: 0, radiance: Texture::Constant(Color::new(3.0, 2.0, 1.0)) }),
        Light::Point(PointLight { position: Vec3::new(-1.0, 0.0, 1.0), intensity: Color::new(1.0, 2.0, 0.5) }),
        Light::Spot(SpotLight::new(&spot_to_world, Color::splat(20.0), 30.0, 20.0)),
        Light::Directional(DirectionalLight {
            direction: Vec3::new(0.3, 0.2, -1.0).normalize(),
            irradiance: Color::new(0.5, 0.5, 1.0),
            scene_center: Vec3::ZERO,
            scene_radius: 1.0,
        }),
    ];
    // A black floor ends every path at its first hit.
    let scene = scene(vec![area, floor(3.0, 1)], vec![diffuse(0.0), diffuse(0.0)], lights);
    let maps = trace_photons(&scene, &settings(100_000, 0), 0, None, None);
    let power = total_power(&scene);
    let e = maps.stats.emitted_flux;
    for i in 0..3 {
        assert!(rel(e[i], power[i]) < 0.01, "emitted {e:?} vs power {power:?}");
    }
    assert_identity(&maps);
    assert!(maps.warnings.is_empty(), "{:?}", maps.warnings);
}

/// Lights at infinity deliver their irradiance (issue 14 §6: the photon mapper and the
/// progressive family emit from the disk covering the scene's bounding sphere): a black
/// two-sided floor of area A under a constant sky of radiance L absorbs 2πL·A (each side sees
/// a hemisphere), and under the envmap A·∫ L(ω)|cos θ| dω (the map integrated numerically
/// here, independent of its sampling distribution), to 1 %.
#[test]
fn infinite_lights_deliver_their_irradiance() {
    let sky = caustic::image_io::read_image(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/textures/sky.exr"),
        true,
    )
    .unwrap();
    let envmap = caustic::light::Envmap::new(std::sync::Arc::new(sky), 1.0, Transform::default());
    // ∫ L(ω)|n·ω| dω over the sphere on a fine (θ, φ) grid, n = +z (either side's half).
    let (nt, np) = (400, 800);
    let mut expected_env = [0f64; 3];
    for i in 0..nt {
        let theta = (i as f64 + 0.5) / nt as f64 * std::f64::consts::PI;
        for j in 0..np {
            let phi = (j as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
            let d = Vec3::new((theta.sin() * phi.cos()) as f32, (theta.sin() * phi.sin()) as f32, theta.cos() as f32);
            let l = envmap.radiance(d);
            let w = theta.cos().abs()
                * theta.sin()
                * (std::f64::consts::PI / nt as f64)
                * (2.0 * std::f64::consts::PI / np as f64);
            for c in 0..3 {
                expected_env[c] += l[c] as f64 * w;
            }
        }
    }
    let area = 4.0; // floor(1.0): [−1, 1]²
    let l_const = Color::new(0.7, 0.5, 0.3);
    let cases = [
        (
            "constant",
            Light::Constant(caustic::light::ConstantLight {
                radiance: l_const,
                scene_center: Vec3::ZERO,
                scene_radius: 1.0,
            }),
            l_const * (2.0 * PI * area),
        ),
        (
            "envmap",
            Light::Envmap(envmap.clone()),
            Color::new(expected_env[0] as f32, expected_env[1] as f32, expected_env[2] as f32) * area,
        ),
    ];
    for (name, light, expected) in cases {
        // Every hit is absorbed, on either side.
        let scene = scene(vec![floor(1.0, 0)], vec![diffuse(0.0)], vec![light]);
        let maps = trace_photons(&scene, &settings(200_000, 0), 0, None, None);
        let a = maps.stats.absorbed_flux;
        for i in 0..3 {
            assert!(rel(a[i], expected[i]) < 0.01, "{name}: absorbed {a:?} vs expected {expected:?}");
        }
        assert_identity(&maps);
    }
}

/// A point light at the centre of a closed diffuse sphere of albedo ρ.
fn furnace(rho: f32) -> (Scene, Color) {
    let sphere = Shape::new(
        Geometry::Sphere(Sphere { center: Vec3::ZERO, radius: 1.0, flip_normals: true, rotation: None }),
        0,
        "furnace",
    );
    let light = Light::Point(PointLight { position: Vec3::new(0.1, -0.2, 0.05), intensity: Color::splat(1.0) });
    let s = scene(vec![sphere], vec![diffuse(rho)], vec![light]);
    let phi = total_power(&s);
    (s, phi)
}

/// Stored flux in a furnace: photons arrive at hit k with Φ·ρ^(k−1) in expectation (roulette
/// keeps the expectation), so a map over max_depth D holds Φ·Σ_{k=1..D} ρ^(k−1), 2Φ unbounded.
#[test]
fn furnace_stored_flux_is_geometric_series() {
    let rho = 0.5f32;
    let (scene, phi) = furnace(rho);
    for (max_depth, rr_depth) in [(-1, 1), (-1, 4), (3, 1), (1, 1)] {
        let st = PhotonTraceSettings { max_depth, rr_depth, ..settings(100_000, 0) };
        let maps = trace_photons(&scene, &st, 0, None, None);
        let expected =
            if max_depth < 0 { phi.r / (1.0 - rho) } else { (0..max_depth).map(|k| phi.r * rho.powi(k)).sum() };
        let stored = map_flux(&maps.global).r;
        // ~50k paths, ≤ 2 photons of equal flux on average: σ ≈ 0.35 %.
        assert!(rel(stored, expected) < 0.015, "depth {max_depth}, rr {rr_depth}: stored {stored} vs {expected}");
        assert!(maps.global.len() >= 100_000 && maps.global_emitted > 0);
        assert_eq!(maps.stats.escaped_flux, Color::BLACK);
        assert_identity(&maps);
        if max_depth < 0 {
            assert_eq!(maps.stats.truncated_flux, Color::BLACK);
            assert!(rel(maps.stats.absorbed_flux.r, phi.r) < 1e-3);
        }
        if rr_depth == 1 {
            // Roulette by reflectance: every photon carries Φ / N exactly (Jensen's equal-flux photons).
            let f0 = phi.r / maps.global_emitted as f32;
            assert!(maps.global.iter().all(|p| rel(p.flux().r, f0) < 1e-4));
        }
        assert!(maps.global.iter().all(|p| (p.position.length() - 1.0).abs() < 1e-3));
        assert!(maps.global.iter().all(|p| p.direction().dot(-p.position) > 0.0 && p.normal().dot(-p.position) > 0.99));
    }
}

/// Open scene: a point light above a large floor of (coloured) albedo ρ. Half the flux reaches
/// the floor, which absorbs (1 − ρ) of it; everything else escapes. Roulette by the largest
/// channel boosts the weaker channels of survivors (negative per-bounce "absorbed" terms), so
/// this also checks that the accounting stays right per channel in expectation.
#[test]
fn emitted_equals_absorbed_plus_escaped() {
    let rho = Color::new(0.6, 0.3, 0.1);
    let light = Light::Point(PointLight { position: Vec3::new(0.0, 0.0, 1.0), intensity: Color::splat(2.0) });
    let floor_bsdf = Bsdf::Diffuse(Diffuse::new(Texture::Constant(rho)));
    let scene = scene(vec![floor(1e4, 0)], vec![floor_bsdf], vec![light]);
    let maps = trace_photons(&scene, &settings(100_000, 0), 0, None, None);
    let phi = total_power(&scene).r;
    let s = maps.stats;
    assert_identity(&maps);
    assert_eq!(s.truncated_flux, Color::BLACK);
    for i in 0..3 {
        let (absorbed, escaped) = (0.5 * (1.0 - rho[i]) * phi, 0.5 * (1.0 + rho[i]) * phi);
        assert!(rel(s.absorbed_flux[i], absorbed) < 0.03, "absorbed {:?}, Φ {phi}", s.absorbed_flux);
        assert!(rel(s.escaped_flux[i], escaped) < 0.02, "escaped {:?}, Φ {phi}", s.escaped_flux);
    }
    // Only direct hits exist: the global map holds the flux reaching the floor, Φ/2.
    assert!(rel(map_flux(&maps.global).r, 0.5 * phi) < 0.01);
}

#[test]
fn no_specular_surface_gives_empty_caustic_map_and_warning() {
    let (scene, _) = furnace(0.5);
    // Unprojected: the emission cap ends the caustic map.
    let st = PhotonTraceSettings { max_emitted_factor: 10, projection_maps: false, ..settings(1000, 1000) };
    let maps = trace_photons(&scene, &st, 0, None, None);
    assert!(maps.caustic.is_empty());
    assert_eq!(maps.caustic_emitted, 10_000, "the cap is factor × requested emitted paths");
    assert_eq!(maps.warnings.len(), 1, "{:?}", maps.warnings);
    assert!(maps.warnings[0].contains("caustic") && maps.warnings[0].contains("10000"), "{}", maps.warnings[0]);
    assert!(maps.global.len() >= 1000);
    assert!(!maps.interrupted);
    // Projected: no light sees a specular target, so no caustic path is emitted at all.
    let maps = trace_photons(&scene, &PhotonTraceSettings { projection_maps: true, ..st }, 0, None, None);
    assert!(maps.caustic.is_empty() && maps.caustic_emitted == 0 && maps.projected_stats.paths == 0);
    assert_eq!(maps.warnings.len(), 1, "{:?}", maps.warnings);
    assert!(maps.warnings[0].contains("no light sees a specular surface"), "{}", maps.warnings[0]);
    assert!(maps.global.len() >= 1000);
}

/// A glass sphere of radius 0.5 at height 1 above a diffuse floor, a point light above it.
fn glass_scene() -> Scene {
    let ball = Shape::new(
        Geometry::Sphere(Sphere { center: Vec3::new(0.0, 0.0, 1.0), radius: 0.5, flip_normals: false, rotation: None }),
        1,
        "ball",
    );
    let light = Light::Point(PointLight { position: Vec3::new(0.0, 0.0, 3.0), intensity: Color::splat(10.0) });
    scene(vec![floor(4.0, 0), ball], vec![diffuse(0.5), glass()], vec![light])
}

#[test]
fn glass_sphere_focuses_caustic_photons_under_it() {
    let scene = glass_scene();
    let maps = trace_photons(&scene, &settings(20_000, 5_000), 0, None, None);
    assert!(maps.warnings.is_empty(), "{:?}", maps.warnings);
    assert!(maps.caustic.len() >= 5_000 && maps.global.len() >= 20_000);
    // Every caustic photon lies on the floor after ≥ 1 specular bounces (LS+D).
    assert!(maps.caustic.iter().all(|p| p.position.z.abs() < 1e-3 && p.depth() >= 2));
    // Refraction focuses them under the ball (Fresnel reflections land elsewhere).
    let r = |p: &caustic::photon::Photon| p.position.truncate().length();
    let under = maps.caustic.iter().filter(|p| r(p) < 0.5).count() as f32 / maps.caustic.len() as f32;
    assert!(under > 0.8, "only {under} of the caustic photons lie under the ball");
    // Photons are never stored on the glass.
    assert!(maps.global.iter().all(|p| p.position.z.abs() < 1e-3));
    // The focus: caustic flux density under the ball exceeds the direct density there.
    let caustic_flux: f32 = maps.caustic.iter().filter(|p| r(p) < 0.2).map(|p| p.flux().r).sum();
    let direct_flux_per_area = 10.0 / (3.0 * 3.0); // I / h², cos θ ≈ 1
    assert!(caustic_flux / (PI * 0.04) > 2.0 * direct_flux_per_area, "caustic flux {caustic_flux}");
    assert_identity(&maps);
}

#[test]
fn maps_are_identical_for_any_thread_count() {
    let scene = glass_scene();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| trace_photons(&scene, &settings(20_000, 2_000), 3, None, None))
    };
    let (a, b) = (run(1), run(3));
    assert_eq!((a.global_emitted, a.caustic_emitted), (b.global_emitted, b.caustic_emitted));
    assert!(a.global == b.global, "global maps differ between 1 and 3 threads");
    assert!(a.caustic == b.caustic, "caustic maps differ between 1 and 3 threads");
    assert_eq!(a.stats, b.stats);
    // A different pass gives different photons.
    let c = trace_photons(&scene, &settings(20_000, 2_000), 4, None, None);
    assert!(a.global != c.global);
}

#[test]
fn stop_flag_and_time_limit_stop_tracing() {
    let scene = glass_scene();
    let st = settings(10_000_000, 10_000_000);
    // Set before the start: nothing is traced.
    let stop = AtomicBool::new(true);
    let maps = trace_photons(&scene, &st, 0, Some(&stop), None);
    assert!(maps.interrupted && maps.global.is_empty() && maps.stats.paths == 0);
    // Set during tracing (here after the first batch): tracing ends between batches.
    let stop = AtomicBool::new(false);
    let batches = std::sync::atomic::AtomicUsize::new(0);
    let report = |_: caustic::photon::TraceProgress| {
        batches.fetch_add(1, Ordering::Relaxed);
        stop.store(true, Ordering::Relaxed);
    };
    let maps = trace_photons(&scene, &st, 0, Some(&stop), Some(&report));
    assert!(maps.interrupted);
    assert_eq!(batches.load(Ordering::Relaxed), 1);
    assert_eq!(maps.stats.paths, st.batch_paths as u64);
    assert_eq!(maps.global_emitted, st.batch_paths as u64);
    assert!(!maps.global.is_empty());
    // A zero time budget.
    let maps = trace_photons(
        &scene,
        &PhotonTraceSettings { time_limit: Some(std::time::Duration::ZERO), ..st },
        0,
        None,
        None,
    );
    assert!(maps.interrupted && maps.stats.paths == 0);
}

/// Caustic flux (channel average) per bin, with the last entry the whole map, and a variance
/// bound Σ f² per entry: a caustic path stores at most one photon, so the map's photons are
/// independent path contributions X/N and Var(Σ X/N) = (E[X²] − E[X]²)/N ≤ Σ f².
fn binned_flux(photons: &[Photon], bins: usize, bin: &impl Fn(Vec3) -> Option<usize>) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0f64, 0.0f64); bins + 1];
    for p in photons {
        let f = p.flux().average() as f64;
        for i in bin(p.position).into_iter().chain(std::iter::once(bins)) {
            out[i].0 += f;
            out[i].1 += f * f;
        }
    }
    out
}

/// A `cells`² grid on the square [lo, hi]² of the two coordinates `axes` of photons on the
/// plane `coord[plane] = at`.
fn floor_grid(
    plane: usize,
    at: f32,
    axes: [usize; 2],
    lo: [f32; 2],
    hi: [f32; 2],
    cells: usize,
) -> impl Fn(Vec3) -> Option<usize> {
    move |p: Vec3| {
        if (p[plane] - at).abs() > 1e-3 {
            return None;
        }
        let cell = |k: usize| {
            let t = (p[axes[k]] - lo[k]) / (hi[k] - lo[k]);
            (0.0..1.0).contains(&t).then_some((t * cells as f32) as usize)
        };
        Some(cell(0)? * cells + cell(1)?)
    }
}

/// Traces the caustic map with and without projection maps and checks that the total flux and
/// the flux in every bin agree within 4.5 σ (Šidák-safe for a few dozen bins); returns the
/// emitted paths (projected, unprojected).
fn compare_projection(scene: &Scene, photons: usize, bins: usize, bin: impl Fn(Vec3) -> Option<usize>) -> (u64, u64) {
    let run = |projection_maps: bool| {
        let st = PhotonTraceSettings { projection_maps, ..settings(0, photons) };
        let maps = trace_photons(scene, &st, 0, None, None);
        assert!(maps.warnings.is_empty(), "{:?}", maps.warnings);
        assert!(maps.caustic.len() >= photons);
        assert_identity(&maps);
        maps
    };
    let (on, off) = (run(true), run(false));
    assert!(on.projected_stats.paths > 0 && off.projected_stats.paths == 0);
    let (a, b) = (binned_flux(&on.caustic, bins, &bin), binned_flux(&off.caustic, bins, &bin));
    for (i, (a, b)) in a.iter().zip(&b).enumerate() {
        let sigma = (a.1 + b.1).sqrt();
        assert!(
            (a.0 - b.0).abs() <= 4.5 * sigma,
            "bin {i} of {bins} (the last is the whole map): projected {} vs unprojected {} (σ {sigma})",
            a.0,
            b.0
        );
    }
    // The comparison has power: the bins are not empty.
    assert!(a[bins].0 > 0.0 && a[..bins].iter().filter(|x| x.0 > 0.0).count() >= bins / 2);
    println!("caustic map emitted paths: {} projected, {} unprojected", on.caustic_emitted, off.caustic_emitted);
    (on.caustic_emitted, off.caustic_emitted)
}

/// The default scene: a small glass sphere under a large area light (one-sided, in the
/// ceiling). Projection keeps the caustic map's flux, in total and on the floor under the
/// sphere, and needs at most a third of the emitted paths.
#[test]
fn projection_maps_are_unbiased_and_cheaper_in_the_default_scene() {
    let scene = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, std::path::Path::new("."), &LoadOptions::default())
        .expect("default scene")
        .scene;
    // Floor y = −1; the sphere (centre (0.25, −0.6, 0.1), radius 0.4) focuses around x = 0.25, z = 0.1.
    let grid = floor_grid(1, -1.0, [0, 2], [-0.35, -0.5], [0.85, 0.7], 4);
    let (projected, unprojected) = compare_projection(&scene, 20_000, 16, grid);
    assert!(3 * projected <= unprojected, "emitted paths: {projected} projected vs {unprojected} unprojected");
}

/// Two glass spheres whose cones overlap as seen from a point light: the mixture density must
/// count both cones where they overlap.
#[test]
fn projection_maps_count_overlapping_cones() {
    let ball = |c: Vec3, r: f32| {
        Shape::new(Geometry::Sphere(Sphere { center: c, radius: r, flip_normals: false, rotation: None }), 1, "ball")
    };
    let light = Light::Point(PointLight { position: Vec3::new(0.0, 0.0, 3.0), intensity: Color::splat(10.0) });
    let scene = scene(
        vec![floor(4.0, 0), ball(Vec3::new(0.0, 0.0, 1.0), 0.4), ball(Vec3::new(0.35, 0.0, 1.9), 0.3)],
        vec![diffuse(0.5), glass()],
        vec![light],
    );
    let grid = floor_grid(2, 0.0, [0, 1], [-1.0, -1.0], [1.0, 1.0], 5);
    let (projected, unprojected) = compare_projection(&scene, 20_000, 25, grid);
    assert!(3 * projected <= unprojected, "emitted paths: {projected} projected vs {unprojected} unprojected");
}

/// The glass ball of radius 0.5 at height 1 over a floor [−s, s]², lit by `lights` (and `emitter`).
fn ball_scene(s: f32, lights: Vec<Light>, emitter: Option<Shape>) -> Scene {
    let ball = Shape::new(
        Geometry::Sphere(Sphere { center: Vec3::new(0.0, 0.0, 1.0), radius: 0.5, flip_normals: false, rotation: None }),
        1,
        "ball",
    );
    let shapes = [floor(s, 0), ball].into_iter().chain(emitter).collect();
    scene(shapes, vec![diffuse(0.5), glass()], lights)
}

/// A one-sided area light tilted so that the ball's cone straddles its plane: directions on
/// the back side carry no flux, and the cosine varies over the cone.
#[test]
fn projection_maps_are_unbiased_for_a_tilted_one_sided_area_light() {
    let at = Vec3::new(-0.3, 0.0, 2.0);
    let to_world = Transform::look_at(at, at + Vec3::new(1.0, 0.0, -0.1), Vec3::Z)
        .unwrap()
        .after(&Transform::scale(Vec3::splat(0.2)).unwrap());
    let mut emitter = Shape::new(Geometry::Mesh(TriangleMesh::rectangle(&to_world, false)), 0, "emitter");
    emitter.light = Some(0);
    let light = Light::Area(AreaLight { shape: 2, radiance: Texture::Constant(Color::splat(10.0)) });
    let scene = ball_scene(4.0, vec![light], Some(emitter));
    let grid = floor_grid(2, 0.0, [0, 1], [-0.5, -1.0], [1.5, 1.0], 5);
    let (projected, unprojected) = compare_projection(&scene, 20_000, 25, grid);
    assert!(2 * projected <= unprojected, "emitted paths: {projected} projected vs {unprojected} unprojected");
}

/// A spot light on the ball.
#[test]
fn projection_maps_are_unbiased_for_a_spot_light() {
    let spot_to_world = Transform::look_at(Vec3::new(0.5, 0.0, 3.0), Vec3::new(0.0, 0.0, 1.0), Vec3::Y).unwrap();
    let scene =
        ball_scene(4.0, vec![Light::Spot(SpotLight::new(&spot_to_world, Color::splat(20.0), 25.0, 15.0))], None);
    let grid = floor_grid(2, 0.0, [0, 1], [-1.0, -1.0], [1.0, 1.0], 5);
    let (projected, unprojected) = compare_projection(&scene, 20_000, 25, grid);
    assert!(projected < unprojected, "emitted paths: {projected} projected vs {unprojected} unprojected");
}

/// A directional light on the ball: its origins are drawn on the ball's projected disk.
#[test]
fn projection_maps_are_unbiased_for_a_directional_light() {
    let light = Light::Directional(DirectionalLight {
        direction: Vec3::new(0.2, 0.1, -1.0).normalize(),
        irradiance: Color::splat(2.0),
        scene_center: Vec3::ZERO,
        scene_radius: 1.0,
    });
    // A small floor: the unprojected stream spreads its origins over the scene's disk.
    let scene = ball_scene(1.5, vec![light], None);
    let grid = floor_grid(2, 0.0, [0, 1], [-1.0, -1.0], [1.0, 1.0], 5);
    let (projected, unprojected) = compare_projection(&scene, 20_000, 25, grid);
    assert!(3 * projected <= unprojected, "emitted paths: {projected} projected vs {unprojected} unprojected");
}
