//! `ppb` (progressive photon beams, `caustic::integrator::ppb`): the beam × beam estimate
//! against closed forms and volpath as the radius shrinks, its kernel normalisation, the
//! scene checks.
//!
//! * [`single_scattering_slab_converges_with_the_beam_radius`]: a slab lit obliquely by a
//!   directional light, one scattering (max_depth 2): L = σ_s p E ∫₀¹ e^{−σ_t (1−z)/μ_l − σ_t z} dz
//!   along the camera ray (volpath's `tests/media.rs` checks the same closed form for a
//!   perpendicular light). The beam field is uniform, so the estimate is unbiased at every
//!   radius (checked at three), long and short beams alike; the estimate with a kernel off by
//!   π/4 is not.
//! * [`volumetric_caustic_agrees_with_volpath`]: `scenes/fog_caustic.xml` at 8² (box filter)
//!   against a volpath render of 8192 samples per pixel: the squared bias (noise removed)
//!   at three fixed beam radii and its slope are printed; at the smallest radius the pixels
//!   and the image mean agree with volpath; with the kernel off by π/4 the image mean does not.

mod common;

use caustic::integrator::ppb::{BeamType, PpbRenderer, PpbSettings};
use caustic::integrator::IntegratorSettings;
use caustic::math::Color;
use caustic::spatial::Kernel;
use common::load_xml;

const SLAB: &str = r#"<scene version="3.0.0"><integrator type="volpath"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective"><float name="fov" value="0.5"/>
      <transform name="to_world"><lookat origin="0,0,-4" target="0,0,0" up="0,1,0"/></transform>
      <film type="hdrfilm"><integer name="width" value="1"/><integer name="height" value="1"/></film></sensor>
    <medium type="homogeneous" id="m"><float name="sigma_t" value="1"/><float name="albedo" value="0.5"/>
      <phase type="hg"><float name="g" value="0.5"/></phase></medium>
    <shape type="cube"><transform name="to_world"><scale x="2" y="2" z="0.5"/><translate z="0.5"/></transform>
      <bsdf type="null"/><ref name="interior" id="m"/></shape>
    <emitter type="directional"><vector name="direction" value="0.6, 0, -0.8"/><rgb name="irradiance" value="1"/></emitter>
  </scene>"#;

/// σ_s p E ∫₀¹ e^{−σ_t (1−z)/μ − σ_t z} dz for the slab (σ_t 1, σ_s 0.5, g 0.5, μ = 0.8, the
/// camera looking along +z, the light travelling along (0.6, 0, −0.8)).
fn slab_truth() -> f64 {
    let (sigma_t, sigma_s, g, mu) = (1.0f64, 0.5f64, 0.5f64, 0.8f64);
    // Mitsuba's HG with cos θ' = wi · wo, wi = −z (towards the camera), wo = (−0.6, 0, 0.8).
    let cos = -mu;
    let p = (1.0 - g * g) / (4.0 * std::f64::consts::PI * (1.0 + g * g + 2.0 * g * cos).powf(1.5));
    let k = sigma_t * (1.0 / mu - 1.0);
    sigma_s * p * (-sigma_t / mu).exp() * (k.exp() - 1.0) / k
}

