//! The BVH against a brute-force loop over every primitive: same closest hits (t within 1e-5
//! relative; the same shape and primitive except on exact ties), `occluded` consistent with
//! `intersect`, `tmax` respected, on triangle soups, a mesh full of coplanar and sliver
//! triangles, mixed spheres + disks + triangles, axis-aligned rays and rays starting inside
//! boxes. Also the empty scene. Runs in about a second in release mode.

use caustic::accel::{Accel, Hit};
use caustic::geometry::Ray;
use caustic::math::{Sampler, Transform};
use caustic::shape::{Disk, Geometry, Shape, Sphere, TriangleMesh};
use glam::Vec3;

/// The reference: every primitive of every shape in order, shrinking tmax (the old linear scan).
fn brute_force(shapes: &[Shape], ray: &Ray) -> Option<Hit> {
    let mut r = *ray;
    let mut best = None;
    for (s, shape) in shapes.iter().enumerate() {
        for p in 0..shape.primitive_count() as u32 {
            if let Some((t, u, v)) = shape.intersect_primitive(p, &r) {
                r.tmax = t;
                best = Some(Hit { t, shape: s as u32, prim: p, u, v, instance: caustic::accel::NO_INSTANCE });
            }
        }
    }
    best
}

fn mesh(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Shape {
    let m = TriangleMesh::new(positions, vec![], vec![], indices, &Transform::IDENTITY, true, false)
        .expect("valid mesh")
        .mesh;
    Shape::new(Geometry::Mesh(m), 0, "mesh")
}

fn v3(rng: &mut Sampler) -> Vec3 {
    Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d())
}

