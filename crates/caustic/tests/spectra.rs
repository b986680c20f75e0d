//! Spectra in scenes (issue 14, section 5): `<spectrum value=…>`, `.spd` files found through
//! `<path>`, the explicit `uniform` / `srgb` spectrum plugins, reduced to the RGB colours
//! Mitsuba 3's RGB variants give them. (The conversion itself is unit-tested against Mitsuba's
//! numbers in `math::spectrum`; the images against Mitsuba's in `mitsuba_reference.rs`, scene
//! `scenes/reference/spectra.xml`.)

#![allow(clippy::excessive_precision)] // Mitsuba's printed values, quoted as printed

use caustic::bsdf::Bsdf;
use caustic::light::Light;
use caustic::scene::xml::{load_file, load_str, LoadOptions};
use glam::Vec2;
use std::path::Path;

fn repo_root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Spectra become the RGB colours Mitsuba 3.9.1's `scalar_rgb` variant gives them (the values
/// `mi.traverse` reports for `scenes/reference/spectra.xml`): emitted spectra without D65, a
/// uniform emitted spectrum tinted by sRGB's D65 white point, reflectances with D65, a
/// conductor's `eta` and `k` read from `.spd` files through `<path>` (issue 14, section 5; the
/// scene was `scenes/broken/spectrum_file.xml`'s kind, refused before).
#[test]
fn spectra_reduce_to_rgb_as_mitsuba_does() {
    let path = repo_root().join("scenes/reference/spectra.xml");
    let l = load_file(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let near = |c: caustic::Color, want: [f32; 3]| (0..3).all(|i| (c[i] - want[i]).abs() <= 2e-6 * want[i].max(1.0));
    let area = l.scene.lights.iter().find_map(|x| match x {
        Light::Area(a) => Some(a.radiance.eval(Vec2::ZERO)),
        _ => None,
    });
    assert!(near(area.unwrap(), [2.0710835, 1.0854634, 0.2771152]), "{area:?}");
    let point = l.scene.lights.iter().find_map(|x| match x {
        Light::Point(p) => Some(p.intensity),
        _ => None,
    });
    assert!(near(point.unwrap(), [2.4095879, 1.896582, 1.8178321]), "{point:?}");
    match (&l.scene.bsdfs[0], &l.scene.bsdfs[1], &l.scene.bsdfs[2]) {
        (Bsdf::Diffuse(floor), Bsdf::Diffuse(wall), Bsdf::Conductor(cu)) => {
            let (f, w) = (floor.reflectance.eval(Vec2::ZERO), wall.reflectance.eval(Vec2::ZERO));
            assert!(near(f, [0.62860447, 0.60458076, 0.27862507]), "{f:?}");
            assert!(near(w, [0.77636677, 0.77981, 0.7760291]), "{w:?}");
            assert!(near(cu.eta, [0.10505588, 0.97681886, 1.2032282]), "{:?}", cu.eta);
            assert!(near(cu.k, [3.2701628, 2.5896027, 2.366343]), "{:?}", cu.k);
        }
        b => panic!("{b:?}"),
    }
    // The .spd files are among the files the scene read (Ray ships them to workers).
    assert!(l.files.iter().any(|f| f.ends_with("spectra/Cu.eta.spd")), "{:?}", l.files);
}

/// `<spectrum type="uniform">` and `<spectrum type="srgb">` are Mitsuba's explicit spectrum
/// plugins that its RGB variants evaluate: the value as written, untinted even for emitters.
#[test]
fn explicit_uniform_and_srgb_spectra_load() {
    let xml = r#"<scene version="3.0.0">
        <emitter type="point"><spectrum type="uniform" name="intensity"><float name="value" value="2"/></spectrum></emitter>
        <shape type="sphere"><bsdf type="diffuse"><spectrum type="srgb" name="reflectance"><rgb name="color" value="0.1, 0.2, 0.3"/></spectrum></bsdf></shape>
    </scene>"#;
    let l = load_str(xml, "test.xml", Path::new("."), &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(&l.scene.lights[0], Light::Point(p) if p.intensity == caustic::Color::splat(2.0)));
    match &l.scene.bsdfs[0] {
        Bsdf::Diffuse(d) => assert_eq!(d.reflectance.eval(Vec2::ZERO), caustic::Color::new(0.1, 0.2, 0.3)),
        b => panic!("{b:?}"),
    }
}

/// Bad spectra are errors naming the element and what was expected.
#[test]
fn bad_spectra_are_errors() {
    let cases: &[(&str, &str)] = &[
        (r#"<spectrum name="reflectance" value="500:0.5"/>"#, "at least two wavelength:value pairs"),
        (r#"<spectrum name="reflectance" value="600:0.5, 500:0.2"/>"#, "wavelengths must increase (500 after 600)"),
        (r#"<spectrum name="reflectance" value="400:0.5, 500"/>"#, "expected wavelength:value pairs, got '500'"),
        (r#"<spectrum name="reflectance" value="0.5, 0.2"/>"#, "expected wavelength:value pairs"),
        (r#"<spectrum name="reflectance"/>"#, "either a value or a filename attribute"),
        (r#"<spectrum name="reflectance" value="1" filename="x.spd"/>"#, "but not both"),
        (r#"<spectrum name="reflectance" filename="nowhere.spd"/>"#, "cannot read spectrum file"),
        (r#"<spectrum name="reflectance" type="regular"/>"#, "only evaluated by Mitsuba 3's spectral variants"),
        (r#"<spectrum name="reflectance" type="rainbow"/>"#, "unknown spectrum type 'rainbow'"),
        (r#"<spectrum name="reflectance" type="uniform"><rgb name="value" value="1"/></spectrum>"#, "expects <float>"),
        (r#"<spectrum name="reflectance" type="uniform"/>"#, "needs a <float> named 'value'"),
        (r#"<spectrum name="reflectance" value="400:-1, 700:-1"/>"#, ""),
    ];
    for (element, want) in cases {
        let xml = format!(
            r#"<scene version="3.0.0"><shape type="sphere"><bsdf type="diffuse">{element}</bsdf></shape></scene>"#
        );
        match load_str(&xml, "test.xml", Path::new("."), &LoadOptions::default()) {
            Err(e) => {
                let e = e.to_string();
                assert!(e.contains("test.xml:1: <") && e.contains(want), "{element}: {e}");
            }
            // A negative spectrum is clipped to black, as Mitsuba clips it.
            Ok(l) if want.is_empty() => match &l.scene.bsdfs[0] {
                Bsdf::Diffuse(d) => assert!(d.reflectance.eval(Vec2::ZERO).is_black()),
                b => panic!("{b:?}"),
            },
            Ok(_) => panic!("{element} loaded"),
        }
    }
}