/// Mean and standard error of `passes` independent passes' pixel values (channel average).
fn render(scene: &caustic::scene::Scene, settings: &PpbSettings, passes: u32, seed: u64) -> (f64, f64) {
    let mut r = PpbRenderer::new(scene, settings.clone()).unwrap();
    let pixels = (scene.camera.width * scene.camera.height) as usize;
    let mut prev = vec![0.0f64; pixels];
    let mut values = Vec::with_capacity(passes as usize);
    for _ in 0..passes {
        r.pass(seed);
        let mut v = 0.0;
        for (p, s) in prev.iter_mut().zip(r.sums()) {
            let now = (s[0] + s[1] + s[2]) / 3.0;
            v += now - *p;
            *p = now;
        }
        values.push(v / pixels as f64);
    }
    let n = values.len() as f64;
    let m = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

fn slab_settings(r: f32, beam_type: BeamType) -> PpbSettings {
    PpbSettings {
        photons_per_pass: 4000,
        beam_radius: r,
        initial_radius: 0.05,
        // α = 1: the radius stays r_1 (the loader asks for α < 1; fixed radii measure the bias).
        alpha: 1.0,
        beam_type,
        max_depth: 2,
        ..PpbSettings::default()
    }
}

#[test]
fn single_scattering_slab_converges_with_the_beam_radius() {
    let l = load_xml(SLAB).unwrap();
    let truth = slab_truth();
    let mut errors = Vec::new();
    for (i, r) in [1.0f32, 0.5, 0.05].into_iter().enumerate() {
        let (m, se) = render(&l.scene, &slab_settings(r, BeamType::Long), 400, 11 + i as u64);
        println!("r {r}: {m:.5} ± {se:.5} (truth {truth:.5}, error {:+.4})", m - truth);
        errors.push((r, m - truth, se));
    }
    // The beam field is uniform across the slab: the estimate is unbiased at every radius
    // (the closest points must lie on both segments, so beams and queries ending at the faces
    // lose nothing in expectation), and the noise grows as r shrinks.
    for &(r, e, se) in &errors {
        assert!(e.abs() < 4.0 * se + 0.01 * truth, "r {r}: error {e} ± {se}");
    }
    assert!(errors[2].2 > errors[0].2, "the noise should grow as the radius shrinks: {errors:?}");
    // Short beams: the same expectation.
    let (m, se) = render(&l.scene, &slab_settings(0.05, BeamType::Short), 400, 41);
    assert!((m - truth).abs() < 4.0 * se + 0.01 * truth, "short beams: {m} ± {se}, truth {truth}");
    // The kernel off by π/4 (the ratio of a disc's area to its square's): the test sees it.
    let broken = PpbSettings { kernel_scale: std::f32::consts::FRAC_PI_4, ..slab_settings(0.05, BeamType::Long) };
    let (m, se) = render(&l.scene, &broken, 400, 43);
    assert!((m - truth).abs() > 4.0 * se + 0.01 * truth, "a broken kernel normalisation passed: {m} ± {se}");
}

#[test]
fn ppb_refuses_heterogeneous_media_and_chromatic_short_beams() {
    let chromatic =
        SLAB.replace(r#"<float name="sigma_t" value="1"/>"#, r#"<rgb name="sigma_t" value="1, 0.5, 0.25"/>"#);
    let l = load_xml(&chromatic).unwrap();
    let short = PpbSettings { beam_type: BeamType::Short, ..PpbSettings::default() };
    let e = PpbRenderer::new(&l.scene, short).err().expect("short beams in a chromatic medium must be refused");
    assert!(e.contains("beam_type") && e.contains("'m'"), "{e}");
    assert!(PpbRenderer::new(&l.scene, PpbSettings::default()).is_ok());
    let het = SLAB.replace(
        r#"<float name="sigma_t" value="1"/>"#,
        r#"<volume name="sigma_t" type="constvolume"><float name="value" value="1"/></volume>"#,
    );
    let het = het.replace(r#"type="homogeneous""#, r#"type="heterogeneous""#);
    let l = load_xml(&het).unwrap();
    let settings = IntegratorSettings::Ppb(PpbSettings::default());
    let e = caustic::job::registry::check_media(&l.scene, &settings).unwrap_err();
    assert!(e.contains("heterogeneous") && e.contains("'m'") && e.contains("ppb"), "{e}");
    let _ = Color::BLACK;
    let _ = Kernel::Constant;
}

/// Per-pixel means and variances of the mean of a ppb render (passes as samples).
fn ppb_moments(scene: &caustic::scene::Scene, settings: &PpbSettings, passes: u32, seed: u64) -> common::Iterations {
    let mut r = PpbRenderer::new(scene, settings.clone()).unwrap();
    let pixels = (scene.camera.width * scene.camera.height) as usize;
    let mut prev = vec![[0.0f64; 3]; pixels];
    (0..passes)
        .map(|_| {
            r.pass(seed);
            r.sums()
                .iter()
                .zip(prev.iter_mut())
                .map(|(s, p)| {
                    let v = [(s[0] - p[0]) as f32, (s[1] - p[1]) as f32, (s[2] - p[2]) as f32];
                    *p = [s[0], s[1], s[2]];
                    v
                })
                .collect()
        })
        .collect()
}

/// Σ over pixels of (a − b)² − (var_a + var_b): the squared bias between two renders with
/// the noise taken out, and its standard error (from the noise terms' size).
fn squared_bias(a: &common::Iterations, b: &common::Iterations) -> (f64, f64) {
    let ((ma, va), (mb, vb)) = (common::pixel_moments(a), common::pixel_moments(b));
    let (mut s, mut noise) = (0.0, 0.0);
    for p in 0..ma.len() {
        for c in 0..3 {
            let v = va[p][c] + vb[p][c];
            s += (ma[p][c] - mb[p][c]).powi(2) - v;
            noise += 2.0 * v * v;
        }
    }
    (s, noise.sqrt())
}

#[test]
fn volumetric_caustic_agrees_with_volpath() {
    let mut l = common::load(&common::repo().join("scenes/fog_caustic.xml"), &[("res", "8".to_string())]);
    l.scene.filter = caustic::film::Filter::Box;
    let volpath = common::render_path(&l.scene, &l.job.integrator, 8192, 5);
    let mut results = Vec::new();
    for (i, r) in [0.4f32, 0.2, 0.05].into_iter().enumerate() {
        let s = PpbSettings {
            photons_per_pass: 4000,
            beam_radius: r,
            initial_radius: 0.1,
            alpha: 1.0,
            max_depth: 12,
            ..PpbSettings::default()
        };
        let ppb = ppb_moments(&l.scene, &s, 120, 21 + i as u64);
        let (b2, b2_se) = squared_bias(&ppb, &volpath);
        let z = common::z_test(&ppb, &volpath);
        println!(
            "r {r}: squared bias {b2:.3e} ± {b2_se:.3e}, pixel pass fraction {:.3}, means {:.5} / {:.5} (z {:.2})",
            z.pass_fraction, z.means.0, z.means.1, z.image_z
        );
        results.push((r, b2, b2_se, z));
    }
    // The measured bias falls with r: the squared bias (noise removed) at the largest radius
    // above that at the smallest, whose renders agree with volpath pixel by pixel and in the
    // image mean.
    let slope = (results[0].1.max(1e-12) / results[2].1.max(1e-12)).ln() / (results[0].0 / results[2].0).ln() as f64;
    println!("squared bias slope against r (0.4 → 0.05): {slope:.2}");
    let small = &results[2].3;
    assert!(small.pass_fraction >= 0.95, "pixels agreeing with volpath: {}", small.pass_fraction);
    assert!(small.image_z.abs() < 4.0, "image mean z {}", small.image_z);
    // A broken kernel normalisation (π/4) leaves the volumetric caustic visibly off.
    let broken = PpbSettings {
        photons_per_pass: 4000,
        beam_radius: 0.05,
        initial_radius: 0.1,
        alpha: 1.0,
        max_depth: 12,
        kernel_scale: std::f32::consts::FRAC_PI_4,
        ..PpbSettings::default()
    };
    let z = common::z_test(&ppb_moments(&l.scene, &broken, 120, 23), &volpath);
    println!("broken kernel: pass fraction {:.3}, image z {:.2}", z.pass_fraction, z.image_z);
    assert!(z.image_z.abs() > 4.0, "a broken kernel normalisation passed: image z {}", z.image_z);
}
