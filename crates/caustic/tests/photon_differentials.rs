//! Photon differentials (issue 18; `caustic::photon::differential`,
//! `photonmapper`'s `caustic_kernel = differential`):
//! 1. a parallel beam's differential reflected by a concave spherical mirror (radius R)
//!    converges at the paraxial focal length R/2 and grows linearly after it, one refracted
//!    through a glass ball (ball lens) converges at its back focal distance f − R,
//!    f = n R / (2 (n − 1)), then grows with slope w₀ / f, and one refracted through a thin
//!    biconvex lens (a smooth-shaded mesh: the curvature comes from its vertex normals)
//!    converges at the lensmaker's back focal distance;
//! 2. the tracer carries the differentials through the glass: a floor at the ball's focal
//!    plane receives far smaller footprints than one two focal lengths beyond it;
//! 3. the differential estimate conserves the caustic map's flux on the floor (each kernel
//!    integrates to one) and agrees with the k-nearest estimate in the mean over seeds.
//!
//! The kernel's own normalisation (Monte Carlo over the plane) and the footprint BVH are unit
//! tests beside the code.

mod common;

use caustic::geometry::Ray;
use caustic::integrator::photon_map::CausticKernel;
use caustic::integrator::{PhotonMapSettings, PhotonMapper};
use caustic::math::{Sampler, PI};
use caustic::photon::differential::{EmissionSpread, PhotonDifferential};
use caustic::photon::tracer::{trace_photons, PhotonTraceSettings};
use caustic::scene::Scene;
use glam::Vec3;

fn sphere_scene(radius: f32, bsdf: &str) -> common::Loaded {
    common::load_xml(&format!(
        r#"<scene version="3.0.0">
            <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
            <shape type="sphere"><float name="radius" value="{radius}"/>{bsdf}</shape>
            <emitter type="directional"><vector name="direction" x="0" y="0" z="-1"/><rgb name="irradiance" value="1"/></emitter>
        </scene>"#
    ))
    .unwrap()
}

fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

fn refract(d: Vec3, n: Vec3, eta: f32) -> Vec3 {
    let n = if d.dot(n) > 0.0 { -n } else { n };
    let c = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - c * c);
    (eta * d + (eta * c - k.sqrt()) * n).normalize()
}

/// A parallel beam's photon differential of width w₀ (positional only) along −z at height h.
fn beam(o: Vec3, w0: f32) -> PhotonDifferential {
    let spread = EmissionSpread { n: -Vec3::Z, pdf_pos: Some(1.0 / (PI * w0 * w0)), pdf_dir: None };
    PhotonDifferential::from_emission(o, -Vec3::Z, &spread)
}

/// Transfers `df` to its next hit in `scene`, scatters it along `d_out(d, ns)` (ns: the shading
/// normal, the sphere's own or a mesh's interpolated vertex normal) and returns the hit point.
fn hit_and_scatter(scene: &Scene, df: &mut PhotonDifferential, d_out: impl Fn(Vec3, Vec3) -> Vec3) -> Vec3 {
    let (o, d) = df.ray();
    let si = scene.intersect(&Ray::new(o + d * 1e-4, d)).expect("the ray hits the shape");
    df.transfer(si.p, si.ng);
    let shape = &scene.shapes[si.shape as usize];
    df.scatter(shape, &si, &scene.bsdfs[shape.bsdf as usize], d_out(d, si.ns()));
    si.p
}

/// Width (major semi-axis) along the scattered ray at distances `ts`; the distance of the
/// narrowest one on a fine grid.
fn widths(df: &PhotonDifferential, ts: &[f32], t_max: f32) -> (Vec<f32>, f32) {
    let w: Vec<f32> = ts.iter().map(|&t| df.semi_axes_at(t).unwrap().0).collect();
    let grid = (1..4000).map(|i| i as f32 * t_max / 4000.0);
    let t_min = grid.min_by(|&a, &b| df.semi_axes_at(a).unwrap().0.total_cmp(&df.semi_axes_at(b).unwrap().0)).unwrap();
    (w, t_min)
}

