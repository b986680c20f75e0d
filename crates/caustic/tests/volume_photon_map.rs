//! Volume photon maps (issue 17, estimators 1 and 2) and photon tracing through media
//! (issue 16): the BRE's geometry, the volume radiance estimate's normalisation, flux
//! accounting of photons in media, surface photons behind an absorber, and `photonmapper`
//! (ray marching and the BRE) against `volpath` as the radius shrinks, on homogeneous and
//! heterogeneous fog.

mod common;

use caustic::integrator::photon_map::{VolumeEstimate, VolumeMap};
use caustic::integrator::{IntegratorSettings, PhotonMapSettings};
use caustic::math::{Color, Sampler};
use caustic::medium::{Homogeneous, Medium, MediumKind, PhaseFunction};
use caustic::photon::tracer::{trace_photons, PhotonTraceSettings, TraceStats};
use caustic::photon::{Kernel, Photon};
use common::load_xml;
use glam::{Vec2, Vec3};
use rayon::prelude::*;

fn clear_medium() -> Medium {
    Medium {
        name: "clear".into(),
        phase: PhaseFunction::Isotropic,
        kind: MediumKind::Homogeneous(Homogeneous::new(Color::BLACK, Color::BLACK)),
        sample_emitters: true,
    }
}

/// The BRE's geometry: a photon counts only when the foot of its perpendicular lies on the
/// segment: not behind the origin, not beyond the end, even where its sphere reaches over
/// them; one photon crossed at distance 0.1 from its centre gives its 2D kernel's weight there
/// times the phase function.
#[test]
fn bre_counts_photons_between_origin_and_segment_end() {
    let medium = clear_medium();
    let mut s = Sampler::new(1, 2, 3, 4);
    let map = |p: Vec3| VolumeMap::build(vec![Photon::in_medium(p, Vec3::Y, Color::WHITE, 2, 0)], 1, 0.5, true);
    let (o, d) = (Vec3::ZERO, Vec3::Z);
    let k = Kernel::Constant;
    let along = map(Vec3::new(0.1, 0.0, 2.0));
    assert_eq!(along.radius(0), Some(0.5), "one photon: the radius is the cap");
    let inside = along.beam_radiance_estimate(k, 0, &medium, o, d, 4.0, u32::MAX, &mut s);
    let expect = k.weight(0.01, 0.25) * std::f32::consts::FRAC_1_PI / 4.0;
    assert!((inside.r - expect).abs() < 1e-5 * expect, "{inside:?} vs {expect}");
    // Behind the origin (its sphere reaches over it), beyond the end (also reaching over it),
    // beside the segment.
    for p in [Vec3::new(0.0, 0.0, -0.2), Vec3::new(0.0, 0.0, 4.3), Vec3::new(0.6, 0.0, 2.0)] {
        let e = map(p).beam_radiance_estimate(k, 0, &medium, o, d, 4.0, u32::MAX, &mut s);
        assert!(e.is_black(), "{p}: {e:?}");
    }
    // The depth limit excludes photons deeper than it.
    assert!(along.beam_radiance_estimate(k, 0, &medium, o, d, 4.0, 1, &mut s).is_black());
    // A query in another medium does not see it.
    assert!(along.beam_radiance_estimate(k, 1, &medium, o, d, 4.0, u32::MAX, &mut s).is_black());
}

