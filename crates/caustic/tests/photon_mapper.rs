//! The photon mapper against analytic answers and against Mitsuba 3's path-traced reference
//! (`tests/reference/`, the same data as `mitsuba_reference.rs`).

use caustic::image_io;
use caustic::integrator::{Integrator, PhotonMapSettings};
use caustic::math::Color;
use caustic::render::{render, RenderOptions};

mod common;
use common::{block_error, load_photon_mapped as load, masked, mean, repo};

/// The constant furnace (a diffuse sphere of albedo 0.5 under a uniform sky of radiance 1)
/// has Mitsuba's reference; the photon mapper must reproduce its image mean within 1 %.
#[test]
fn constant_furnace_matches_reference() {
    let settings =
        PhotonMapSettings { global_photons: 100_000, caustic_photons: 0, gather_samples: 16, ..Default::default() };
    let scene = load("constant_furnace.xml", 32, settings);
    let integrator = Integrator::new(&scene);
    let img = render(&scene, &integrator, &RenderOptions::new(16, 1)).film.image();
    let reference =
        image_io::read_image(&repo().join("crates/caustic/tests/reference/constant_furnace.ref.exr"), true).unwrap();
    let (m, r) = (mean(&img).average(), mean(&reference.data).average());
    assert!((m - r).abs() < 0.01 * r, "photon mapper {m} vs reference {r}");
}

/// The default caustic Cornell box: the photon mapper (final gathering + caustic map) agrees
/// with Mitsuba 3's path-traced reference away from the light's own pixels: image mean within
/// 2 %, 8×8 blocks within 4 % on
/// average (the estimator is consistent, not unbiased: this bounds its bias at these photon
/// counts), and the caustic region under the sphere carries the reference's energy within 5 %.
#[test]
fn cornell_caustic_agrees_with_path_traced_reference() {
    let settings = PhotonMapSettings {
        global_photons: 200_000,
        caustic_photons: 200_000,
        gather_samples: 16,
        ..Default::default()
    };
    let scene = load("cornell_caustic.xml", 32, settings);
    let integrator = Integrator::new(&scene);
    let img = render(&scene, &integrator, &RenderOptions::new(16, 2)).film.image();
    let reference =
        image_io::read_image(&repo().join("crates/caustic/tests/reference/cornell_caustic.ref.exr"), true).unwrap();
    let (img, refd) = (masked(&img, &reference.data), masked(&reference.data, &reference.data));
    let (m, r) = (mean(&img).average(), mean(&refd).average());
    let err = block_error(&img, &refd, 32, 32);
    eprintln!("photon mapper mean {m:.4} vs reference {r:.4}; block error {:.2}%", 100.0 * err);
    assert!((m - r).abs() < 0.02 * r, "image mean {m} vs reference {r}");
    assert!(err < 0.04, "8x8 block mean relative error {:.2}%", 100.0 * err);
    // The caustic under the sphere (sphere at x = 0.25, floor at y = -1): the bottom rows
    // below the sphere's centre.
    let region = |im: &[Color]| -> f64 {
        let mut s = 0.0;
        for y in 27..32 {
            for x in 17..23 {
                s += im[y * 32 + x].average() as f64;
            }
        }
        s
    };
    let (c, cr) = (region(&img), region(&refd));
    assert!((c - cr).abs() < 0.05 * cr, "caustic region energy {c} vs reference {cr}");
}

#[test]
fn direct_visualisation_is_close_but_blotchy() {
    let settings = PhotonMapSettings { global_photons: 100_000, direct_visualization: true, ..Default::default() };
    let scene = load("cornell_caustic.xml", 32, settings);
    let integrator = Integrator::new(&scene);
    let img = render(&scene, &integrator, &RenderOptions::new(4, 3)).film.image();
    let reference =
        image_io::read_image(&repo().join("crates/caustic/tests/reference/cornell_caustic.ref.exr"), true).unwrap();
    let (img, refd) = (masked(&img, &reference.data), masked(&reference.data, &reference.data));
    let (m, r) = (mean(&img).average(), mean(&refd).average());
    assert!((m - r).abs() < 0.1 * r, "direct visualisation mean {m} vs reference {r}");
}

#[test]
fn photon_mapper_is_deterministic_across_thread_counts() {
    let settings =
        PhotonMapSettings { global_photons: 20_000, caustic_photons: 20_000, gather_samples: 4, ..Default::default() };
    let scene = load("cornell_caustic.xml", 16, settings);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let integrator = Integrator::new(&scene);
            render(&scene, &integrator, &RenderOptions::new(2, 9)).film.image()
        })
    };
    assert!(run(1) == run(2), "photon mapper images differ between 1 and 2 threads");
}

/// Rough glass (GGX α = 0.1) and rough gold (α = 0.2) sit at and above the default
/// `specular_threshold` (0.1), so both are non-specular for the photon mapper: photons are
/// stored on them and they are gathered over. Moving the threshold above both makes them
/// specular (no photons, camera paths continue through them). Either way the photon mapper must
/// agree with Mitsuba's path-traced reference: no light may go missing or be counted twice on
/// either side of the threshold.
#[test]
fn rough_glass_and_metal_agree_with_reference_on_both_sides_of_the_threshold() {
    let reference =
        image_io::read_image(&repo().join("crates/caustic/tests/reference/cornell_glossy.ref.exr"), true).unwrap();
    for threshold in [0.1f32, 0.5] {
        let settings = PhotonMapSettings {
            global_photons: 200_000,
            caustic_photons: 100_000,
            gather_samples: 16,
            glossy_samples: 16,
            specular_threshold: threshold,
            ..Default::default()
        };
        let scene = load("cornell_glossy.xml", 32, settings);
        let integrator = Integrator::new(&scene);
        let img = render(&scene, &integrator, &RenderOptions::new(16, 4)).film.image();
        let (img, refd) = (masked(&img, &reference.data), masked(&reference.data, &reference.data));
        let (m, r) = (mean(&img).average(), mean(&refd).average());
        let err = block_error(&img, &refd, 32, 32);
        eprintln!("threshold {threshold}: mean {m:.4} vs reference {r:.4}; block error {:.2}%", 100.0 * err);
        assert!((m - r).abs() < 0.03 * r, "threshold {threshold}: image mean {m} vs reference {r}");
        assert!(err < 0.05, "threshold {threshold}: 8x8 block mean relative error {:.2}%", 100.0 * err);
    }
}