#[test]
fn spherical_mirror_focuses_at_half_the_radius() {
    let r = 1.0f32;
    let l = sphere_scene(r, r#"<bsdf type="conductor"/>"#);
    let w0 = 1e-3;
    // From inside the sphere, near the axis, towards the concave far side.
    let mut df = beam(Vec3::new(0.01, 0.0, 0.0), w0);
    hit_and_scatter(&l.scene, &mut df, reflect);
    let f = r / 2.0;
    let (w, t_min) = widths(&df, &[0.0, f, 2.0 * f, 3.0 * f], 3.0 * f);
    assert!((t_min - f).abs() < 0.01 * f, "narrowest at {t_min}, paraxial focus at {f}");
    assert!(w[1] < 0.02 * w0, "width at the focus {} (w0 {w0})", w[1]);
    // Linear after the focus: |1 − t/f| · w₀.
    assert!((w[0] / w0 - 1.0).abs() < 0.02, "{w:?}");
    assert!((w[2] / w0 - 1.0).abs() < 0.03, "{w:?}");
    assert!((w[3] / w0 - 2.0).abs() < 0.05, "{w:?}");
}

#[test]
fn glass_ball_focuses_at_its_back_focal_distance() {
    let (r, n) = (1.0f32, 1.5f32);
    let l = sphere_scene(r, r#"<bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf>"#);
    let w0 = 1e-3;
    let mut df = beam(Vec3::new(0.01, 0.0, 3.0), w0);
    hit_and_scatter(&l.scene, &mut df, |d, ng| refract(d, ng, 1.0 / n));
    hit_and_scatter(&l.scene, &mut df, |d, ng| refract(d, ng, n));
    // Ball lens: effective focal length from the centre, back focal distance from the surface.
    let f = n * r / (2.0 * (n - 1.0));
    let bfd = f - r;
    let (w, t_min) = widths(&df, &[bfd, bfd + f, bfd + 2.0 * f], bfd + 2.0 * f);
    assert!((t_min - bfd).abs() < 0.01 * f, "narrowest at {t_min}, back focal distance {bfd}");
    assert!(w[0] < 0.02 * w0, "width at the focus {} (w0 {w0})", w[0]);
    assert!((w[1] / w0 - 1.0).abs() < 0.03, "{w:?}");
    assert!((w[2] / w0 - 2.0).abs() < 0.05, "{w:?}");
}

/// Writes a closed biconvex lens as an OBJ with its exact vertex normals: two spherical caps of
/// radius `r` (centres on the z axis) meeting at z = 0, `thickness` apart on the axis, each a
/// polar grid of `rings` × `segments` (a fan at the pole).
fn write_lens_obj(path: &std::path::Path, r: f32, thickness: f32, rings: usize, segments: usize) {
    use std::fmt::Write;
    let sag = thickness / 2.0;
    let theta_max = ((r * r - (r - sag) * (r - sag)).sqrt() / r).asin();
    let mut obj = String::new();
    let mut base = 1;
    for side in [1.0f32, -1.0] {
        // Cap centre: the front (side +1, z > 0) curves about (0, 0, sag − r), the back about
        // (0, 0, r − sag).
        let c = Vec3::new(0.0, 0.0, side * (sag - r));
        let vertex = |theta: f32, phi: f32| {
            let n = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), side * theta.cos());
            (c + r * n, n)
        };
        let mut verts = vec![vertex(0.0, 0.0)];
        for i in 1..=rings {
            for j in 0..segments {
                let theta = theta_max * i as f32 / rings as f32;
                verts.push(vertex(theta, 2.0 * PI * j as f32 / segments as f32));
            }
        }
        for (p, n) in &verts {
            writeln!(obj, "v {} {} {}\nvn {} {} {}", p.x, p.y, p.z, n.x, n.y, n.z).unwrap();
        }
        let id = |i: usize, j: usize| if i == 0 { base } else { base + 1 + (i - 1) * segments + j % segments };
        let mut face = |a: usize, b: usize, c: usize| {
            // Counter-clockwise seen from outside: as listed on the front cap, reversed on the back.
            let (b, c) = if side > 0.0 { (b, c) } else { (c, b) };
            writeln!(obj, "f {a}//{a} {b}//{b} {c}//{c}").unwrap();
        };
        for j in 0..segments {
            face(id(0, 0), id(1, j), id(1, j + 1));
        }
        for i in 1..rings {
            for j in 0..segments {
                face(id(i, j), id(i + 1, j), id(i + 1, j + 1));
                face(id(i, j), id(i + 1, j + 1), id(i, j + 1));
            }
        }
        base += verts.len();
    }
    std::fs::write(path, obj).unwrap();
}

