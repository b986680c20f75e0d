//! White-furnace and estimator-consistency tests of the BSDFs.
//!
//! * Albedo: E[weight] = ∫ f |cos θo| dωo over 1e5 samples, for BSDFs that conserve energy
//!   (exactly 1 within noise) and for microfacet models (≥ 0.9 at α = 0.2: single scattering
//!   loses some energy, never gains). Transmissive BSDFs are checked in importance mode (flux)
//!   and in radiance mode after undoing the 1/η² factor (E[weight·η²] = 1).
//! * Consistency: for every non-delta variant, each sample's weight equals eval/pdf at the
//!   sampled direction, and its pdf equals `pdf`, within 1e-3 relative.

use caustic::bsdf::*;
use caustic::geometry::SurfaceInteraction;
use caustic::math::{Color, Sampler};
use caustic::texture::{Bitmap, Texture};
use glam::Vec3;
use std::sync::Arc;

#[path = "bsdf_mitsuba/table.rs"]
#[allow(dead_code)]
mod table;

/// A BSDF of `bsdf_mitsuba/table.rs` by name, loaded through the scene loader.
fn table_bsdf(name: &str) -> Bsdf {
    let Some((_, xml)) = table::BSDFS.iter().find(|(n, _)| *n == name) else { panic!("no BSDF '{name}'") };
    let scene = format!(r#"<scene version="3.0.0"><shape type="rectangle">{xml}</shape></scene>"#);
    match caustic::scene::xml::load_str(&scene, "bsdf.xml", std::path::Path::new("."), &Default::default()) {
        Ok(l) => l.scene.bsdfs[l.scene.shapes[0].bsdf as usize].clone(),
        Err(e) => panic!("{xml}: {e}"),
    }
}

const SAMPLES: usize = 100_000;

fn interaction(wi: Vec3) -> SurfaceInteraction {
    SurfaceInteraction::with_local_frame(wi)
}

fn dir(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

fn white() -> Texture {
    Texture::constant(1.0)
}

/// Mean and standard error of the (channel-averaged) estimator; in radiance mode each
/// transmitted sample's weight is multiplied by bs.eta² to undo the radiance compression.
fn albedo(bsdf: &Bsdf, mode: TransportMode, wi: Vec3, seed: u64) -> (f64, f64) {
    let si = interaction(wi);
    let mut s = Sampler::new(seed, 0, 0, 0);
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..SAMPLES {
        let (u1, u2) = (s.next_1d(), s.next_2d());
        let Some(bs) = bsdf.sample(mode, &si, u1, u2) else { continue };
        let mut w = bs.weight.average() as f64;
        if mode == TransportMode::Radiance && bs.flags.intersects(BsdfFlags::TRANSMISSION) {
            w *= (bs.eta * bs.eta) as f64;
        }
        sum += w;
        sum2 += w * w;
    }
    let n = SAMPLES as f64;
    let mean = sum / n;
    let var = (sum2 / n - mean * mean).max(0.0);
    (mean, (var / n).sqrt())
}

fn rough_dielectric(kind: MicrofacetType, alpha: f32) -> Bsdf {
    let a = || Texture::constant(alpha);
    Bsdf::RoughDielectric(RoughDielectric::new(kind, a(), a(), 1.5, 1.0, white(), white()))
}

#[test]
fn lossless_bsdfs_have_unit_albedo() {
    let bsdfs = [
        ("diffuse", Bsdf::Diffuse(Diffuse::new(white()))),
        ("dielectric", Bsdf::Dielectric(Dielectric::new(1.5, 1.0, white(), white()))),
        ("dielectric water", Bsdf::Dielectric(Dielectric::new(1.33, 1.000277, white(), white()))),
        ("thindielectric", Bsdf::ThinDielectric(ThinDielectric::new(1.5046, 1.000277, white(), white()))),
        ("conductor mirror", Bsdf::Conductor(Conductor::mirror(white()))),
        ("twosided diffuse", Bsdf::TwoSided(TwoSided::single(Bsdf::Diffuse(Diffuse::new(white()))))),
        ("mask diffuse", Bsdf::Mask(Mask::new(Texture::constant(0.4), Bsdf::Diffuse(Diffuse::new(white()))))),
    ];
    let mut failures = Vec::new();
    for (name, bsdf) in &bsdfs {
        for mode in [TransportMode::Importance, TransportMode::Radiance] {
            for wi in [dir(0.0, 0.0), dir(40.0, 10.0), dir(80.0, 100.0), dir(130.0, 20.0), dir(175.0, 0.0)] {
                let one_sided = matches!(name, &"diffuse" | &"conductor mirror");
                if one_sided && wi.z < 0.0 {
                    continue;
                }
                // From below, the mask's nested diffuse BSDF is black: only the pass-through
                // (probability 1 − opacity, weight 1) is left.
                let expected = if *name == "mask diffuse" && wi.z < 0.0 { 0.6 } else { 1.0 };
                let (mean, se) = albedo(bsdf, mode, wi, 7);
                // Deterministic weights (delta BSDFs) have se = 0: allow float round-off.
                if (mean - expected).abs() > 4.0 * se + 1e-5 {
                    failures.push(format!("{name} {mode:?} wi {wi}: {mean} ± {se}"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn microfacet_bsdfs_lose_a_little_energy_and_never_gain() {
    let mut failures = Vec::new();
    for kind in [MicrofacetType::Beckmann, MicrofacetType::Ggx] {
        let a = || Texture::constant(0.2);
        let cases = [
            (
                "roughdielectric",
                rough_dielectric(kind, 0.2),
                [dir(0.0, 0.0), dir(45.0, 30.0), dir(75.0, 0.0), dir(150.0, 60.0)],
            ),
            (
                "roughconductor mirror",
                Bsdf::RoughConductor(RoughConductor::mirror(kind, a(), a(), white())),
                [dir(0.0, 0.0), dir(30.0, 30.0), dir(60.0, 0.0), dir(70.0, 200.0)],
            ),
        ];
        for (name, bsdf, dirs) in &cases {
            for mode in [TransportMode::Importance, TransportMode::Radiance] {
                for &wi in dirs {
                    let (mean, se) = albedo(bsdf, mode, wi, 11);
                    // Single-scattering microfacet models lose energy, most at grazing angles
                    // and for GGX's long tails: a GGX mirror with α = 0.2 keeps only 0.86 at
                    // 70° (Mitsuba 3.9.1 agrees, see `albedo_matches_mitsuba`).
                    let min =
                        if name.starts_with("roughconductor") && kind == MicrofacetType::Ggx { 0.85 } else { 0.9 };
                    if mean < min || mean > 1.0 + 4.0 * se + 1e-5 {
                        failures.push(format!("{name} {kind:?} {mode:?} wi {wi}: {mean} ± {se}"));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Albedo estimates against Mitsuba 3.9.1's own (`scalar_rgb`, importance mode, 1e5 samples of
/// `bsdf.sample`, standard error in the last column), α = 0.2, int_ior 1.5, ext_ior 1.
#[test]
fn albedo_matches_mitsuba() {
    let a = || Texture::constant(0.2);
    let cases = [
        (
            Bsdf::RoughConductor(RoughConductor::mirror(MicrofacetType::Ggx, a(), a(), white())),
            60.0,
            0.894_054_1,
            7.5e-4,
        ),
        (
            Bsdf::RoughConductor(RoughConductor::mirror(MicrofacetType::Beckmann, a(), a(), white())),
            70.0,
            0.932_777_9,
            6.8e-4,
        ),
        (rough_dielectric(MicrofacetType::Ggx, 0.2), 75.0, 0.931_819_8, 5.7e-4),
        (rough_dielectric(MicrofacetType::Beckmann, 0.2), 150.0, 0.999_869_2, 2.6e-5),
        (rough_dielectric(MicrofacetType::Ggx, 0.2), 45.0, 0.986_692_7, 2.8e-4),
    ];
    for (bsdf, theta, reference, reference_se) in &cases {
        let (mean, se) = albedo(bsdf, TransportMode::Importance, dir(*theta, 0.0), 13);
        let tol = 4.0 * (se * se + reference_se * reference_se).sqrt() + 1e-4;
        assert!(
            (mean - reference).abs() < tol,
            "{bsdf:?} at {theta}°: {mean} ± {se}, Mitsuba {reference} ± {reference_se}"
        );
    }
}

/// Albedo (mean sample weight) of the principled family against Mitsuba 3.9.1's own
/// (`scalar_rgb`, importance mode, 1e5 samples of `bsdf.sample`, its standard error last),
/// wi in the xz plane at the given polar angle; the BSDFs are those of `bsdf_mitsuba/table.rs`.
/// These BSDFs are not energy conserving (Disney's retro-reflection and sheen), so the
/// reference is Mitsuba's value, not 1.
#[test]
fn principled_albedo_matches_mitsuba() {
    let cases = [
        ("principled documentation example", 30.0, 0.5760821, 4.60e-04),
        ("principled documentation example", 140.0, 0.1071872, 5.59e-05),
        ("principled glass", 45.0, 0.8864189, 6.99e-04),
        ("principled glass", 150.0, 0.7997609, 2.26e-04),
        ("principled metal", 60.0, 0.6466795, 4.99e-04),
        ("principled clearcoat rates", 20.0, 0.4240272, 1.16e-03),
        ("principled flat sheen", 70.0, 0.6527450, 7.94e-04),
        ("principledthin all lobes", 40.0, 0.4354032, 9.47e-04),
        ("principledthin all lobes", 120.0, 0.4489264, 8.54e-04),
        ("principledthin specular", 60.0, 0.5517172, 5.41e-04),
        ("blendbsdf principled roughdielectric", 50.0, 0.8393414, 9.08e-04),
    ];
    let mut failures = Vec::new();
    for (name, theta, reference, reference_se) in cases {
        let bsdf = table_bsdf(name);
        let (mean, se) = albedo(&bsdf, TransportMode::Importance, dir(theta, 0.0), 13);
        let tol = 4.0 * (se * se + reference_se * reference_se).sqrt() + 1e-4;
        if (mean - reference).abs() > tol {
            failures.push(format!("{name} at {theta}°: {mean} ± {se}, Mitsuba {reference} ± {reference_se}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `null` passes everything straight through with weight 1 (and is no scattering event);
/// `blendbsdf` of two lossless BSDFs is lossless.
#[test]
fn null_and_blend_of_lossless_bsdfs_have_unit_albedo() {
    let null = table_bsdf("null");
    let si = interaction(dir(35.0, 20.0));
    let bs = null.sample(TransportMode::Radiance, &si, 0.3, glam::Vec2::new(0.2, 0.9)).expect("pass-through");
    assert_eq!(bs.wo, -si.wi);
    assert_eq!(bs.weight, Color::WHITE);
    assert!(bs.flags.contains(BsdfFlags::NULL));
    assert!(null.eval(TransportMode::Radiance, &si, Vec3::Z).is_black());
    let blend = Bsdf::BlendBsdf(BlendBsdf::new(
        Texture::constant(0.35),
        Bsdf::Diffuse(Diffuse::new(white())),
        Bsdf::Dielectric(Dielectric::new(1.5, 1.0, white(), white())),
    ));
    for mode in [TransportMode::Importance, TransportMode::Radiance] {
        for wi in [dir(10.0, 0.0), dir(60.0, 40.0)] {
            let (mean, se) = albedo(&blend, mode, wi, 5);
            assert!((mean - 1.0).abs() < 4.0 * se + 1e-4, "{mode:?} {wi}: {mean} ± {se}");
        }
    }
}

/// Plastic with a white base: the coating reflects F, the rest enters and (after internal
/// scattering with F̄_int) leaves again, so the albedo is 1 up to the accuracy of the
/// diffuse-Fresnel fit (< 1 %).
#[test]
fn white_plastic_conserves_energy() {
    for nonlinear in [false, true] {
        let bsdf = Bsdf::Plastic(Plastic::new(1.5, 1.0, white(), white(), nonlinear));
        for wi in [dir(0.0, 0.0), dir(50.0, 0.0), dir(80.0, 0.0)] {
            let (mean, se) = albedo(&bsdf, TransportMode::Radiance, wi, 3);
            assert!((mean - 1.0).abs() < 0.015 + 4.0 * se, "nonlinear {nonlinear} wi {wi}: {mean} ± {se}");
        }
    }
}

/// Normalised Phong (Lafortune & Willems 1994): the Phong lobe's albedo is ρs at normal
/// incidence and less elsewhere (part of the lobe falls below the surface), so with ρd + ρs = 1
/// the albedo is 1 at normal incidence and never above 1.
#[test]
fn phong_never_gains_energy() {
    let c = Texture::constant;
    let mut failures = Vec::new();
    for (d, s) in [(0.0, 1.0), (0.5, 0.5), (0.1, 0.9)] {
        for n in [1.0, 10.0, 90.0, 1000.0] {
            let bsdf = Bsdf::Phong(Phong::new(c(d), c(s), n));
            for theta in [0.0, 30.0, 60.0, 85.0] {
                for mode in [TransportMode::Radiance, TransportMode::Importance] {
                    let (mean, se) = albedo(&bsdf, mode, dir(theta, 40.0), 17);
                    let bad = if theta == 0.0 { (mean - 1.0).abs() > 4.0 * se + 1e-4 } else { mean > 1.0 + 4.0 * se };
                    if bad || mean <= 0.0 || mean.is_nan() {
                        failures.push(format!("phong ρd {d} ρs {s} n {n} {mode:?} θ {theta}: {mean} ± {se}"));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn non_delta_bsdfs() -> Vec<(&'static str, Bsdf)> {
    let c = Texture::constant;
    let rgb = Texture::Constant(Color::new(0.3, 0.5, 0.7));
    let (au, cu) = (named_conductor("Au"), named_conductor("Cu"));
    let (au, cu) = (au.unwrap_or((Color::BLACK, Color::WHITE)), cu.unwrap_or((Color::BLACK, Color::WHITE)));
    let normals = Arc::new(Bitmap::new(2, 1, vec![Color::new(0.65, 0.4, 0.85), Color::new(0.4, 0.55, 0.9)]));
    vec![
        ("diffuse", Bsdf::Diffuse(Diffuse::new(rgb.clone()))),
        (
            "roughconductor beckmann",
            Bsdf::RoughConductor(RoughConductor::new(MicrofacetType::Beckmann, c(0.3), c(0.3), au.0, au.1, c(1.0))),
        ),
        (
            "roughconductor ggx aniso",
            Bsdf::RoughConductor(RoughConductor::new(MicrofacetType::Ggx, c(0.1), c(0.5), cu.0, cu.1, c(0.9))),
        ),
        ("roughdielectric beckmann", rough_dielectric(MicrofacetType::Beckmann, 0.3)),
        (
            "roughdielectric ggx aniso",
            Bsdf::RoughDielectric(RoughDielectric::new(
                MicrofacetType::Ggx,
                c(0.15),
                c(0.4),
                1.33,
                1.0,
                c(0.8),
                c(0.9),
            )),
        ),
        ("plastic", Bsdf::Plastic(Plastic::new(1.5, 1.0, rgb.clone(), c(1.0), false))),
        ("phong", Bsdf::Phong(Phong::new(rgb.clone(), c(0.4), 20.0))),
        ("phong n=90", Bsdf::Phong(Phong::new(c(0.1), c(0.7), 90.0))),
        ("phong lobe only", Bsdf::Phong(Phong::new(c(0.0), rgb.clone(), 3.0))),
        (
            "roughplastic",
            Bsdf::RoughPlastic(RoughPlastic::new(MicrofacetType::Ggx, c(0.25), 1.5, 1.0, rgb.clone(), c(1.0), true)),
        ),
        (
            "twosided",
            Bsdf::TwoSided(TwoSided::new(
                Bsdf::Diffuse(Diffuse::new(rgb.clone())),
                Bsdf::Plastic(Plastic::new(1.7, 1.0, rgb.clone(), c(1.0), false)),
            )),
        ),
        (
            "mask",
            Bsdf::Mask(Mask::new(
                c(0.7),
                Bsdf::RoughConductor(RoughConductor::new(MicrofacetType::Ggx, c(0.3), c(0.3), au.0, au.1, c(1.0))),
            )),
        ),
        ("principled documentation example", table_bsdf("principled documentation example")),
        ("principled glass", table_bsdf("principled glass")),
        ("principled clearcoat rates", table_bsdf("principled clearcoat rates")),
        ("principledthin all lobes", table_bsdf("principledthin all lobes")),
        ("blendbsdf principled roughdielectric", table_bsdf("blendbsdf principled roughdielectric")),
        (
            "normalmap",
            Bsdf::NormalMap(NormalMap::new(
                normals,
                Bsdf::RoughPlastic(RoughPlastic::new(MicrofacetType::Beckmann, c(0.3), 1.5, 1.0, rgb, c(1.0), false)),
            )),
        ),
    ]
}

#[test]
fn sample_weight_and_pdf_agree_with_eval_and_pdf() {
    let rel = |a: f32, b: f32| (a - b).abs() <= 1e-3 * a.abs().max(b.abs()) + 1e-7;
    let mut failures = Vec::new();
    for (name, bsdf) in non_delta_bsdfs() {
        for mode in [TransportMode::Radiance, TransportMode::Importance] {
            for wi in [dir(20.0, 10.0), dir(65.0, 250.0), dir(140.0, 30.0)] {
                let si = interaction(wi);
                let mut s = Sampler::new(99, 0, 0, 0);
                let (mut checked, mut bad) = (0usize, 0usize);
                let mut example = String::new();
                for _ in 0..SAMPLES / 10 {
                    let (u1, u2) = (s.next_1d(), s.next_2d());
                    let Some(bs) = bsdf.sample(mode, &si, u1, u2) else { continue };
                    if bs.flags.intersects(BsdfFlags::DELTA) {
                        continue;
                    }
                    checked += 1;
                    let f = bsdf.eval(mode, &si, bs.wo);
                    let p = bsdf.pdf(mode, &si, bs.wo);
                    let expected = f / p;
                    let ok = p > 0.0
                        && rel(bs.pdf, p)
                        && rel(bs.weight.r, expected.r)
                        && rel(bs.weight.g, expected.g)
                        && rel(bs.weight.b, expected.b);
                    if !ok {
                        bad += 1;
                        if example.is_empty() {
                            example = format!(
                                "wo {} weight {:?} pdf {} vs eval/pdf {expected:?} pdf {p}",
                                bs.wo, bs.weight, bs.pdf
                            );
                        }
                    }
                }
                if bad > 0 {
                    failures.push(format!("{name} {mode:?} wi {wi}: {bad} of {checked} disagree, e.g. {example}"));
                }
                let one_sided = !matches!(
                    name,
                    "roughdielectric beckmann"
                        | "roughdielectric ggx aniso"
                        | "twosided"
                        | "principled documentation example"
                        | "principled glass"
                        | "principledthin all lobes"
                        | "blendbsdf principled roughdielectric"
                );
                if !(one_sided && wi.z < 0.0) && checked < SAMPLES / 40 {
                    failures.push(format!("{name} {mode:?} wi {wi}: only {checked} samples"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
