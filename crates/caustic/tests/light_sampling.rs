//! Sampling tests for every light kind:
//! * chi-square of `Light::sample_li` directions from a reference point against `Light::pdf_li`
//!   (area lights get the hit point and normal by intersecting the shape along the direction);
//! * chi-square of `Light::sample_emission` directions (and positions for an area light);
//! * E[emission weight] = `Light::power` = the analytic flux, for every light kind;
//! * the projector and the textured spot: irradiance in closed form, ∫ pdf dω = 1;
//! * next-event estimation of irradiance against closed forms (disk, rectangle, sphere);
//! * power-proportional light selection, and next-event selection at a receiver.
//!
//! Chi-square tests share a family-wise significance of 1 % (Šidák); mean tests accept
//! |mean − exact| < 4.5 standard errors. Area-light and envmap directions use `chi2_cap` below,
//! which integrates the expected counts adaptively (see there why `chi2_sphere` is not enough);
//! its p-values were checked to be uniform over 50 seeds per test. About two seconds in release.

use caustic::geometry::Ray;
use caustic::light::{
    AreaLight, ConstantLight, DirectionalLight, Envmap, Light, LightSampler, PointLight, Projector, Receiver, SpotLight,
};
use caustic::math::chi2::{chi2_plane, chi2_sphere, pearson, sidak_alpha, ChiSquareResult};
use caustic::math::{warp, Color, Frame, Sampler, Transform, PI};
use caustic::shape::{Disk, Geometry, Shape, Sphere, TriangleMesh};
use caustic::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

/// Number of chi-square tests in this file that must pass.
const PASSING_TESTS: usize = 17;
const SAMPLES: usize = 100_000;
/// Tolerance of the Monte Carlo mean tests, in standard errors.
const Z_MAX: f64 = 4.5;

fn alpha() -> f64 {
    sidak_alpha(0.01, PASSING_TESTS)
}

fn assert_passes(name: &str, r: &ChiSquareResult) {
    assert!(r.passes(alpha()), "{name}: rejected at alpha {:.2e}: {r:?}", alpha());
}

// ---------------------------------------------------------------------------------------------
// Scene pieces

fn emitter(geometry: Geometry) -> Vec<Shape> {
    let mut s = Shape::new(geometry, 0, "emitter");
    s.light = Some(0);
    vec![s]
}

fn area(radiance: Texture) -> Light {
    Light::Area(AreaLight { shape: 0, radiance })
}

fn transform(translate: Vec3, axis: Vec3, angle_deg: f32, scale: Vec3) -> Transform {
    let r = Transform::rotate(axis, angle_deg).unwrap();
    let s = Transform::scale(scale).unwrap();
    Transform::translate(translate).after(&r.after(&s))
}

/// A tilted 1.6 × 1.0 rectangle above the origin, facing roughly −z.
fn rectangle_to_world() -> Transform {
    transform(Vec3::new(0.3, -0.2, 2.0), Vec3::new(1.0, 0.2, 0.0), 160.0, Vec3::new(0.8, 0.5, 1.0))
}

/// A tilted ellipse (semi-axes 0.9 and 0.6) above the origin, facing roughly −z.
fn disk_to_world() -> Transform {
    transform(Vec3::new(-0.4, 0.5, 1.5), Vec3::Y, 150.0, Vec3::new(0.9, 0.6, 1.0))
}

fn sphere() -> Sphere {
    Sphere::new(Vec3::new(0.5, 0.3, 3.0), 0.8, false)
}

/// 4 × 3 non-uniform texture for area lights.
fn small_texture() -> Texture {
    let data = (0..12).map(|i| Color::new(0.5 + (i % 4) as f32, 1.0 + (i / 4) as f32, 0.2 * i as f32)).collect();
    Texture::Bitmap(Arc::new(Bitmap::new(4, 3, data)))
}

/// A 24 × 12 environment: smooth sky gradient, a bright sun, a black patch and a dim horizon.
fn synthetic_envmap() -> Arc<Bitmap> {
    let (w, h) = (24, 12);
    let mut data = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let sky = 0.3 + 0.7 * (1.0 - y as f32 / (h - 1) as f32);
            let mut c = Color::new(0.6 * sky, 0.8 * sky, sky) * (1.0 + 0.5 * (x as f32 * 0.7).sin());
            if (x, y) == (17, 3) || (x, y) == (18, 3) {
                c = Color::new(60.0, 50.0, 40.0);
            }
            if (4..8).contains(&x) && (6..10).contains(&y) {
                c = Color::BLACK;
            }
            data.push(c);
        }
    }
    Arc::new(Bitmap::new(w, h, data))
}

fn envmap_light() -> Light {
    let to_world = Transform::rotate(Vec3::new(1.0, 1.0, 0.3), 50.0).unwrap();
    Light::Envmap(Envmap::new(synthetic_envmap(), 1.7, to_world))
}

/// Closest hit of the ray `o + t d` with the shape: (point, geometric normal).
fn hit(shape: &Shape, o: Vec3, d: Vec3) -> Option<(Vec3, Vec3)> {
    let mut ray = Ray::new(o, d);
    let mut best = None;
    for prim in 0..shape.primitive_count() as u32 {
        if let Some((t, u, v)) = shape.intersect_primitive(prim, &ray) {
            ray.tmax = t;
            best = Some((t, prim, u, v));
        }
    }
    let (t, prim, u, v) = best?;
    let si = shape.interaction(&ray, t, prim, u, v, 0, true);
    Some((si.p, si.ng))
}

/// `Light::pdf_li` for the direction `wi`, finding the light point by ray casting.
fn pdf_li_along(light: &Light, shapes: &[Shape], ref_p: Vec3, wi: Vec3) -> f32 {
    match light {
        Light::Area(l) => match hit(&shapes[l.shape as usize], ref_p, wi) {
            Some((p, n)) => light.pdf_li(shapes, ref_p, p, n, wi),
            None => 0.0,
        },
        _ => light.pdf_li(shapes, ref_p, Vec3::ZERO, Vec3::ZERO, wi),
    }
}

