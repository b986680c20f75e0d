//! Issue 14 §2: a mesh whose triangle winding disagrees with its vertex normals renders like
//! the same mesh wound consistently (pbrt-v4 faces the geometric normal towards the shading
//! normal; Mitsuba 3 renders both windings alike).
//!
//! The scene: a water surface as a smooth heightfield OBJ (vertex normals up) over a diffuse
//! pool floor with a diffuse back wall, lit by a one-sided area light; the heightfield is
//! written twice into `target/mis-wound/`, wound so that its face normals point up (agreeing
//! with the vertex normals) and down (disagreeing). For each water material (dielectric,
//! roughdielectric, conductor, diffuse) both windings are rendered with the path tracer
//! (radiance transport) and with progressive photon mapping (`vcm` mode `ppm`: photons, i.e.
//! importance transport, through the water onto the floor and the wall), and the two
//! windings are z-tested against each other per pixel (`common::z_test`: box filter, one
//! independent sample per pixel per iteration). A fifth case winds the *emitter* both ways
//! (a smooth OBJ whose vertex normals point down, towards the scene): it must emit on its
//! vertex-normal side either way, as in Mitsuba 3 and pbrt-v4.
//!
//! Passes when ≥ 99 % of the pixels have |z| < 3.29 in every channel and the whole-image
//! means agree within 4 standard errors. Runtime: ~3 s on 2 cores (release).

mod common;

use caustic::film::Filter;
use caustic::integrator::{BidirMode, BidirSettings};
use caustic::scene::xml::LoadOptions;
use common::{render_bidir, render_path, repo, z_test, Iterations};
use std::fmt::Write;
use std::path::{Path, PathBuf};

const RES: usize = 32;
const PASS_FRACTION: f64 = 0.99;
const Z_IMAGE_CRIT: f64 = 4.0;
const PATH_SPP: u32 = 128;
const PPM_ITERATIONS: u32 = 64;

/// Heightfield water over [-1, 1]², z = 0.6 + 0.06 sin(2.5x + 0.3) cos 2y, on an 8×8 grid
/// (low-poly: the interpolated normals differ from the face normals by up to ~10°), with the
/// analytic normals (up) as vertex normals. `faces_up` winds the triangles so that the face
/// normal points up too.
fn water_obj(faces_up: bool) -> String {
    let n = 8;
    let mut s = String::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (-1.0 + 2.0 * i as f64 / n as f64, -1.0 + 2.0 * j as f64 / n as f64);
            let z = 0.6 + 0.06 * (2.5 * x + 0.3).sin() * (2.0 * y).cos();
            let dzdx = 0.06 * 2.5 * (2.5 * x + 0.3).cos() * (2.0 * y).cos();
            let dzdy = -0.06 * 2.0 * (2.5 * x + 0.3).sin() * (2.0 * y).sin();
            let _ = writeln!(s, "v {x} {y} {z}");
            let _ = writeln!(s, "vn {} {} 1", -dzdx, -dzdy);
        }
    }
    quads(&mut s, n, faces_up);
    s
}

/// The faces of an (n+1)² vertex grid (row-major, x fastest), counter-clockwise seen from
/// +z when `faces_up`.
fn quads(s: &mut String, n: usize, faces_up: bool) {
    let v = |i: usize, j: usize| j * (n + 1) + i + 1;
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            for [p, q, r] in [[a, b, c], [a, c, d]] {
                let [p, q, r] = if faces_up { [p, q, r] } else { [p, r, q] };
                let _ = writeln!(s, "f {p}//{p} {q}//{q} {r}//{r}");
            }
        }
    }
}

/// A flat 2×2-quad emitter over [-0.6, 0.6]² at z = 2.5 whose vertex normals point down (at
/// the scene); `faces_up` winds it against them.
fn light_obj(faces_up: bool) -> String {
    let n = 2;
    let mut s = String::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (-0.6 + 1.2 * i as f64 / n as f64, -0.6 + 1.2 * j as f64 / n as f64);
            let _ = writeln!(s, "v {x} {y} 2.5\nvn 0 0 -1");
        }
    }
    quads(&mut s, n, faces_up);
    s
}

