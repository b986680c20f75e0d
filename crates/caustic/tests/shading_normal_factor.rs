//! The importance-mode shading-normal factor |ωo·ns||ωi·ng| / (|ωo·ng||ωi·ns|) (Veach 1997,
//! eq. 5.19; `bsdf::shading_correction`) on a smooth-shaded low-poly sphere, where it is
//! largest: light-tracer and photon-mapping (`vcm` mode `ppm`) pixel variance, the largest
//! single-iteration pixel value (the fireflies), and the image mean against the path tracer's
//! (radiance transport has no such factor), for the record in `bench/RESULTS.md`:
//!
//! ```text
//! cargo test --release -p caustic --test shading_normal_factor -- --ignored --nocapture
//! ```

mod common;

use caustic::film::Filter;
use caustic::integrator::photon_map::PhotonMapper;
use caustic::integrator::{BidirMode, BidirSettings, PhotonMapSettings};
use caustic::math::Sampler;
use caustic::scene::xml::LoadOptions;
use caustic::scene::Scene;
use common::{pixel_moments, render_bidir, render_path, repo, Iterations};
use std::fmt::Write;

/// A UV sphere of radius 0.5 at (0, 0, 0.5) with `segments` × `rings` quads and the exact
/// (radial) vertex normals.
fn sphere_obj(segments: usize, rings: usize) -> String {
    let mut s = String::new();
    for j in 0..=rings {
        let theta = std::f64::consts::PI * j as f64 / rings as f64;
        for i in 0..=segments {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / segments as f64;
            let n = [theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()];
            let _ = writeln!(s, "v {} {} {}\nvn {} {} {}", 0.5 * n[0], 0.5 * n[1], 0.5 + 0.5 * n[2], n[0], n[1], n[2]);
        }
    }
    let v = |i: usize, j: usize| j * (segments + 1) + i + 1;
    for j in 0..rings {
        for i in 0..segments {
            let (a, b, c, d) = (v(i, j), v(i, j + 1), v(i + 1, j + 1), v(i + 1, j));
            // Outward (counter-clockwise seen from outside); the poles' degenerate halves are
            // dropped by the loader.
            for [p, q, r] in [[a, b, c], [a, c, d]] {
                let _ = writeln!(s, "f {p}//{p} {q}//{q} {r}//{r}");
            }
        }
    }
    s
}

fn scene_xml() -> String {
    r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world"><lookat origin="0, -3, 1.2" target="0, 0, 0.45" up="0, 0, 1"/></transform>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/><rfilter type="box"/></film>
    </sensor>
    <shape type="obj"><string name="filename" value="sphere.obj"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.3"/><lookat origin="1.6, 0.4, 1.0" target="0, 0, 0.5" up="0, 0, 1"/></transform>
        <emitter type="area"><rgb name="radiance" value="20"/></emitter>
    </shape>
</scene>
"#
    .to_string()
}

/// Image mean, summed per-pixel variance of the mean over the pixels whose centre sees the
/// sphere and over the others, and the largest per-iteration pixel value (channel averages).
struct Summary {
    mean: f64,
    var_sphere: f64,
    var_rest: f64,
    max: f64,
}

fn summary(it: &Iterations, sphere: &[bool]) -> Summary {
    let (mean, var) = pixel_moments(it);
    let avg = |v: &[f64; 3]| (v[0] + v[1] + v[2]) / 3.0;
    let sum_var = |on: bool| var.iter().zip(sphere).filter(|(_, &s)| s == on).map(|(v, _)| avg(v)).sum::<f64>();
    Summary {
        mean: mean.iter().map(avg).sum::<f64>() / mean.len() as f64,
        var_sphere: sum_var(true),
        var_rest: sum_var(false),
        max: it.iter().flatten().map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0).fold(0.0, f64::max),
    }
}