/// Chi-square test of directions over the cap cos ≥ `cos_lo` around `axis` (−1: the whole
/// sphere), with 20 equal-area theta bins and 40 phi bins (`fine` doubles both). Every sample
/// must lie in the cap; `pdf` is the claimed solid-angle density of world directions.
///
/// `chi2_sphere` integrates the pdf with a fixed 6 × 6 midpoint rule per bin. The outline of
/// a rectangle or disk cuts bins arbitrarily, and a bin whose corner it clips may hold samples
/// while none of its 36 midpoints sees the light (an infinite statistic); an environment map's
/// pdf jumps at every texel edge, by 60× around its sun, and has 1/sin θ peaks at its poles,
/// which biases the 6 × 6 rule by more than the statistic tolerates. So here every bin whose
/// neighbourhood varies by more than 2 % gets a 24 × 24 rule, and a bin next to an outline
/// that holds samples but still integrates to zero gets a 400 × 400 rule.
fn chi2_cap(
    axis: Vec3,
    cos_lo: f32,
    fine: bool,
    seed: u64,
    mut sample: impl FnMut(&mut Sampler) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
) -> ChiSquareResult {
    let frame = Frame::from_normal(axis.normalize());
    let (nt, np) = if fine { (40usize, 80usize) } else { (20, 40) };
    let two_pi = 2.0 * std::f64::consts::PI;
    let z_lo = cos_lo as f64;
    let (dz, dphi) = ((1.0 - z_lo) / nt as f64, two_pi / np as f64);
    let mut rng = Sampler::new(seed, 0xC43, 0, 0);
    let (mut observed, mut produced) = (vec![0.0f64; nt * np], 0usize);
    for _ in 0..SAMPLES {
        let Some(w) = sample(&mut rng) else { continue };
        produced += 1;
        let w = frame.to_local(w.normalize());
        assert!(w.z as f64 >= z_lo, "sample {w} outside the cap cos >= {cos_lo}");
        let ti = (((w.z as f64 - z_lo) / dz) as usize).min(nt - 1);
        let pi = (((w.y as f64).atan2(w.x as f64).rem_euclid(two_pi) / dphi) as usize).min(np - 1);
        observed[ti * np + pi] += 1.0;
    }
    // n × n midpoint rule over bin b; also reports the pdf's range over the points.
    let integrate = |b: usize, n: usize| -> (f64, f64, f64) {
        let (ti, pi) = (b / np, b % np);
        let (mut acc, mut lo, mut hi) = (0.0, f64::INFINITY, 0.0f64);
        for i in 0..n {
            let z = z_lo + (ti as f64 + (i as f64 + 0.5) / n as f64) * dz;
            let r = (1.0 - z * z).max(0.0).sqrt();
            for j in 0..n {
                let phi = (pi as f64 + (j as f64 + 0.5) / n as f64) * dphi;
                let w = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
                let p = pdf(frame.to_world(w));
                let p = if p.is_finite() { p } else { 0.0 };
                acc += p;
                (lo, hi) = (lo.min(p), hi.max(p));
            }
        }
        (acc / (n * n) as f64 * dz * dphi, lo, hi)
    };
    let coarse: Vec<(f64, f64, f64)> = (0..nt * np).map(|b| integrate(b, 6)).collect();
    let mut expected = vec![0.0f64; nt * np];
    for (b, e) in expected.iter_mut().enumerate() {
        let (ti, pi) = (b / np, b % np);
        let neighbours =
            (ti.saturating_sub(1)..(ti + 2).min(nt)).flat_map(|t| [np - 1, 0, 1].map(move |o| t * np + (pi + o) % np));
        let (mut rough, mut outline) = (false, false);
        for (_, lo, hi) in neighbours.map(|n| coarse[n]) {
            rough |= hi - lo > 0.02 * hi;
            outline |= lo == 0.0 && hi > 0.0;
        }
        let mut integral = if rough { integrate(b, 24).0 } else { coarse[b].0 };
        if outline && integral == 0.0 && observed[b] > 0.0 {
            integral = integrate(b, 400).0;
        }
        *e = integral * SAMPLES as f64;
    }
    let pdf_integral = expected.iter().sum::<f64>() / SAMPLES as f64;
    let (statistic, dof, p_value) = pearson(&observed, &expected, 5.0);
    ChiSquareResult {
        statistic,
        dof,
        p_value,
        samples: SAMPLES,
        pdf_integral,
        sample_fraction: produced as f64 / SAMPLES as f64,
    }
}

/// Chi-square of `sample_li` from `ref_p` against `pdf_li`, over the cap cos ≥ `cos_lo`
/// around `axis`; also checks that each sample's pdf agrees with `pdf_li`.
fn chi2_li(light: &Light, shapes: &[Shape], ref_p: Vec3, axis: Vec3, cos_lo: f32, seed: u64) -> ChiSquareResult {
    let mut mismatches = 0usize;
    let r = chi2_cap(
        axis,
        cos_lo,
        matches!(light, Light::Envmap(_)),
        seed,
        |s| {
            let ls = light.sample_li(shapes, ref_p, s.next_2d())?;
            assert!(!ls.is_delta && ls.pdf > 0.0 && ls.pdf.is_finite(), "{ls:?}");
            let pdf = pdf_li_along(light, shapes, ref_p, ls.wi);
            if (pdf - ls.pdf).abs() > 1e-3 * ls.pdf {
                mismatches += 1;
            }
            Some(ls.wi)
        },
        |w| pdf_li_along(light, shapes, ref_p, w) as f64,
    );
    // Rays grazing a rectangle's edge may miss it: allow a handful.
    assert!(mismatches <= SAMPLES / 10_000, "{mismatches} samples whose pdf disagrees with pdf_li");
    r
}

/// Smallest cosine between `axis` and the directions from `ref_p` to `points`.
fn cos_bound(ref_p: Vec3, axis: Vec3, points: impl Iterator<Item = Vec3>) -> f32 {
    points.map(|p| (p - ref_p).normalize().dot(axis)).fold(1.0, f32::min)
}