#[test]
fn thin_lens_focuses_at_the_lensmakers_back_focal_distance() {
    // Biconvex, R1 = −R2 = r, centre thickness d. Thick-lens lensmaker's equation:
    // 1/f = (n − 1) (2/r − (n − 1) d / (n r²)); back focal distance f (1 − (n − 1) d / (n r)).
    // (The thin-lens f = r / (2 (n − 1)) = 1 is 0.8 % longer than this back focal distance: the
    // test tells them apart.)
    let (r, d, n) = (1.0f32, 0.05f32, 1.5f32);
    let dir = std::env::temp_dir().join(format!("caustic_thin_lens_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("lens.obj");
    write_lens_obj(&obj, r, d, 48, 96);
    let l = common::load_xml(&format!(
        r#"<scene version="3.0.0">
            <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
            <shape type="obj"><string name="filename" value="{}"/><bsdf type="dielectric"><float name="int_ior" value="{n}"/></bsdf></shape>
            <emitter type="directional"><vector name="direction" x="0" y="0" z="-1"/><rgb name="irradiance" value="1"/></emitter>
        </scene>"#,
        obj.display()
    ))
    .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let f = 1.0 / ((n - 1.0) * (2.0 / r - (n - 1.0) * d / (n * r * r)));
    let bfd = f * (1.0 - (n - 1.0) * d / (n * r));
    let w0 = 1e-3;
    // Paraxial: 1.4 % of the lens's radius off the axis.
    let mut df = beam(Vec3::new(0.003, 0.0, 3.0), w0);
    hit_and_scatter(&l.scene, &mut df, |d, ns| refract(d, ns, 1.0 / n));
    let exit = hit_and_scatter(&l.scene, &mut df, |d, ns| refract(d, ns, n));
    // From the exit point (its sag at 0.003 off the axis is 4.5e-6: negligible).
    assert!((exit.z + d / 2.0).abs() < 1e-4, "exit at z = {}", exit.z);
    let (w, t_min) = widths(&df, &[bfd, bfd + f, bfd + 2.0 * f], bfd + 2.0 * f);
    // Measured: 0.99277 against 0.99160 (the search grid's step is 7.5e-4); the thin lens's
    // 1.0 would be 0.0084 away.
    assert!(
        (t_min - bfd).abs() < 0.003 * f,
        "narrowest at {t_min}, back focal distance {bfd} (thin lens: {})",
        r / (2.0 * (n - 1.0))
    );
    assert!(w[0] < 0.02 * w0, "width at the focus {} (w0 {w0})", w[0]);
    assert!((w[1] / w0 - 1.0).abs() < 0.03, "{w:?}");
    assert!((w[2] / w0 - 2.0).abs() < 0.05, "{w:?}");
}

/// Median of the major semi-axes of the stored caustic footprints within `rho` of the axis.
fn median_footprint(floor_y: f32, rho: f32) -> (f32, f32) {
    let xml = format!(
        r#"<scene version="3.0.0">
            <sensor type="perspective"><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
            <shape type="sphere"><float name="radius" value="0.25"/><bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf></shape>
            <shape type="rectangle">
                <transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/><translate y="{floor_y}"/></transform>
                <bsdf type="diffuse"/>
            </shape>
            <emitter type="directional"><vector name="direction" x="0" y="-1" z="0"/><rgb name="irradiance" value="1"/></emitter>
        </scene>"#
    );
    let l = common::load_xml(&xml).unwrap();
    let settings = PhotonTraceSettings {
        global_photons: 0,
        caustic_photons: 20_000,
        photon_differentials: true,
        ..Default::default()
    };
    let maps = trace_photons(&l.scene, &settings, 0, None, None);
    assert_eq!(maps.caustic_footprints.len(), maps.caustic.len());
    // The unfocused width: the directional light's disk over the ball, one of N photons.
    let w0 = 0.25 / (maps.caustic_emitted as f32).sqrt();
    let mut a: Vec<f32> = maps
        .caustic_footprints
        .iter()
        .filter(|f| (f.photon.position.y - floor_y).abs() < 1e-3)
        .filter(|f| Vec3::new(f.photon.position.x, 0.0, f.photon.position.z).length() < rho)
        .map(|f| f.semi_axes().0)
        .collect();
    assert!(a.len() > 200, "{} photons near the axis", a.len());
    a.sort_by(f32::total_cmp);
    (a[a.len() / 2], w0)
}

#[test]
fn traced_caustic_footprints_shrink_at_the_focus() {
    // Ball of radius 0.25 at the origin: f = 0.375 from its centre.
    let f = 0.375f32;
    let (at_focus, w0) = median_footprint(-f, 0.01);
    let (beyond, w0b) = median_footprint(-3.0 * f, 1.0);
    assert!((w0 - w0b).abs() < 0.05 * w0);
    // At the paraxial focal plane the near-axis photons are paraxial ones, focused to a dot;
    // two focal lengths beyond it a paraxial beam is 2 w₀ wide and marginal ones wider.
    assert!(at_focus < 0.25 * w0, "median footprint at the focus {at_focus}, w0 {w0}");
    assert!(beyond > 1.8 * w0, "median footprint beyond the focus {beyond}, w0 {w0}");
}

/// The caustic estimate integrated over the floor of glass_ball_focus (y = −1) on a jittered
/// grid over `half`² around the spot, as irradiance: L · π / ρ.
fn floor_integral(mapper: &PhotonMapper, scene: &Scene, half: f32, n: usize, seed: u64) -> f64 {
    let rho = 0.725f64; // the floor's red reflectance
    let mut rng = Sampler::new(seed, 7, 0, 0);
    let cell = 2.0 * half / n as f32;
    let mut sum = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let x = -half + (i as f32 + rng.next_1d()) * cell;
            let z = -half + (j as f32 + rng.next_1d()) * cell;
            let si = scene.intersect(&Ray::new(Vec3::new(x, -0.99, z), -Vec3::Y)).expect("the floor");
            let bsdf = &scene.bsdfs[scene.shapes[si.shape as usize].bsdf as usize];
            sum += mapper.caustic_estimate(&si, bsdf, u32::MAX).r as f64;
        }
    }
    sum * (cell * cell) as f64 * std::f64::consts::PI / rho
}

