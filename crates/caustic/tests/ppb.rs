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
//! * [`ppb_converges_with_the_beam_radius_in_dense_fog`]: a dense fog box over a floor, with
//!   and without a glass sphere (a volumetric caustic), against volpath as the radius halves:
//!   the image mean's error falls first order in r (the kernel's support cut at the medium's
//!   boundary), slope ≥ 0.7 per halving; with the kernel off by π/4 the caustic scene fails.
//! * [`volumetric_caustic_agrees_with_volpath`]: `scenes/fog_caustic.xml` at 8² (box filter,
//!   thin fog): pixels and image mean agree with volpath at r = 0.4 and 0.1 (the bias is
//!   below the noise there); with the kernel off by π/4 the image mean does not.
//! * [`ppb_bias_sweep`] (ignored, slow): the table of bench/RESULTS.md.

mod common;

use caustic::integrator::ppb::{BeamType, PpbRenderer, PpbSettings, SingleScatter};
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
        // Every beam: at max_depth 2 the image is single scattering, which `nee` leaves out
        // of the beams.
        single_scatter: SingleScatter::Beams,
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
    // Single scattering by NEE at an equiangular distance (the default): the same closed form,
    // with no radius and less noise than the beams at r = 0.05 with the same passes.
    let nee = PpbSettings { single_scatter: SingleScatter::Nee, ..slab_settings(0.05, BeamType::Long) };
    let (m, se) = render(&l.scene, &nee, 400, 47);
    println!("nee: {m:.5} ± {se:.5} (truth {truth:.5}); beams at r 0.05: ± {:.5}", errors[2].2);
    assert!((m - truth).abs() < 4.0 * se + 0.005 * truth, "nee single scattering: {m} ± {se}, truth {truth}");
    assert!(se < errors[2].2, "nee single scattering noisier than the beams: {se} vs {}", errors[2].2);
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

/// ppb at a fixed beam radius (α = 1, the surface radius equal to it) on `l`: the relative
/// error of the image mean against `volpath`, its standard error, and the pixel z-test.
#[allow(clippy::too_many_arguments)]
fn mean_error(
    l: &common::Loaded,
    volpath: &common::Iterations,
    r: f32,
    max_depth: i32,
    kernel_scale: f32,
    single_scatter: SingleScatter,
    passes: u32,
    seed: u64,
) -> (f64, f64, common::ZTest) {
    let s = PpbSettings {
        single_scatter,
        photons_per_pass: 4000,
        beam_radius: r,
        initial_radius: r,
        alpha: 1.0,
        max_depth,
        kernel_scale,
        ..PpbSettings::default()
    };
    let z = common::z_test(&common::render_ppb(&l.scene, &s, passes, seed), volpath);
    let rel = z.means.0 / z.means.1 - 1.0;
    let se = (z.means.0 - z.means.1).abs() / z.image_z.abs().max(1e-9) / z.means.1;
    (rel, se, z)
}