/// Mean and standard error of `f` over `n` draws.
fn mean_and_error(n: usize, seed: u64, mut f: impl FnMut(&mut Sampler) -> f64) -> (f64, f64) {
    let mut rng = Sampler::new(seed, 0, 0, 0);
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let x = f(&mut rng);
        sum += x;
        sum2 += x * x;
    }
    let mean = sum / n as f64;
    let var = (sum2 / n as f64 - mean * mean).max(0.0);
    (mean, (var / n as f64).sqrt())
}

fn assert_mean(name: &str, (mean, error): (f64, f64), exact: f64) {
    let tol = Z_MAX * error + 1e-5 * exact.abs();
    assert!((mean - exact).abs() <= tol, "{name}: mean {mean} ± {error} vs exact {exact}");
}

fn assert_close(name: &str, got: f64, exact: f64, rel: f64) {
    assert!((got - exact).abs() <= rel * exact.abs(), "{name}: {got} vs {exact}");
}

// ---------------------------------------------------------------------------------------------
// sample_li against pdf_li

#[test]
fn rectangle_light_directions() {
    let to_world = rectangle_to_world();
    let shapes = emitter(Geometry::Mesh(TriangleMesh::rectangle(&to_world, false)));
    let light = area(Texture::constant(1.0));
    let ref_p = Vec3::new(0.1, 0.2, -0.3);
    let axis = (to_world.point(Vec3::ZERO) - ref_p).normalize();
    let corners =
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| to_world.point(Vec3::new(x, y, 0.0)));
    let c = cos_bound(ref_p, axis, corners.into_iter());
    assert_passes("rectangle sample_li", &chi2_li(&light, &shapes, ref_p, axis, c, 1));
}

#[test]
fn disk_light_directions() {
    let to_world = disk_to_world();
    let shapes = emitter(Geometry::Disk(Disk::new(to_world, false)));
    let light = area(Texture::constant(1.0));
    let ref_p = Vec3::new(0.2, -0.1, 0.0);
    let axis = (to_world.point(Vec3::ZERO) - ref_p).normalize();
    let rim = (0..256).map(|i| {
        let phi = i as f32 / 256.0 * 2.0 * PI;
        to_world.point(Vec3::new(phi.cos(), phi.sin(), 0.0))
    });
    let c = cos_bound(ref_p, axis, rim) - 1e-3;
    assert_passes("disk sample_li", &chi2_li(&light, &shapes, ref_p, axis, c, 2));
}

#[test]
fn sphere_light_directions_from_outside() {
    let s = sphere();
    let shapes = emitter(Geometry::Sphere(s.clone()));
    let light = area(Texture::constant(1.0));
    let ref_p = Vec3::new(-0.2, 0.1, 0.4);
    let to_c = s.center - ref_p;
    let cos_max = (1.0 - s.radius * s.radius / to_c.length_squared()).sqrt();
    let r = chi2_li(&light, &shapes, ref_p, to_c, cos_max - 1e-3, 3);
    assert_passes("sphere sample_li (cone)", &r);
}

/// A small, distant sphere (θmax ≈ 0.9°, 1 − cos θmax ≈ 1.2·10⁻⁴): the cone's density and the
/// sampled directions must stay exact where 1 − cos θ cancels in f32.
#[test]
fn small_sphere_light_directions_from_far() {
    let s = Sphere::new(Vec3::new(-0.6, 2.0, -1.2), 0.03, false);
    let shapes = emitter(Geometry::Sphere(s.clone()));
    let light = area(Texture::constant(1.0));
    let ref_p = Vec3::new(0.1, 0.0, 0.3);
    let to_c = s.center - ref_p;
    let cos_max = (1.0 - (s.radius * s.radius / to_c.length_squared()) as f64).sqrt();
    let r = chi2_li(&light, &shapes, ref_p, to_c, (cos_max - 1e-5) as f32, 13);
    assert_passes("small sphere sample_li (cone)", &r);
}

#[test]
fn constant_light_directions() {
    let light =
        Light::Constant(ConstantLight { radiance: Color::splat(0.7), scene_center: Vec3::ZERO, scene_radius: 1.0 });
    let r = chi2_sphere(
        20,
        40,
        SAMPLES,
        4,
        |s| light.sample_li(&[], Vec3::ONE, s.next_2d()).map(|ls| ls.wi),
        |w| light.pdf_li(&[], Vec3::ONE, Vec3::ZERO, Vec3::ZERO, w) as f64,
    );
    assert_passes("constant sample_li", &r);
}

#[test]
fn envmap_light_directions() {
    let light = envmap_light();
    assert_passes("envmap sample_li", &chi2_li(&light, &[], Vec3::ZERO, Vec3::Z, -1.0, 5));
}

/// Light that only the back of a one-sided emitter faces: no samples, zero pdf.
#[test]
fn area_lights_are_one_sided() {
    let to_world = rectangle_to_world();
    let shapes = emitter(Geometry::Mesh(TriangleMesh::rectangle(&to_world, false)));
    let light = area(Texture::constant(1.0));
    let behind = to_world.point(Vec3::new(0.1, 0.2, -1.0)); // local −z is behind the +z face
    let mut rng = Sampler::new(6, 0, 0, 0);
    for _ in 0..1000 {
        assert!(light.sample_li(&shapes, behind, rng.next_2d()).is_none());
        let p = to_world.point(Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, 0.0));
        assert_eq!(pdf_li_along(&light, &shapes, behind, (p - behind).normalize()), 0.0);
    }
}

// ---------------------------------------------------------------------------------------------
// Emission sampling