const WATER_BSDFS: [(&str, &str); 4] = [
    ("dielectric", r#"<bsdf type="dielectric"><float name="int_ior" value="1.33"/></bsdf>"#),
    (
        "roughdielectric",
        r#"<bsdf type="roughdielectric"><float name="alpha" value="0.2"/><float name="int_ior" value="1.33"/></bsdf>"#,
    ),
    ("conductor", r#"<bsdf type="conductor"/>"#),
    ("diffuse", r#"<bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.6, 0.7"/></bsdf>"#),
];

/// Writes the scene (and its OBJs) to `target/mis-wound/NAME.xml`: water with `water_bsdf`,
/// wound with its face normals up (`water_up`) or down, and the light as the mis-windable
/// OBJ (`light_obj`: Some(faces_up)) or a rectangle facing down. The files are kept for the
/// Mitsuba 3 comparison in `bench/RESULTS.md`.
fn write_scene(name: &str, water_bsdf: &str, water_up: bool, light: Option<bool>) -> PathBuf {
    let dir = repo().join("target/mis-wound");
    std::fs::create_dir_all(&dir).unwrap();
    let water = format!("{name}.water.obj");
    std::fs::write(dir.join(&water), water_obj(water_up)).unwrap();
    let emitter = r#"<emitter type="area"><rgb name="radiance" value="6"/></emitter>"#;
    let light_shape = match light {
        Some(up) => {
            let file = format!("{name}.light.obj");
            std::fs::write(dir.join(&file), light_obj(up)).unwrap();
            format!(r#"<shape type="obj"><string name="filename" value="{file}"/>{emitter}</shape>"#)
        }
        None => format!(
            r#"<shape type="rectangle"><transform name="to_world"><scale value="0.6"/><rotate x="1" angle="180"/><translate z="2.5"/></transform>{emitter}</shape>"#
        ),
    };
    let xml = format!(
        r#"<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="{RES}"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, -2.4, 2.8" target="0, 0.1, 0.3" up="0, 0, 1"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/><integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="obj"><string name="filename" value="{water}"/>{water_bsdf}</shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.4"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="1.3"/><rotate x="1" angle="90"/><translate y="1.3" z="1.3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
    </shape>
    {light_shape}
</scene>
"#
    );
    let path = dir.join(format!("{name}.xml"));
    std::fs::write(&path, xml).unwrap();
    path
}

fn load(path: &Path) -> common::Loaded {
    let mut scene = common::load_with(path, &LoadOptions::default());
    scene.filter = Filter::Box;
    scene
}

/// Renders both windings with both estimators and z-tests them; returns the failures.
fn check(case: &str, water_bsdf: &str, light_wound: bool) -> Vec<String> {
    let scenes = [true, false].map(|up| {
        let name = format!("{case}.{}", if up { "wound" } else { "miswound" });
        let (water_up, light) = if light_wound { (true, Some(!up)) } else { (up, None) };
        load(&write_scene(&name, water_bsdf, water_up, light))
    });
    let ppm = BidirSettings { max_depth: 8, radius_factor: 0.03, ..BidirSettings::new(BidirMode::Ppm) };
    let mut failures = Vec::new();
    for estimator in ["path", "ppm"] {
        // Distinct seeds for the two windings: independent renders.
        let render = |scene: &common::Loaded, seed: u64| -> Iterations {
            match estimator {
                "path" => render_path(scene, &scene.job.integrator, PATH_SPP, seed),
                _ => render_bidir(scene, &ppm, PPM_ITERATIONS, seed),
            }
        };
        let (a, b) = (render(&scenes[0], 11), render(&scenes[1], 12));
        let z = z_test(&a, &b);
        let ok = z.pass_fraction >= PASS_FRACTION && z.image_z.abs() < Z_IMAGE_CRIT;
        let line = format!(
            "{case} {estimator}: {:.1}% of pixels pass (worst |z| {:.1} at ({}, {})), means {:.4} (wound) vs {:.4} \
             (mis-wound), ratio {:.3}, image z {:.2}",
            100.0 * z.pass_fraction,
            z.worst.1,
            z.worst.0 % RES,
            z.worst.0 / RES,
            z.means.0,
            z.means.1,
            z.means.1 / z.means.0,
            z.image_z
        );
        eprintln!("{}{line}", if ok { "" } else { "FAILED " });
        if !ok {
            failures.push(line);
        }
    }
    failures
}

#[test]
fn mis_wound_water_renders_like_wound_water() {
    let start = std::time::Instant::now();
    let mut failures = Vec::new();
    for (name, bsdf) in WATER_BSDFS {
        failures.extend(check(name, bsdf, false));
    }
    eprintln!("{:.1} s", start.elapsed().as_secs_f64());
    assert!(failures.is_empty(), "windings disagree:\n{}", failures.join("\n"));
}

#[test]
fn mis_wound_emitter_emits_on_its_vertex_normal_side() {
    let failures = check("emitter", WATER_BSDFS[3].1, true);
    assert!(failures.is_empty(), "windings disagree:\n{}", failures.join("\n"));
}
