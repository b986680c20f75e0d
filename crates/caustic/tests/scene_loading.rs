//! The Mitsuba XML loader on valid input: the built-in and shipped scenes, transform order,
//! `$name` defaults and overrides, `<ref>`, includes, OBJ/PLY meshes, instances, emitters.

use caustic::bsdf::Bsdf;
use caustic::light::Light;
use caustic::scene::builtin::{DEFAULT_SCENE_NAME, DEFAULT_SCENE_XML};
use caustic::scene::xml::{load_file, load_str, LoadOptions, Loaded};
use caustic::shape::Geometry;
use glam::{Vec2, Vec3};
use std::path::{Path, PathBuf};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caustic-scene-loading-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A scene with a tiny camera around the given body.
fn scene(body: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film>
    </sensor>
{body}
</scene>"#
    )
}

fn load(xml: &str, dir: &Path) -> Loaded {
    match load_str(xml, "test.xml", dir, &LoadOptions::default()) {
        Ok(l) => l,
        Err(e) => panic!("scene failed to load: {e}\n{xml}"),
    }
}

/// The integrator settings the file asks for (built by the job layer's registry).
fn settings(l: &Loaded) -> caustic::integrator::IntegratorSettings {
    caustic::job::registry::settings(&caustic::job::file_integrator(l.integrator.as_ref())).unwrap()
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

fn disk_origin(l: &Loaded, i: usize) -> Vec3 {
    match &l.scene.shapes[i].geometry {
        Geometry::Disk(d) => d.to_world.point(Vec3::ZERO),
        g => panic!("expected a disk, got {g:?}"),
    }
}

#[test]
fn default_scene_loads() {
    let l = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, &repo_root().join("scenes"), &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let s = &l.scene;
    assert_eq!(s.shapes.len(), 7);
    assert_eq!(s.lights.len(), 1);
    assert_eq!((s.camera.width, s.camera.height, l.spp), (256, 256, 64));
    assert!(
        matches!(&settings(&l), caustic::integrator::IntegratorSettings::Path(p) if p.max_depth == 16 && p.rr_depth == 5)
    );
    let light_shape = s.shapes.iter().position(|sh| sh.light.is_some()).unwrap();
    assert!(matches!(&s.lights[0], Light::Area(a) if a.shape as usize == light_shape));
    // The light: a 0.3 × 0.3 rectangle (scale 0.15 of [-1,1]²) facing down at y = 0.99.
    assert!((s.shapes[light_shape].surface_area() - 0.09).abs() < 1e-5);
    let glass = s.shapes.iter().find(|sh| sh.name == "glass_sphere").unwrap();
    assert!(matches!(s.bsdfs[glass.bsdf as usize], Bsdf::Dielectric(_)));
    match &glass.geometry {
        Geometry::Sphere(sp) => assert!(close(sp.center, Vec3::new(0.25, -0.6, 0.1)) && (sp.radius - 0.4).abs() < 1e-6),
        g => panic!("{g:?}"),
    }
}

#[test]
fn defaults_and_overrides() {
    let opts = LoadOptions { defaults: vec![("spp".into(), "16".into()), ("res".into(), "32".into())] };
    let l = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, &repo_root().join("scenes"), &opts).unwrap();
    assert_eq!((l.scene.camera.width, l.spp), (32, 16));
    // An override nobody uses is a warning, not an error.
    let opts = LoadOptions { defaults: vec![("nothing".into(), "1".into())] };
    let l = load_str(DEFAULT_SCENE_XML, DEFAULT_SCENE_NAME, &repo_root().join("scenes"), &opts).unwrap();
    assert!(l.warnings.iter().any(|w| w.contains("'nothing'")), "{:?}", l.warnings);
    // $name inside a longer value, and a default that refers to an earlier one.
    let xml = scene(
        r#"<default name="r" value="0.25"/><default name="c" value="$r, 0, 1"/>
        <shape type="sphere"><point name="center" value="$c"/><float name="radius" value="$r"/></shape>"#,
    );
    let l = load(&xml, Path::new("."));
    match &l.scene.shapes[0].geometry {
        Geometry::Sphere(s) => assert!(close(s.center, Vec3::new(0.25, 0.0, 1.0)) && s.radius == 0.25),
        g => panic!("{g:?}"),
    }
}

#[test]
fn transforms_compose_in_mitsuba_order() {
    let xml = scene(
        r#"
        <shape type="disk"><transform name="to_world"><translate x="1"/><scale value="2"/></transform></shape>
        <shape type="disk"><transform name="to_world"><scale value="2"/><translate x="1"/></transform></shape>
        <shape type="disk"><transform name="to_world"><translate value="1, 0, 0"/><rotate z="1" angle="90"/><translate y="3"/></transform></shape>
        <shape type="disk"><transform name="to_world"><matrix value="1 0 0 5  0 1 0 6  0 0 1 7  0 0 0 1"/></transform></shape>
        <shape type="disk"><transform name="to_world"><scale x="2" y="3"/><matrix value="0 -1 0  1 0 0  0 0 1"/></transform></shape>
    "#,
    );
    let l = load(&xml, Path::new("."));
    // translate then scale: (0,0,0) -> (1,0,0) -> (2,0,0).
    assert!(close(disk_origin(&l, 0), Vec3::new(2.0, 0.0, 0.0)));
    // scale then translate: (0,0,0) -> (0,0,0) -> (1,0,0).
    assert!(close(disk_origin(&l, 1), Vec3::new(1.0, 0.0, 0.0)));
    // (1,0,0) rotated 90° about z is (0,1,0), then +3 in y.
    assert!(close(disk_origin(&l, 2), Vec3::new(0.0, 4.0, 0.0)));
    // Row-major matrix: the translation is the last column.
    assert!(close(disk_origin(&l, 3), Vec3::new(5.0, 6.0, 7.0)));
    // 3x3 row-major after a scale: x = (1,0,0) -> (2,0,0) -> rotate: (0, 2, 0).
    match &l.scene.shapes[4].geometry {
        Geometry::Disk(d) => {
            assert!(close(d.to_world.vector(Vec3::X), Vec3::new(0.0, 2.0, 0.0)));
            assert!(close(d.to_world.vector(Vec3::Y), Vec3::new(-3.0, 0.0, 0.0)));
        }
        g => panic!("{g:?}"),
    }
}