/// Media tags: a dense cloud of medium 1 (z < 0) beside a sparse one of medium 0 (z > 0),
/// 100× less flux per volume. Queries in medium 0 just beside the boundary: tagged, both
/// estimates give medium 0's density; untagged (the photons of every medium), the dense
/// photons leak in (the k-NN sphere shrinks onto them): many times too bright.
#[test]
fn volume_estimates_gather_the_query_medium_only() {
    let mut s = Sampler::new(4, 0, 0, 0);
    let n = 100_000;
    let photons: Vec<Photon> = (0..2 * n)
        .map(|i| {
            let dense = i < n;
            let v = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d());
            // Medium 1 fills [0,1]² × [−1, 0] with n photons of flux 100/n; medium 0 the unit
            // cube above with n photons of flux 1/n.
            let (p, flux, m) = if dense { (v - Vec3::Z, 100.0, 1) } else { (v, 1.0, 0) };
            Photon::in_medium(p, Vec3::Y, Color::splat(flux / n as f32), 2, m)
        })
        .collect();
    let medium = clear_medium();
    let four_pi = 4.0 * std::f64::consts::PI;
    let k = Kernel::Constant;
    for tags in [true, false] {
        let march = VolumeMap::build_with(photons.clone(), 50, 0.2, false, tags);
        let bre = VolumeMap::build_with(photons.clone(), 50, 0.2, true, tags);
        let (mut sum, mut sum_bre) = (0.0f64, 0.0f64);
        let queries = 200;
        for i in 0..queries {
            let mut q = Sampler::new(5, 0, i, 0);
            // 0.02 above the boundary, away from the other faces.
            let x = Vec3::new(0.3 + 0.4 * q.next_1d(), 0.3 + 0.4 * q.next_1d(), 0.02);
            sum += march.radiance_estimate(k, 0, &medium, x, Vec3::X, u32::MAX).r as f64;
            let o = Vec3::new(0.3, x.y, x.z);
            sum_bre += bre.beam_radiance_estimate(k, 0, &medium, o, Vec3::X, 0.4, u32::MAX, &mut q).r as f64 / 0.4;
        }
        let (mean, mean_bre) = (sum / queries as f64 * four_pi, sum_bre / queries as f64 * four_pi);
        eprintln!("medium tags {tags}: volume radiance estimate {mean:.3}, BRE {mean_bre:.3} (medium 0's density: 1)");
        if tags {
            // The kernels reach below the boundary, where medium 0 has no photons: low by up
            // to half at 0.02 from it (first order in r).
            assert!(mean > 0.5 && mean < 1.05 && mean_bre > 0.5 && mean_bre < 1.05, "{mean} {mean_bre}");
        } else {
            assert!(mean > 3.0 && mean_bre > 3.0, "untagged: {mean} {mean_bre}");
        }
    }
}

/// A uniform cloud of photons of total flux 1 in the unit cube: both estimates give the flux
/// density 1 times the isotropic phase function, 1/(4π): the volume radiance estimate per
/// point (3D kernel, k − 1 rule), the BRE per unit length of a segment (2D kernel). Every
/// kernel.
#[test]
fn volume_estimates_of_a_uniform_cloud() {
    let mut s = Sampler::new(9, 0, 0, 0);
    let n = 200_000;
    let photons: Vec<Photon> = (0..n)
        .map(|_| {
            let p = Vec3::new(s.next_1d(), s.next_1d(), s.next_1d());
            Photon::in_medium(p, Vec3::Y, Color::splat(1.0 / n as f32), 2, 0)
        })
        .collect();
    let medium = clear_medium();
    let four_pi = 4.0 * std::f64::consts::PI;
    for kernel in [Kernel::Constant, Kernel::Cone { k: 1.1 }, Kernel::Gaussian] {
        let march = VolumeMap::build(photons.clone(), 50, 0.2, false);
        let bre = VolumeMap::build(photons.clone(), 50, 0.2, true);
        // Memory: 24 B per photon for ray marching; the BRE's radius and BVH add to it.
        let per = |m: &VolumeMap| m.memory_bytes() as f64 / m.len() as f64;
        eprintln!("bytes per volume photon: ray marching {:.1}, BRE {:.1}", per(&march), per(&bre));
        assert!(per(&march) <= 24.5 && per(&bre) <= 64.0, "{} {}", per(&march), per(&bre));
        let (mut sum, mut sum_bre) = (0.0f64, 0.0f64);
        let queries = 400;
        for i in 0..queries {
            let mut q = Sampler::new(3, 0, i, 0);
            let x = Vec3::new(0.3, 0.3, 0.3) + 0.4 * Vec3::new(q.next_1d(), q.next_1d(), q.next_1d());
            sum += march.radiance_estimate(kernel, 0, &medium, x, Vec3::X, u32::MAX).r as f64;
            // A segment of length 0.4 along x inside the cube, away from its faces.
            let o = Vec3::new(0.3, x.y, x.z);
            sum_bre += bre.beam_radiance_estimate(kernel, 0, &medium, o, Vec3::X, 0.4, u32::MAX, &mut q).r as f64 / 0.4;
        }
        let mean = sum / queries as f64 * four_pi;
        let mean_bre = sum_bre / queries as f64 * four_pi;
        eprintln!("{kernel:?}: volume radiance estimate {mean:.4}, BRE {mean_bre:.4} (expected 1)");
        // The k − 1 rule is exact for the constant kernel; the others' k-NN radius leaves
        // them about 2 % low at k = 50.
        assert!((mean - 1.0).abs() < 0.035, "{kernel:?}: volume radiance estimate {mean}");
        assert!((mean_bre - 1.0).abs() < 0.03, "{kernel:?}: BRE {mean_bre}");
    }
}

