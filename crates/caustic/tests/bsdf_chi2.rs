//! Chi-square goodness-of-fit tests of every BSDF with smooth lobes: the directions `sample`
//! draws are histogrammed on the sphere and compared with the density `pdf` claims
//! (`caustic::math::chi2::chi2_sphere`). One Šidák-corrected family of tests at α = 0.01 over
//! every case in this file. Delta samples (plastic's coating, mask's pass-through) are
//! excluded from the histogram; `pdf` is the density of the remaining part including its
//! selection probability, which the integral check of `chi2_sphere` verifies.

use caustic::bsdf::*;
use caustic::geometry::SurfaceInteraction;
use caustic::math::chi2::{chi2_sphere, sidak_alpha, ChiSquareResult};
use caustic::math::Color;
use caustic::texture::{Bitmap, Texture};
use glam::Vec3;
use std::sync::Arc;

/// Local shading frame = world frame, ng = +z.
fn interaction(wi: Vec3) -> SurfaceInteraction {
    SurfaceInteraction::with_local_frame(wi)
}

/// Direction with polar angle `theta_deg` (measured from +z; > 90° is below) and azimuth
/// `phi_deg`.
fn dir(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

struct Case {
    name: String,
    bsdf: fn(f32, f32) -> Bsdf,
    /// A BSDF given as Mitsuba XML instead (loaded through the scene loader; `bsdf` unused).
    xml: Option<&'static str>,
    params: (f32, f32),
    wi: Vec3,
    mode: TransportMode,
    bins: (usize, usize),
    samples: usize,
}

fn case(name: &str, bsdf: fn(f32, f32) -> Bsdf, params: (f32, f32), wi: Vec3, bins: (usize, usize)) -> Case {
    Case { name: name.to_string(), bsdf, params, wi, mode: TransportMode::Radiance, bins, samples: 100_000, xml: None }
}

/// A case for a BSDF given as Mitsuba XML.
fn xml_case(name: &str, xml: &'static str, wi: Vec3, bins: (usize, usize)) -> Case {
    Case { xml: Some(xml), ..case(name, diffuse, (0.0, 0.0), wi, bins) }
}

/// The BSDF of a one-rectangle scene whose shape has the given `<bsdf>`.
fn load_bsdf(xml: &str) -> Bsdf {
    let scene = format!(r#"<scene version="3.0.0"><shape type="rectangle">{xml}</shape></scene>"#);
    match caustic::scene::xml::load_str(&scene, "bsdf.xml", std::path::Path::new("."), &Default::default()) {
        Ok(l) => l.scene.bsdfs[l.scene.shapes[0].bsdf as usize].clone(),
        Err(e) => panic!("{xml}: {e}"),
    }
}

/// Every lobe of `principled` (Mitsuba's documentation example, with a base colour).
const PRINCIPLED_ALL: &str = r#"<bsdf type="principled"> <rgb name="base_color" value="0.8, 0.5, 0.3"/>
    <float name="metallic" value="0.3"/> <float name="specular" value="0.6"/> <float name="roughness" value="0.4"/>
    <float name="spec_tint" value="0.4"/> <float name="anisotropic" value="0.5"/> <float name="sheen" value="0.3"/>
    <float name="sheen_tint" value="0.2"/> <float name="clearcoat" value="0.6"/> <float name="clearcoat_gloss" value="0.3"/>
    <float name="spec_trans" value="0.4"/> <float name="flatness" value="0.5"/> </bsdf>"#;
const PRINCIPLED_GLASS: &str = r#"<bsdf type="principled"> <rgb name="base_color" value="0.9, 0.8, 0.7"/>
    <float name="spec_trans" value="0.9"/> <float name="eta" value="1.33"/> <float name="roughness" value="0.5"/> </bsdf>"#;
const PRINCIPLED_METAL: &str = r#"<bsdf type="principled"> <rgb name="base_color" value="0.95, 0.64, 0.54"/>
    <float name="metallic" value="1"/> <float name="roughness" value="0.45"/> <float name="anisotropic" value="0.8"/> </bsdf>"#;
const PRINCIPLED_CLEARCOAT: &str = r#"<bsdf type="principled"> <float name="clearcoat" value="1"/>
    <float name="clearcoat_gloss" value="0.2"/> <float name="roughness" value="0.6"/>
    <float name="diffuse_reflectance_sampling_rate" value="0.5"/> <float name="main_specular_sampling_rate" value="2"/>
    <float name="clearcoat_sampling_rate" value="3"/> </bsdf>"#;
const PRINCIPLED_THIN: &str = r#"<bsdf type="principledthin"> <rgb name="base_color" value="0.7, 0.4, 0.2"/>
    <float name="spec_trans" value="0.6"/> <float name="diff_trans" value="0.8"/> <float name="eta" value="1.3"/>
    <float name="roughness" value="0.45"/> <float name="spec_tint" value="0.5"/> <float name="sheen" value="0.4"/>
    <float name="anisotropic" value="0.4"/> </bsdf>"#;
const PRINCIPLED_THIN_SPECULAR: &str = r#"<bsdf type="principledthin"> <float name="spec_trans" value="1"/>
    <float name="roughness" value="0.5"/> <float name="eta" value="1.6"/> </bsdf>"#;
const BLEND: &str = r#"<bsdf type="blendbsdf"> <float name="weight" value="0.3"/>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf>
    <bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/></bsdf> </bsdf>"#;
const BLEND_TRANSMISSIVE: &str = r#"<bsdf type="blendbsdf"> <float name="weight" value="0.6"/>
    <bsdf type="principled"><float name="roughness" value="0.5"/><float name="spec_trans" value="0.3"/></bsdf>
    <bsdf type="roughdielectric"><float name="alpha" value="0.3"/></bsdf> </bsdf>"#;

fn constant(v: f32) -> Texture {
    Texture::constant(v)
}

fn diffuse(_: f32, _: f32) -> Bsdf {
    Bsdf::Diffuse(Diffuse::new(Texture::Constant(Color::new(0.2, 0.5, 0.8))))
}
fn conductor_beckmann(au: f32, av: f32) -> Bsdf {
    let (eta, k) = named_conductor("Au").unwrap_or((Color::BLACK, Color::WHITE));
    Bsdf::RoughConductor(RoughConductor::new(
        MicrofacetType::Beckmann,
        constant(au),
        constant(av),
        eta,
        k,
        constant(1.0),
    ))
}
fn conductor_ggx(au: f32, av: f32) -> Bsdf {
    let (eta, k) = named_conductor("Cu").unwrap_or((Color::BLACK, Color::WHITE));
    Bsdf::RoughConductor(RoughConductor::new(MicrofacetType::Ggx, constant(au), constant(av), eta, k, constant(1.0)))
}
fn dielectric_beckmann(a: f32, _: f32) -> Bsdf {
    Bsdf::RoughDielectric(RoughDielectric::new(
        MicrofacetType::Beckmann,
        constant(a),
        constant(a),
        1.5,
        1.0,
        constant(1.0),
        constant(1.0),
    ))
}
fn dielectric_ggx(a: f32, _: f32) -> Bsdf {
    Bsdf::RoughDielectric(RoughDielectric::new(
        MicrofacetType::Ggx,
        constant(a),
        constant(a),
        1.5,
        1.0,
        constant(1.0),
        constant(1.0),
    ))
}
fn plastic(_: f32, _: f32) -> Bsdf {
    Bsdf::Plastic(Plastic::new(1.5, 1.0, Texture::Constant(Color::new(0.3, 0.5, 0.7)), constant(1.0), false))
}
fn rough_plastic_beckmann(a: f32, _: f32) -> Bsdf {
    Bsdf::RoughPlastic(RoughPlastic::new(
        MicrofacetType::Beckmann,
        constant(a),
        1.5,
        1.0,
        Texture::Constant(Color::new(0.3, 0.5, 0.7)),
        constant(1.0),
        false,
    ))
}
fn rough_plastic_ggx(a: f32, _: f32) -> Bsdf {
    Bsdf::RoughPlastic(RoughPlastic::new(
        MicrofacetType::Ggx,
        constant(a),
        1.49,
        1.000277,
        Texture::Constant(Color::new(0.3, 0.5, 0.7)),
        constant(1.0),
        true,
    ))
}
/// Normalised Phong with exponent `n` and a diffuse lobe scaled by `d` (0: the Phong lobe alone).
fn phong(n: f32, d: f32) -> Bsdf {
    Bsdf::Phong(Phong::new(
        Texture::Constant(Color::new(0.5, 0.3, 0.2) * d),
        Texture::Constant(Color::new(0.3, 0.5, 0.4)),
        n,
    ))
}
fn two_sided_diffuse(_: f32, _: f32) -> Bsdf {
    Bsdf::TwoSided(TwoSided::single(diffuse(0.0, 0.0)))
}
fn mask_conductor(opacity: f32, a: f32) -> Bsdf {
    Bsdf::Mask(Mask::new(constant(opacity), conductor_ggx(a, a)))
}
fn normal_map_conductor(a: f32, _: f32) -> Bsdf {
    let normals = Arc::new(Bitmap::new(1, 1, vec![Color::new(0.7, 0.45, 0.8)]));
    Bsdf::NormalMap(NormalMap::new(normals, conductor_beckmann(a, a)))
}

fn all_cases() -> Vec<Case> {
    let mut v = Vec::new();
    let coarse = (20, 40);
    let fine = (40, 80);
    for theta in [20.0, 75.0] {
        v.push(case("diffuse", diffuse, (0.0, 0.0), dir(theta, 30.0), (10, 20)));
    }
    for (name, f) in
        [("roughconductor beckmann", conductor_beckmann as fn(f32, f32) -> Bsdf), ("roughconductor ggx", conductor_ggx)]
    {
        for params in [(0.2, 0.2), (0.5, 0.5), (0.1, 0.4)] {
            for theta in [30.0, 70.0] {
                v.push(case(name, f, params, dir(theta, 120.0), coarse));
            }
        }
        v.push(case(name, f, (0.05, 0.05), dir(45.0, 10.0), fine));
    }
    for (name, f) in [
        ("roughdielectric beckmann", dielectric_beckmann as fn(f32, f32) -> Bsdf),
        ("roughdielectric ggx", dielectric_ggx),
    ] {
        for a in [0.2, 0.5] {
            // From outside, from inside below the critical angle, from inside beyond it.
            for theta in [40.0, 150.0, 120.0] {
                v.push(case(name, f, (a, a), dir(theta, -60.0), coarse));
            }
        }
        let mut c = case(name, f, (0.3, 0.3), dir(160.0, 45.0), coarse);
        c.mode = TransportMode::Importance;
        v.push(c);
    }
    for theta in [10.0, 60.0] {
        v.push(case("plastic", plastic, (0.0, 0.0), dir(theta, 0.0), (10, 20)));
    }
    for theta in [25.0, 70.0] {
        v.push(case("roughplastic beckmann", rough_plastic_beckmann, (0.3, 0.0), dir(theta, 200.0), coarse));
        v.push(case("roughplastic ggx", rough_plastic_ggx, (0.2, 0.0), dir(theta, 200.0), coarse));
    }
    // n = 90 at normal incidence puts the lobe within ~15° of the pole, where bins equal in cos θ
    // are coarse in θ: finer rows keep the per-bin pdf integration accurate.
    for (n, bins) in [(1.0, coarse), (10.0, coarse), (90.0, (160, 80))] {
        for theta in [0.0, 35.0, 80.0] {
            v.push(case("phong", phong, (n, 0.0), dir(theta, 50.0), bins));
        }
    }
    for theta in [20.0, 70.0] {
        v.push(case("phong + diffuse", phong, (10.0, 1.0), dir(theta, 300.0), coarse));
        v.push(case("phong + diffuse", phong, (90.0, 1.0), dir(theta, 300.0), fine));
    }
    v.push(case("twosided diffuse (back)", two_sided_diffuse, (0.0, 0.0), dir(130.0, 80.0), (10, 20)));
    v.push(case("mask roughconductor", mask_conductor, (0.6, 0.3), dir(35.0, 0.0), coarse));
    v.push(case("normalmap roughconductor", normal_map_conductor, (0.3, 0.0), dir(30.0, 160.0), coarse));
    // From outside, from inside (transmission on), from inside beyond the critical angle.
    // (The rough transmission's support ends where wi + η·wo turns horizontal, with the density
    // non-zero there; angles are chosen so that no bin holds only a sliver of it, which the
    // 6×6 quadrature of a bin could miss.)
    for theta in [30.0, 75.0, 140.0, 110.0] {
        v.push(xml_case("principled all lobes", PRINCIPLED_ALL, dir(theta, 70.0), coarse));
    }
    for theta in [30.0, 60.0, 140.0, 110.0] {
        v.push(xml_case("principled glass", PRINCIPLED_GLASS, dir(theta, -40.0), coarse));
    }
    for theta in [20.0, 70.0] {
        v.push(xml_case("principled metal", PRINCIPLED_METAL, dir(theta, 100.0), coarse));
        v.push(xml_case("principled clearcoat", PRINCIPLED_CLEARCOAT, dir(theta, 10.0), fine));
    }
    // Both sides; not beyond ~70°, where the reflection lobe's peak at the horizon is finer
    // than the bins' quadrature (sampling and pdf agree there by direct integration).
    for theta in [35.0, 65.0, 150.0] {
        v.push(xml_case("principledthin", PRINCIPLED_THIN, dir(theta, 200.0), coarse));
        v.push(xml_case("principledthin specular", PRINCIPLED_THIN_SPECULAR, dir(theta, 20.0), coarse));
    }
    v.push(xml_case("blendbsdf", BLEND, dir(40.0, 30.0), coarse));
    for theta in [40.0, 150.0] {
        v.push(xml_case("blendbsdf transmissive", BLEND_TRANSMISSIVE, dir(theta, 30.0), coarse));
    }
    let mut c = xml_case("principled glass", PRINCIPLED_GLASS, dir(150.0, 45.0), coarse);
    c.mode = TransportMode::Importance;
    v.push(c);
    v
}

fn run(c: &Case) -> ChiSquareResult {
    let bsdf = match c.xml {
        Some(xml) => load_bsdf(xml),
        None => (c.bsdf)(c.params.0, c.params.1),
    };
    let si = interaction(c.wi.normalize());
    let mode = c.mode;
    chi2_sphere(
        c.bins.0,
        c.bins.1,
        c.samples,
        0xB5DF,
        |s| {
            let (u1, u2) = (s.next_1d(), s.next_2d());
            let bs = bsdf.sample(mode, &si, u1, u2)?;
            (!bs.flags.intersects(BsdfFlags::DELTA)).then_some(bs.wo)
        },
        |w| bsdf.pdf(mode, &si, w) as f64,
    )
}

/// Runs the cases whose name starts with `family`, at the file-wide Šidák level.
fn check_family(family: &str) {
    let cases = all_cases();
    let alpha = sidak_alpha(0.01, cases.len());
    let mut failures = Vec::new();
    let mut ran = 0;
    for c in cases.iter().filter(|c| c.name.starts_with(family)) {
        let r = run(c);
        ran += 1;
        if std::env::var_os("CAUSTIC_CHI2_VERBOSE").is_some() {
            eprintln!(
                "{:<28} {:?} {:?}: p = {:.3}, dof {}, produced {:.3}",
                c.name, c.params, c.wi, r.p_value, r.dof, r.sample_fraction
            );
        }
        // A sampler that produced (almost) nothing would pass vacuously.
        if !r.passes(alpha) || r.sample_fraction < 0.2 {
            failures.push(format!("{} {:?} wi {:?} {:?}: {r:?}", c.name, c.params, c.wi, c.mode));
        }
    }
    assert!(ran > 0, "no cases for {family}");
    assert!(failures.is_empty(), "alpha {alpha:.2e}:\n{}", failures.join("\n"));
}

#[test]
fn diffuse_and_adapters() {
    check_family("diffuse");
    check_family("twosided");
    check_family("mask");
    check_family("normalmap");
}

#[test]
fn rough_conductor() {
    check_family("roughconductor");
}

#[test]
fn rough_dielectric() {
    check_family("roughdielectric");
}

#[test]
fn phong_lobes() {
    check_family("phong");
}

#[test]
fn plastics() {
    check_family("plastic");
    check_family("roughplastic");
}

#[test]
fn principled_family() {
    check_family("principled");
    check_family("blendbsdf");
}

/// Power check: the same harness rejects a pdf that is only slightly wrong (roughness off by
/// 10 %), so passing above means something.
#[test]
fn slightly_wrong_pdf_is_rejected() {
    let alpha = sidak_alpha(0.01, all_cases().len());
    let bsdf = conductor_ggx(0.3, 0.3);
    let wrong = conductor_ggx(0.33, 0.33);
    let si = interaction(dir(40.0, 0.0));
    let r = chi2_sphere(
        20,
        40,
        100_000,
        0xB5DF,
        |s| {
            let (u1, u2) = (s.next_1d(), s.next_2d());
            bsdf.sample(TransportMode::Radiance, &si, u1, u2).map(|bs| bs.wo)
        },
        |w| wrong.pdf(TransportMode::Radiance, &si, w) as f64,
    );
    assert!(!r.passes(alpha), "{r:?}");
}

/// The same power check for the Phong lobe: an exponent 10 % off is rejected.
#[test]
fn slightly_wrong_phong_pdf_is_rejected() {
    let alpha = sidak_alpha(0.01, all_cases().len());
    let (bsdf, wrong) = (phong(90.0, 0.0), phong(99.0, 0.0));
    let si = interaction(dir(35.0, 50.0));
    let r = chi2_sphere(
        160,
        80,
        100_000,
        0xB5DF,
        |s| {
            let (u1, u2) = (s.next_1d(), s.next_2d());
            bsdf.sample(TransportMode::Radiance, &si, u1, u2).map(|bs| bs.wo)
        },
        |w| wrong.pdf(TransportMode::Radiance, &si, w) as f64,
    );
    assert!(!r.passes(alpha), "{r:?}");
}

/// The photon mapper splits rough plastic into the coating's lobe (sampled alone,
/// `sample_specular`) and the diffuse base (`diffuse_factor` times the transmittance-weighted
/// irradiance its cache stores): the two terms must add up to `eval` at every direction, for
/// both distributions and the nonlinear variant.
#[test]
fn rough_plastic_lobe_split_adds_up_to_eval() {
    use caustic::bsdf::TransportMode;
    let mut s = caustic::math::Sampler::new(5, 0, 0, 0);
    for (name, make) in [("beckmann", rough_plastic_beckmann as fn(f32, f32) -> Bsdf), ("ggx", rough_plastic_ggx)] {
        for alpha in [0.05, 0.1, 0.3] {
            let Bsdf::RoughPlastic(rp) = make(alpha, 0.0) else { unreachable!() };
            let mut checked = 0;
            for _ in 0..2000 {
                let u = s.next_2d();
                let cos = 0.05 + 0.95 * u.x;
                let phi = std::f32::consts::TAU * u.y;
                let wi = Vec3::new((1.0 - cos * cos).sqrt() * phi.cos(), (1.0 - cos * cos).sqrt() * phi.sin(), cos);
                let si = SurfaceInteraction::with_local_frame(wi);
                let Some((wo, pdf, weight)) = rp.sample_specular(&si, s.next_2d()) else { continue };
                let f = rp.eval(TransportMode::Radiance, &si, wo);
                let split = weight * pdf + rp.diffuse_factor(&si) * (rp.transmittance_weight(wo.z) * wo.z);
                for c in 0..3 {
                    let (a, b) = (f[c] as f64, split[c] as f64);
                    assert!((a - b).abs() <= 1e-4 * a.abs().max(1e-3), "{name} α={alpha}: eval {f:?}, split {split:?}");
                }
                checked += 1;
            }
            assert!(checked > 1500, "{name} α={alpha}: {checked} samples");
        }
    }
}