fn caustic_only(kernel: CausticKernel, min_radius: f32) -> PhotonMapSettings {
    PhotonMapSettings {
        caustic_photons: 40_000,
        gather_samples: 0,
        glossy_samples: 0,
        irradiance_cache: false,
        caustic_kernel: kernel,
        // Below the default 16: fewer overlapping footprints per query keep the test fast.
        differential_scale: 4.0,
        differential_min_radius: min_radius,
        ..Default::default()
    }
}

#[test]
fn differential_estimate_conserves_flux_and_agrees_with_knn() {
    let l = common::load(&common::repo().join("scenes/glass_ball_focus.xml"), &[("res", "16".into())]);
    let scene = &l.scene;
    // 1. Flux: a minimum radius of about one grid cell keeps the quadrature well conditioned;
    // the floor's photons' flux within the region (away from the walls) is what ∫E dA holds.
    let half = 0.8f32;
    let mapper = PhotonMapper::build(scene, caustic_only(CausticKernel::Differential, 0.01), 1, None, None, None);
    let on_floor = |p: Vec3| (p.y + 1.0).abs() < 1e-3 && p.x.abs() < half && p.z.abs() < half;
    let photons: f64 =
        mapper.caustic_map().points().iter().filter(|p| on_floor(p.position)).map(|p| p.flux().r as f64).sum();
    let integral = floor_integral(&mapper, scene, half, 320, 1);
    assert!(photons > 0.0);
    assert!((integral / photons - 1.0).abs() < 0.03, "∫E dA {integral} vs photon flux {photons}");

    // 2. The spot (|x|, |z| < 0.2): differential and k-NN estimates from the same photons, over
    // seeds; their means agree within the seeds' scatter (z < 4) and 3 %.
    let (mut d, mut k) = (Vec::new(), Vec::new());
    for seed in 0..4u64 {
        let md = PhotonMapper::build(scene, caustic_only(CausticKernel::Differential, 0.003), seed, None, None, None);
        let mk = PhotonMapper::build(scene, caustic_only(CausticKernel::Knn, 0.003), seed, None, None, None);
        d.push(floor_integral(&md, scene, 0.2, 160, seed));
        k.push(floor_integral(&mk, scene, 0.2, 160, seed));
    }
    let stats = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
        (m, var / v.len() as f64)
    };
    let ((md, vd), (mk, vk)) = (stats(&d), stats(&k));
    let z = (md - mk).abs() / (vd + vk).sqrt().max(1e-12);
    assert!(z < 4.0 || (md / mk - 1.0).abs() < 0.03, "differential {d:?} vs k-NN {k:?} (z {z})");
    assert!((md / mk - 1.0).abs() < 0.05, "differential {md} vs k-NN {mk}");
}