#[test]
fn lookat_and_camera_parameters() {
    let xml = r#"<scene version="3.0.0">
        <sensor type="thinlens">
            <float name="fov" value="30"/><string name="fov_axis" value="y"/>
            <float name="aperture_radius" value="0.1"/><float name="focus_distance" value="4"/>
            <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
            <sampler type="independent"><integer name="sample_count" value="7"/><integer name="seed" value="3"/></sampler>
            <film type="hdrfilm"><integer name="width" value="20"/><integer name="height" value="10"/>
                <rfilter type="tent"/><string name="pixel_format" value="rgb"/></film>
        </sensor>
    </scene>"#;
    let l = load(xml, Path::new("."));
    let c = &l.scene.camera;
    assert!(close(c.to_world.point(Vec3::ZERO), Vec3::new(0.0, 0.0, 5.0)));
    assert!(close(c.to_world.vector(Vec3::Z), Vec3::new(0.0, 0.0, -1.0)));
    assert!((c.tan_half.y - 15f32.to_radians().tan()).abs() < 1e-5);
    assert!((c.tan_half.x - 2.0 * c.tan_half.y).abs() < 1e-5);
    assert_eq!((c.aperture_radius, c.focus_distance), (0.1, 4.0));
    assert_eq!((l.spp, l.seed), (7, 3));
    assert_eq!(l.scene.filter, caustic::film::Filter::Tent { radius: 1.0 });
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    // focal_length: Mitsuba's diagonal fov on 36x24 mm film.
    let xml = r#"<scene version="3.0.0"><sensor type="perspective"><string name="focal_length" value="50mm"/>
        <film type="hdrfilm"><integer name="width" value="36"/><integer name="height" value="24"/></film></sensor></scene>"#;
    let l = load(xml, Path::new("."));
    assert!((l.scene.camera.tan_half.x - 36.0 / 100.0).abs() < 1e-4, "{:?}", l.scene.camera.tan_half);
}

#[test]
fn refs_share_bsdfs_and_forward_refs_work() {
    let xml = scene(
        r#"
        <shape type="sphere"><ref id="later"/></shape>
        <bsdf type="roughconductor" id="metal"><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/>
            <string name="material" value="none"/></bsdf>
        <shape type="rectangle"><ref id="metal"/></shape>
        <shape type="cube"><ref name="bsdf" id="metal"/></shape>
        <bsdf type="twosided" id="later"><bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.1, 0.2, 0.3"/>
            <string name="int_ior" value="acrylic glass"/></bsdf></bsdf>
        <alias id="metal" as="metal2"/>
        <shape type="disk"><ref id="metal2"/></shape>
    "#,
    );
    let l = load(&xml, Path::new("."));
    let s = &l.scene;
    assert_eq!(s.shapes[1].bsdf, s.shapes[2].bsdf);
    assert_eq!(s.shapes[1].bsdf, s.shapes[3].bsdf);
    assert!(matches!(s.bsdfs[s.shapes[1].bsdf as usize], Bsdf::RoughConductor(_)));
    assert!(matches!(s.bsdfs[s.shapes[0].bsdf as usize], Bsdf::TwoSided(_)));
}

#[test]
fn every_bsdf_type_loads() {
    let xml = scene(
        r#"
        <bsdf type="diffuse" id="a"><spectrum name="reflectance" value="400:0.5, 700:0.5"/></bsdf>
        <bsdf type="dielectric" id="b"><string name="int_ior" value="water"/><float name="ext_ior" value="1"/></bsdf>
        <bsdf type="thindielectric" id="c"/>
        <bsdf type="conductor" id="d"><rgb name="eta" value="0.2, 0.9, 1.1"/><rgb name="k" value="3.9, 2.4, 2.2"/></bsdf>
        <bsdf type="roughconductor" id="e"><float name="alpha_u" value="0.1"/><float name="alpha_v" value="0.3"/></bsdf>
        <bsdf type="roughdielectric" id="f"><string name="distribution" value="ggx"/><float name="alpha" value="0.3"/></bsdf>
        <bsdf type="plastic" id="g"><boolean name="nonlinear" value="true"/></bsdf>
        <bsdf type="roughplastic" id="h"><float name="alpha" value="0.05"/></bsdf>
        <bsdf type="twosided" id="i"><ref id="a"/><ref id="g"/></bsdf>
        <bsdf type="mask" id="j"><float name="opacity" value="0.3"/><ref id="a"/></bsdf>
    "#,
    );
    let l = load(&xml, Path::new("."));
    assert_eq!(l.scene.bsdfs.len(), 10);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    match &l.scene.bsdfs[0] {
        Bsdf::Diffuse(d) => {
            let c = d.reflectance.eval(Vec2::ZERO);
            assert!((c.r - 0.5).abs() < 0.05 && (c.g - 0.5).abs() < 0.05 && (c.b - 0.5).abs() < 0.05, "{c:?}");
        }
        b => panic!("{b:?}"),
    }
}