/// A point light (intensity 1) at the centre of a null sphere of radius 1 holding a medium of
/// extinction 1 and albedo `albedo`, inside a black diffuse sphere of radius 2.
fn shell_scene(albedo: f32) -> common::Loaded {
    let xml = format!(
        r#"<scene version="3.0.0"><integrator type="photonmapper"/>
        <sensor type="perspective"><transform name="to_world"><lookat origin="0,0,-1.5" target="0,0,0" up="0,1,0"/></transform>
            <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>
        <medium type="homogeneous" id="m"><float name="sigma_t" value="1"/><float name="albedo" value="{albedo}"/></medium>
        <shape type="sphere"><float name="radius" value="1"/><bsdf type="null"/><ref name="interior" id="m"/></shape>
        <shape type="sphere"><float name="radius" value="2"/><bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf></shape>
        <emitter type="point"><rgb name="intensity" value="1"/></emitter></scene>"#
    );
    load_xml(&xml).unwrap()
}

/// Exactly `paths` photon paths (the maps' emission cap: in media the global map holds no
/// direct photons, so here it never fills), with `volume` volume photons wanted.
fn trace(l: &common::Loaded, paths: usize, volume: usize, rr_depth: i32, seed: u64) -> (TraceStats, Vec<Photon>) {
    let settings = PhotonTraceSettings {
        global_photons: paths,
        caustic_photons: 0,
        volume_photons: volume,
        rr_depth,
        seed,
        max_emitted_factor: 1,
        batch_paths: paths,
        ..Default::default()
    };
    let maps = trace_photons(&l.scene, &settings, 0, None, None);
    (maps.stats, maps.volume)
}

/// Photons through an absorber (albedo 0): the flux reaching the black sphere is
/// 4π e^{−σ_t·1} (every path crosses exactly one unit of medium), the rest is absorbed in the
/// medium; per path, emitted = absorbed in media + absorbed at surfaces + escaped + truncated.
/// The global map's surface photons behind the medium carry the attenuated flux.
#[test]
fn surface_photons_behind_an_absorber_are_attenuated() {
    let l = shell_scene(0.0);
    let n = 200_000;
    let (stats, _) = trace(&l, n, 0, 1, 3);
    let phi = 4.0 * std::f64::consts::PI;
    let p = (-1.0f64).exp();
    // Each path's surface flux is Φ or 0 (Bernoulli).
    let se = phi * (p * (1.0 - p) / stats.paths as f64).sqrt();
    let stored = stats.stored_flux_global.r as f64;
    assert!((stats.emitted_flux.r as f64 - phi).abs() < 1e-3 * phi, "{stats:?}");
    assert!((stored - phi * p).abs() < 4.5 * se, "stored {stored} vs {} ± {se}", phi * p);
    let media = stats.absorbed_media_flux.r as f64;
    assert!((media - phi * (1.0 - p)).abs() < 4.5 * se, "absorbed in media {media} vs {}", phi * (1.0 - p));
    assert_flux_identity(&stats);
}

fn assert_flux_identity(s: &TraceStats) {
    let (e, a, x, t) = (s.emitted_flux, s.absorbed_flux, s.escaped_flux, s.truncated_flux);
    for (k, (e, rest)) in e.to_array().into_iter().zip((a + x + t).to_array()).enumerate() {
        assert!((e - rest).abs() < 1e-4 * e.abs().max(1e-6), "channel {k}: emitted {e} vs {rest}: {s:?}");
    }
    assert!(s.absorbed_media_flux.r <= s.absorbed_flux.r + 1e-4 * s.emitted_flux.r, "{s:?}");
}