#[test]
fn area_emission_directions_are_cosine_and_positions_uniform() {
    let to_world = rectangle_to_world();
    let shapes = emitter(Geometry::Mesh(TriangleMesh::rectangle(&to_world, false)));
    let light = area(small_texture());
    let n = to_world.normal(Vec3::Z).normalize();
    let frame = Frame::from_normal(n);
    let dirs = chi2_sphere(
        20,
        40,
        SAMPLES,
        7,
        |s| {
            let es = light.sample_emission(&shapes, s.next_2d(), s.next_2d())?;
            assert!((es.n - n).length() < 1e-4);
            let local = frame.to_local(es.ray.d);
            assert!((es.pdf_dir - warp::cosine_hemisphere_pdf(local)).abs() < 1e-4);
            Some(local)
        },
        |w| warp::cosine_hemisphere_pdf(w) as f64,
    );
    assert_passes("area emission directions", &dirs);
    let to_local = to_world.inverse();
    let positions = chi2_plane(
        Vec2::splat(-1.0),
        Vec2::splat(1.0),
        20,
        SAMPLES,
        8,
        |s| {
            let es = light.sample_emission(&shapes, s.next_2d(), s.next_2d())?;
            Some(to_local.point(es.ray.o).truncate())
        },
        |_| 0.25,
    );
    assert_passes("area emission positions", &positions);
}

fn spot() -> SpotLight {
    let to_world = Transform::look_at(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y).unwrap();
    SpotLight::new(&to_world, Color::new(3.0, 2.0, 1.0), 60.0, 25.0)
}

#[test]
fn spot_emission_directions_are_uniform_in_the_cone() {
    let spot = spot();
    let frame = spot.frame;
    let cos_cutoff = spot.cos_cutoff;
    let light = Light::Spot(spot);
    // 80 theta bins put a bin edge at z = 0.5, the cone's edge.
    let r = chi2_sphere(
        80,
        40,
        SAMPLES,
        9,
        |s| light.sample_emission(&[], s.next_2d(), s.next_2d()).map(|es| frame.to_local(es.ray.d)),
        |w| warp::uniform_cone_pdf(w, cos_cutoff) as f64,
    );
    assert_passes("spot emission directions", &r);
}

#[test]
fn point_emission_directions_are_uniform() {
    let light = Light::Point(PointLight { position: Vec3::new(1.0, -2.0, 0.5), intensity: Color::splat(2.0) });
    let r = chi2_sphere(
        20,
        40,
        SAMPLES,
        10,
        |s| light.sample_emission(&[], s.next_2d(), s.next_2d()).map(|es| es.ray.d),
        |_| warp::uniform_sphere_pdf() as f64,
    );
    assert_passes("point emission directions", &r);
}

#[test]
fn envmap_emission_directions_and_origins() {
    let mut light = envmap_light();
    let (center, radius) = (Vec3::new(1.0, 0.5, -2.0), 3.0);
    light.set_scene_bounds(center, radius);
    let r = chi2_cap(
        Vec3::Z,
        -1.0,
        true,
        11,
        |s| {
            let es = light.sample_emission(&[], s.next_2d(), s.next_2d())?;
            let wi = -es.ray.d;
            let pdf = light.pdf_li(&[], Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, wi);
            assert!((es.pdf_dir - pdf).abs() <= 2e-3 * pdf, "{} vs {pdf}", es.pdf_dir);
            // The origin lies on the disk of radius R facing the scene, one radius out.
            let rel = es.ray.o - center;
            assert!((rel.dot(es.ray.d) + radius).abs() < 1e-3 * radius);
            assert!((rel + es.ray.d * radius).length() <= radius * (1.0 + 1e-4));
            Some(wi)
        },
        |w| light.pdf_li(&[], Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, w) as f64,
    );
    assert_passes("envmap emission directions", &r);
}

// ---------------------------------------------------------------------------------------------
// E[emission weight] = power

/// Mean emission weight (channel average) over many samples.
fn mean_weight(light: &Light, shapes: &[Shape], seed: u64) -> (f64, f64) {
    mean_and_error(200_000, seed, |s| match light.sample_emission(shapes, s.next_2d(), s.next_2d()) {
        Some(es) => es.weight.average() as f64,
        None => 0.0,
    })
}

fn check_power(name: &str, light: &Light, shapes: &[Shape], exact: f64, seed: u64) {
    assert_close(&format!("{name}: Light::power"), light.power(shapes).average() as f64, exact, 1e-3);
    assert_mean(&format!("{name}: E[weight]"), mean_weight(light, shapes, seed), exact);
}

#[test]
fn emission_weights_average_to_the_power_of_every_light() {
    let pi = PI as f64;
    // Rectangle with a bitmap: its uv map is affine, so the mean radiance is the texel mean.
    let shapes = emitter(Geometry::Mesh(TriangleMesh::rectangle(&rectangle_to_world(), false)));
    let tex = small_texture();
    let texel_mean = tex.mean().average() as f64;
    check_power("rectangle", &area(tex), &shapes, texel_mean * pi * (4.0 * 0.8 * 0.5), 20);

    let shapes = emitter(Geometry::Disk(Disk::new(disk_to_world(), false)));
    check_power("disk", &area(Texture::constant(1.5)), &shapes, 1.5 * pi * (pi * 0.9 * 0.6), 21);

    let shapes = emitter(Geometry::Sphere(sphere()));
    check_power("sphere", &area(Texture::constant(0.5)), &shapes, 0.5 * pi * (4.0 * pi * 0.64), 22);

    let point = Light::Point(PointLight { position: Vec3::ONE, intensity: Color::new(1.0, 2.0, 3.0) });
    check_power("point", &point, &[], 2.0 * 4.0 * pi, 23);

    // Spot: I ∫ falloff dω = 2π I [(1 − cos β) + ∫_β^c (c − θ)/(c − β) sin θ dθ].
    let s = spot();
    let (c, b) = (s.cutoff_angle as f64, s.beam_width as f64);
    let ramp = (b.sin() - c.sin() + (c - b) * b.cos()) / (c - b);
    let exact = s.intensity.average() as f64 * 2.0 * pi * ((1.0 - b.cos()) + ramp);
    check_power("spot", &Light::Spot(s), &[], exact, 24);

    let (center, radius) = (Vec3::new(0.5, 1.0, -1.0), 2.5f32);
    let r2 = (radius * radius) as f64;
    let mut dir = Light::Directional(DirectionalLight {
        direction: Vec3::new(0.2, -1.0, 0.3).normalize(),
        irradiance: Color::splat(2.0),
        scene_center: Vec3::ZERO,
        scene_radius: 1.0,
    });
    dir.set_scene_bounds(center, radius);
    check_power("directional", &dir, &[], 2.0 * pi * r2, 25);

    let mut constant =
        Light::Constant(ConstantLight { radiance: Color::splat(0.3), scene_center: Vec3::ZERO, scene_radius: 1.0 });
    constant.set_scene_bounds(center, radius);
    check_power("constant", &constant, &[], 0.3 * 4.0 * pi * pi * r2, 26);

    // Envmap: π R² ∫ L dω, the integral by brute-force quadrature over world directions.
    let mut env = envmap_light();
    env.set_scene_bounds(center, radius);
    let (nz, nphi) = (600, 1200);
    let mut integral = 0.0f64;
    for i in 0..nz {
        let z = -1.0 + (i as f64 + 0.5) * 2.0 / nz as f64;
        let r = (1.0 - z * z).sqrt();
        for j in 0..nphi {
            let phi = (j as f64 + 0.5) * 2.0 * pi / nphi as f64;
            let d = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
            integral += env.radiance_infinite(d).average() as f64;
        }
    }
    integral *= 4.0 * pi / (nz * nphi) as f64;
    check_power("envmap", &env, &[], pi * r2 * integral, 27);
}

