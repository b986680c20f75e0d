//! Participating media (issue 16): analytic tests of `volpath` and of the medium-aware walk
//! and visibility, the loader's media, and the refusal of estimators without media support.
//!
//! * a pure absorber around the camera (σ_t = 1, R = 1, constant emitter 1): e⁻¹ in the mean;
//! * furnaces: an albedo-1 medium in a null sphere, and in a dielectric sphere, under a uniform
//!   environment of radiance 1, from outside: 1 in the mean (any phase function);
//! * single scattering in a slab lit by a directional light along its normal, against the
//!   closed form σ_s p(θ) E L e^{−σ_t L} (HG with g = 0.5: checks Mitsuba's sign convention);
//! * the shadow ray's transmittance through media and null boundaries;
//! * the loader's errors.
//!
//! Each mean is compared with a z-test against its own standard error (|z| < 4.5).

mod common;

use caustic::job::registry;
use caustic::math::{Color, Sampler};
use caustic::transport::{transmittance_in, SegmentEnd};
use common::load_xml;
use glam::Vec3;

/// Mean and standard error of `n` radiance samples along the rays `ray(i, sampler)`.
fn estimate(l: &common::Loaded, n: u32, ray: impl Fn(&mut Sampler) -> caustic::geometry::Ray) -> ([f64; 3], [f64; 3]) {
    let integrator = l.integrator();
    let (mut s1, mut s2) = ([0.0f64; 3], [0.0f64; 3]);
    for i in 0..n {
        let mut sampler = Sampler::new(17, 0, i, 0);
        let r = ray(&mut sampler);
        let c = integrator.li(&l.scene, &r, &mut sampler);
        assert!(c.is_valid(), "invalid sample {c:?}");
        for (k, v) in c.to_array().into_iter().enumerate() {
            s1[k] += v as f64;
            s2[k] += (v as f64) * (v as f64);
        }
    }
    let n = n as f64;
    let mean = s1.map(|s| s / n);
    let mut se = [0.0; 3];
    for k in 0..3 {
        se[k] = ((s2[k] / n - mean[k] * mean[k]).max(0.0) / (n - 1.0)).sqrt();
    }
    (mean, se)
}

fn assert_mean(what: &str, (mean, se): ([f64; 3], [f64; 3]), expected: [f64; 3]) {
    for k in 0..3 {
        let z = (mean[k] - expected[k]) / se[k].max(1e-9);
        assert!(
            z.abs() < 4.5,
            "{what}: channel {k}: mean {} ± {} vs expected {} (z = {z:.2})",
            mean[k],
            se[k],
            expected[k]
        );
    }
}

fn uniform_dir(s: &mut Sampler) -> Vec3 {
    caustic::math::warp::square_to_uniform_sphere(s.next_2d())
}

const CAMERA: &str = r#"<sensor type="perspective"><float name="fov" value="30"/>
    <transform name="to_world"><lookat origin="0,0,-4" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film>
    MEDIUM</sensor>"#;

fn scene(integrator: &str, camera_medium: &str, body: &str) -> String {
    format!(
        r#"<scene version="3.0.0"><integrator type="{integrator}"/>{}{body}</scene>"#,
        CAMERA.replace("MEDIUM", camera_medium)
    )
}

/// Camera at the centre of an absorbing sphere (null boundary, σ_t = 1, albedo 0, R = 1)
/// under a constant emitter of radiance 1: every direction sees e⁻¹. Also through `path`,
/// which renders media with volpath (and warns).
#[test]
fn pure_absorber_gives_exp_minus_one() {
    for integrator in ["volpath", "path"] {
        let xml = scene(
            integrator,
            r#"<ref id="absorber"/>"#,
            r#"<medium type="homogeneous" id="absorber"><float name="sigma_t" value="1"/><float name="albedo" value="0"/></medium>
               <shape type="sphere"><float name="radius" value="1"/><bsdf type="null"/><ref name="interior" id="absorber"/></shape>
               <emitter type="constant"><rgb name="radiance" value="1"/></emitter>"#,
        );
        let l = load_xml(&xml).unwrap();
        let e = (-1.0f64).exp();
        let est = estimate(&l, 20_000, |s| caustic::geometry::Ray::new(Vec3::ZERO, uniform_dir(s)));
        assert_mean(&format!("{integrator}: absorber"), est, [e; 3]);
    }
}