/// A scattering medium (albedo 0.8): the accounting identity per path, volume photons only at
/// depth ≥ 2, and every term's expectation the same with Jensen's roulette at every collision
/// (rr_depth 1) as without roulette (rr_depth 10⁶): independent runs, z-tests against the
/// terms' spread over the runs.
#[test]
fn flux_accounting_in_a_scattering_medium() {
    let l = shell_scene(0.8);
    let runs = 8;
    let terms = |s: &TraceStats| {
        [
            s.absorbed_media_flux.r as f64,
            (s.absorbed_flux.r - s.absorbed_media_flux.r) as f64,
            s.stored_flux_global.r as f64,
            s.stored_flux_volume.r as f64,
        ]
    };
    let mut sums = [[0.0f64; 4]; 2];
    let mut sq = [[0.0f64; 4]; 2];
    for (v, rr) in [1, 1_000_000].into_iter().enumerate() {
        for run in 0..runs {
            let (stats, volume) = trace(&l, 20_000, 20_000, rr, 100 + run);
            assert_flux_identity(&stats);
            assert!(!volume.is_empty() && volume.iter().all(|p| p.depth() >= 2), "volume photons at depth 1");
            for (k, t) in terms(&stats).into_iter().enumerate() {
                sums[v][k] += t;
                sq[v][k] += t * t;
            }
        }
    }
    let n = runs as f64;
    for k in 0..4 {
        let m = [sums[0][k] / n, sums[1][k] / n];
        let var = |v: usize| (sq[v][k] / n - m[v] * m[v]).max(0.0) / (n - 1.0);
        let se = (var(0) + var(1)).sqrt();
        let z = (m[0] - m[1]) / se.max(1e-9);
        eprintln!("term {k}: roulette {:.5}, none {:.5} (z = {z:.2})", m[0], m[1]);
        assert!(z.abs() < 4.5, "term {k}: {} vs {} (z = {z:.2})", m[0], m[1]);
    }
}

/// A fog box (null cube, side 2) under a small area light, seen against black, or with a
/// glass sphere inside (a volumetric caustic); `medium` is the medium element.
fn fog_scene(medium: &str, glass: bool, res: u32) -> String {
    let sphere = if glass {
        r#"<shape type="sphere"><float name="radius" value="0.45"/><point name="center" x="0" y="0.2" z="0"/>
            <bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf><ref name="exterior" id="fog"/></shape>"#
    } else {
        ""
    };
    format!(
        r#"<scene version="3.0.0"><integrator type="volpath"/>
        <sensor type="perspective"><float name="fov" value="40"/>
            <transform name="to_world"><lookat origin="0,0,-4.5" target="0,0,0" up="0,1,0"/></transform>
            <film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/></film></sensor>
        {medium}
        <shape type="cube"><bsdf type="null"/><ref name="interior" id="fog"/></shape>
        {sphere}
        <shape type="rectangle"><transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="1.8"/></transform>
            <emitter type="area"><rgb name="radiance" value="30"/></emitter></shape></scene>"#
    )
}

const FOG: &str = r#"<medium type="homogeneous" id="fog"><float name="sigma_t" value="1.5"/><float name="albedo" value="0.9"/>
    <phase type="hg"><float name="g" value="0.3"/></phase></medium>"#;

/// Mean image radiance (per channel average) of `settings` and its standard error over
/// pixels × samples (independent camera samples; for the photon mapper the maps' own error is
/// common to all of them).
fn image_mean(l: &common::Loaded, settings: &IntegratorSettings, spp: u32, seed: u64) -> (f64, f64) {
    let integrator = caustic::job::registry::pixel_integrator(&l.scene, settings, seed).unwrap();
    let (w, h) = (l.scene.camera.width, l.scene.camera.height);
    let (s1, s2): (f64, f64) = (0..w * h)
        .into_par_iter()
        .map(|px| {
            let (mut a, mut b) = (0.0f64, 0.0f64);
            for s in 0..spp {
                let mut sampler = Sampler::new(seed ^ 0x5eed, 1, px, s);
                let pos = Vec2::new((px % w) as f32, (px / w) as f32) + sampler.next_2d();
                let ray = l.scene.camera.generate_ray(pos, Vec2::splat(0.5));
                let c = integrator.li(&l.scene, &ray, &mut sampler);
                assert!(c.is_valid(), "{c:?}");
                let v = c.average() as f64;
                a += v;
                b += v * v;
            }
            (a, b)
        })
        .reduce(|| (0.0, 0.0), |x, y| (x.0 + y.0, x.1 + y.1));
    let n = (w * h * spp) as f64;
    let mean = s1 / n;
    (mean, ((s2 / n - mean * mean).max(0.0) / (n - 1.0)).sqrt())
}

fn pm(estimate: VolumeEstimate, photons: usize, surface_photons: usize) -> IntegratorSettings {
    IntegratorSettings::PhotonMap(PhotonMapSettings {
        volume_photons: photons,
        volume_lookup_size: 32,
        volume_lookup_radius: 1.0,
        volume_estimate: estimate,
        global_photons: surface_photons,
        caustic_photons: surface_photons,
        ..Default::default()
    })
}

