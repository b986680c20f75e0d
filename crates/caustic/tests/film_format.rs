//! The film's output format (Mitsuba 3's hdrfilm `pixel_format`, `component_format`,
//! `sample_border`; `film::format`): parsing and its errors, the alpha channel (Mitsuba's
//! fraction of valid camera rays: `render::coverage_alpha`) against the analytic coverage of a
//! sphere, and the EXR channels and sample types written (`image_io::write_image_formatted`).

use caustic::film::{ComponentFormat, FilmFormat, PixelFormat};
use caustic::image_io::{read_exr_channels, write_image_formatted, Channel};
use caustic::math::Color;
use caustic::render::coverage_alpha;
use caustic::scene::xml::{load_str, LoadOptions, Loaded};
use caustic::scene::SceneError;
use std::path::Path;

/// A sphere of radius `R` at distance `D` before a 32×32 perspective camera (fov 40°), box
/// filter unless `film` adds another; `extra` goes into the scene (emitters).
fn scene(film: &str, extra: &str) -> Result<Loaded, SceneError> {
    let xml = format!(
        r#"<scene version="3.0.0">
            <sensor type="perspective"><float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0, 0, {D}" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/>{film}</film>
            </sensor>
            <shape type="sphere"><float name="radius" value="{R}"/></shape>
            {extra}
        </scene>"#
    );
    load_str(&xml, "film_format", Path::new("."), &LoadOptions::default())
}

const R: f32 = 0.6;
const D: f32 = 4.0;