fn uniform_direction(rng: &mut Sampler) -> Vec3 {
    let z = 1.0 - 2.0 * rng.next_1d();
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * std::f32::consts::PI * rng.next_1d();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Axis-aligned directions (zero components) and directions with one or two zero components.
fn special_direction(rng: &mut Sampler) -> Vec3 {
    let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
    let k = (rng.next_u32() % 9) as usize;
    if k < 6 {
        axes[k]
    } else {
        let mut d = uniform_direction(rng);
        d[k - 6] = 0.0;
        d.normalize()
    }
}

#[derive(Default)]
struct Tally {
    rays: usize,
    hits: usize,
    ties: usize,
}

/// Compares the BVH with brute force on one ray, including `occluded` and `tmax` handling.
fn check_ray(accel: &Accel, shapes: &[Shape], ray: &Ray, tally: &mut Tally) {
    let want = brute_force(shapes, ray);
    let got = accel.intersect(shapes, ray);
    tally.rays += 1;
    assert_eq!(accel.occluded(shapes, ray), want.is_some(), "occluded disagrees, {ray:?}");
    let (w, g) = match (want, got) {
        (None, None) => return,
        (Some(w), Some(g)) => (w, g),
        _ => panic!("brute force {want:?}, BVH {got:?}, ray {ray:?}"),
    };
    tally.hits += 1;
    assert!((g.t - w.t).abs() <= 1e-5 * w.t.abs(), "t {} vs brute force {}, {ray:?}", g.t, w.t);
    if (g.shape, g.prim) != (w.shape, w.prim) {
        // Only an exact tie may pick another primitive: it must hit at the same t on its own.
        let alone = shapes[g.shape as usize].intersect_primitive(g.prim, ray).map(|h| h.0);
        assert_eq!(alone, Some(w.t), "BVH hit {g:?}, brute force {w:?}, {ray:?}");
        tally.ties += 1;
    } else {
        assert_eq!((g.u, g.v), (w.u, w.v), "same primitive, different (u, v), {ray:?}");
    }
    // tmax is exclusive: nothing at or beyond it; a little past the hit it is found again
    // (a little: the box test is exact to a few ulps, a triangle's t only to the rounding of
    // the watertight test, which grows with the distance to its vertices).
    let before = Ray::with_tmax(ray.o, ray.d, w.t);
    assert!(!accel.occluded(shapes, &before), "hit at t = tmax, {ray:?}");
    assert!(accel.intersect(shapes, &before).is_none(), "hit at t = tmax, {ray:?}");
    let past = Ray::with_tmax(ray.o, ray.d, w.t * 1.001 + 1e-4);
    assert!(accel.intersect(shapes, &past).is_some_and(|h| h.t == g.t), "tmax just past the hit, {ray:?}");
}

fn random_soup(rng: &mut Sampler, n: usize, size: f32) -> Shape {
    let mut positions = Vec::with_capacity(3 * n);
    for _ in 0..n {
        let c = (v3(rng) - 0.5) * 4.0;
        for _ in 0..3 {
            positions.push(c + (v3(rng) - 0.5) * size);
        }
    }
    let indices = (0..n as u32).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    mesh(positions, indices)
}

#[test]
fn random_triangle_soups_match_brute_force() {
    let mut rng = Sampler::new(11, 0, 0, 0);
    let mut tally = Tally::default();
    for (n, size) in [(1, 1.0), (5, 1.0), (300, 0.5), (3000, 0.3)] {
        let shapes = vec![random_soup(&mut rng, n, size)];
        let accel = Accel::build(&shapes);
        for i in 0..1500 {
            // Origins inside and outside the soup's bounds; tmax finite for a third of them.
            let o = (v3(&mut rng) - 0.5) * 7.0;
            let d = if i % 4 == 0 { special_direction(&mut rng) } else { uniform_direction(&mut rng) };
            let tmax = if i % 3 == 0 { 0.5 + 3.0 * rng.next_1d() } else { f32::INFINITY };
            check_ray(&accel, &shapes, &Ray::with_tmax(o, d, tmax), &mut tally);
        }
    }
    assert!(tally.hits > 250, "too few hits to mean anything: {}", tally.hits);
}

/// Larger than the builder's parallel thresholds (parallel binning and recursion).
#[test]
fn large_soup_built_in_parallel_matches_brute_force() {
    let mut rng = Sampler::new(12, 0, 0, 0);
    let shapes = vec![random_soup(&mut rng, 70_000, 0.05)];
    let accel = Accel::build(&shapes);
    let mut tally = Tally::default();
    for _ in 0..300 {
        let o = (v3(&mut rng) - 0.5) * 5.0;
        check_ray(&accel, &shapes, &Ray::new(o, uniform_direction(&mut rng)), &mut tally);
    }
    assert!(tally.hits > 40, "{}", tally.hits);
}

/// A grid of coplanar triangles (shared edges and vertices hit exactly by axis-aligned rays),
/// thin slivers, duplicated triangles (exact ties) and a closed box around them.
#[test]
fn coplanar_and_degenerate_looking_triangles_match_brute_force() {
    let n = 24;
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(Vec3::new(i as f32 / n as f32 * 2.0 - 1.0, j as f32 / n as f32 * 2.0 - 1.0, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            indices.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            indices.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            if (i + j) % 5 == 0 {
                indices.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]); // exact duplicate
            }
        }
    }
    // Slivers: long, nearly collinear triangles in another plane.
    for k in 0..200 {
        let x = k as f32 / 200.0 - 0.5;
        let base = positions.len() as u32;
        positions.extend([
            Vec3::new(x, -1.0, 0.5),
            Vec3::new(x + 1e-4, 1.0, 0.5),
            Vec3::new(x + 2e-6, 0.0, 0.5 + 1e-6),
        ]);
        indices.push([base, base + 1, base + 2]);
    }
    let grid = mesh(positions, indices);
    let cube = Shape::new(Geometry::Mesh(TriangleMesh::cube(&Transform::IDENTITY, false)), 0, "cube");
    let shapes = vec![grid, cube];
    let accel = Accel::build(&shapes);
    let mut rng = Sampler::new(13, 0, 0, 0);
    let mut tally = Tally::default();
    // Axis-aligned rays onto interior grid vertices and edge midpoints (shared by two to six
    // triangles): watertightness, no leaks through to the cube.
    for j in 1..2 * n {
        for i in 1..2 * n {
            let p = Vec3::new(i as f32 / n as f32 - 1.0, j as f32 / n as f32 - 1.0, 0.0);
            for o in [p + Vec3::Z * 0.25, p - Vec3::Z * 0.25] {
                let ray = Ray::new(o, (p - o).normalize());
                check_ray(&accel, &shapes, &ray, &mut tally);
                let h = accel.intersect(&shapes, &ray).expect("ray onto the grid must hit");
                assert!(h.shape == 0 && (h.t - 0.25).abs() < 1e-5, "leak at {p}: {h:?}");
            }
        }
    }
    // Random rays from inside the cube, many in or parallel to the grid plane.
    for i in 0..3000 {
        let mut o = (v3(&mut rng) - 0.5) * 1.9;
        let d = if i % 2 == 0 { special_direction(&mut rng) } else { uniform_direction(&mut rng) };
        if i % 5 == 0 {
            o.z = 0.0;
        }
        check_ray(&accel, &shapes, &Ray::new(o, d), &mut tally);
    }
    assert!(tally.ties > 0, "the duplicated triangles should produce exact ties");
    // Every ray from inside the closed cube hits something.
    assert_eq!(tally.hits, tally.rays, "rays from inside a closed cube escaped");
}