// ---------------------------------------------------------------------------------------------
// Next-event estimation of irradiance

/// E[L cos θ / pdf] at the origin, normal +z, from `sample_li`.
fn nee_irradiance(light: &Light, shapes: &[Shape], seed: u64) -> (f64, f64) {
    mean_and_error(200_000, seed, |s| match light.sample_li(shapes, Vec3::ZERO, s.next_2d()) {
        Some(ls) => (ls.radiance.average() * ls.wi.z.max(0.0) / ls.pdf) as f64,
        None => 0.0,
    })
}

#[test]
fn nee_matches_analytic_irradiance() {
    let (l, h) = (2.0f64, 1.3f64);
    // Disk of radius R at height h on the axis, facing down: E = π L R² / (h² + R²).
    let r = 0.6f64;
    let disk = Transform::translate(Vec3::new(0.0, 0.0, h as f32))
        .after(&Transform::scale(Vec3::new(r as f32, r as f32, 1.0)).unwrap());
    let shapes = emitter(Geometry::Disk(Disk::new(disk, true)));
    let exact = PI as f64 * l * r * r / (h * h + r * r);
    assert_mean("disk irradiance", nee_irradiance(&area(Texture::constant(l as f32)), &shapes, 30), exact);

    // Rectangle [−a, a] × [−b, b] at height h, facing down: four corner form factors
    // F = 1/(2π) [X/√(1+X²) atan(Y/√(1+X²)) + Y/√(1+Y²) atan(X/√(1+Y²))], X = a/h, Y = b/h.
    let (a, b) = (0.8f64, 0.5f64);
    let rect = Transform::translate(Vec3::new(0.0, 0.0, h as f32))
        .after(&Transform::scale(Vec3::new(a as f32, b as f32, 1.0)).unwrap());
    let shapes = emitter(Geometry::Mesh(TriangleMesh::rectangle(&rect, true)));
    let (x, y) = (a / h, b / h);
    let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
    let f = (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / (2.0 * PI as f64);
    let exact = 4.0 * PI as f64 * l * f;
    assert_mean("rectangle irradiance", nee_irradiance(&area(Texture::constant(l as f32)), &shapes, 31), exact);

    // Sphere of radius r centred at height d on the normal: E = π L (r/d)².
    let d = 2.5f64;
    let shapes = emitter(Geometry::Sphere(Sphere {
        center: Vec3::new(0.0, 0.0, d as f32),
        radius: r as f32,
        flip_normals: false,
        rotation: None,
    }));
    let exact = PI as f64 * l * (r / d) * (r / d);
    assert_mean("sphere irradiance", nee_irradiance(&area(Texture::constant(l as f32)), &shapes, 32), exact);
    // Small spheres off the normal, E = π L (r/d)² cos θc: the estimate barely varies over a
    // tiny cone, so an error of 10⁻⁴ in 1 − cos θmax (f32 cancellation) shows. Mitsuba 3.9's
    // llvm_ad_rgb is 0.1–0.3 % bright on the r = 0.01 case (issue 14's sphere-light scene,
    // bench/RESULTS.md), which is why that case is judged here, analytically.
    for (r, c) in [(0.01f64, [0.3f64, 0.2, 1.2]), (0.03, [-0.7, 0.4, 2.0]), (0.002, [0.0, 0.1, 3.0])] {
        let d = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        let shapes = emitter(Geometry::Sphere(Sphere {
            center: Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32),
            radius: r as f32,
            flip_normals: false,
            rotation: None,
        }));
        let exact = PI as f64 * l * (r / d) * (r / d) * (c[2] / d);
        assert_mean(
            &format!("small sphere irradiance (r = {r})"),
            nee_irradiance(&area(Texture::constant(l as f32)), &shapes, 34),
            exact,
        );
    }

    // Constant sky: E = π L; envmap: E = ∫ L cos⁺ dω (checked against a quadrature).
    let sky = Light::Constant(ConstantLight {
        radiance: Color::splat(l as f32),
        scene_center: Vec3::ZERO,
        scene_radius: 1.0,
    });
    assert_mean("constant irradiance", nee_irradiance(&sky, &[], 33), PI as f64 * l);
    let env = envmap_light();
    let (nz, nphi) = (400, 800);
    let mut exact = 0.0f64;
    for i in 0..nz {
        let z = (i as f64 + 0.5) / nz as f64;
        let s = (1.0 - z * z).sqrt();
        for j in 0..nphi {
            let phi = (j as f64 + 0.5) * 2.0 * PI as f64 / nphi as f64;
            let w = Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, z as f32);
            exact += env.radiance_infinite(w).average() as f64 * z;
        }
    }
    exact *= 2.0 * PI as f64 / (nz * nphi) as f64;
    assert_mean("envmap irradiance", nee_irradiance(&env, &[], 34), exact);
}