#[test]
fn pixel_and_component_formats_parse_as_mitsuba_names_them() {
    let cases = [
        ("rgb", PixelFormat::Rgb),
        ("rgba", PixelFormat::Rgba),
        ("luminance", PixelFormat::Luminance),
        ("luminance_alpha", PixelFormat::LuminanceAlpha),
        ("xyz", PixelFormat::Xyz),
        ("XYZA", PixelFormat::Xyza),
    ];
    for (name, want) in cases {
        let film =
            format!(r#"<string name="pixel_format" value="{name}"/><string name="component_format" value="float16"/>"#);
        let l = scene(&film, "").unwrap();
        assert_eq!(l.scene.camera.film_format, FilmFormat { pixel: want, component: ComponentFormat::Float16 });
    }
    assert_eq!(scene("", "").unwrap().scene.camera.film_format, FilmFormat::default());
    let err = scene(r#"<string name="pixel_format" value="rgbz"/>"#, "").unwrap_err().to_string();
    assert!(err.contains("pixel_format 'rgbz'") && err.contains("luminance_alpha"), "{err}");
    let err = scene(r#"<string name="component_format" value="uint32"/>"#, "").unwrap_err().to_string();
    assert!(err.contains("uint32") && err.contains("not supported"), "{err}");
    // sample_border: nothing to do with the box filter; with a wider filter a warning says
    // what differs.
    let boxed = scene(r#"<boolean name="sample_border" value="true"/><rfilter type="box"/>"#, "").unwrap();
    assert!(!boxed.warnings.iter().any(|w| w.contains("sample_border")), "{:?}", boxed.warnings);
    let wide = scene(r#"<boolean name="sample_border" value="true"/><rfilter type="gaussian"/>"#, "").unwrap();
    assert!(wide.warnings.iter().any(|w| w.contains("sample_border") && w.contains("2 pixel")), "{:?}", wide.warnings);
}

/// Alpha is the fraction of camera rays that hit the sphere: its mean over the image is the
/// silhouette's share of the image plane, π t² / (2 tan 20°)² with t = tan(asin(R / D)).
#[test]
fn alpha_is_the_coverage_of_valid_camera_rays() {
    let l = scene(r#"<rfilter type="box"/>"#, "").unwrap();
    let alpha = coverage_alpha(&l.scene, 64, 3, false);
    assert_eq!(alpha.len(), 32 * 32);
    assert!(alpha.iter().all(|a| (0.0..=1.0).contains(a)));
    let t = (R / D).asin().tan();
    let expected = std::f64::consts::PI * (t as f64).powi(2) / (2.0 * 20f64.to_radians().tan()).powi(2);
    let mean = alpha.iter().map(|&a| a as f64).sum::<f64>() / alpha.len() as f64;
    // 65 536 rays: standard error √(p(1−p)/N) ≈ 0.0014.
    assert!((mean - expected).abs() < 0.007, "mean alpha {mean}, coverage {expected}");
    assert_eq!(alpha[16 * 32 + 16], 1.0);
    assert_eq!(alpha[0], 0.0);
    // A Gaussian filter splats as the image does: still a coverage in [0, 1].
    let g = scene(r#"<rfilter type="gaussian"/>"#, "").unwrap();
    let ga = coverage_alpha(&g.scene, 16, 3, false);
    assert!(ga.iter().all(|a| (0.0..=1.0).contains(a)) && ga[16 * 32 + 16] == 1.0 && ga[0] == 0.0);
    // An environment makes every ray valid unless the integrator hides emitters; an area
    // light elsewhere does not.
    let sky = scene(r#"<rfilter type="box"/>"#, r#"<emitter type="constant"/>"#).unwrap();
    assert!(coverage_alpha(&sky.scene, 4, 3, false).iter().all(|&a| a == 1.0));
    assert_eq!(coverage_alpha(&sky.scene, 4, 3, true)[0], 0.0);
}

#[test]
fn exr_channels_follow_the_pixel_and_component_formats() {
    let dir = std::env::temp_dir().join(format!("caustic-film-format-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (w, h) = (4u32, 3u32);
    let data: Vec<Color> = (0..w * h).map(|i| Color::new(0.1 * i as f32, 0.5, 2.0 - 0.1 * i as f32)).collect();
    let alpha: Vec<f32> = (0..w * h).map(|i| (i % 2) as f32).collect();
    let extra = [Channel { name: "dd.T".into(), values: vec![1.5; (w * h) as usize] }];
    let cases = [
        (PixelFormat::Rgba, ComponentFormat::Float32, vec!["A", "B", "G", "R", "dd.T"]),
        (PixelFormat::LuminanceAlpha, ComponentFormat::Float16, vec!["A", "Y", "dd.T"]),
        (PixelFormat::Luminance, ComponentFormat::Float32, vec!["Y", "dd.T"]),
        (PixelFormat::Xyz, ComponentFormat::Float16, vec!["X", "Y", "Z", "dd.T"]),
    ];
    for (pixel, component, names) in cases {
        let path = dir.join(format!("{pixel:?}_{component:?}.exr"));
        let format = FilmFormat { pixel, component };
        write_image_formatted(&path, w, h, &data, Some(&alpha), &extra, format, 0.0).unwrap();
        let (rw, rh, channels) = read_exr_channels(&path).unwrap();
        assert_eq!((rw, rh), (w as usize, h as usize));
        let mut got: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
        got.sort();
        assert_eq!(got, names, "{pixel:?}");
        let tol = if component == ComponentFormat::Float16 { 2e-3 } else { 1e-6 };
        let find = |n: &str| &channels.iter().find(|c| c.name == n).unwrap().values;
        for (i, c) in data.iter().enumerate() {
            if let Some(y) = channels.iter().find(|c| c.name == "Y").map(|c| c.values[i]) {
                // Mitsuba's luminance: the Y of sRGB → XYZ.
                let want = 0.212671 * c.r + 0.715160 * c.g + 0.072169 * c.b;
                assert!((y - want).abs() <= tol * want.abs().max(1.0), "{pixel:?} Y {y} vs {want}");
            }
        }
        if pixel.has_alpha() {
            assert_eq!(find("A"), &alpha);
        }
        // The sample type: half floats hold 11 significant bits.
        let t = find("dd.T");
        assert!(t.iter().all(|&v| v == 1.5));
        let half_sized = std::fs::metadata(&path).unwrap().len();
        let full = dir.join("full.exr");
        write_image_formatted(
            &full,
            w,
            h,
            &data,
            Some(&alpha),
            &extra,
            FilmFormat { pixel, component: ComponentFormat::Float32 },
            0.0,
        )
        .unwrap();
        let full_sized = std::fs::metadata(&full).unwrap().len();
        assert_eq!(component == ComponentFormat::Float16, half_sized < full_sized, "{pixel:?} {component:?}");
    }
    // A pixel format with alpha needs the alpha channel.
    let err = write_image_formatted(
        &dir.join("x.exr"),
        w,
        h,
        &data,
        None,
        &[],
        FilmFormat { pixel: PixelFormat::Rgba, component: ComponentFormat::Float32 },
        0.0,
    );
    assert!(err.is_err());
    let _ = std::fs::remove_dir_all(&dir);
}