/// `maps` independent global photon maps (`photons` each), each shown directly (the photon
/// mapper's `direct_visualization`: the radiance estimate at the first non-specular hit of
/// each pixel's centre ray): one image per map, so the per-pixel variance is that of the
/// radiance estimate.
fn photon_map_images(scene: &Scene, photons: usize, maps: u64) -> Iterations {
    let settings = PhotonMapSettings {
        global_photons: photons,
        direct_visualization: true,
        irradiance_cache: false,
        global_lookup_radius: 0.05,
        ..PhotonMapSettings::default()
    };
    let (w, h) = (scene.camera.width, scene.camera.height);
    (0..maps)
        .map(|seed| {
            let pm = PhotonMapper::build(scene, settings.clone(), 100 + seed, None, None, None);
            (0..w * h)
                .map(|p| {
                    let pos = glam::Vec2::new((p % w) as f32 + 0.5, (p / w) as f32 + 0.5);
                    let ray = scene.camera.generate_ray(pos, glam::Vec2::splat(0.5));
                    let l = pm.li(scene, &ray, &mut Sampler::new(1, 0, p, 0));
                    if l.is_valid() {
                        l.to_array()
                    } else {
                        [0.0; 3]
                    }
                })
                .collect()
        })
        .collect()
}

#[test]
#[ignore = "measurement for bench/RESULTS.md (~20 s)"]
fn low_poly_sphere_importance_variance() {
    let dir = repo().join("target/shading-normal-factor");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("sphere.obj"), sphere_obj(12, 6)).unwrap();
    std::fs::write(dir.join("scene.xml"), scene_xml()).unwrap();
    let mut scene = common::load_with(&dir.join("scene.xml"), &LoadOptions::default());
    scene.filter = Filter::Box;
    let (w, h) = (scene.camera.width, scene.camera.height);
    let sphere: Vec<bool> = (0..w * h)
        .map(|p| {
            let pos = glam::Vec2::new((p % w) as f32 + 0.5, (p / w) as f32 + 0.5);
            let ray = scene.camera.generate_ray(pos, glam::Vec2::splat(0.5));
            scene.intersect(&ray).is_some_and(|si| si.shape == 0)
        })
        .collect();
    let path = summary(&render_path(&scene, &scene.job.integrator, 1024, 7), &sphere);
    eprintln!(
        "{} of {} pixels see the sphere; path (radiance, no factor), 1024 spp: mean {:.5}, Σ var sphere {:.3e}, rest \
         {:.3e}, max {:.2}",
        sphere.iter().filter(|&&s| s).count(),
        w * h,
        path.mean,
        path.var_sphere,
        path.var_rest,
        path.max
    );
    let pm = summary(&photon_map_images(&scene, 20_000, 64), &sphere);
    eprintln!(
        "photonmapper (direct visualization), 64 maps × 20k photons: mean {:.5} ({:+.2} % vs path), Σ var sphere \
         {:.3e}, rest {:.3e}, max {:.2}",
        pm.mean,
        100.0 * (pm.mean / path.mean - 1.0),
        pm.var_sphere,
        pm.var_rest,
        pm.max
    );
    for (mode, iterations) in [(BidirMode::LightTrace, 1024), (BidirMode::Ppm, 1024)] {
        let settings = BidirSettings { max_depth: 8, radius_factor: 0.02, ..BidirSettings::new(mode) };
        // Four seeds: the variance of a heavy-tailed estimate is itself noisy.
        for seed in 1..=4u64 {
            let s = summary(&render_bidir(&scene, &settings, iterations, seed), &sphere);
            eprintln!(
                "{} seed {seed}, {iterations} iterations: mean {:.5} ({:+.2} % vs path), Σ var sphere {:.3e}, rest \
                 {:.3e}, max {:.2}",
                mode.name(),
                s.mean,
                100.0 * (s.mean / path.mean - 1.0),
                s.var_sphere,
                s.var_rest,
                s.max
            );
        }
    }
}
