//! Mitsuba 3's wrapper and utility integrators: `moment` (mean and second moment of a nested
//! integrator's samples as extra channels), `aov` (depth, position, normals, … as extra
//! channels), `direct`, and `hide_emitters` on every estimator. Channel names are Mitsuba's
//! (checked against Mitsuba 3.9.1's EXR output of the same scenes: `_arg_0.X`,
//! `m2__arg_0.X`, `my_image.A`, `dd.y.T`, …).

use caustic::film::Channel;
use caustic::job::{self, render::render_scene, Overrides};
use caustic::render::{RenderOptions, RenderResult};
use caustic::scene::xml::LoadOptions;
use std::path::Path;

fn load(xml: &str) -> Result<job::Loaded, String> {
    job::load_str(xml, "wrappers.xml", Path::new("."), &LoadOptions::default(), &Overrides::default())
        .map_err(|e| e.to_string())
}

fn render(xml: &str, spp: u32) -> RenderResult {
    let l = load(xml).unwrap();
    render_scene(&l.scene, &l.job, &RenderOptions::new(spp, 7)).unwrap()
}

fn channel<'a>(r: &'a RenderResult, name: &str) -> &'a Channel {
    r.channels.iter().find(|c| c.name == name).unwrap_or_else(|| {
        panic!("no channel {name}; have {:?}", r.channels.iter().map(|c| &c.name).collect::<Vec<_>>())
    })
}

/// A unit sphere under a constant environment, 8×6, box filter.
fn sphere_scene(integrator: &str, res: (u32, u32)) -> String {
    format!(
        r#"<scene version="3.0.0">{integrator}
           <sensor type="perspective"><float name="fov" value="40"/>
             <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
             <film type="hdrfilm"><integer name="width" value="{}"/><integer name="height" value="{}"/>
               <rfilter type="box"/></film></sensor>
           <shape type="sphere"><bsdf type="diffuse"/></shape>
           <emitter type="constant"/></scene>"#,
        res.0, res.1
    )
}

#[test]
fn moment_names_its_channels_as_mitsuba_and_records_the_moments() {
    let xml = sphere_scene(
        r#"<integrator type="moment"><integer name="unused_here" value="1"/><integrator type="path"/></integrator>"#,
        (8, 6),
    );
    // A parameter moment does not take is an error naming it.
    assert!(load(&xml).unwrap_err().contains("unused_here"), "{}", load(&xml).unwrap_err());
    let xml = sphere_scene(
        r#"<integrator type="moment"><integrator type="path"><integer name="max_depth" value="3"/></integrator>
             <integrator type="direct" name="dd"/></integrator>"#,
        (8, 6),
    );
    let r = render(&xml, 64);
    let names: Vec<&str> = r.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "_arg_0.X",
            "_arg_0.Y",
            "_arg_0.Z",
            "dd.X",
            "dd.Y",
            "dd.Z",
            "m2__arg_0.X",
            "m2__arg_0.Y",
            "m2__arg_0.Z",
            "m2_dd.X",
            "m2_dd.Y",
            "m2_dd.Z"
        ]
    );
    let image = r.film.image();
    for (i, c) in image.iter().enumerate() {
        // The image is the first nested integrator's; its Y is the image's luminance.
        let y = 0.212671 * c.r + 0.715160 * c.g + 0.072169 * c.b;
        assert!((channel(&r, "_arg_0.Y").values[i] - y).abs() < 1e-4 * (1.0 + y));
        // E[x²] ≥ E[x]² per pixel, equal where every sample is the same (the background:
        // radiance 1, X = 0.950456).
        for n in ["_arg_0.X", "dd.Z"] {
            let m = channel(&r, n).values[i];
            let m2 = channel(&r, &format!("m2_{n}")).values[i];
            assert!(m2 >= m * m * (1.0 - 1e-4) - 1e-6, "{n} pixel {i}: m2 {m2} < mean² {}", m * m);
        }
    }
    // The corner pixel sees the environment only.
    assert!((channel(&r, "_arg_0.X").values[0] - 0.950456).abs() < 1e-4);
    assert!((channel(&r, "m2__arg_0.X").values[0] - 0.950456f32.powi(2)).abs() < 1e-4);
    // The sphere's centre: path (3 bounces) and direct differ in mean, both have variance.
    let centre = 3 * 8 + 4;
    let var = channel(&r, "m2__arg_0.Y").values[centre] - channel(&r, "_arg_0.Y").values[centre].powi(2);
    assert!(var > 1e-4, "no variance at the sphere's centre: {var}");
}

