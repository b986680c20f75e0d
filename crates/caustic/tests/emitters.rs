//! Emitter parameters as Mitsuba 3 reads them (issue 14, section 5): `projector` (`fov`,
//! `fov_axis`, `focal_length` with the irradiance texture's aspect, `scale`), `spot` with a
//! `texture`, and `envmap`'s parameter list. Their sampling is tested in `light_sampling.rs`,
//! their images against Mitsuba's in `mitsuba_reference.rs` (scenes/reference/projector.xml,
//! spot_texture.xml).

use caustic::light::Light;
use caustic::scene::xml::{load_str, LoadOptions, Loaded};
use std::path::{Path, PathBuf};

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/reference")
}

fn load(body: &str) -> Result<Loaded, String> {
    let xml = format!(r#"<scene version="3.0.0">{body}</scene>"#);
    load_str(&xml, "test.xml", &reference_dir(), &LoadOptions::default()).map_err(|e| e.to_string())
}

fn projector(body: &str) -> caustic::light::Projector {
    let l = load(&format!(r#"<emitter type="projector">{body}</emitter>"#)).unwrap_or_else(|e| panic!("{e}"));
    match &l.scene.lights[0] {
        Light::Projector(p) => p.clone(),
        l => panic!("{l:?}"),
    }
}

const SLIDE: &str =
    r#"<texture type="bitmap" name="irradiance"><string name="filename" value="textures/slide.png"/></texture>"#;

#[test]
fn projector_field_of_view_follows_mitsubas_parse_fov() {
    let tan = |deg: f32| (0.5 * deg.to_radians()).tan();
    let close = |a: f32, b: f32| (a - b).abs() < 1e-5 * b.max(1.0);
    // fov on x (the default axis); the 8 × 6 slide makes tan_y = tan_x · 3/4.
    let p = projector(&format!(r#"<float name="fov" value="40"/>{SLIDE}"#));
    assert!(close(p.tan_half.x, tan(40.0)) && close(p.tan_half.y, 0.75 * tan(40.0)), "{:?}", p.tan_half);
    // fov on y: tan_x = tan(fov/2) · aspect.
    let p = projector(&format!(r#"<float name="fov" value="30"/><string name="fov_axis" value="y"/>{SLIDE}"#));
    assert!(close(p.tan_half.y, tan(30.0)), "{:?}", p.tan_half);
    // smaller = y for a wide image; diagonal: the half diagonal is tan(fov/2).
    let p = projector(&format!(r#"<float name="fov" value="30"/><string name="fov_axis" value="smaller"/>{SLIDE}"#));
    assert!(close(p.tan_half.y, tan(30.0)), "{:?}", p.tan_half);
    let p = projector(&format!(r#"<float name="fov" value="50"/><string name="fov_axis" value="diagonal"/>{SLIDE}"#));
    assert!(close(p.tan_half.length(), tan(50.0)), "{:?}", p.tan_half);
    // Without fov: a 50 mm lens on 36 × 24 mm film, as a diagonal; a constant is square.
    let p = projector("");
    let diag = 2.0 * ((36.0f32 * 36.0 + 24.0 * 24.0).sqrt() / 100.0).atan().to_degrees();
    assert!(close(p.tan_half.length(), tan(diag)) && close(p.tan_half.x, p.tan_half.y), "{:?}", p.tan_half);
    assert_eq!(p.scale, 1.0);
    let p = projector(r#"<string name="focal_length" value="35mm"/><float name="scale" value="3"/>"#);
    assert!(close(p.tan_half.length(), (36.0f32 * 36.0 + 24.0 * 24.0).sqrt() / 70.0) && p.scale == 3.0);
}

#[test]
fn bad_emitter_parameters_are_errors() {
    let cases: &[(&str, &str)] = &[
        (
            r#"<emitter type="projector"><float name="fov" value="180"/></emitter>"#,
            "fov is 180; expected a value in (0, 180)",
        ),
        (
            r#"<emitter type="projector"><float name="fov" value="40"/><string name="focal_length" value="50mm"/></emitter>"#,
            "either fov or focal_length",
        ),
        (
            r#"<emitter type="projector"><string name="focal_length" value="wide"/></emitter>"#,
            "cannot parse focal_length",
        ),
        (
            r#"<emitter type="projector"><float name="fov" value="40"/><string name="fov_axis" value="z"/></emitter>"#,
            "unknown fov_axis 'z'",
        ),
        (r#"<emitter type="projector"><float name="scale" value="-1"/></emitter>"#, "expected a non-negative value"),
        (r#"<emitter type="spot"><rgb name="texture" value="0.5"/></emitter>"#, "must vary over the cone"),
        // Mitsuba 3's envmap has no filter_type: the unknown-parameter error Mitsuba gives too.
        (
            r#"<emitter type="envmap"><string name="filename" value="../textures/sky.exr"/><string name="filter_type" value="nearest"/></emitter>"#,
            "unknown parameter 'filter_type'",
        ),
        (
            r#"<emitter type="constant"><texture type="bitmap" name="radiance"><string name="filename" value="textures/slide.png"/></texture></emitter>"#,
            "textures are not supported here",
        ),
    ];
    for (body, want) in cases {
        match load(body) {
            Err(e) => assert!(e.contains("test.xml:1: <") && e.contains(want), "{body}: {e}"),
            Ok(_) => panic!("{body} loaded"),
        }
    }
}

#[test]
fn envmap_mis_compensation_is_accepted_with_a_warning() {
    let l = load(
        r#"<emitter type="envmap"><string name="filename" value="../textures/sky.exr"/><boolean name="mis_compensation" value="true"/><float name="scale" value="2"/></emitter>"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(&l.scene.lights[0], Light::Envmap(e) if e.scale == 2.0));
    assert!(l.warnings.iter().any(|w| w.contains("mis_compensation")), "{:?}", l.warnings);
}

#[test]
fn spot_texture_loads() {
    let l = load(
        r#"<emitter type="spot"><float name="cutoff_angle" value="30"/>
            <texture type="bitmap" name="texture"><string name="filename" value="textures/slide.png"/></texture></emitter>"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(&l.scene.lights[0], Light::Spot(s) if s.texture.is_some()));
}