/// ppb against volpath as the radius halves, on the dense fog box over a floor (σ_t 1.5) and
/// the same box with a glass sphere (a volumetric caustic). The beam × beam kernel is
/// symmetric, so inside the fog its bias is O(r²); where the kernel's support leaves the
/// medium (beams and query segments within r of the fog's boundary, cut there) it loses a
/// share of order r: first order, the image mean's error halving with r (measured 0.8–1.0
/// per halving, `ppb_bias_sweep`), and the test asks for ≥ 0.7 over two halvings, the last
/// error within 6 % (measured −3.2 % and −4.9 % at r = 0.1). With the kernel off by π/4 the
/// error is ≈ −20 % at every radius: the final-error check fails.
#[test]
fn ppb_converges_with_the_beam_radius_in_dense_fog() {
    for (name, glass) in [("fog box + floor", false), ("volumetric caustic in dense fog", true)] {
        let l = common::fog_floor(8, glass);
        let volpath = common::render_path(&l.scene, &l.job.integrator, 8192, 5);
        let mut errors = Vec::new();
        for (i, r) in [0.4f32, 0.2, 0.1].into_iter().enumerate() {
            let (e, se, z) = mean_error(&l, &volpath, r, -1, 1.0, SingleScatter::Beams, 100, 51 + i as u64);
            eprintln!(
                "{name}: r {r}: image mean {:+.2} % ± {:.2} %, pixels passing {:.3}",
                100.0 * e,
                100.0 * se,
                z.pass_fraction
            );
            errors.push((e, se));
        }
        let slope = (errors[0].0.abs() / errors[2].0.abs().max(1e-9)).log2() / 2.0;
        eprintln!("{name}: slope {slope:.2} per halving of r (first order: 1)");
        let (last, se) = errors[2];
        assert!(last.abs() < 0.06 + 3.0 * se, "{name}: error {last} at r = 0.1");
        assert!(slope >= 0.7, "{name}: slope {slope:.2} ({errors:?})");
        // With single scattering by NEE (the default) the beams keep the multiple scattering
        // and the caustic: agreement at the smallest radius.
        let (e, se, z) = mean_error(&l, &volpath, 0.1, -1, 1.0, SingleScatter::Nee, 100, 57);
        eprintln!(
            "{name}: nee single scattering, r 0.1: {:+.2} % ± {:.2} %, pixels passing {:.3}",
            100.0 * e,
            100.0 * se,
            z.pass_fraction
        );
        assert!(e.abs() < 0.06 + 3.0 * se, "{name}: nee single scattering: error {e} at r = 0.1");
        if glass {
            let (e, se, _) =
                mean_error(&l, &volpath, 0.1, -1, std::f32::consts::FRAC_PI_4, SingleScatter::Beams, 100, 61);
            eprintln!("{name}: kernel × π/4: {:+.2} % ± {:.2} %", 100.0 * e, 100.0 * se);
            assert!(e.abs() > 0.06 + 3.0 * se, "a broken kernel normalisation passed: {e}");
        }
    }
}