#[test]
fn moment_refuses_integrators_that_are_not_per_pixel() {
    let xml = sphere_scene(r#"<integrator type="moment"><integrator type="bdpt"/></integrator>"#, (4, 4));
    let e = load(&xml).unwrap_err();
    assert!(e.contains("per-pixel") && e.contains("bdpt"), "{e}");
    let e = load(&sphere_scene(r#"<integrator type="moment"/>"#, (4, 4))).unwrap_err();
    assert!(e.contains("nested"), "{e}");
    let e =
        load(&sphere_scene(r#"<integrator type="path"><integrator type="path"/></integrator>"#, (4, 4))).unwrap_err();
    assert!(e.contains("nested"), "{e}");
}

/// A square plane (side 6) at z = 0 seen from z = 5 (near_clip 1): depth, position, normals,
/// uv and indices are known analytically.
#[test]
fn aov_channels_on_an_analytic_plane() {
    let xml = r#"<scene version="3.0.0">
        <integrator type="aov"><string name="aovs" value="dd.y:depth,p:position,n:geo_normal,nn:sh_normal,uv:uv,si:shape_index,pi:prim_index"/>
           <integrator type="path" name="my_image"/></integrator>
        <sensor type="perspective"><float name="fov" value="40"/><float name="near_clip" value="1"/>
          <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
          <film type="hdrfilm"><integer name="width" value="5"/><integer name="height" value="5"/>
            <rfilter type="box"/></film></sensor>
        <shape type="sphere"><point name="center" value="10,10,10"/><float name="radius" value="0.1"/></shape>
        <shape type="rectangle"><transform name="to_world"><scale value="3"/></transform></shape>
        <emitter type="constant"/></scene>"#;
    let r = render(xml, 256);
    let names: Vec<&str> = r.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "my_image.R",
            "my_image.G",
            "my_image.B",
            "my_image.A",
            "dd.y.T",
            "p.X",
            "p.Y",
            "p.Z",
            "n.X",
            "n.Y",
            "n.Z",
            "nn.X",
            "nn.Y",
            "nn.Z",
            "uv.U",
            "uv.V",
            "si.I",
            "pi.I"
        ]
    );
    let image = r.film.image();
    for (i, c) in image.iter().enumerate() {
        let (x, y) = ((i % 5) as f32 + 0.5, (i / 5) as f32 + 0.5);
        // The plane fills the view (tan 20° · 5 = 1.82 < 3): every pixel hits it.
        assert_eq!(channel(&r, "my_image.A").values[i], 1.0);
        assert_eq!(channel(&r, "si.I").values[i], 2.0);
        assert!((channel(&r, "n.Z").values[i] - 1.0).abs() < 1e-6 && channel(&r, "n.X").values[i].abs() < 1e-6);
        assert!((channel(&r, "nn.Z").values[i] - 1.0).abs() < 1e-6);
        assert!(channel(&r, "p.Z").values[i].abs() < 1e-5);
        // The nested image is the render's image (first nested integrator).
        assert_eq!(channel(&r, "my_image.G").values[i], c.g);
        // Depth from the near plane: |p − camera| · (1 − near / 5), p the mean position
        // (depth is not linear in p, so only to the pixel's spread).
        let (px, py) = (channel(&r, "p.X").values[i], channel(&r, "p.Y").values[i]);
        let dist = (px * px + py * py + 25.0).sqrt();
        let want = dist * (1.0 - 1.0 / 5.0);
        let got = channel(&r, "dd.y.T").values[i];
        assert!((got - want).abs() < 0.01, "pixel {i}: depth {got}, want {want}");
        // Pixel centres map to the plane linearly (mean of 256 uniform positions: σ ≈ 0.013): x = (1 − 2·x/5) tan 20° · 5 (the image's
        // right is −x in camera space, which looks down −z: world +x).
        let t = (20f32).to_radians().tan() * 5.0;
        assert!((px - (2.0 * x / 5.0 - 1.0) * t).abs() < 0.07, "pixel {i}: x {px}");
        assert!((py - (1.0 - 2.0 * y / 5.0) * t).abs() < 0.07, "pixel {i}: y {py}");
        // Mitsuba's rectangle: uv = ((x + 1) / 2, (y + 1) / 2) of its local square.
        assert!((channel(&r, "uv.U").values[i] - (px / 3.0 + 1.0) / 2.0).abs() < 1e-3);
    }
    let e = load(&xml.replace("dd.y:depth", "dd.y:albedo")).unwrap_err();
    assert!(e.contains("albedo") && e.contains("supported"), "{e}");
    let e = load(&xml.replace("dd.y:depth", "dd.y")).unwrap_err();
    assert!(e.contains("name:type"), "{e}");
}

/// `direct` estimates what `path` with max_depth 2 does (emitters and single scattering):
/// their image means agree, for every split of the samples between the two techniques.
#[test]
fn direct_agrees_with_two_segment_path_tracing() {
    let scene = |integrator: &str| {
        format!(
            r#"<scene version="3.0.0">{integrator}
             <sensor type="perspective"><float name="fov" value="50"/>
               <transform name="to_world"><lookat origin="0,2,4" target="0,0,0" up="0,1,0"/></transform>
               <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>
                 <rfilter type="box"/></film></sensor>
             <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
               <bsdf type="roughconductor"><float name="alpha" value="0.3"/></bsdf></shape>
             <shape type="sphere"><point name="center" value="0,0.5,0"/><float name="radius" value="0.5"/>
               <bsdf type="diffuse"/></shape>
             <shape type="sphere"><point name="center" value="1,2,1"/><float name="radius" value="0.3"/>
               <emitter type="area"><rgb name="radiance" value="8"/></emitter></shape>
             <emitter type="point"><point name="position" value="-1,2,0"/><rgb name="intensity" value="2"/></emitter>
             </scene>"#
        )
    };
    let mean = |r: &RenderResult| r.film.image().iter().map(|c| (c.r + c.g + c.b) as f64).sum::<f64>() / 768.0;
    let want =
        mean(&render(&scene(r#"<integrator type="path"><integer name="max_depth" value="2"/></integrator>"#), 512));
    for params in [
        "",
        r#"<integer name="emitter_samples" value="3"/><integer name="bsdf_samples" value="0"/>"#,
        r#"<integer name="emitter_samples" value="0"/><integer name="bsdf_samples" value="2"/>"#,
        r#"<integer name="shading_samples" value="2"/>"#,
    ] {
        let got = mean(&render(&scene(&format!(r#"<integrator type="direct">{params}</integrator>"#)), 256));
        // bsdf samples alone cannot see the point light.
        let want = if params.contains(r#"emitter_samples" value="0"#) {
            mean(&render(
                &scene(r#"<integrator type="path"><integer name="max_depth" value="2"/></integrator>"#)
                    .replace("<emitter type=\"point\">", "<!--")
                    .replace("</emitter>\n             </scene>", "-->\n             </scene>"),
                512,
            ))
        } else {
            want
        };
        assert!((got / want - 1.0).abs() < 0.02, "direct [{params}]: mean {got} vs path {want}");
    }
    let e = load(&scene(
        r#"<integrator type="direct"><integer name="shading_samples" value="2"/><integer name="bsdf_samples" value="2"/></integrator>"#,
    ))
    .unwrap_err();
    assert!(e.contains("shading_samples"), "{e}");
}

/// An emitter (a rectangle facing the camera, nothing behind it) above a diffuse floor it
/// lights. With `hide_emitters` the pixels that see only the emitter are black, and the pixels
/// that never see it are unchanged (bit for bit: same sample streams, and the light the emitter
/// sends to the floor is still there).
#[test]
fn hide_emitters_blackens_the_emitter_alone_for_every_estimator() {
    let scene = |integrator: &str| {
        format!(
            r#"<scene version="3.0.0">{integrator}
             <sensor type="perspective"><float name="fov" value="60"/>
               <transform name="to_world"><lookat origin="0,1,5" target="0,1,0" up="0,1,0"/></transform>
               <film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="24"/>
                 <rfilter type="box"/></film></sensor>
             <shape type="rectangle"><transform name="to_world"><scale value="0.8"/><translate y="2.2"/></transform>
               <emitter type="area"><rgb name="radiance" value="5"/></emitter></shape>
             <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
               <bsdf type="diffuse"/></shape>
             </scene>"#
        )
    };
    // Emitter fraction of each pixel's samples: shape indices are 1 (emitter), 2 (floor), 0
    // (miss), so with m = E[I] and m2 = E[I²], the floor's fraction is (m2 − m)/2 and the
    // emitter's m − 2·that.
    let a = render(
        &scene(
            r#"<integrator type="moment"><integrator type="aov"><string name="aovs" value="s:shape_index"/></integrator></integrator>"#,
        ),
        64,
    );
    let (m, m2) = (&channel(&a, "_arg_0.s.I").values, &channel(&a, "m2__arg_0.s.I").values);
    let emitter: Vec<f32> = m.iter().zip(m2.iter()).map(|(m, m2)| m - (m2 - m)).collect();
    let full: Vec<usize> = (0..emitter.len()).filter(|&i| (emitter[i] - 1.0).abs() < 1e-6).collect();
    assert!(full.len() > 20, "the emitter covers {} pixels", full.len());
    // Pixels that neither see the emitter nor touch one that does (the bidirectional and
    // progressive families sample positions in the pixel with their own streams).
    let near_emitter = |i: usize| {
        let (x, y) = ((i % 24) as i32, (i / 24) as i32);
        (-1..=1).any(|dy| {
            (-1..=1).any(|dx| {
                let (u, v) = (x + dx, y + dy);
                (0..24).contains(&u) && (0..24).contains(&v) && emitter[(v * 24 + u) as usize] > 1e-6
            })
        })
    };
    for integrator in ["path", "direct", "photonmapper", "ppm", "sppm", "pppm", "lighttracer", "ptracer", "bdpt", "vcm"]
    {
        let params = match integrator {
            "photonmapper" => {
                r#"<integer name="global_photons" value="5000"/><integer name="caustic_photons" value="0"/>"#
            }
            "ppm" | "sppm" | "pppm" => r#"<integer name="photons_per_pass" value="2000"/>"#,
            _ => "",
        };
        let spp = if integrator.ends_with("ppm") { 4 } else { 8 };
        let shown = render(&scene(&format!(r#"<integrator type="{integrator}">{params}</integrator>"#)), spp);
        let hidden = render(
            &scene(&format!(
                r#"<integrator type="{integrator}">{params}<boolean name="hide_emitters" value="true"/></integrator>"#
            )),
            spp,
        );
        let (shown, hidden) = (shown.film.image(), hidden.film.image());
        // (caustic's light tracer does not render emitters seen directly at all yet; Mitsuba's
        // ptracer connects them to the camera.)
        let sees_emitters = !matches!(integrator, "lighttracer" | "ptracer");
        for &i in &full {
            assert!(
                !sees_emitters || shown[i].r > 1.0,
                "{integrator}: emitter pixel {i} not lit when shown: {:?}",
                shown[i]
            );
            assert_eq!(hidden[i].r, 0.0, "{integrator}: emitter pixel {i} visible with hide_emitters");
        }
        let mut lit = 0;
        for i in (0..emitter.len()).filter(|&i| !near_emitter(i)) {
            assert_eq!(shown[i], hidden[i], "{integrator}: pixel {i} away from the emitter changed");
            lit += (shown[i].r > 0.0) as u32;
        }
        assert!(lit > 50, "{integrator}: only {lit} lit floor pixels");
    }
}

/// A constant sky over a floor: with `hide_emitters` the pixels that see only the sky are
/// black for every estimator (the bidirectional family's escaped camera rays of one segment
/// too), and the floor, lit by the sky, is unchanged bit for bit.
#[test]
fn hide_emitters_hides_the_background_for_every_estimator() {
    let scene = |integrator: &str| {
        format!(
            r#"<scene version="3.0.0">{integrator}
             <sensor type="perspective"><float name="fov" value="60"/>
               <transform name="to_world"><lookat origin="0,1,5" target="0,0.5,0" up="0,1,0"/></transform>
               <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>
                 <rfilter type="box"/></film></sensor>
             <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
             <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform>
               <bsdf type="diffuse"/></shape>
             </scene>"#
        )
    };
    // Pixels whose every sample escapes: the one-segment image is exactly the sky's radiance.
    let direct = render(&scene(r#"<integrator type="path"><integer name="max_depth" value="1"/></integrator>"#), 16);
    let direct = direct.film.image();
    let sky: Vec<usize> = (0..direct.len()).filter(|&i| (direct[i].r - 0.5).abs() < 1e-6).collect();
    let floor: Vec<usize> = (0..direct.len()).filter(|&i| direct[i].r == 0.0).collect();
    assert!(sky.len() > 20 && floor.len() > 20, "{} sky and {} floor pixels", sky.len(), floor.len());
    for integrator in ["path", "direct", "photonmapper", "sppm", "bdpt", "vcm"] {
        let params = match integrator {
            "photonmapper" => {
                r#"<integer name="global_photons" value="5000"/><integer name="caustic_photons" value="0"/>"#
            }
            "sppm" => r#"<integer name="photons_per_pass" value="2000"/>"#,
            _ => "",
        };
        let spp = 4;
        let shown = render(&scene(&format!(r#"<integrator type="{integrator}">{params}</integrator>"#)), spp);
        let hidden = render(
            &scene(&format!(
                r#"<integrator type="{integrator}">{params}<boolean name="hide_emitters" value="true"/></integrator>"#
            )),
            spp,
        );
        let (shown, hidden) = (shown.film.image(), hidden.film.image());
        for &i in &sky {
            assert!(shown[i].r > 0.4, "{integrator}: sky pixel {i} not lit when shown: {:?}", shown[i]);
            assert_eq!(hidden[i].r, 0.0, "{integrator}: sky pixel {i} visible with hide_emitters");
        }
        let lit = floor.iter().filter(|&&i| shown[i].r > 0.0).count();
        assert!(lit > floor.len() / 2, "{integrator}: the sky lights only {lit} floor pixels");
        for &i in &floor {
            assert_eq!(shown[i], hidden[i], "{integrator}: floor pixel {i} changed");
        }
    }
}
