//! Analytic and furnace tests for the path tracer, plus determinism and NaN-safety of the
//! render loop. Scenes are built directly (no XML) so these tests isolate the integrator.

use caustic::bsdf::{Bsdf, Diffuse};
use caustic::camera::{Camera, FovAxis};
use caustic::film::Filter;
use caustic::integrator::{IntegratorSettings, PathSettings};
use caustic::light::{AreaLight, ConstantLight, Light};
use caustic::math::{Color, Transform};
use caustic::render::{render, RenderOptions};
use caustic::scene::{Scene, SceneParts};
use caustic::shape::{Geometry, Shape, Sphere, TriangleMesh};
use caustic::texture::Texture;
use glam::Vec3;

fn camera(origin: Vec3, target: Vec3, res: u32) -> Camera {
    let t = Transform::look_at(origin, target, Vec3::Y).unwrap();
    Camera::new(t, 40.0, FovAxis::X, res, res, 0.01, 1e4, 0.0, 1.0)
}

fn path(max_depth: i32) -> IntegratorSettings {
    IntegratorSettings::Path(PathSettings { max_depth, ..PathSettings::default() })
}

fn mean(img: &[Color]) -> Color {
    img.iter().copied().sum::<Color>() / img.len() as f32
}

fn render_scene((scene, settings): &(Scene, IntegratorSettings), spp: u32) -> Vec<Color> {
    let integrator = caustic::job::registry::pixel_integrator(scene, settings, 0).unwrap();
    let r = render(scene, &integrator, &RenderOptions::new(spp, 7));
    assert_eq!(r.spp_done, spp);
    r.film.image()
}

/// Inside a closed sphere with diffuse albedo ρ = 0.5 emitting Le = 0.5 everywhere, the
/// radiance is Le / (1 − ρ) = 1 in every direction.
fn furnace_scene(max_depth: i32) -> (Scene, IntegratorSettings) {
    let sphere = Shape {
        geometry: Geometry::Sphere(Sphere::new(Vec3::ZERO, 1.0, true)),
        bsdf: 0,
        light: Some(0),
        name: "furnace".into(),
        interior: None,
        exterior: None,
        uv_needed: true,
    };
    let scene = Scene::new(SceneParts {
        shapes: vec![sphere],
        bsdfs: vec![Bsdf::Diffuse(Diffuse::new(Texture::constant(0.5)))],
        lights: vec![Light::Area(AreaLight { shape: 0, radiance: Texture::constant(0.5) })],
        camera: camera(Vec3::new(0.1, 0.2, 0.3), Vec3::new(1.0, 0.0, 0.0), 16),
        filter: Filter::Box,
        instancing: Default::default(),
        media: Vec::new(),
        camera_medium: None,
    })
    .unwrap();
    (scene, path(max_depth))
}

#[test]
fn closed_sphere_furnace_gives_radiance_one() {
    let img = render_scene(&furnace_scene(-1), 128);
    let m = mean(&img);
    for c in [m.r, m.g, m.b] {
        assert!((c - 1.0).abs() < 0.01, "furnace mean {m:?}");
    }
}

#[test]
fn furnace_with_bounded_depth_matches_geometric_series() {
    // max_depth = d keeps d segments: Le · Σ_{k<d} ρ^k.
    for d in [1, 2, 3] {
        let img = render_scene(&furnace_scene(d), 64);
        let expected: f32 = (0..d).map(|k| 0.5 * 0.5f32.powi(k)).sum();
        let m = mean(&img).average();
        assert!((m - expected).abs() < 0.01 * expected, "depth {d}: {m} vs {expected}");
    }
}

/// A diffuse quad under a constant environment of radiance 1 reflects exactly ρ (it sees the
/// whole upper hemisphere unoccluded).
#[test]
fn diffuse_plane_under_constant_sky_reflects_albedo() {
    let quad = TriangleMesh::rectangle(&Transform::scale(Vec3::splat(100.0)).unwrap(), false);
    let scene = Scene::new(SceneParts {
        shapes: vec![Shape::new(Geometry::Mesh(quad), 0, "floor")],
        bsdfs: vec![Bsdf::Diffuse(Diffuse::new(Texture::Constant(Color::new(0.2, 0.5, 0.8))))],
        lights: vec![Light::Constant(ConstantLight {
            radiance: Color::WHITE,
            scene_center: Vec3::ZERO,
            scene_radius: 1.0,
        })],
        camera: camera(Vec3::new(0.0, 0.0, 2.0), Vec3::new(0.0, 0.0, 0.0), 8),
        filter: Filter::Box,
        instancing: Default::default(),
        media: Vec::new(),
        camera_medium: None,
    })
    .unwrap();
    let m = mean(&render_scene(&(scene, path(-1)), 256));
    assert!((m.r - 0.2).abs() < 0.004 && (m.g - 0.5).abs() < 0.01 && (m.b - 0.8).abs() < 0.016, "{m:?}");
}

#[test]
fn image_is_identical_for_any_thread_count() {
    let (scene, settings) = furnace_scene(-1);
    let integrator = caustic::job::registry::pixel_integrator(&scene, &settings, 0).unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render(&scene, &integrator, &RenderOptions::new(8, 3)).film.image())
    };
    let a = run(1);
    let b = run(3);
    assert!(a.iter().zip(&b).all(|(x, y)| x == y), "renders differ between 1 and 3 threads");
}

#[test]
fn nan_and_inf_never_reach_the_film() {
    let (mut scene, settings) = furnace_scene(-1);
    scene.bsdfs[0] = Bsdf::Diffuse(Diffuse::new(Texture::Constant(Color::new(f32::INFINITY, 0.5, f32::NAN))));
    scene.lights[0] =
        Light::Area(AreaLight { shape: 0, radiance: Texture::Constant(Color::new(f32::NAN, 1.0, f32::INFINITY)) });
    let integrator = caustic::job::registry::pixel_integrator(&scene, &settings, 0).unwrap();
    let r = render(&scene, &integrator, &RenderOptions::new(4, 1));
    assert!(r.invalid_samples > 0, "the test must actually produce invalid samples");
    assert!(r.film.image().iter().all(|c| c.is_valid()));
}

#[test]
fn stop_flag_keeps_completed_passes_only() {
    let (scene, settings) = furnace_scene(-1);
    let integrator = caustic::job::registry::pixel_integrator(&scene, &settings, 0).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(true);
    let mut opts = RenderOptions::new(8, 1);
    opts.stop = Some(&stop);
    let r = render(&scene, &integrator, &opts);
    assert!(r.interrupted);
    assert_eq!(r.spp_done, 0);
    assert!(r.film.image().iter().all(|c| *c == Color::BLACK));
}