#[test]
fn includes_resolve_relative_to_the_including_file() {
    let dir = temp_dir("include");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(
        dir.join("main.xml"),
        scene(r#"<include filename="sub/a.xml"/><shape type="sphere"><ref id="red"/></shape>"#),
    )
    .unwrap();
    std::fs::write(
        dir.join("sub/a.xml"),
        r#"<scene version="3.0.0"><include filename="b.xml"/><shape type="ply"><string name="filename" value="tri.ply"/></shape></scene>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("sub/b.xml"),
        r#"<bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.8, 0.1, 0.1"/></bsdf>"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("sub/tri.ply"),
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    )
    .unwrap();
    let l = load_file(&dir.join("main.xml"), &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(l.scene.shapes.len(), 2);
    assert!(matches!(&l.scene.shapes[0].geometry, Geometry::Mesh(m) if m.indices.len() == 1));
    let _ = std::fs::remove_dir_all(&dir);
}

const PLY_HEADER_BODY: &str = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
const QUAD: [[f32; 8]; 4] = [
    [0., 0., 0., 0., 0., 1., 0., 0.],
    [1., 0., 0., 0., 0., 1., 1., 0.],
    [1., 1., 0., 0., 0., 1., 1., 1.],
    [0., 1., 0., 0., 0., 1., 0., 1.],
];

/// A quad as a triangle (0,1,2) plus a degenerate triangle (0,0,1).
fn write_meshes(dir: &Path) {
    let mut ascii = format!("ply\nformat ascii 1.0\n{PLY_HEADER_BODY}");
    for v in QUAD {
        ascii += &v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" ");
        ascii += "\n";
    }
    ascii += "3 0 1 2\n3 0 0 1\n";
    std::fs::write(dir.join("quad_ascii.ply"), ascii).unwrap();
    for (name, be) in [("quad_le.ply", false), ("quad_be.ply", true)] {
        let fmt = if be { "binary_big_endian" } else { "binary_little_endian" };
        let mut b = format!("ply\nformat {fmt} 1.0\n{PLY_HEADER_BODY}").into_bytes();
        for v in QUAD {
            for x in v {
                b.extend_from_slice(&if be { x.to_be_bytes() } else { x.to_le_bytes() });
            }
        }
        for f in [[0i32, 1, 2], [0, 0, 1]] {
            b.push(3);
            for i in f {
                b.extend_from_slice(&if be { i.to_be_bytes() } else { i.to_le_bytes() });
            }
        }
        std::fs::write(dir.join(name), b).unwrap();
    }
    std::fs::write(
        dir.join("quad.obj"),
        "# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf 1/1/1 1/1/1 2/2/1\n",
    )
    .unwrap();
}

#[test]
fn obj_and_ply_meshes_load_with_normals_and_uvs() {
    let dir = temp_dir("meshes");
    write_meshes(&dir);
    let mut body = String::new();
    for (ty, f) in [("ply", "quad_ascii.ply"), ("ply", "quad_le.ply"), ("ply", "quad_be.ply"), ("obj", "quad.obj")] {
        body += &format!(
            r#"<shape type="{ty}"><string name="filename" value="{f}"/><transform name="to_world"><translate z="2"/></transform></shape>"#
        );
    }
    body += r#"<shape type="obj"><string name="filename" value="quad.obj"/><boolean name="face_normals" value="true"/>
        <boolean name="flip_tex_coords" value="false"/></shape>"#;
    let l = load(&scene(&body), &dir);
    for (i, sh) in l.scene.shapes.iter().enumerate() {
        let Geometry::Mesh(m) = &sh.geometry else { panic!("{:?}", sh.geometry) };
        assert_eq!(m.indices.len(), if i < 3 { 1 } else { 2 }, "mesh {i}");
        assert_eq!(m.uvs.len(), m.positions.len(), "mesh {i}");
        if i < 4 {
            assert_eq!(m.normals.len(), m.positions.len(), "mesh {i}");
            assert!(m.normals.iter().all(|n| close(*n, Vec3::Z)), "mesh {i}");
            assert!(m.positions.iter().all(|p| p.z == 2.0), "mesh {i}");
        } else {
            assert!(m.normals.is_empty(), "face_normals drops vertex normals");
        }
        let p1 =
            m.positions.iter().position(|p| close(*p, Vec3::new(1.0, 0.0, if i < 4 { 2.0 } else { 0.0 }))).unwrap();
        // OBJ flips v by default (Mitsuba's flip_tex_coords); PLY keeps it.
        let want = if i == 3 { Vec2::new(1.0, 1.0) } else { Vec2::new(1.0, 0.0) };
        assert!((m.uvs[p1] - want).length() < 1e-6, "mesh {i}: {:?}", m.uvs[p1]);
    }
    // One warning per mesh counting its degenerate triangles.
    let degenerate: Vec<_> = l.warnings.iter().filter(|w| w.contains("dropped 1 degenerate")).collect();
    assert_eq!(degenerate.len(), 5, "{:?}", l.warnings);
    assert!(degenerate[0].contains("test.xml:"), "{}", degenerate[0]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn non_manifold_meshes_load() {
    // Three triangles share the edge (0,1); a fourth touches the mesh at a single vertex.
    let dir = temp_dir("non_manifold");
    std::fs::write(
        dir.join("fan.obj"),
        "v 0 0 0\nv 1 0 0\nv 0.5 1 0\nv 0.5 -1 0\nv 0.5 0 1\nv 2 0 0\nv 2 1 0\nf 1 2 3\nf 1 2 4\nf 2 1 5\nf 2 6 7\n",
    )
    .unwrap();
    let l = load(&scene(r#"<shape type="obj"><string name="filename" value="fan.obj"/></shape>"#), &dir);
    let Geometry::Mesh(m) = &l.scene.shapes[0].geometry else { panic!() };
    assert_eq!(m.indices.len(), 4);
    assert!(m.normals.iter().all(|n| n.is_finite()));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn instances_share_their_group_and_hit_where_world_copies_would() {
    // A group of a sphere and a mesh, instanced with a translation and with a scale and a
    // rotation, against the same four shapes written out in world space.
    let group = r#"<shape type="sphere"><float name="radius" value="0.5"/></shape>
            <shape type="rectangle"><transform name="to_world"><translate z="1"/></transform></shape>"#;
    let t1 = r#"<transform name="to_world"><translate x="3"/></transform>"#;
    let t2 = r#"<transform name="to_world"><scale value="2"/><rotate y="1" angle="90"/></transform>"#;
    let instanced = scene(&format!(
        r#"<shape type="shapegroup" id="pair">{group}</shape>
        <shape type="instance"><ref id="pair"/>{t1}</shape>
        <shape type="instance"><ref id="pair"/>{t2}</shape>"#
    ));
    let flat = scene(
        r#"<shape type="sphere"><point name="center" x="3" y="0" z="0"/><float name="radius" value="0.5"/></shape>
        <shape type="rectangle"><transform name="to_world"><translate z="1"/><translate x="3"/></transform></shape>
        <shape type="sphere"><float name="radius" value="1"/></shape>
        <shape type="rectangle"><transform name="to_world"><translate z="1"/><scale value="2"/><rotate y="1" angle="90"/></transform></shape>"#,
    );
    let (a, b) = (load(&instanced, Path::new(".")), load(&flat, Path::new(".")));
    // The group is built once, whatever the number of instances.
    assert_eq!(a.scene.shapes.len(), 2);
    assert_eq!(a.scene.accel.instance_counts(), (2, 1));
    assert!((a.scene.bounds.min - b.scene.bounds.min).abs().max_element() < 1e-4, "{:?}", a.scene.bounds);
    assert!((a.scene.bounds.max - b.scene.bounds.max).abs().max_element() < 1e-4, "{:?}", a.scene.bounds);
    let mut rng = caustic::math::Sampler::new(3, 0, 0, 0);
    let mut hits = 0;
    for _ in 0..20_000 {
        let o = Vec3::new(rng.next_1d() * 10.0 - 3.0, rng.next_1d() * 6.0 - 3.0, rng.next_1d() * 10.0 - 5.0);
        let d = caustic::math::warp::square_to_uniform_sphere(rng.next_2d());
        let ray = caustic::geometry::Ray::new(o, d);
        match (a.scene.intersect(&ray), b.scene.intersect(&ray)) {
            (None, None) => {}
            (Some(x), Some(y)) => {
                hits += 1;
                let what = format!("ray {o:?} {d:?}: {x:?} vs {y:?}");
                assert!((x.t - y.t).abs() < 1e-3 * y.t.max(1.0), "{what}");
                assert!((x.p - y.p).length() < 1e-3 * y.t.max(1.0), "{what}");
                assert!(x.ng.dot(y.ng) > 0.9999 && x.sh_frame.n.dot(y.sh_frame.n) > 0.9999, "{what}");
                // A sphere's (u, v) and tangent turn with its instance (as in Mitsuba 3); a
                // world-space caustic sphere has no rotation, so compare those on the meshes.
                let mesh = matches!(a.scene.shapes[x.shape as usize].geometry, Geometry::Mesh(_));
                assert!(!mesh || (x.uv - y.uv).abs().max_element() < 1e-3, "{what}");
                assert!(!mesh || (x.sh_frame.s - y.sh_frame.s).length() < 1e-3, "{what}");
                let (wx, wy) = (x.sh_frame.to_world(x.wi), y.sh_frame.to_world(y.wi));
                assert!((wx - y.sh_frame.to_world(y.wi)).length() < 1e-3 && (wx + d).length() < 1e-3, "{what}: {wy:?}");
                assert_eq!(x.winding_flipped, y.winding_flipped, "{what}");
                assert_eq!(a.scene.shapes[x.shape as usize].bsdf, b.scene.shapes[y.shape as usize].bsdf);
            }
            (x, y) => {
                // Only grazing rays may disagree (a hit within rounding of an edge).
                let t = x.or(y).unwrap();
                let g = t.ng.dot(d).abs();
                assert!(g < 1e-3, "ray {o:?} {d:?}: one scene hits, the other misses ({t:?})");
            }
        }
        let dist = 4.0;
        assert_eq!(a.scene.occluded(o, d, d, dist), b.scene.occluded(o, d, d, dist), "occlusion of {o:?} along {d:?}");
    }
    assert!(hits > 2000, "{hits} hits");
}

#[test]
fn emitters_load() {
    let dir = temp_dir("emitters");
    let sky: Vec<caustic::Color> = (0..8).map(|i| caustic::Color::splat(i as f32)).collect();
    caustic::image_io::write_image(&dir.join("sky.exr"), 4, 2, &sky, 0.0).unwrap();
    let xml = scene(
        r#"
        <emitter type="point"><point name="position" x="1" y="2" z="3"/><rgb name="intensity" value="5"/></emitter>
        <emitter type="spot"><transform name="to_world"><lookat origin="0,1,0" target="0,0,0"/></transform>
            <float name="cutoff_angle" value="30"/></emitter>
        <emitter type="directional"><vector name="direction" x="0" y="-2" z="0"/><spectrum name="irradiance" value="2"/></emitter>
        <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
        <emitter type="envmap"><string name="filename" value="sky.exr"/><float name="scale" value="2"/></emitter>
        <shape type="sphere"><emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter></shape>
    "#,
    );
    let l = load(&xml, &dir);
    let s = &l.scene;
    assert_eq!(s.lights.len(), 6);
    assert!(matches!(&s.lights[0], Light::Point(p) if close(p.position, Vec3::new(1.0, 2.0, 3.0))));
    match &s.lights[1] {
        Light::Spot(sp) => {
            assert!((sp.cutoff_angle - 30f32.to_radians()).abs() < 1e-6);
            assert!((sp.beam_width - 22.5f32.to_radians()).abs() < 1e-6);
            assert!(close(sp.frame.n, Vec3::new(0.0, -1.0, 0.0)));
        }
        l => panic!("{l:?}"),
    }
    assert!(matches!(&s.lights[2], Light::Directional(d) if close(d.direction, Vec3::new(0.0, -1.0, 0.0))));
    assert!(matches!(&s.lights[4], Light::Envmap(e) if e.scale == 2.0 && e.bitmap.width == 4));
    assert_eq!(s.shapes[0].light, Some(5));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bitmap_textures_and_normal_maps() {
    let dir = temp_dir("textures");
    let img =
        image::RgbImage::from_fn(
            2,
            2,
            |x, _| if x == 0 { image::Rgb([255, 255, 255]) } else { image::Rgb([128, 128, 255]) },
        );
    img.save(dir.join("t.png")).unwrap();
    let xml = scene(
        r#"
        <texture type="bitmap" id="tex"><string name="filename" value="t.png"/></texture>
        <bsdf type="diffuse" id="d"><ref name="reflectance" id="tex"/></bsdf>
        <bsdf type="normalmap" id="n">
            <texture name="normalmap" type="bitmap"><string name="filename" value="t.png"/><boolean name="raw" value="true"/></texture>
            <ref id="d"/>
        </bsdf>
        <bsdf type="roughplastic" id="r"><texture type="bitmap" name="alpha"><string name="filename" value="t.png"/>
            <string name="filter_type" value="nearest"/></texture></bsdf>
    "#,
    );
    let l = load(&xml, &dir);
    assert_eq!(l.scene.bsdfs.len(), 3);
    match &l.scene.bsdfs[0] {
        Bsdf::Diffuse(d) => {
            // sRGB-decoded: 128/255 -> about 0.216.
            let caustic::texture::Texture::Bitmap(b) = &d.reflectance else { panic!() };
            assert!((b.data[1].r - 0.2158).abs() < 1e-3, "{:?}", b.data[1]);
        }
        b => panic!("{b:?}"),
    }
    // filter_type nearest is honoured (it used to be a warning and bilinear).
    assert!(!l.warnings.iter().any(|w| w.contains("nearest")), "{:?}", l.warnings);
    match &l.scene.bsdfs[2] {
        Bsdf::RoughPlastic(r) => {
            let caustic::texture::Texture::Bitmap(b) = &r.alpha else { panic!() };
            assert_eq!(b.sampling.filter, caustic::texture::bitmap::FilterType::Nearest);
        }
        b => panic!("{b:?}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_sensor_gives_mitsubas_default_camera() {
    let xml = r#"<scene version="3.0.0"><shape type="cube"/></scene>"#;
    let l = load(xml, Path::new("."));
    let c = &l.scene.camera;
    assert_eq!((c.width, c.height), (768, 576));
    let o = c.to_world.point(Vec3::ZERO);
    assert!(o.z < -1.0 && o.x.abs() < 1e-6, "{o:?}");
    assert!(l.warnings.iter().any(|w| w.contains("no <sensor>")));
    // Mitsuba 2 scenes load with a warning.
    let l = load(r#"<scene version="2.1.0"><shape type="cube"/></scene>"#, Path::new("."));
    assert!(l.warnings.iter().any(|w| w.contains("Mitsuba 2")));
}

/// The shipped scenes and the benchmarks' own (`bench/scenes/`) load without warnings.
#[test]
fn shipped_scenes_load() {
    let dir = repo_root().join("scenes");
    let mut n = 0;
    let mut paths: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    paths.extend(std::fs::read_dir(repo_root().join("bench/scenes")).unwrap().map(|e| e.unwrap().path()));
    for path in paths {
        if path.extension().and_then(|e| e.to_str()) != Some("xml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        if text.contains("mesh/bumpy_sphere.ply") && !dir.join("mesh/bumpy_sphere.ply").exists() {
            eprintln!("skipping {}: run `python3 bench/gen_bumpy_sphere.py` to generate its mesh", path.display());
            continue;
        }
        let opts = LoadOptions { defaults: vec![("res".into(), "16".into()), ("spp".into(), "1".into())] };
        let l = load_file(&path, &opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(l.warnings.is_empty(), "{}: {:?}", path.display(), l.warnings);
        assert!(!l.scene.lights.is_empty(), "{}", path.display());
        n += 1;
    }
    assert!(n >= 5, "only {n} scenes found in {} and bench/scenes", dir.display());
}

/// Regenerates the small textures committed under `scenes/textures/` (deterministic):
/// `cargo test --release -p caustic --test scene_loading -- --ignored generate_shipped_textures`.
#[test]
#[ignore]
fn generate_shipped_textures() {
    use caustic::Color;
    use std::f32::consts::PI;
    let dir = repo_root().join("scenes/textures");
    std::fs::create_dir_all(&dir).unwrap();
    // sky.exr: lat-long as Mitsuba's envmap (row 0 is +y, the zenith); a blue gradient above the
    // horizon, a dim ground below it, and a sun at 35° elevation.
    let (w, h) = (64usize, 32usize);
    let sun_dir = {
        let (el, az) = (35f32.to_radians(), 0.3 * 2.0 * PI);
        Vec3::new(el.cos() * az.sin(), el.sin(), -el.cos() * az.cos())
    };
    let mut sky = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let theta = PI * (y as f32 + 0.5) / h as f32;
            let phi = 2.0 * PI * (x as f32 + 0.5) / w as f32;
            let d = Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos());
            let up = d.y;
            let mut c = if up >= 0.0 {
                let t = up.sqrt();
                Color::new(0.9, 0.95, 1.0) * (1.0 - t) + Color::new(0.25, 0.45, 0.95) * t
            } else {
                Color::new(0.25, 0.2, 0.15)
            };
            let cos = d.dot(sun_dir);
            c += Color::new(60.0, 55.0, 45.0) * (-(1.0 - cos) / 0.002).exp();
            sky.push(c);
        }
    }
    caustic::image_io::write_exr(&dir.join("sky.exr"), w as u32, h as u32, &sky).unwrap();
    // checker.png: 16x16, 4x4-pixel squares.
    let checker = image::RgbImage::from_fn(16, 16, |x, y| {
        if (x / 4 + y / 4) % 2 == 0 {
            image::Rgb([230, 225, 215])
        } else {
            image::Rgb([60, 70, 90])
        }
    });
    checker.save(dir.join("checker.png")).unwrap();
    // bumps.png: a tangent-space normal map of sinusoidal bumps, encoded as (n + 1) / 2.
    let bumps = image::RgbImage::from_fn(16, 16, |x, y| {
        let sx = 0.5 * (2.0 * PI * x as f32 / 8.0).sin();
        let sy = 0.5 * (2.0 * PI * y as f32 / 8.0).sin();
        let n = Vec3::new(sx, sy, 1.0).normalize();
        let enc = |v: f32| ((v * 0.5 + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8;
        image::Rgb([enc(n.x), enc(n.y), enc(n.z)])
    });
    bumps.save(dir.join("bumps.png")).unwrap();
}

#[test]
fn phong_loads_with_mitsuba_names_and_rejects_bad_exponents() {
    let xml = scene(
        r#"
        <bsdf type="phong" id="a"/>
        <bsdf type="phong" id="b">
            <rgb name="diffuse_reflectance" value="0.1, 0.2, 0.3"/>
            <float name="specular_reflectance" value="0.6"/>
            <float name="exponent" value="90"/>
        </bsdf>
        <bsdf type="phong" id="c">
            <float name="diffuseReflectance" value="0.25"/>
            <float name="specularReflectance" value="0.5"/>
            <integer name="exponent" value="7"/>
        </bsdf>
    "#,
    );
    let l = load(&xml, Path::new("."));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let expected = [(0.5, 0.2, 30.0), (0.1, 0.6, 90.0), (0.25, 0.5, 7.0)];
    for (b, (d, s, n)) in l.scene.bsdfs.iter().zip(expected) {
        let Bsdf::Phong(p) = b else { panic!("{b:?}") };
        let (pd, ps) = (p.diffuse_reflectance.eval(Vec2::ZERO), p.specular_reflectance.eval(Vec2::ZERO));
        assert!((pd.r - d).abs() < 1e-6 && (ps.b - s).abs() < 1e-6 && p.exponent == n, "{p:?}");
    }
    // n = 90 with a diffuse lobe is not specular for photon mapping.
    assert!(l.scene.bsdfs[1].roughness() > 0.1);
    for bad in ["0", "-3", "inf", "nan"] {
        let xml = scene(&format!(r#"<bsdf type="phong"><float name="exponent" value="{bad}"/></bsdf>"#));
        let e = load_str(&xml, "test.xml", Path::new("."), &LoadOptions::default()).err();
        let msg = e.map(|e| e.to_string()).unwrap_or_default();
        assert!(msg.contains("exponent") && msg.contains("test.xml"), "exponent {bad}: {msg:?}");
    }
    let both = scene(
        r#"<bsdf type="phong"><float name="diffuse_reflectance" value="0.1"/><float name="diffuseReflectance" value="0.2"/></bsdf>"#,
    );
    let e = load_str(&both, "test.xml", Path::new("."), &LoadOptions::default()).err();
    assert!(e.is_some_and(|e| e.to_string().contains("not both")));
}

/// SmallVCM's Cornell box in `scenes/vcm/`: counts, parameters, and walls (and the light) facing
/// into the box.
#[test]
fn vcm_cornell_scenes_load() {
    use caustic::geometry::Ray;
    let dir = repo_root().join("scenes/vcm");
    for (file, shapes) in [("cornell_area.xml", 13), ("cornell_point.xml", 7)] {
        let path = dir.join(file);
        let l = load_file(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(l.warnings.is_empty(), "{file}: {:?}", l.warnings);
        let s = &l.scene;
        assert_eq!(s.shapes.len(), shapes, "{file}");
        assert_eq!(s.lights.len(), 1, "{file}");
        assert_eq!((s.camera.width, s.camera.height, l.spp), (512, 512, 16), "{file}");
        assert_eq!(s.filter, caustic::film::Filter::Box, "{file}");
        assert!(
            matches!(&settings(&l), caustic::integrator::IntegratorSettings::Path(p) if p.max_depth == 10),
            "{file}"
        );
        assert!((s.camera.tan_half.x - 22.5f32.to_radians().tan()).abs() < 1e-5, "{file}");
        let by_name = |n: &str| s.shapes.iter().find(|sh| sh.name == n).unwrap_or_else(|| panic!("{file}: {n}"));
        assert!(matches!(s.bsdfs[by_name("mirror_sphere").bsdf as usize], Bsdf::Conductor(_)));
        assert!(matches!(s.bsdfs[by_name("glass_sphere").bsdf as usize], Bsdf::Dielectric(_)));
        // From inside the box, every wall is hit on its front side.
        let inside = Vec3::new(0.0, 0.9, 0.0);
        for (d, wall) in
            [(Vec3::NEG_Z, "floor"), (Vec3::Z, "ceiling"), (Vec3::Y, "back"), (Vec3::NEG_X, "left"), (Vec3::X, "right")]
        {
            let si = s.intersect(&Ray::new(inside, d)).unwrap_or_else(|| panic!("{file}: no {wall}"));
            assert_eq!(s.shapes[si.shape as usize].name, wall, "{file}");
            assert!(si.ng.dot(d) < -0.99 && si.sh_frame.n.dot(d) < -0.99, "{file}: {wall} faces outwards");
        }
        // The front is open.
        assert!(s.intersect(&Ray::new(inside, Vec3::NEG_Y)).is_none(), "{file}");
        match &s.lights[0] {
            Light::Area(a) => {
                let light = &s.shapes[a.shape as usize];
                assert_eq!(light.name, "light");
                assert!((light.surface_area() - 0.25).abs() < 1e-5);
                let si = s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z)).unwrap();
                assert_eq!(si.shape, a.shape);
                assert!((si.p.z - 1.26002).abs() < 1e-5 && si.ng.z < -0.99, "{:?}", si.p);
            }
            Light::Point(p) => {
                assert!(close(p.position, Vec3::new(0.0, -0.5, 1.0)));
                assert!((p.intensity.g - 5.5704).abs() < 1e-5);
                let floor = &s.bsdfs[by_name("floor").bsdf as usize];
                assert!(matches!(floor, Bsdf::Phong(ph) if ph.exponent == 90.0), "{floor:?}");
                assert!(floor.roughness() > 0.1, "the glossy floor must not count as specular");
            }
            other => panic!("{file}: {other:?}"),
        }
    }
}

/// `<path value>` (issue 14 §5): a folder searched after the including file's own directory,
/// for includes and meshes; relative to the file; only directly in `<scene>`; a missing folder
/// is an error naming it.
#[test]
fn path_elements_add_search_folders() {
    let dir = temp_dir("path");
    std::fs::create_dir_all(dir.join("parts/meshes")).unwrap();
    std::fs::write(dir.join("parts/meshes/tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    // world.xml (in parts/) includes a sibling by a name relative to the main scene's folder,
    // as Mitsuba's own test scenes do (participating_media/include/test-scene-base.xml).
    std::fs::write(
        dir.join("parts/world.xml"),
        r#"<scene version="3.0.0"><shape type="obj"><string name="filename" value="tri.obj"/></shape>
           <include filename="parts/extra.xml"/></scene>"#,
    )
    .unwrap();
    std::fs::write(dir.join("parts/extra.xml"), r#"<scene version="3.0.0"><shape type="sphere"/></scene>"#).unwrap();
    let main = r#"<scene version="3.0.0"><path value="parts"/><path value="parts/meshes"/>
        <include filename="world.xml"/></scene>"#;
    std::fs::write(dir.join("main.xml"), main).unwrap();
    let l = load_file(&dir.join("main.xml"), &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(l.scene.shapes.len(), 2);
    assert!(l.files.contains(&dir.join("parts/meshes/tri.obj")), "{:?}", l.files);
    // Without the <path>, the mesh is not found.
    std::fs::write(dir.join("bad.xml"), main.replace(r#"<path value="parts/meshes"/>"#, "")).unwrap();
    let e = load_file(&dir.join("bad.xml"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("tri.obj"), "{e}");
    let e =
        load_str(r#"<scene version="3.0.0"><path value="nowhere"/></scene>"#, "p.xml", &dir, &LoadOptions::default())
            .unwrap_err()
            .to_string();
    assert!(e.contains("p.xml:1:") && e.contains("folder") && e.contains("nowhere"), "{e}");
    let nested = r#"<scene version="3.0.0"><shape type="sphere"><path value="parts"/></shape></scene>"#;
    let e = load_str(nested, "p.xml", &dir, &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("only be a child of <scene>"), "{e}");
}

/// Objects declared at the top level with an id and referenced where they are used: a sampler
/// and a film from a sensor, an area emitter from a shape (issue 14 §5). An area emitter
/// belongs to one shape (a second reference is an error, as in Mitsuba 3); one nobody
/// references is a warning.
#[test]
fn top_level_declarations_are_built_where_referenced() {
    let xml = r#"<scene version="3.0.0">
        <sampler type="independent" id="s"><integer name="sample_count" value="9"/></sampler>
        <film type="hdrfilm" id="f"><integer name="width" value="12"/><integer name="height" value="7"/></film>
        <emitter type="area" id="lamp"><rgb name="radiance" value="2"/></emitter>
        <sensor type="perspective"><ref id="s"/><ref id="f"/></sensor>
        <shape type="rectangle"><ref id="lamp"/></shape>
    </scene>"#;
    let l = load(xml, Path::new("."));
    assert_eq!((l.scene.camera.width, l.scene.camera.height, l.spp), (12, 7, 9));
    assert_eq!(l.scene.lights.len(), 1);
    assert!(matches!(l.scene.lights[0], Light::Area(_)));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let twice = xml.replace(
        r#"<shape type="rectangle"><ref id="lamp"/></shape>"#,
        r#"<shape type="rectangle"><ref id="lamp"/></shape><shape type="disk"><ref id="lamp"/></shape>"#,
    );
    let e = load_str(&twice, "t.xml", Path::new("."), &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("already attached"), "{e}");
    let unused = xml.replace(r#"<shape type="rectangle"><ref id="lamp"/></shape>"#, r#"<shape type="rectangle"/>"#);
    let l = load(&unused, Path::new("."));
    assert!(l.scene.lights.is_empty());
    assert!(l.warnings.iter().any(|w| w.contains("never referenced")), "{:?}", l.warnings);
}

/// `orthographic` (Mitsuba 3): its to_world may scale the sensor region; near/far clip apply.
/// `cylinder` with p0, p1, radius; `checkerboard` with to_uv (issue 14 §5).
#[test]
fn orthographic_cylinder_and_checkerboard_load() {
    let xml = r#"<scene version="3.0.0">
        <sensor type="orthographic"><float name="near_clip" value="0.5"/><float name="far_clip" value="9"/>
            <transform name="to_world"><scale x="2" y="2"/><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
            <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
        <shape type="cylinder"><point name="p0" x="0" y="-1" z="0"/><point name="p1" x="0" y="1" z="0"/>
            <float name="radius" value="0.5"/>
            <bsdf type="diffuse"><texture type="checkerboard" name="reflectance">
                <transform name="to_uv"><scale x="4" y="2"/></transform></texture></bsdf></shape>
    </scene>"#;
    let l = load(xml, Path::new("."));
    let ray = l.scene.camera.generate_ray(Vec2::new(4.0, 4.0), Vec2::ZERO);
    assert!((ray.o - Vec3::new(0.0, 0.0, 4.5)).length() < 1e-4 && (ray.d + Vec3::Z).length() < 1e-5, "{ray:?}");
    assert!((ray.tmax - 8.5).abs() < 1e-3);
    let hit = l.scene.intersect(&ray).expect("the cylinder is in front of the sensor");
    assert!((hit.p.z - 0.5).abs() < 1e-4 && (hit.ng - Vec3::Z).length() < 1e-4, "{:?}", hit.p);
    assert!(matches!(l.scene.shapes[0].geometry, Geometry::Cylinder(_)));
    for (bad, want) in [
        (r#"<float name="radius" value="0.5"/>"#, r#"<float name="radius" value="-1"/>"#),
        (r#"<point name="p1" x="0" y="1" z="0"/>"#, r#"<point name="p1" x="0" y="-1" z="0"/>"#),
    ] {
        let e = load_str(&xml.replace(bad, want), "t.xml", Path::new("."), &LoadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("cylinder"), "{e}");
    }
    // A perspective sensor still refuses a scale in to_world.
    let persp = xml.replace(r#"type="orthographic""#, r#"type="perspective""#);
    let e = load_str(&persp, "t.xml", Path::new("."), &LoadOptions::default()).unwrap_err().to_string();
    assert!(e.contains("scale"), "{e}");
}

#[test]
fn samplers_load_with_mitsubas_names_and_rounding() {
    use caustic::math::{SamplerKind, SamplerSpec};
    let with = |sampler: &str| {
        format!(
            r#"<scene version="3.0.0"><sensor type="perspective">
            <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film>
            {sampler}</sensor></scene>"#
        )
    };
    let cases = [
        ("stratified", "", 10, SamplerKind::Stratified, 16, true),
        ("multijitter", r#"<boolean name="jitter" value="false"/>"#, 10, SamplerKind::Multijitter, 12, false),
        ("orthogonal", r#"<integer name="strength" value="2"/>"#, 10, SamplerKind::Orthogonal, 25, true),
        ("ldsampler", "", 64, SamplerKind::LowDiscrepancy, 64, true),
        ("sobol", "", 48, SamplerKind::Sobol, 64, true),
        ("independent", "", 10, SamplerKind::Independent, 10, true),
    ];
    for (ty, extra, spp, kind, rounded, jitter) in cases {
        let xml = with(&format!(
            r#"<sampler type="{ty}"><integer name="sample_count" value="{spp}"/><integer name="seed" value="5"/>{extra}</sampler>"#
        ));
        let l = load(&xml, Path::new("."));
        assert_eq!((l.spp, l.seed, l.sampler), (rounded, 5, SamplerSpec { kind, jitter }), "{ty}");
        // A rounded count says so (as Mitsuba's log does); an exact one says nothing.
        assert_eq!(l.warnings.iter().any(|w| w.contains("rounded to")), rounded != spp, "{ty}: {:?}", l.warnings);
    }
    // Parameters a sampler does not take, an unsupported strength and unknown types are errors.
    for (sampler, expect) in [
        (r#"<sampler type="ldsampler"><boolean name="jitter" value="false"/></sampler>"#, "jitter"),
        (r#"<sampler type="orthogonal"><integer name="strength" value="3"/></sampler>"#, "strength"),
        (r#"<sampler type="correlated"/>"#, "unknown sampler type 'correlated'"),
    ] {
        let e = load_str(&with(sampler), "test.xml", Path::new("."), &LoadOptions::default()).unwrap_err().to_string();
        assert!(e.contains(expect) && e.contains("test.xml:"), "{sampler}: {e}");
    }
    // The bidirectional and progressive families sample independently and say so.
    let xml = with(r#"<sampler type="stratified"/>"#).replace("<sensor", r#"<integrator type="bdpt"/><sensor"#);
    let j = caustic::job::load_str(
        &xml,
        "test.xml",
        Path::new("."),
        &LoadOptions::default(),
        &caustic::job::Overrides::default(),
    )
    .unwrap();
    assert!(j.warnings.iter().any(|w| w.contains("'bdpt' samples independently")), "{:?}", j.warnings);
}

/// Mitsuba 3's `rawconstant` texture: a float or a vector, as it is (here as a diffuse
/// reflectance and as a constant normal map, as Mitsuba's test_normalmap_identity scene uses it).
#[test]
fn rawconstant_textures_load() {
    let xml = scene(
        r#"<bsdf type="diffuse"><texture type="rawconstant" name="reflectance"><float name="value" value="0.25"/></texture></bsdf>
        <bsdf type="normalmap"><texture name="normalmap" type="rawconstant"><vector name="value" value="0.5, 0.5, 1"/></texture>
            <bsdf type="diffuse"/></bsdf>"#,
    );
    let l = load(&xml, Path::new("."));
    match &l.scene.bsdfs[0] {
        Bsdf::Diffuse(d) => assert_eq!(d.reflectance.eval(glam::Vec2::new(0.3, 0.9)), caustic::Color::splat(0.25)),
        b => panic!("{b:?}"),
    }
    assert!(l.scene.bsdfs.len() >= 2, "the diffuse and the normal map");
}