/// scenes/fog_caustic.xml at 8² (thin fog, σ_t 0.12): the beams carry a small share of the
/// image, and their bias is below the comparison's noise (0.7 % of the mean) at every radius
/// of `ppb_bias_sweep` (0.4 to 0.025): ppb agrees with volpath pixel by pixel and in the mean
/// at r = 0.4 and 0.1, and with the kernel off by π/4 it does not.
#[test]
fn volumetric_caustic_agrees_with_volpath() {
    let mut l = common::load(&common::repo().join("scenes/fog_caustic.xml"), &[("res", "8".to_string())]);
    l.scene.filter = caustic::film::Filter::Box;
    let volpath = common::render_path(&l.scene, &l.job.integrator, 8192, 5);
    for (i, (r, single)) in [
        (0.4f32, SingleScatter::Beams),
        (0.1, SingleScatter::Beams),
        (0.4, SingleScatter::Nee),
        (0.1, SingleScatter::Nee),
    ]
    .into_iter()
    .enumerate()
    {
        let (e, se, z) = mean_error(&l, &volpath, r, 12, 1.0, single, 120, 21 + i as u64);
        eprintln!(
            "fog_caustic: r {r}, {}: {:+.2} % ± {:.2} %, pixels passing {:.3}",
            single.name(),
            100.0 * e,
            100.0 * se,
            z.pass_fraction
        );
        assert!(z.pass_fraction >= 0.95, "r {r}: pixels agreeing with volpath: {}", z.pass_fraction);
        assert!(z.image_z.abs() < 4.0, "r {r}: image mean z {}", z.image_z);
    }
    let (e, se, z) = mean_error(&l, &volpath, 0.1, 12, std::f32::consts::FRAC_PI_4, SingleScatter::Beams, 120, 23);
    eprintln!("broken kernel: {:+.2} % ± {:.2} %, image z {:.2}", 100.0 * e, 100.0 * se, z.image_z);
    assert!(z.image_z.abs() > 4.0, "a broken kernel normalisation passed: image z {}", z.image_z);
}

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// The bias of ppb against volpath as the beam radius halves (α = 1: fixed radii), on
/// fog_caustic and the fog box over a floor, 8²: the image mean's relative error and the
/// per-pixel squared bias (noise removed) per radius, with the surface radius held at
/// `PPB_SWEEP_RS` (0: equal to the beam radius). Slow: `cargo test --release -p caustic
/// --test ppb -- --ignored ppb_bias_sweep --nocapture` (env: PPB_SWEEP_PASSES, PPB_SWEEP_RS,
/// PPB_SWEEP_SCENE = caustic | floor | glass | both, PPB_SWEEP_SPP, PPB_SWEEP_SHORT = 1, PPB_SWEEP_NEE = 1: single
/// scattering by NEE).
#[test]
#[ignore]
fn ppb_bias_sweep() {
    let passes: u32 = env("PPB_SWEEP_PASSES", 200);
    let rs: f32 = env("PPB_SWEEP_RS", 0.0);
    let spp: u32 = env("PPB_SWEEP_SPP", 16384);
    let which: String = env("PPB_SWEEP_SCENE", "both".to_string());
    let beam_type = if env("PPB_SWEEP_SHORT", 0u32) == 1 { BeamType::Short } else { BeamType::Long };
    let mut scenes = Vec::new();
    if which == "caustic" || which == "both" {
        let mut l = common::load(&common::repo().join("scenes/fog_caustic.xml"), &[("res", "8".to_string())]);
        l.scene.filter = caustic::film::Filter::Box;
        scenes.push(("fog_caustic", l, 12));
    }
    if which == "floor" || which == "both" {
        scenes.push(("fog box + floor", common::fog_floor(8, false), -1));
    }
    if which == "glass" || which == "both" {
        scenes.push(("fog box + floor + glass sphere", common::fog_floor(8, true), -1));
    }
    // max_depth as the scene's volpath (fog_caustic: 12; the fog boxes: unbounded).
    for (name, l, max_depth) in &scenes {
        let t = std::time::Instant::now();
        let volpath = common::render_path(&l.scene, &l.job.integrator, spp, 5);
        let z = common::z_test(&volpath, &volpath);
        eprintln!("{name}: volpath {spp} spp, mean {:.5} ({:.1} s)", z.means.0, t.elapsed().as_secs_f64());
        for (i, r) in [0.4f32, 0.2, 0.1, 0.05, 0.025].into_iter().enumerate() {
            let t = std::time::Instant::now();
            let s = PpbSettings {
                photons_per_pass: 4000,
                beam_radius: r,
                initial_radius: if rs > 0.0 { rs } else { r },
                alpha: 1.0,
                beam_type,
                max_depth: *max_depth,
                single_scatter: if env("PPB_SWEEP_NEE", 0u32) == 1 { SingleScatter::Nee } else { SingleScatter::Beams },
                ..PpbSettings::default()
            };
            let ppb = common::render_ppb(&l.scene, &s, passes, 31 + i as u64);
            let (b2, b2_se) = squared_bias(&ppb, &volpath);
            let z = common::z_test(&ppb, &volpath);
            let rel = z.means.0 / z.means.1 - 1.0;
            let rel_se = (z.means.0 - z.means.1).abs() / z.image_z.abs().max(1e-9) / z.means.1;
            eprintln!(
                "{name}: r {r:.3}: mean {:+.2} % ± {:.2} %, squared bias {b2:.3e} ± {b2_se:.3e}, pixels passing {:.3} ({:.1} s)",
                100.0 * rel,
                100.0 * rel_se,
                z.pass_fraction,
                t.elapsed().as_secs_f64()
            );
        }
    }
}

/// `single_scattering` from the scene file: `nee` (the default) or `beams`; anything else is an
/// error naming the parameter and the values it takes.
#[test]
fn single_scattering_parameter_is_read_and_checked() {
    let with = |v: &str| {
        SLAB.replace(
            r#"<integrator type="volpath"><integer name="max_depth" value="2"/></integrator>"#,
            &format!(r#"<integrator type="ppb"><string name="single_scattering" value="{v}"/></integrator>"#),
        )
    };
    for (v, want) in [("nee", SingleScatter::Nee), ("beams", SingleScatter::Beams)] {
        let l = load_xml(&with(v)).unwrap();
        let IntegratorSettings::Ppb(s) = &l.job.integrator else { panic!("not ppb: {:?}", l.job.integrator) };
        assert_eq!(s.single_scatter, want);
    }
    let default = SLAB.replace(
        r#"<integrator type="volpath"><integer name="max_depth" value="2"/></integrator>"#,
        r#"<integrator type="ppb"/>"#,
    );
    let IntegratorSettings::Ppb(s) = load_xml(&default).unwrap().job.integrator else { panic!("not ppb") };
    assert_eq!(s.single_scatter, SingleScatter::Nee);
    let e = load_xml(&with("both")).err().expect("single_scattering = both must be refused");
    assert!(e.contains("single_scattering") && e.contains("'nee' or 'beams'"), "{e}");
}
