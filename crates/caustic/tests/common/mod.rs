//! Helpers shared by the integration tests that compare images.
#![allow(dead_code)] // each test binary uses a subset

use caustic::film::Filter;
use caustic::integrator::{IntegratorSettings, PhotonMapSettings};
use caustic::math::Color;
use caustic::scene::xml::{load_file, LoadOptions};
use caustic::scene::Scene;
use std::path::{Path, PathBuf};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Loads `scenes/NAME` at `res`² with the photon mapper and a box filter.
pub fn load_photon_mapped(name: &str, res: usize, settings: PhotonMapSettings) -> Scene {
    let opts = LoadOptions { defaults: vec![("res".into(), res.to_string())] };
    let mut scene = load_file(&repo().join("scenes").join(name), &opts).unwrap().scene;
    scene.integrator = IntegratorSettings::PhotonMap(settings);
    scene.filter = Filter::Box;
    scene
}

pub fn mean(img: &[Color]) -> Color {
    img.iter().copied().sum::<Color>() / img.len() as f32
}

/// Pixels that see the (tiny, very bright) light directly, even partially, are left out of the
/// comparisons: with a box filter their value is mostly pixel-coverage noise of the light's
/// edge, for every estimator alike, and says nothing about the estimators.
pub fn masked(img: &[Color], reference: &[Color]) -> Vec<Color> {
    img.iter().zip(reference).map(|(&a, r)| if r.average() < 1.5 { a } else { Color::BLACK }).collect()
}

/// Mean relative error of 8×8 block averages, ε = 1 % of the reference mean.
pub fn block_error(a: &[Color], b: &[Color], w: usize, h: usize) -> f64 {
    let eps = 0.01 * b.iter().map(|c| c.average() as f64).sum::<f64>() / b.len() as f64;
    let (mut sum, mut n) = (0.0, 0);
    for by in (0..h).step_by(8) {
        for bx in (0..w).step_by(8) {
            let (mut x, mut y) = (0.0f64, 0.0f64);
            for j in by..(by + 8).min(h) {
                for i in bx..(bx + 8).min(w) {
                    x += a[j * w + i].average() as f64;
                    y += b[j * w + i].average() as f64;
                }
            }
            sum += (x - y).abs() / (y + 64.0 * eps);
            n += 1;
        }
    }
    sum / n as f64
}

/// A committed Mitsuba 3 reference (`tests/reference/NAME.{ref,var,json}`): the per-pixel mean,
/// the variance of that mean, and the samples per pixel behind it (`spp` × `runs`).
pub struct MitsubaReference {
    pub mean: Vec<Color>,
    pub var: Vec<Color>,
    pub samples: u32,
}

pub fn mitsuba_reference(name: &str) -> MitsubaReference {
    let dir = repo().join("crates/caustic/tests/reference");
    let read = |ext: &str| caustic::image_io::read_image(&dir.join(format!("{name}.{ext}.exr")), true).unwrap().data;
    let json = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
    let num = |key: &str| -> u32 {
        let k = format!("\"{key}\"");
        let rest = &json[json.find(&k).unwrap_or_else(|| panic!("{name}.json: no {key}")) + k.len()..];
        let rest = rest.trim_start().trim_start_matches(':').trim_start();
        rest[..rest.find([',', '}', '\n']).unwrap_or(rest.len())].trim().parse().unwrap()
    };
    MitsubaReference { mean: read("ref"), var: read("var"), samples: num("spp") * num("runs") }
}