// ---------------------------------------------------------------------------------------------
// Light selection

#[test]
fn power_sampler_probabilities_are_proportional_to_power() {
    let shapes = emitter(Geometry::Disk(Disk::new(disk_to_world(), false)));
    let lights = vec![
        area(Texture::constant(2.0)),
        Light::Point(PointLight { position: Vec3::ZERO, intensity: Color::splat(1.0) }),
        Light::Point(PointLight { position: Vec3::ONE, intensity: Color::BLACK }),
        Light::Spot(spot()),
        envmap_light(),
    ];
    let powers: Vec<f64> = lights.iter().map(|l| l.power(&shapes).average() as f64).collect();
    let total: f64 = powers.iter().sum();
    let sampler = LightSampler::power(&lights, &shapes);
    for (i, p) in powers.iter().enumerate() {
        assert_close(&format!("pmf of light {i}"), sampler.pmf(i) as f64 + 1e-12, p / total + 1e-12, 1e-5);
    }
    assert_eq!(sampler.pmf(2), 0.0);
    let mut rng = Sampler::new(40, 0, 0, 0);
    let mut observed = vec![0.0f64; lights.len()];
    for _ in 0..SAMPLES {
        let (i, p, u) = sampler.sample(rng.next_1d()).expect("lights with power");
        assert!((p - sampler.pmf(i)).abs() < 1e-6 && (0.0..1.0).contains(&u));
        observed[i] += 1.0;
    }
    assert_eq!(observed[2], 0.0, "a light without power was chosen");
    let expected: Vec<f64> = powers.iter().map(|p| p / total * SAMPLES as f64).collect();
    let (stat, dof, p_value) = pearson(&observed, &expected, 5.0);
    assert!(p_value >= alpha(), "selection: statistic {stat} dof {dof} p {p_value}");

    let uniform = LightSampler::uniform(4);
    assert!((0..4).all(|i| (uniform.pmf(i) - 0.25).abs() < 1e-7));
    assert!(LightSampler::power(&[], &[]).sample(0.5).is_none());
}

/// A constant sky of radiance `r` around a scene of radius 10.
fn sky(r: f32) -> Light {
    Light::Constant(ConstantLight { radiance: Color::splat(r), scene_center: Vec3::ZERO, scene_radius: 10.0 })
}

/// Next-event selection (pbrt-v4's BVHLightSampler rule): each light at infinity with power by
/// count, the finite lights as one more slot shared by power; zero power is never chosen. On
/// Mitsuba's `spot_direct` scene (a 0.1 sky and a spot of intensity 5) power alone gave the
/// sky 0.993; here the sky gets 1/2.
#[test]
fn next_event_sampler_gives_infinite_lights_a_share_by_count() {
    let shapes = emitter(Geometry::Disk(Disk::new(disk_to_world(), false)));
    let lights = vec![
        area(Texture::constant(2.0)),
        sky(0.1),
        Light::Point(PointLight { position: Vec3::ZERO, intensity: Color::splat(1.0) }),
        Light::Point(PointLight { position: Vec3::ONE, intensity: Color::BLACK }),
        Light::Spot(spot()),
        envmap_light(),
        sky(0.0),
    ];
    let powers: Vec<f64> = lights.iter().map(|l| l.power(&shapes).average() as f64).collect();
    let finite: f64 = [0, 2, 3, 4].iter().map(|&i| powers[i]).sum();
    // Two infinite lights with power (sky, envmap) + the finite lights' slot.
    let mut expected_pmf = vec![0.0f64; lights.len()];
    for i in [0, 2, 4] {
        expected_pmf[i] = powers[i] / finite / 3.0;
    }
    expected_pmf[1] = 1.0 / 3.0;
    expected_pmf[5] = 1.0 / 3.0;
    let sampler = LightSampler::next_event(&lights, &shapes);
    for (i, p) in expected_pmf.iter().enumerate() {
        assert_close(&format!("pmf of light {i}"), sampler.pmf(i) as f64 + 1e-12, p + 1e-12, 1e-5);
    }
    let mut rng = Sampler::new(41, 0, 0, 0);
    let mut observed = vec![0.0f64; lights.len()];
    for _ in 0..SAMPLES {
        let (i, p, _) = sampler.sample(rng.next_1d()).expect("lights with power");
        assert!((p - sampler.pmf(i)).abs() < 1e-6);
        observed[i] += 1.0;
    }
    assert_eq!(observed[3] + observed[6], 0.0, "a light without power was chosen");
    let expected: Vec<f64> = expected_pmf.iter().map(|p| p * SAMPLES as f64).collect();
    let (stat, dof, p_value) = pearson(&observed, &expected, 5.0);
    assert!(p_value >= alpha(), "selection: statistic {stat} dof {dof} p {p_value}");

    // Only finite lights: power-proportional, as emission; only infinite lights: by count.
    let only_finite = [lights[0].clone(), lights[2].clone()];
    let (a, b) = (LightSampler::next_event(&only_finite, &shapes), LightSampler::power(&only_finite, &shapes));
    assert!((a.pmf(0) - b.pmf(0)).abs() < 1e-6 && (a.pmf(1) - b.pmf(1)).abs() < 1e-6);
    let only_infinite = [sky(0.1), envmap_light()];
    let s = LightSampler::next_event(&only_infinite, &shapes);
    assert!((s.pmf(0) - 0.5).abs() < 1e-6 && (s.pmf(1) - 0.5).abs() < 1e-6);
    // Mitsuba's spot_direct lights: the sky no longer takes 99 % of the samples.
    let spot_scene = [sky(0.1), Light::Spot(spot())];
    assert!((LightSampler::next_event(&spot_scene, &shapes).pmf(1) - 0.5).abs() < 1e-6);
    assert!(LightSampler::next_event(&[], &[]).sample(0.5).is_none());
}