/// Each volume estimate against volpath on `l` as the radius shrinks (the k-NN radius with
/// k fixed falls as N^(−1/3): N ×8 halves it): the relative errors per N, and the relative
/// standard error of the comparison (camera samples of both; the photon maps' own noise is
/// correlated over the image and not in it).
fn convergence(
    l: &common::Loaded,
    what: &str,
    ns: &[usize],
    surface_photons: usize,
    spp_march: Option<u32>,
    spp_ref: u32,
    spp: u32,
) -> Vec<(VolumeEstimate, Vec<f64>, f64)> {
    let (reference, se_ref) = image_mean(l, &l.job.integrator, spp_ref, 1);
    let mut out = Vec::new();
    for estimate in [VolumeEstimate::RayMarch, VolumeEstimate::Bre] {
        let spp = if estimate == VolumeEstimate::RayMarch { spp_march.unwrap_or(spp) } else { spp };
        let (mut errs, mut se_rel) = (Vec::new(), 0.0);
        for &n in ns {
            let started = std::time::Instant::now();
            let (m, se) = image_mean(l, &pm(estimate, n, surface_photons), spp, 2);
            let rel = (m - reference) / reference;
            se_rel = (se * se + se_ref * se_ref).sqrt() / reference;
            eprintln!(
                "{what}: {} N = {n}: {m:.5} ± {se:.5} vs volpath {reference:.5} ± {se_ref:.5}: {:+.2} % ({:.1} s)",
                estimate.name(),
                100.0 * rel,
                started.elapsed().as_secs_f64()
            );
            errs.push(rel);
        }
        out.push((estimate, errs, se_rel));
    }
    out
}

/// The measured convergence: the error falls with the radius (log-log slope over the series,
/// r halving per step, at least `min_slope`) and ends within `tol` + 3 standard errors.
fn assert_converges(what: &str, results: &[(VolumeEstimate, Vec<f64>, f64)], min_slope: f64, tol: f64) {
    for (estimate, errs, se) in results {
        let (first, last) = (errs[0].abs(), errs.last().unwrap().abs());
        let steps = (errs.len() - 1) as f64;
        let slope = (first.max(1e-9) / last.max(1e-9)).log2() / steps;
        eprintln!("{what}: {}: errors {errs:?}, slope {slope:.2} (per halving of r), se {se:.4}", estimate.name());
        assert!(last < tol + 3.0 * se, "{what}: {}: final error {last} ({errs:?})", estimate.name());
        if min_slope > 0.0 {
            assert!(slope >= min_slope, "{what}: {}: slope {slope:.2} ({errs:?})", estimate.name());
        }
    }
}

/// Fog box (homogeneous, HG g = 0.3, σ_t = 1.5, albedo 0.9: multiple scattering is most of
/// the light) under a small area light: both estimates converge to volpath as the radius
/// halves twice (their bias is the spheres reaching out of the fog at its boundary, first
/// order in r).
#[test]
fn photonmapper_agrees_with_volpath_in_fog() {
    let l = load_xml(&fog_scene(FOG, false, 8)).unwrap();
    let results = convergence(&l, "fog box", &[2_000, 16_000, 128_000], 0, None, 1024, 128);
    assert_converges("fog box", &results, 0.5, 0.03);
}

/// The same fog with a glass sphere inside: the volumetric caustic below it is light that
/// entered the fog through glass, all of it from the volume map.
#[test]
fn photonmapper_agrees_with_volpath_in_a_volumetric_caustic() {
    let l = load_xml(&fog_scene(FOG, true, 8)).unwrap();
    let results = convergence(&l, "volumetric caustic", &[4_000, 128_000], 0, None, 2048, 128);
    assert_converges("volumetric caustic", &results, 0.5, 0.03);
}

/// The heterogeneous cloud (`scenes/reference/hetero_cloud.xml`, scale 3): σ_s(x) along the
/// march, ratio-tracked transmittance, a sun and a sky, a diffuse ground (the surface maps).
#[test]
fn photonmapper_agrees_with_volpath_in_a_heterogeneous_cloud() {
    let mut l = common::load(
        &common::repo().join("scenes/reference/hetero_cloud.xml"),
        &[("res", "8".into()), ("scale", "3".into())],
    );
    l.scene.filter = caustic::film::Filter::Box;
    let results = convergence(&l, "heterogeneous cloud", &[64_000], 20_000, Some(8), 512, 32);
    assert_converges("heterogeneous cloud", &results, 0.0, 0.05);
}
