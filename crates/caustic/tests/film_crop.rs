//! The film's crop window (Mitsuba 3's `crop_offset_x/y`, `crop_width/height`): the image is
//! the window, and each of its pixels is the whole film's pixel at the same place, rendered
//! with the same random numbers (samples are keyed on the pixel's index on the whole film).
//! With a box filter the two renders agree to float rounding (a window's film position
//! (x + u) + offset rounds differently from the whole film's (x + offset) + u, so rays differ
//! in the last bit); with a wider filter, so do the pixels whose filter footprint stays inside
//! the window (the window's edge pixels miss the splats of samples outside it, as in Mitsuba
//! without `sample_border`).

use caustic::film::{develop, Filter};
use caustic::job::render::render_scene;
use caustic::job::{load_file, Overrides};
use caustic::math::Color;
use caustic::render::RenderOptions;
use caustic::scene::xml::LoadOptions;
use std::path::{Path, PathBuf};

const SEED: u64 = 0xC40F;

fn scene_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/reference/crop_window.xml")
}

/// Renders scenes/reference/crop_window.xml (8 spp, path tracer) with the crop window given
/// by the defaults; returns (width, height, image).
fn render(defaults: &[(&str, &str)], filter: Option<Filter>) -> (u32, u32, Vec<Color>) {
    let opts = LoadOptions { defaults: defaults.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect() };
    let l = load_file(&scene_path(), &opts, &Overrides::default()).unwrap();
    let mut scene = l.scene;
    if let Some(f) = filter {
        scene.filter = f;
    }
    let r = render_scene(&scene, &l.job, &RenderOptions::new(8, SEED)).unwrap();
    (r.film.width, r.film.height, develop(&r.film.data))
}

/// Equal up to float rounding (10⁻⁴ relative: a ray that differs in its last bit may still
/// take another path at a rare sample, but not at 8 of them in a pixel by more than this).
fn close(a: Color, b: Color) -> bool {
    (0..3).all(|c| (a[c] - b[c]).abs() <= 1e-4 * (a[c].abs() + b[c].abs()) + 1e-7)
}

const WHOLE: &[(&str, &str)] = &[("ox", "0"), ("oy", "0"), ("cw", "48"), ("ch", "40")];

#[test]
fn crop_window_renders_the_same_pixels_as_the_whole_film() {
    let (fw, fh, full) = render(WHOLE, None);
    assert_eq!((fw, fh), (48, 40));
    let (cw, ch, crop) = render(&[], None);
    assert_eq!((cw, ch), (24, 16), "the image is the crop window");
    let (ox, oy) = (10, 14);
    for y in 0..ch as usize {
        for x in 0..cw as usize {
            let (a, b) = (crop[y * 24 + x], full[(y + oy) * 48 + x + ox]);
            assert!(close(a, b), "pixel ({x}, {y}) of the window: {a:?} vs {b:?}");
        }
    }
    assert!(crop.iter().any(|c| c.max_component() > 0.0));
}

#[test]
fn wide_filters_agree_away_from_the_window_edge() {
    let gauss = Some(Filter::Gaussian { stddev: 0.5 });
    let (_, _, full) = render(WHOLE, gauss);
    let (cw, ch, crop) = render(&[("ox", "5"), ("oy", "3"), ("cw", "30"), ("ch", "20")], gauss);
    // The Gaussian reaches 2 pixels: pixels at least 3 from the window's edge see every splat.
    for y in 3..ch as usize - 3 {
        for x in 3..cw as usize - 3 {
            let (a, b) = (crop[y * 30 + x], full[(y + 3) * 48 + x + 5]);
            assert!(close(a, b), "pixel ({x}, {y}): {a:?} vs {b:?}");
        }
    }
}

#[test]
fn crop_window_past_the_film_edge_is_an_error() {
    let opts = LoadOptions { defaults: vec![("ox".into(), "30".into())] };
    let Err(e) = load_file(&scene_path(), &opts, &Overrides::default()) else { panic!("must fail") };
    let e = e.to_string();
    assert!(
        e.contains("invalid crop window: crop_offset (30, 14) + crop size (24, 16) exceeds the film (48x40)"),
        "{e}"
    );
}