/// Next-event selection at a receiver (`LightSampler::sample_at`, pbrt-v4's light bounds):
/// the lights at infinity keep their share by count, the finite lights' share is split by
/// importance at the receiver; sampling frequencies follow `pmf_at` (chi-square), the pmfs sum
/// to one, zero power is never chosen, a spot does not get receivers outside its cone, and a
/// nearer light gets more. With one finite light it is `sample`, bit for bit.
#[test]
fn next_event_sampler_weighs_finite_lights_at_the_receiver() {
    let shapes = emitter(Geometry::Disk(Disk::new(disk_to_world(), false)));
    // The lights of the test above, the point light moved below the disk.
    let lights = vec![
        area(Texture::constant(2.0)),
        sky(0.1),
        Light::Point(PointLight { position: Vec3::new(0.0, -3.0, 0.0), intensity: Color::splat(1.0) }),
        Light::Point(PointLight { position: Vec3::ONE, intensity: Color::BLACK }),
        Light::Spot(spot()),
        envmap_light(),
    ];
    let sampler = LightSampler::next_event(&lights, &shapes);
    let receivers = [
        Receiver { p: Vec3::new(0.0, 0.0, 0.0), n: Vec3::Z, one_sided: true },
        Receiver { p: Vec3::new(0.2, -2.5, 0.1), n: -Vec3::Y, one_sided: true },
        Receiver { p: Vec3::new(0.5, 0.5, 1.0), n: Vec3::X, one_sided: false },
        Receiver::point(Vec3::new(-1.0, 4.0, -2.0)),
    ];
    for (k, r) in receivers.iter().enumerate() {
        let pmf: Vec<f64> = (0..lights.len()).map(|i| sampler.pmf_at(r, i) as f64).collect();
        assert_close(&format!("receiver {k}: pmfs sum"), pmf.iter().sum(), 1.0, 1e-5);
        for i in [1, 5] {
            assert_close(&format!("receiver {k}: infinite light {i}"), pmf[i], 1.0 / 3.0, 1e-5);
        }
        assert_eq!(pmf[3], 0.0, "receiver {k}: a light without power has a pmf");
        let mut rng = Sampler::new(43, k as u32, 0, 0);
        let mut observed = vec![0.0f64; lights.len()];
        for _ in 0..SAMPLES {
            let (i, p, ur) = sampler.sample_at(r, rng.next_1d()).expect("lights with power");
            assert!((p - sampler.pmf_at(r, i)).abs() < 1e-6 && (0.0..1.0).contains(&ur));
            observed[i] += 1.0;
        }
        let expected: Vec<f64> = pmf.iter().map(|p| p * SAMPLES as f64).collect();
        let (stat, dof, p_value) = pearson(&observed, &expected, 5.0);
        assert!(p_value >= alpha(), "receiver {k}: statistic {stat} dof {dof} p {p_value}");
    }
    // The point light below: its share grows as the receiver comes near it.
    let near = Receiver { p: Vec3::new(0.0, -2.5, 0.0), n: -Vec3::Y, one_sided: true };
    let far = Receiver { p: Vec3::new(0.0, 1.0, 0.0), n: -Vec3::Y, one_sided: true };
    assert!(sampler.pmf_at(&near, 2) > 0.3 && sampler.pmf_at(&near, 2) > 3.0 * sampler.pmf_at(&far, 2));
    // The spot (at (1, 2, 3), 60° cone towards (0, 0.5, 0)): nothing behind it.
    let behind = Receiver::point(Vec3::new(2.0, 3.5, 6.0));
    assert_eq!(sampler.pmf_at(&behind, 4), 0.0);
    assert!(sampler.pmf_at(&Receiver::point(Vec3::new(0.0, 0.5, 0.0)), 4) > 0.0);
    // One finite light: the receiver changes nothing.
    let one = [sky(0.1), Light::Spot(spot())];
    let s = LightSampler::next_event(&one, &shapes);
    let mut rng = Sampler::new(44, 0, 0, 0);
    for _ in 0..1000 {
        let u = rng.next_1d();
        assert_eq!(s.sample_at(&behind, u), s.sample(u));
    }
}

// ---------------------------------------------------------------------------------------------
// Projector and textured spot (Mitsuba 3's `projector`, `spot` with `texture`)

/// A projector 2 units above the origin looking down -y, 50° horizontal field of view, with
/// the 4 × 3 texture (aspect 4:3) scaled by 1.5.
fn projector(irradiance: Texture) -> Projector {
    let to_world = Transform::look_at(Vec3::new(0.3, 2.0, -0.2), Vec3::new(0.3, 0.0, -0.2), Vec3::Z).unwrap();
    Projector::new(&to_world, irradiance, 1.5, 50.0)
}

/// Irradiance on the plane one unit in front of the projector is π · scale · E(uv) (Mitsuba's
/// normalisation), at every uv; outside the frustum it is 0.
#[test]
fn projector_irradiance_on_its_image_plane() {
    let tex = small_texture();
    let p = projector(tex.clone());
    let light = Light::Projector(p.clone());
    let (tx, ty) = (p.tan_half.x, p.tan_half.y);
    assert!((tx - 25f32.to_radians().tan()).abs() < 1e-6 && (ty - tx * 0.75).abs() < 1e-6);
    // Local frame of look_at(up = +z): x = up × (-y)... take it from the transform itself.
    let to_world = Transform::look_at(Vec3::new(0.3, 2.0, -0.2), Vec3::new(0.3, 0.0, -0.2), Vec3::Z).unwrap();
    for (u, v) in [(0.5f32, 0.5f32), (0.1, 0.2), (0.9, 0.7), (0.3, 0.95)] {
        let local = Vec3::new((1.0 - 2.0 * u) * tx, (1.0 - 2.0 * v) * ty, 1.0);
        let x = to_world.point(local);
        let ls = light.sample_li(&[], x, Vec2::ZERO).expect("inside the frustum");
        let cos_surface = ls.wi.dot(p.axis.normalize() * -1.0).abs();
        let e = ls.radiance * cos_surface;
        let want = tex.eval(Vec2::new(u, v)) * (PI * 1.5);
        for k in 0..3 {
            assert!((e[k] - want[k]).abs() <= 1e-4 * want[k].max(1.0), "uv ({u}, {v}): {e:?} vs {want:?}");
        }
    }
    assert!(light.sample_li(&[], to_world.point(Vec3::new(2.0 * tx, 0.0, 1.0)), Vec2::ZERO).is_none());
    assert!(light.sample_li(&[], to_world.point(Vec3::new(0.0, 0.0, -1.0)), Vec2::ZERO).is_none());
}