#[test]
fn mixed_spheres_disks_and_triangles_match_brute_force() {
    let mut rng = Sampler::new(14, 0, 0, 0);
    let mut shapes = vec![random_soup(&mut rng, 400, 0.4)];
    for k in 0..40 {
        let c = (v3(&mut rng) - 0.5) * 4.0;
        if k % 2 == 0 {
            let sphere = Sphere { center: c, radius: 0.05 + 0.3 * rng.next_1d(), flip_normals: false, rotation: None };
            shapes.push(Shape::new(Geometry::Sphere(sphere), 0, "sphere"));
        } else {
            let rotate = Transform::rotate(uniform_direction(&mut rng), 360.0 * rng.next_1d()).expect("rotation");
            let scale = Transform::scale(Vec3::splat(0.1 + 0.4 * rng.next_1d())).expect("scale");
            let to_world = Transform::translate(c).after(&rotate.after(&scale));
            shapes.push(Shape::new(Geometry::Disk(Disk::new(to_world, false)), 0, "disk"));
        }
    }
    shapes.push(random_soup(&mut rng, 400, 0.4));
    let accel = Accel::build(&shapes);
    let mut tally = Tally::default();
    for i in 0..4000 {
        let o = (v3(&mut rng) - 0.5) * 6.0;
        let d = if i % 5 == 0 { special_direction(&mut rng) } else { uniform_direction(&mut rng) };
        let tmax = if i % 3 == 0 { 1.0 + 2.0 * rng.next_1d() } else { f32::INFINITY };
        check_ray(&accel, &shapes, &Ray::with_tmax(o, d, tmax), &mut tally);
    }
    assert!(tally.hits > 400, "{}", tally.hits);
}

/// Rays from the centre of a closed bumpy sphere always hit it once, from inside every box.
#[test]
fn rays_from_inside_a_closed_mesh_always_hit() {
    let (n_theta, n_phi) = (60, 120);
    let mut positions = vec![Vec3::Z];
    for i in 1..n_theta {
        let theta = std::f32::consts::PI * i as f32 / n_theta as f32;
        for j in 0..n_phi {
            let phi = 2.0 * std::f32::consts::PI * j as f32 / n_phi as f32;
            let r = 1.0 + 0.05 * (17.0 * theta).sin() * (13.0 * phi).cos();
            positions.push(r * Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()));
        }
    }
    positions.push(-Vec3::Z);
    let south = positions.len() as u32 - 1;
    let vid = |i: u32, j: u32| 1 + i * n_phi + j % n_phi;
    let mut indices = Vec::new();
    for j in 0..n_phi {
        indices.push([0, vid(0, j), vid(0, j + 1)]);
        indices.push([vid(n_theta - 2, j), south, vid(n_theta - 2, j + 1)]);
        for i in 0..n_theta - 2 {
            indices.push([vid(i, j), vid(i + 1, j), vid(i, j + 1)]);
            indices.push([vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)]);
        }
    }
    let shapes = vec![mesh(positions, indices)];
    let accel = Accel::build(&shapes);
    let mut rng = Sampler::new(15, 0, 0, 0);
    let mut tally = Tally::default();
    for i in 0..3000 {
        let o = (v3(&mut rng) - 0.5) * 0.5;
        let d = if i % 3 == 0 { special_direction(&mut rng) } else { uniform_direction(&mut rng) };
        check_ray(&accel, &shapes, &Ray::new(o, d), &mut tally);
    }
    assert_eq!(tally.hits, tally.rays, "a ray leaked out of the closed mesh");
}

#[test]
fn empty_scenes_hit_nothing() {
    let ray = Ray::new(Vec3::ZERO, Vec3::Z);
    let accel = Accel::build(&[]);
    assert!(accel.bounds().is_empty());
    assert!(accel.intersect(&[], &ray).is_none());
    assert!(!accel.occluded(&[], &ray));
    // A shape without primitives (every triangle degenerate, so dropped).
    let shapes = vec![mesh(vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0], vec![[0, 1, 2]])];
    assert_eq!(shapes[0].primitive_count(), 0);
    let accel = Accel::build(&shapes);
    assert!(accel.intersect(&shapes, &ray).is_none());
    assert!(!accel.occluded(&shapes, &ray));
}

/// Degenerate rays (zero or NaN direction) must not panic and hit nothing sensible.
#[test]
fn degenerate_rays_do_not_panic() {
    let mut rng = Sampler::new(16, 0, 0, 0);
    let shapes = vec![random_soup(&mut rng, 100, 0.5)];
    let accel = Accel::build(&shapes);
    for d in [Vec3::ZERO, Vec3::splat(f32::NAN), Vec3::new(f32::INFINITY, 0.0, 0.0)] {
        let ray = Ray::new(Vec3::ZERO, d);
        assert_eq!(accel.intersect(&shapes, &ray).is_some(), brute_force(&shapes, &ray).is_some());
        let _ = accel.occluded(&shapes, &ray);
    }
}