/// An albedo-1 medium inside a sphere under a uniform environment of radiance 1: radiance 1
/// in every direction from outside, whatever the phase function and the boundary (null or
/// dielectric. An error in the free-flight weights, the phase sampling,
/// the medium changes at the boundary or the NEE through the medium breaks it.
#[test]
fn furnace_albedo_one_medium() {
    let cases = [
        ("null, isotropic", r#"<bsdf type="null"/>"#, ""),
        ("null, hg 0.7", r#"<bsdf type="null"/>"#, r#"<phase type="hg"><float name="g" value="0.7"/></phase>"#),
        ("dielectric, isotropic", r#"<bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf>"#, ""),
        // (A rough dielectric is no furnace: its single-scattering microfacet model loses
        // energy; the Mitsuba references test that boundary.)
        (
            "dielectric, hg -0.4",
            r#"<bsdf type="dielectric"/>"#,
            r#"<phase type="hg"><float name="g" value="-0.4"/></phase>"#,
        ),
    ];
    for (what, bsdf, phase) in cases {
        let xml = scene(
            "volpath",
            "",
            &format!(
                r#"<medium type="homogeneous" id="m"><rgb name="sigma_t" value="0.5, 0.125, 1"/><float name="scale" value="4"/><float name="albedo" value="1"/>{phase}</medium>
                   <shape type="sphere"><float name="radius" value="1"/>{bsdf}<ref name="interior" id="m"/></shape>
                   <emitter type="constant"><rgb name="radiance" value="1"/></emitter>"#
            ),
        );
        let l = load_xml(&xml).unwrap();
        let est = estimate(&l, 12_000, |s| {
            // Rays from outside at random points of the sphere's disk.
            let d = caustic::math::warp::square_to_uniform_disk_concentric(s.next_2d()) * 0.999;
            caustic::geometry::Ray::new(Vec3::new(d.x, d.y, -4.0), Vec3::Z)
        });
        assert_mean(&format!("furnace, {what}"), est, [1.0; 3]);
    }
}

/// Single scattering in a slab z ∈ [0, 1] (null-bounded box, σ_t = 1, albedo 0.5, HG g = 0.5)
/// seen along +z from z = −4, lit by a directional light of irradiance 1 travelling along −z:
/// L = σ_s p E ∫₀¹ e^{−σ_t t} e^{−σ_t (1 − t)} dt = σ_s p e^{−σ_t}, with the phase function of
/// forward scattering p = (1 + g)/(4π (1 − g)²) (max_depth 2: one scattering).
#[test]
fn single_scattering_slab() {
    for (g, backward) in [(0.5f64, false), (-0.3, false), (0.5, true)] {
        // `backward`: the light travels along +z (from the camera's side): back-scattering,
        // p = (1 − g)/(4π (1 + g)²), and the light's path through the slab is t.
        let dir = if backward { "0, 0, 1" } else { "0, 0, -1" };
        let xml = format!(
            r#"<scene version="3.0.0"><integrator type="volpath"><integer name="max_depth" value="2"/></integrator>
               {}
               <medium type="homogeneous" id="m"><float name="sigma_t" value="1"/><float name="albedo" value="0.5"/>
                 <phase type="hg"><float name="g" value="{g}"/></phase></medium>
               <shape type="cube"><transform name="to_world"><scale x="50" y="50" z="0.5"/><translate z="0.5"/></transform>
                 <bsdf type="null"/><ref name="interior" id="m"/></shape>
               <emitter type="directional"><vector name="direction" value="{dir}"/><rgb name="irradiance" value="1"/></emitter>
             </scene>"#,
            CAMERA.replace("MEDIUM", "")
        );
        let l = load_xml(&xml).unwrap();
        let est = estimate(&l, 40_000, |_| caustic::geometry::Ray::new(Vec3::new(0.0, 0.0, -4.0), Vec3::Z));
        let pi = std::f64::consts::PI;
        let (sigma_t, sigma_s) = (1.0f64, 0.5f64);
        let expected = if backward {
            // ∫₀¹ e^{−2σ_t t} dt
            let p = (1.0 - g) / (4.0 * pi * (1.0 + g).powi(2));
            sigma_s * p * (1.0 - (-2.0 * sigma_t).exp()) / (2.0 * sigma_t)
        } else {
            let p = (1.0 + g) / (4.0 * pi * (1.0 - g).powi(2));
            sigma_s * p * (-sigma_t).exp()
        };
        assert_mean(&format!("slab, g {g}, backward {backward}"), est, [expected; 3]);
    }
}

/// Shadow rays: T = exp(−σ_t d) through the medium inside a null sphere, per channel; an
/// opaque surface still blocks; a segment starting inside takes the medium it starts in.
#[test]
fn transmittance_through_media_and_null_boundaries() {
    let xml = scene(
        "volpath",
        "",
        r#"<medium type="homogeneous" id="m"><rgb name="sigma_t" value="0.25, 0.5, 1"/><float name="scale" value="2"/></medium>
           <shape type="sphere"><float name="radius" value="1"/><bsdf type="null"/><ref name="interior" id="m"/></shape>
           <shape type="rectangle"><transform name="to_world"><translate z="5"/></transform></shape>"#,
    );
    let l = load_xml(&xml).unwrap();
    let mut s = Sampler::new(1, 0, 0, 0);
    let t = transmittance_in(
        &l.scene,
        SegmentEnd::point(Vec3::new(0.0, 0.0, -3.0)),
        SegmentEnd::point(Vec3::new(0.0, 0.0, 3.0)),
        None,
        &mut s,
    );
    let expect = Color::new((-1.0f32).exp(), (-2.0f32).exp(), (-4.0f32).exp());
    for (a, b) in t.to_array().into_iter().zip(expect.to_array()) {
        assert!((a - b).abs() < 2e-3 * b, "through the sphere: {t:?} vs {expect:?}");
    }
    // From the centre outwards: half the chord, starting in the medium.
    let t = transmittance_in(
        &l.scene,
        SegmentEnd::point(Vec3::ZERO),
        SegmentEnd::point(Vec3::new(0.0, 3.0, 0.0)),
        Some(0),
        &mut s,
    );
    assert!((t.r - (-0.5f32).exp()).abs() < 1e-3, "{t:?}");
    // The rectangle at z = 5 blocks.
    let t = transmittance_in(
        &l.scene,
        SegmentEnd::point(Vec3::new(0.0, 0.0, -3.0)),
        SegmentEnd::point(Vec3::new(0.0, 0.0, 7.0)),
        None,
        &mut s,
    );
    assert!(t.is_black(), "{t:?}");
}

/// Estimators without media support refuse a scene with media, naming themselves; `path` and
/// `volpathmis` warn and render with volpath.
#[test]
fn estimators_without_media_refuse() {
    let body = r#"<medium type="homogeneous" id="fog"><float name="sigma_t" value="0.1"/></medium>
        <shape type="sphere"><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        <emitter type="constant"/>"#;
    for integrator in ["bdpt", "vcm", "ppm", "direct"] {
        let l = load_xml(&scene(integrator, "", body)).unwrap();
        let e = registry::check(&l.scene, &l.job.integrator).expect_err(integrator);
        assert!(e.contains(integrator) && e.contains("participating media") && e.contains("fog"), "{e}");
    }
    for (integrator, warning) in [("path", "ignores participating media"), ("volpathmis", "rendered by 'volpath'")] {
        let xml = scene(integrator, "", body);
        let l =
            caustic::job::load_str(&xml, "t.xml", &common::repo(), &Default::default(), &Default::default()).unwrap();
        assert!(l.warnings.iter().any(|w| w.contains(warning)), "{integrator}: {:?}", l.warnings);
        registry::check(&l.scene, &l.job.integrator).unwrap();
    }
    // photonmapper (volume photon map), sppm and pppm (volume photons per pass) render media
    // (issue 17).
    for integrator in ["photonmapper", "sppm", "pppm"] {
        let l = load_xml(&scene(integrator, "", body)).unwrap();
        registry::check(&l.scene, &l.job.integrator).unwrap();
    }
    // Without media nothing changes.
    let l = load_xml(&scene("bdpt", "", "<emitter type=\"constant\"/>")).unwrap();
    registry::check(&l.scene, &l.job.integrator).unwrap();
}

/// Bad media input: an error naming the element, no panic.
#[test]
fn bad_media_input_is_an_error() {
    let shape =
        |m: &str| format!(r#"{m}<shape type="sphere"><bsdf type="null"/><ref name="interior" id="m"/></shape>"#);
    let cases = [
        (shape(r#"<medium type="homogeneous" id="m"><float name="sigma_t" value="-1"/></medium>"#), "sigma_t"),
        (shape(r#"<medium type="homogeneous" id="m"><float name="sigma_t" value="nan"/></medium>"#), "sigma_t"),
        (shape(r#"<medium type="homogeneous" id="m"><rgb name="albedo" value="0.5, 1.2, 0.5"/></medium>"#), "albedo"),
        // Mitsuba 3 reads an <rgb> extinction as a bounded reflectance in both medium types.
        (shape(r#"<medium type="homogeneous" id="m"><rgb name="sigma_t" value="1, 2, 3"/></medium>"#), "'scale'"),
        (shape(r#"<medium type="heterogeneous" id="m"><rgb name="sigma_t" value="1, 2, 3"/></medium>"#), "'scale'"),
        (
            shape(r#"<medium type="homogeneous" id="m"><rgb name="sigma_t" value="0.5, -0.1, 0.5"/></medium>"#),
            "sigma_t",
        ),
        (
            shape(r#"<medium type="homogeneous" id="m"><phase type="hg"><float name="g" value="1"/></phase></medium>"#),
            "(-1, 1)",
        ),
        (
            shape(
                r#"<medium type="homogeneous" id="m"><phase type="hg"><float name="g" value="-1.5"/></phase></medium>"#,
            ),
            "(-1, 1)",
        ),
        (shape(r#"<medium type="homogeneous" id="m"><phase type="rayleigh"/></medium>"#), "unknown phase function"),
        (
            shape(
                r#"<medium type="heterogeneous" id="m"><volume type="constvolume" name="albedo"><float name="value" value="1.5"/></volume></medium>"#,
            ),
            "albedo",
        ),
        (shape(r#"<medium type="fancy" id="m"/>"#), "unknown medium type"),
        (shape(r#"<medium type="homogeneous" id="m"><float name="sigmat" value="1"/></medium>"#), "sigmat"),
        (shape(r#"<medium type="homogeneous" id="m"><float name="scale" value="-2"/></medium>"#), "scale"),
        (shape(""), "m"),
        (
            r#"<medium type="homogeneous" id="m"/><shape type="sphere"><ref name="inside" id="m"/></shape>"#
                .to_string(),
            "interior",
        ),
        (
            r#"<bsdf type="diffuse" id="m"/><shape type="sphere"><ref name="interior" id="m"/></shape>"#.to_string(),
            "medium",
        ),
        (r#"<medium type="homogeneous"/>"#.to_string(), "needs an id"),
    ];
    for (body, needle) in cases {
        let xml = scene("volpath", "", &body);
        match load_xml(&xml) {
            Ok(_) => panic!("accepted: {body}"),
            Err(e) => assert!(e.contains(needle), "error for {body} does not mention '{needle}': {e}"),
        }
    }
    // A medium nested in a shape and one in the sensor load.
    let xml = scene(
        "volpath",
        r#"<medium type="homogeneous" name="m"><float name="sigma_t" value="0.2"/></medium>"#,
        r#"<shape type="sphere"><bsdf type="dielectric"/><medium type="homogeneous" name="interior"><rgb name="sigma_t" value="0.25, 0.5, 0.75"/><float name="scale" value="8"/></medium></shape>"#,
    );
    let l = load_xml(&xml).unwrap();
    assert_eq!(l.scene.media.len(), 2);
    assert!(l.scene.camera_medium.is_some());
    let s = l.scene.shapes.iter().find(|s| s.interior.is_some()).unwrap();
    #[allow(unreachable_patterns)]
    let h = match &l.scene.media[s.interior.unwrap() as usize].kind {
        caustic::medium::MediumKind::Homogeneous(h) => h,
        _ => panic!("not homogeneous"),
    };
    assert_eq!(h.sigma_t, Color::new(2.0, 4.0, 6.0));
    assert_eq!(h.sigma_s, Color::new(1.5, 3.0, 4.5), "default albedo 0.75");
}

/// The measurement behind `medium::ChannelPdf` (bench/RESULTS.md): a strongly chromatic
/// medium (σ_a = (0.02, 2, 2), σ_s = (12, 20, 20)) in a sphere under a uniform environment,
/// null and dielectric boundaries, rendered with each channel weighting: mean, per-sample
/// variance, time per sample and the efficiency 1 / (variance · time), per channel.
/// `cargo test --release -p caustic --test media -- --ignored --nocapture chromatic`
#[test]
#[ignore]
fn chromatic_medium_channel_sampling() {
    use caustic::medium::{ChannelPdf, MediumKind};
    for bsdf in [r#"<bsdf type="null"/>"#, r#"<bsdf type="dielectric"/>"#] {
        let xml = scene(
            "volpath",
            "",
            &format!(
                r#"<medium type="homogeneous" id="m"><rgb name="sigma_t" value="0.546363636, 1, 1"/><float name="scale" value="22"/>
                     <rgb name="albedo" value="0.998336, 0.909091, 0.909091"/></medium>
                   <shape type="sphere"><float name="radius" value="1"/>{bsdf}<ref name="interior" id="m"/></shape>
                   <emitter type="constant"><rgb name="radiance" value="1"/></emitter>"#
            ),
        );
        for mode in [ChannelPdf::Single, ChannelPdf::Segment, ChannelPdf::Path] {
            let mut l = load_xml(&xml).unwrap();
            #[allow(irrefutable_let_patterns)]
            if let MediumKind::Homogeneous(h) = &mut l.scene.media[0].kind {
                h.channel_pdf = mode;
            }
            let n = 200_000;
            let start = std::time::Instant::now();
            let (mean, se) = estimate(&l, n, |s| {
                let d = caustic::math::warp::square_to_uniform_disk_concentric(s.next_2d()) * 0.999;
                caustic::geometry::Ray::new(Vec3::new(d.x, d.y, -4.0), Vec3::Z)
            });
            let secs = start.elapsed().as_secs_f64();
            let var: Vec<f64> = se.iter().map(|s| s * s * n as f64).collect();
            let per_sample = secs / n as f64;
            let eff: Vec<f64> = var.iter().map(|v| 1.0 / (v * per_sample)).collect();
            println!(
                "{bsdf} {mode:?}: mean {:.4} {:.4} {:.4}  variance {:.4} {:.4} {:.4}  {:.2} µs/sample  efficiency {:.3e} {:.3e} {:.3e}",
                mean[0], mean[1], mean[2], var[0], var[1], var[2], per_sample * 1e6, eff[0], eff[1], eff[2]
            );
        }
    }
}

/// Light paths start in the medium their light sits in (`Scene::medium_at`, `light_media`,
/// `EmissionRecord::medium`): a point light inside a fog sphere starts there, one outside in
/// vacuum, whatever surfaces without media lie between; a point no boundary encloses lies in
/// the camera's medium when that medium has no boundary (it fills the scene).
#[test]
fn light_paths_start_in_their_lights_medium() {
    let body = r#"<medium type="homogeneous" id="fog"><float name="sigma_t" value="0.5"/></medium>
        <shape type="sphere"><float name="radius" value="1"/><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        <shape type="sphere"><float name="radius" value="0.2"/><point name="center" value="0.2,0.6,0"/><bsdf type="diffuse"/></shape>
        <shape type="rectangle"><transform name="to_world"><translate y="3"/></transform><bsdf type="diffuse"/></shape>
        <emitter type="point"><point name="position" value="0,0,0"/></emitter>
        <emitter type="point"><point name="position" value="0,2,0"/></emitter>"#;
    let l = load_xml(&scene("volpath", "", body)).unwrap();
    assert_eq!(l.scene.light_media, vec![Some(0), None]);
    assert_eq!(l.scene.medium_at(Vec3::new(0.0, -0.5, 0.3)), Some(0));
    assert_eq!(l.scene.medium_at(Vec3::new(0.0, -1.5, 0.3)), None);
    // Every emitted ray of the inner light carries the fog, of the outer one vacuum.
    for i in 0..64 {
        let mut s = Sampler::new(3, 0, i, 0);
        let e = caustic::transport::sample_emission(&l.scene, &mut s).unwrap();
        assert_eq!(e.medium, if e.light == 0 { Some(0) } else { None });
    }
    // The camera in a medium without a boundary: it fills the scene outside the sphere.
    let body = r#"<medium type="homogeneous" id="haze"><float name="sigma_t" value="0.1"/></medium>
        <shape type="rectangle"><bsdf type="diffuse"/></shape>
        <emitter type="point"><point name="position" value="0,1,0"/></emitter>"#;
    let l = load_xml(&scene("volpath", r#"<ref id="haze"/>"#, body)).unwrap();
    assert_eq!(l.scene.outer_medium, Some(0));
    assert_eq!(l.scene.light_media, vec![Some(0)]);
    // An area light on a fog boundary emits into the side its rays leave by.
    let body = r#"<medium type="homogeneous" id="fog"><float name="sigma_t" value="0.5"/></medium>
        <shape type="sphere"><float name="radius" value="1"/><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        <shape type="sphere"><float name="radius" value="0.3"/><emitter type="area"/><bsdf type="diffuse"/></shape>"#;
    let l = load_xml(&scene("volpath", "", body)).unwrap();
    for i in 0..64 {
        let mut s = Sampler::new(5, 0, i, 0);
        let e = caustic::transport::sample_emission(&l.scene, &mut s).unwrap();
        assert_eq!(e.medium, Some(0), "emitted ray {i} from {:?}", e.ray.o);
    }
}

/// The light tracer (`ptracer`) through media against volpath: z-tests of 4×4-pixel block
/// means (every block and channel within the Šidák-corrected two-sided α = 1 % over the 48
/// tests, |z| < 3.49, and the whole-image mean within 4 standard errors) of two independent
/// renders (1024 volpath samples per pixel, 2048 light-tracing iterations, box filter, 16²):
/// * fog in a null box below an area light, a diffuse floor and a rough-plastic sphere,
///   camera outside (surface and medium vertices' camera connections through the fog and its
///   null boundary; the emitter seen through the fog: `connect_emitter_to_camera`);
/// * a point light and a spot light inside a fog sphere (null boundary), an HG phase function
///   (g = 0.4), a diffuse floor and a back wall. Each light hides behind a small diffuse
///   sphere: fog seen right beside a point light gives next-event estimation from camera rays
///   an infinite variance (radiance ∝ 1/b at distance b from the light; Mitsuba's volpath and
///   caustic's alike, checked at 16 384 spp), which no z-test can judge.
///
/// Blocks, not pixels: a medium vertex near a point light or an area light (volpath's NEE)
/// or near the camera (the light tracer's connection) has a 1/d² weight with an infinite
/// variance even when no such point is in view; per-pixel z-tests of 1024 samples then fail a
/// few percent of pixels where both estimators agree at 8192 spp with Mitsuba's volpath
/// (image means 0.112/0.113/0.113).
#[test]
fn light_tracer_agrees_with_volpath_in_fog() {
    use caustic::integrator::{BidirMode, BidirSettings};
    const RES: u32 = 16;
    const BLOCK: usize = 4;
    const Z_BLOCK: f64 = 3.49; // Šidák: 1 − (1 − 0.01)^(1/48), two-sided
    let film = format!(
        r#"<film type="hdrfilm"><integer name="width" value="{RES}"/><integer name="height" value="{RES}"/><rfilter type="box"/></film>"#
    );
    let camera = format!(
        r#"<sensor type="perspective"><float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0,0.2,-3.5" target="0,-0.2,0" up="0,1,0"/></transform>{film}</sensor>"#
    );
    let floor = r#"<shape type="rectangle"><transform name="to_world"><scale value="2"/><rotate x="1" angle="-90"/><translate y="-1"/></transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7,0.5,0.3"/></bsdf></shape>"#;
    let fog_area = format!(
        r#"{camera}
        <medium type="homogeneous" id="fog"><rgb name="sigma_t" value="0.5,0.75,1"/><float name="scale" value="1.2"/><float name="albedo" value="0.8"/></medium>
        <shape type="cube"><transform name="to_world"><scale x="1.3" y="1.1" z="1.3"/><translate y="-0.2"/></transform><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        {floor}
        <shape type="sphere"><float name="radius" value="0.35"/><point name="center" value="0.3,-0.6,0.2"/>
            <bsdf type="roughplastic"><float name="alpha" value="0.3"/></bsdf></shape>
        <shape type="rectangle"><transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="1.3"/></transform>
            <emitter type="area"><rgb name="radiance" value="12"/></emitter></shape>"#
    );
    let fog_point = format!(
        r#"<medium type="homogeneous" id="haze"><float name="sigma_t" value="0.4"/><float name="albedo" value="0.9"/>
            <phase type="hg"><float name="g" value="0.4"/></phase></medium>
        <shape type="sphere"><float name="radius" value="1.2"/><bsdf type="null"/><ref name="interior" id="haze"/></shape>
        {camera}
        {floor}
        <shape type="rectangle"><transform name="to_world"><scale value="2"/><translate z="1.5"/></transform><bsdf type="diffuse"/></shape>
        <shape type="sphere"><float name="radius" value="0.15"/><point name="center" value="-0.458,0.2,-0.297"/><bsdf type="diffuse"/></shape>
        <shape type="sphere"><float name="radius" value="0.15"/><point name="center" value="0.545,0.563,-0.593"/><bsdf type="diffuse"/></shape>
        <emitter type="point"><point name="position" value="-0.5,0.2,0"/><rgb name="intensity" value="2"/></emitter>
        <emitter type="spot"><transform name="to_world"><lookat origin="0.6,0.6,-0.3" target="0.3,-1,0.5"/></transform>
            <rgb name="intensity" value="6"/><float name="cutoff_angle" value="25"/></emitter>"#
    );
    // Per-iteration means of BLOCK × BLOCK pixel blocks.
    let blocks = |its: &common::Iterations| -> common::Iterations {
        let (r, nb) = (RES as usize, RES as usize / BLOCK);
        its.iter()
            .map(|img| {
                let mut out = vec![[0f32; 3]; nb * nb];
                for (p, v) in img.iter().enumerate() {
                    let b = (p / r / BLOCK) * nb + (p % r) / BLOCK;
                    for c in 0..3 {
                        out[b][c] += v[c] / (BLOCK * BLOCK) as f32;
                    }
                }
                out
            })
            .collect()
    };
    let mut failures = Vec::new();
    for (name, body) in [("fog with an area light", fog_area), ("point and spot light in fog", fog_point)] {
        let path_xml = format!(r#"<scene version="3.0.0"><integrator type="volpath"/>{body}</scene>"#);
        let lt_xml = format!(r#"<scene version="3.0.0"><integrator type="ptracer"/>{body}</scene>"#);
        let (pt, lt) = (load_xml(&path_xml).unwrap(), load_xml(&lt_xml).unwrap());
        registry::check(&lt.scene, &lt.job.integrator).unwrap();
        let a = blocks(&common::render_path(&pt.scene, &pt.job.integrator, 1024, 21));
        let b = blocks(&common::render_bidir(&lt.scene, &BidirSettings::new(BidirMode::LightTrace), 2048, 22));
        let ((ma, va), (mb, vb)) = (common::pixel_moments(&a), common::pixel_moments(&b));
        let mut worst = (0, 0.0f64);
        for k in 0..ma.len() {
            for c in 0..3 {
                let z = ((ma[k][c] - mb[k][c]) / (va[k][c] + vb[k][c]).max(1e-14).sqrt()).abs();
                if z > worst.1 {
                    worst = (k, z);
                }
            }
        }
        let image_z = common::z_test(&a, &b).image_z;
        let ok = worst.1 < Z_BLOCK && image_z.abs() < 4.0;
        let k = worst.0;
        let line = format!(
            "{name}: worst block {k} |z| {:.2} ({:.4?} vs {:.4?}), image z {image_z:.2}",
            worst.1, ma[k], mb[k]
        );
        eprintln!("{line}");
        if !ok {
            failures.push(line);
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A majorant found below the density during a render is reported after it
/// (`Scene::medium_warnings`, printed by the CLI), naming the medium; a correct majorant
/// gives no warning.
#[test]
fn majorant_violations_are_reported() {
    use caustic::medium::MediumKind;
    let grid = common::repo().join("crates/caustic/tests/volume_mitsuba/grid1.vol");
    let body = format!(
        r#"<medium type="heterogeneous" id="smoke"><volume type="gridvolume" name="sigma_t"><string name="filename" value="{}"/></volume>
             <float name="scale" value="4"/></medium>
           <shape type="cube"><bsdf type="null"/><ref name="interior" id="smoke"/></shape>
           <emitter type="constant"/>"#,
        grid.display()
    );
    let mut l = load_xml(&scene("volpath", "", &body)).unwrap();
    let through = |l: &common::Loaded| {
        let mut s = Sampler::new(1, 0, 0, 0);
        for i in 0..200 {
            let y = -0.9 + 1.8 * (i as f32 / 200.0);
            transmittance_in(
                &l.scene,
                SegmentEnd::point(Vec3::new(-3.0, y, 0.1)),
                SegmentEnd::point(Vec3::new(3.0, y, 0.1)),
                None,
                &mut s,
            );
        }
    };
    through(&l);
    assert!(l.scene.medium_warnings().is_empty(), "{:?}", l.scene.medium_warnings());
    let MediumKind::Heterogeneous(h) = &l.scene.media[0].kind else { panic!("not heterogeneous") };
    let low = h.clone().with_majorant(h.majorant_grid().clone().scaled(0.25));
    l.scene.media[0].kind = MediumKind::Heterogeneous(low);
    through(&l);
    let w = l.scene.medium_warnings();
    assert!(w.len() == 1 && w[0].contains("'smoke'") && w[0].contains("majorant"), "{w:?}");
}
