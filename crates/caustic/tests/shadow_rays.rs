//! Shadow rays towards small, curved lights: a sample on a light is never shadowed by the light
//! itself. Issue 14, section 1: with the shadow ray's origin offset along the receiver's normal
//! but its direction and length kept from the unmoved point, the segment's end dipped into a
//! small sphere light near its rim, and 6 % of the direct light from a sphere of radius 0.03 at
//! 2 m was lost (the path tracer's image 6.1 % darker than Mitsuba 3's). Also checks the
//! sphere's cone sampling in f32: points on the surface, on the side facing the receiver, and
//! the returned direction and distance agree with the point.

use caustic::math::Sampler;
use caustic::scene::xml::{load_file, LoadOptions};
use caustic::Scene;
use glam::Vec3;
use std::path::Path;

fn sphere_light_scene(r: f32, center: Vec3) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/reference/sphere_light.xml");
    let defaults = vec![
        ("r".to_string(), r.to_string()),
        ("cx".to_string(), center.x.to_string()),
        ("cy".to_string(), center.y.to_string()),
        ("cz".to_string(), center.z.to_string()),
    ];
    load_file(&path, &LoadOptions { defaults }).unwrap().scene
}

/// Fraction of light samples from receivers on the floor and the back wall that are shadowed.
/// Nothing but the light's own sphere could shadow them in this scene.
fn shadowed_fraction(scene: &Scene) -> (f64, usize) {
    let light = &scene.lights[0];
    let mut sampler = Sampler::new(7, 0, 0, 0);
    let (mut blocked, mut total) = (0usize, 0usize);
    for i in 0..400 {
        // Floor (y = 0, normal +y) and back wall (z = −2, normal +z) points.
        let u = sampler.next_2d();
        let (p, ng) = if i % 2 == 0 {
            (Vec3::new(-3.0 + 6.0 * u.x, 0.0, -1.9 + 3.5 * u.y), Vec3::Y)
        } else {
            (Vec3::new(-3.0 + 6.0 * u.x, 0.05 + 3.5 * u.y, -2.0), Vec3::Z)
        };
        for _ in 0..250 {
            let Some(ls) = light.sample_li(&scene.shapes, p, sampler.next_2d()) else { continue };
            if ls.wi.dot(ng) <= 0.0 {
                continue;
            }
            total += 1;
            blocked += scene.occluded_light(p, ng, &ls) as usize;
        }
    }
    (blocked as f64 / total.max(1) as f64, total)
}

#[test]
fn light_samples_on_small_spheres_are_not_shadowed_by_the_light() {
    // The issue's light, a larger one, and a light 5 mm off the back wall (wall points next
    // to it see it as almost a hemisphere).
    for (r, c) in [
        (0.03, Vec3::new(-0.6, 2.0, -1.2)),
        (0.3, Vec3::new(-0.6, 2.0, -1.2)),
        (0.01, Vec3::new(0.4, 0.8, -1.0)),
        (0.1, Vec3::new(0.2, 1.0, -2.0 + 0.105)),
    ] {
        let scene = sphere_light_scene(r, c);
        let (f, n) = shadowed_fraction(&scene);
        assert!(n > 50_000, "r = {r}: only {n} light samples");
        assert!(f < 1e-4, "r = {r}, centre {c}: {:.3} % of {n} light samples shadowed by the light itself", 100.0 * f);
    }
}

#[test]
fn sphere_cone_samples_lie_on_the_facing_side() {
    for (r, c) in
        [(0.03f32, Vec3::new(-0.6, 2.0, -1.2)), (0.002, Vec3::new(3.0, 40.0, -7.0)), (0.5, Vec3::new(0.0, 0.6, 0.0))]
    {
        let scene = sphere_light_scene(r, c);
        let light = &scene.lights[0];
        let mut sampler = Sampler::new(11, 0, 0, 0);
        let p = Vec3::new(0.3, 0.0, 0.2);
        for _ in 0..20_000 {
            let ls = light.sample_li(&scene.shapes, p, sampler.next_2d()).expect("outside the sphere");
            let on = ((ls.p - c).length() - r).abs();
            assert!(on < 2e-6 * (1.0 + c.length()), "r = {r}: sample {} off the surface by {on}", ls.p);
            assert!(ls.n.dot(p - ls.p) >= 0.0, "r = {r}: sample on the far side");
            assert!((p + ls.wi * ls.dist - ls.p).length() < 1e-5 * (1.0 + ls.dist), "r = {r}: wi·dist misses p");
        }
    }
}