/// The uv of a projector's emission samples follow the texel density (chi-square over 8 × 6
/// bins aligned with the 4 × 3 texels), the sample's `pdf_dir` is `pdf_emission_direction`,
/// and that density integrates to 1 over the sphere.
#[test]
fn projector_emission_follows_its_density() {
    let p = projector(small_texture());
    let light = Light::Projector(p.clone());
    let to_world = Transform::look_at(Vec3::new(0.3, 2.0, -0.2), Vec3::new(0.3, 0.0, -0.2), Vec3::Z).unwrap();
    let uv_of = |d: Vec3| {
        let l = to_world.inv.transform_vector3(d);
        Vec2::new(0.5 - 0.5 * l.x / (l.z * p.tan_half.x), 0.5 - 0.5 * l.y / (l.z * p.tan_half.y))
    };
    // pdf over uv: pdf_dir · area · cos³θ.
    let area = 4.0 * p.tan_half.x * p.tan_half.y;
    let pdf_uv = |uv: Vec2| {
        let local = Vec3::new((1.0 - 2.0 * uv.x) * p.tan_half.x, (1.0 - 2.0 * uv.y) * p.tan_half.y, 1.0);
        let d = to_world.vector(local).normalize();
        let c = d.dot(p.axis);
        (light.pdf_emission_direction(d) * area * c * c * c) as f64
    };
    let r = chi2_plane(
        Vec2::ZERO,
        Vec2::ONE,
        12,
        SAMPLES,
        30,
        |s| {
            let es = light.sample_emission(&[], s.next_2d(), s.next_2d())?;
            let pdf = light.pdf_emission_direction(es.ray.d);
            assert!((es.pdf_dir - pdf).abs() <= 1e-3 * pdf, "{} vs {pdf}", es.pdf_dir);
            Some(uv_of(es.ray.d))
        },
        pdf_uv,
    );
    assert_passes("projector emission uv", &r);
    // ∫ pdf dω over the local hemisphere z > 0 (the frustum lies inside it), by quadrature in
    // (cos θ, φ) around the axis.
    let frame = Frame::from_normal(p.axis);
    let (nz, nphi) = (800, 800);
    let mut total = 0.0f64;
    for i in 0..nz {
        let z = (i as f64 + 0.5) / nz as f64;
        let st = (1.0 - z * z).sqrt();
        for j in 0..nphi {
            let phi = (j as f64 + 0.5) / nphi as f64 * 2.0 * std::f64::consts::PI;
            let d = frame.to_world(Vec3::new((st * phi.cos()) as f32, (st * phi.sin()) as f32, z as f32));
            total += light.pdf_emission_direction(d) as f64;
        }
    }
    total *= 2.0 * std::f64::consts::PI / (nz * nphi) as f64;
    assert!((total - 1.0).abs() < 5e-3, "∫ pdf dω = {total}");
}

#[test]
fn projector_and_textured_spot_emission_weights_average_to_their_power() {
    let pi = PI as f64;
    let tex = small_texture();
    let p = projector(tex.clone());
    let area = 4.0 * (p.tan_half.x * p.tan_half.y) as f64;
    let exact = pi * 1.5 * area * tex.mean().average() as f64;
    check_power("projector (bitmap)", &Light::Projector(p), &[], exact, 31);
    let c = projector(Texture::constant(2.0));
    let exact = pi * 1.5 * 4.0 * (c.tan_half.x * c.tan_half.y) as f64 * 2.0;
    check_power("projector (constant)", &Light::Projector(c), &[], exact, 32);
    // The textured spot's power is a quadrature of its intensity; the mean weight must agree.
    let spot = spot().with_texture(tex);
    let light = Light::Spot(spot);
    let power = light.power(&[]).average() as f64;
    assert_mean("textured spot: E[weight]", mean_weight(&light, &[], 33), power);
}

/// A textured spot's intensity: intensity × falloff × texture(uv), uv = ½ + ½ (x, y)/(z tan c)
/// in the light's local frame (Mitsuba's `direction_to_uv`); on the axis uv = (½, ½).
#[test]
fn spot_texture_is_looked_up_in_the_cone() {
    let to_world = Transform::look_at(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y).unwrap();
    let tex = small_texture();
    let spot = SpotLight::new(&to_world, Color::new(3.0, 2.0, 1.0), 60.0, 25.0).with_texture(tex.clone());
    let axis = to_world.vector(Vec3::Z).normalize();
    let on_axis = spot.intensity_towards(axis);
    assert_eq!(on_axis, Color::new(3.0, 2.0, 1.0) * tex.eval(Vec2::splat(0.5)));
    // A direction 20° off the axis towards local +x: uv.x = ½ + ½ tan 20° / tan 60°, uv.y = ½.
    let t = 20f32.to_radians();
    let d = to_world.vector(Vec3::new(t.sin(), 0.0, t.cos())).normalize();
    let uv = Vec2::new(0.5 + 0.5 * t.tan() / 60f32.to_radians().tan(), 0.5);
    let want = Color::new(3.0, 2.0, 1.0) * tex.eval(uv);
    let got = spot.intensity_towards(d);
    for k in 0..3 {
        assert!((got[k] - want[k]).abs() < 1e-4 * want[k].max(1.0), "{got:?} vs {want:?}");
    }
    // Outside the cone: black.
    assert!(spot.intensity_towards(-axis).is_black());
}
