//! Adjoint-transport tests of the BSDFs:
//! (a) reciprocity of non-refractive BSDFs in both modes, and the adjoint relation
//!     f_importance(wi→wo) = f_radiance(wo→wi) of rough refraction;
//! (b) the η² rule: radiance is scaled by (η_i/η_t)² when it crosses an interface, importance
//!     (flux) is not — checked on a smooth slab and on a rough interface;
//! (c) the shading-normal correction of importance transport, and directions on other sides of
//!     the geometric and shading surfaces kept (Mitsuba 3; `bsdf::shading_correction`);
//! (d) no NaN/Inf from eval/pdf/sample for degenerate inputs.

use caustic::bsdf::*;
use caustic::geometry::SurfaceInteraction;
use caustic::math::{Color, Frame, Sampler};
use caustic::texture::{Bitmap, Texture};
use glam::{Vec2, Vec3};
use std::sync::Arc;

#[path = "bsdf_mitsuba/table.rs"]
#[allow(dead_code)]
mod table;

/// A BSDF given as Mitsuba XML, loaded through the scene loader.
fn xml_bsdf(xml: &str) -> Bsdf {
    let scene = format!(r#"<scene version="3.0.0"><shape type="rectangle">{xml}</shape></scene>"#);
    match caustic::scene::xml::load_str(&scene, "bsdf.xml", std::path::Path::new("."), &Default::default()) {
        Ok(l) => l.scene.bsdfs[l.scene.shapes[0].bsdf as usize].clone(),
        Err(e) => panic!("{xml}: {e}"),
    }
}

/// A BSDF of `bsdf_mitsuba/table.rs` by name.
fn table_bsdf(name: &str) -> Bsdf {
    let Some((_, xml)) = table::BSDFS.iter().find(|(n, _)| *n == name) else { panic!("no BSDF '{name}'") };
    xml_bsdf(xml)
}

/// A hit with geometric normal `ng`, shading normal `ns` and world-space `wi`.
fn interaction_world(ng: Vec3, ns: Vec3, wi_world: Vec3) -> SurfaceInteraction {
    let sh_frame = Frame::from_normal_tangent(ns, Vec3::X);
    SurfaceInteraction {
        p: Vec3::ZERO,
        t: 1.0,
        ng,
        winding_flipped: false,
        sh_frame,
        uv: Vec2::splat(0.5),
        dp_du: Vec3::X,
        dp_dv: Vec3::Y,
        wi: sh_frame.to_local(wi_world),
        shape: 0,
        prim: 0,
    }
}

/// Local frame = world frame, ng = +z.
fn interaction(wi: Vec3) -> SurfaceInteraction {
    interaction_world(Vec3::Z, Vec3::Z, wi)
}

fn dir(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

fn uniform_sphere(s: &mut Sampler) -> Vec3 {
    caustic::math::warp::square_to_uniform_sphere(s.next_2d())
}

fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-7
}

fn close_color(a: Color, b: Color, rel: f32) -> bool {
    close(a.r, b.r, rel) && close(a.g, b.g, rel) && close(a.b, b.b, rel)
}

const MODES: [TransportMode; 2] = [TransportMode::Radiance, TransportMode::Importance];

fn c(v: f32) -> Texture {
    Texture::constant(v)
}

fn rgb() -> Texture {
    Texture::Constant(Color::new(0.3, 0.5, 0.7))
}

fn gold() -> (Color, Color) {
    named_conductor("Au").unwrap_or((Color::BLACK, Color::WHITE))
}

fn rough_dielectric(kind: MicrofacetType, alpha: f32, eta: f32) -> Bsdf {
    Bsdf::RoughDielectric(RoughDielectric::new(kind, c(alpha), c(alpha), eta, 1.0, c(1.0), c(1.0)))
}

// ---------------------------------------------------------------------------------------
// (a) reciprocity
// ---------------------------------------------------------------------------------------

#[test]
fn non_refractive_bsdfs_are_reciprocal_in_both_modes() {
    let (eta, k) = gold();
    let bsdfs: Vec<(&str, Bsdf, bool)> = vec![
        ("diffuse", Bsdf::Diffuse(Diffuse::new(rgb())), false),
        (
            "roughconductor beckmann",
            Bsdf::RoughConductor(RoughConductor::new(MicrofacetType::Beckmann, c(0.3), c(0.3), eta, k, c(1.0))),
            false,
        ),
        (
            "roughconductor ggx aniso",
            Bsdf::RoughConductor(RoughConductor::new(MicrofacetType::Ggx, c(0.1), c(0.5), eta, k, rgb())),
            false,
        ),
        ("plastic", Bsdf::Plastic(Plastic::new(1.5, 1.0, rgb(), c(1.0), true)), false),
        ("phong", Bsdf::Phong(Phong::new(rgb(), c(0.5), 5.0)), false),
        (
            "roughplastic",
            Bsdf::RoughPlastic(RoughPlastic::new(MicrofacetType::Ggx, c(0.3), 1.5, 1.0, rgb(), c(1.0), false)),
            false,
        ),
        // Reflection part only (both directions on one side), from outside and inside.
        ("roughdielectric reflection", rough_dielectric(MicrofacetType::Beckmann, 0.3, 1.5), true),
        ("twosided", Bsdf::TwoSided(TwoSided::single(Bsdf::Diffuse(Diffuse::new(rgb())))), true),
        ("mask", Bsdf::Mask(Mask::new(c(0.4), Bsdf::Plastic(Plastic::new(1.5, 1.0, rgb(), c(1.0), false)))), false),
        ("principled flat sheen", table_bsdf("principled flat sheen"), false),
        ("principled metal", table_bsdf("principled metal"), false),
        ("principled clearcoat rates", table_bsdf("principled clearcoat rates"), false),
        // Reflection half of a transmissive principled (both directions outside).
        ("principled documentation example", table_bsdf("principled documentation example"), false),
        ("principledthin all lobes", table_bsdf("principledthin all lobes"), true),
        ("blendbsdf diffuse conductor", table_bsdf("blendbsdf diffuse conductor"), false),
    ];
    let mut s = Sampler::new(21, 0, 0, 0);
    let mut failures = Vec::new();
    for (name, bsdf, both_sides) in &bsdfs {
        let mut nonzero = 0;
        for _ in 0..2000 {
            let mut wi = uniform_sphere(&mut s);
            let mut wo = uniform_sphere(&mut s);
            wo.z = wo.z.abs().copysign(wi.z);
            if !both_sides {
                wi.z = wi.z.abs();
                wo.z = wo.z.abs();
            }
            for mode in MODES {
                let forward = bsdf.eval(mode, &interaction(wi), wo) / wo.z.abs();
                let backward = bsdf.eval(mode, &interaction(wo), wi) / wi.z.abs();
                if !forward.is_black() {
                    nonzero += 1;
                }
                if !close_color(forward, backward, 1e-4) {
                    failures.push(format!("{name} {mode:?} wi {wi} wo {wo}: {forward:?} vs {backward:?}"));
                }
            }
        }
        assert!(nonzero > 1000, "{name}: only {nonzero} non-zero evaluations");
    }
    assert!(
        failures.is_empty(),
        "{} failures, e.g.\n{}",
        failures.len(),
        failures[..failures.len().min(10)].join("\n")
    );
}

/// For refraction f_importance(wi→wo) = f_radiance(wo→wi): the adjoint BSDF is the BSDF with
/// the arguments swapped (Veach 1997, eq. 3.20), which the 1/η² factor of radiance mode makes
/// true for Walter et al.'s BTDF.
#[test]
fn rough_refraction_satisfies_the_adjoint_relation() {
    let mut s = Sampler::new(22, 0, 0, 0);
    // principled: only the transmission lobe (no diffuse base, no metal), η = 1.5.
    let principled = xml_bsdf(
        r#"<bsdf type="principled"><float name="spec_trans" value="1"/><float name="eta" value="1.5"/>
           <float name="roughness" value="0.63"/></bsdf>"#,
    );
    for (kind, bsdf) in [
        (MicrofacetType::Beckmann, rough_dielectric(MicrofacetType::Beckmann, 0.4, 1.5)),
        (MicrofacetType::Ggx, rough_dielectric(MicrofacetType::Ggx, 0.4, 1.5)),
        (MicrofacetType::Ggx, principled),
    ] {
        // Absolute floor: in the far tails (wi·h ≈ 0, values ~1e-6) f32 cancellation in the
        // half vector costs a few percent of a negligible value.
        let close_abs = |a: Color, b: Color| {
            let d = a - b;
            let m = a.max_component().max(b.max_component());
            d.r.abs().max(d.g.abs()).max(d.b.abs()) <= 1e-3 * m + 1e-5
        };
        let mut nonzero = 0;
        for _ in 0..10_000 {
            let wi = uniform_sphere(&mut s);
            let mut wo = uniform_sphere(&mut s);
            wo.z = -wo.z.abs().copysign(wi.z);
            let importance = bsdf.eval(TransportMode::Importance, &interaction(wi), wo) / wo.z.abs();
            let radiance = bsdf.eval(TransportMode::Radiance, &interaction(wo), wi) / wi.z.abs();
            let radiance_forward = bsdf.eval(TransportMode::Radiance, &interaction(wi), wo) / wo.z.abs();
            if importance.is_black() {
                continue;
            }
            nonzero += 1;
            assert!(close_abs(importance, radiance), "{kind:?} wi {wi} wo {wo}: {importance:?} vs {radiance:?}");
            // And radiance mode on its own is not symmetric: it differs by (η_o/η_i)².
            let eta2 = if wi.z > 0.0 { 1.5f32 * 1.5 } else { 1.0 / (1.5 * 1.5) };
            assert!(close_abs(importance, radiance_forward * eta2), "{kind:?} wi {wi} wo {wo}");
        }
        assert!(nonzero > 1000, "{kind:?}: {nonzero}");
    }
}

// ---------------------------------------------------------------------------------------
// (b) the η² rule
// ---------------------------------------------------------------------------------------

/// A smooth glass slab (η = 1.5) at normal incidence. Convention verified here: a radiance
/// (camera) path entering the glass is weighted by (η_i/η_t)² = 1/η² and leaving by η², i.e.
/// radiance inside the slab is η² times the radiance outside; a photon (importance mode) keeps
/// its flux: each transmission has weight 1 and happens with probability 1 − F, so the slab
/// passes exactly (1 − F)² of the flux, F = ((η − 1)/(η + 1))².
#[test]
fn smooth_slab_conserves_flux_and_scales_radiance_by_eta_squared() {
    let eta = 1.5f32;
    let glass = Bsdf::Dielectric(Dielectric::new(eta, 1.0, c(1.0), c(1.0)));
    let f = ((eta - 1.0) / (eta + 1.0)).powi(2);
    // Top face: outward normal +z, light/camera above.
    let top = interaction_world(Vec3::Z, Vec3::Z, Vec3::Z);
    // Bottom face: outward normal −z; the path arrives from inside, travelling −z.
    let bottom = interaction_world(-Vec3::Z, -Vec3::Z, Vec3::Z);
    for (mode, w_in, w_out) in
        [(TransportMode::Importance, 1.0, 1.0), (TransportMode::Radiance, 1.0 / (eta * eta), eta * eta)]
    {
        // Stratified lobe choice: the expected transmitted flux through each face.
        let n = 10_000;
        let (mut flux_in, mut flux_out) = (0.0f64, 0.0f64);
        for i in 0..n {
            let u1 = (i as f32 + 0.5) / n as f32;
            if let Some(bs) = glass.sample(mode, &top, u1, Vec2::ZERO) {
                if bs.flags.contains(BsdfFlags::DELTA_TRANSMISSION) {
                    assert!((bs.wo + Vec3::Z).length() < 1e-6, "{:?}", bs.wo);
                    assert!((bs.eta - eta).abs() < 1e-6);
                    assert!(close(bs.weight.r, w_in, 1e-6), "{mode:?} in: {:?}", bs.weight);
                    flux_in += bs.weight.r as f64 / n as f64;
                }
            }
            if let Some(bs) = glass.sample(mode, &bottom, u1, Vec2::ZERO) {
                if bs.flags.contains(BsdfFlags::DELTA_TRANSMISSION) {
                    assert!((bs.wo + Vec3::Z).length() < 1e-6, "{:?}", bs.wo);
                    assert!((bs.eta - 1.0 / eta).abs() < 1e-6);
                    assert!(close(bs.weight.r, w_out, 1e-6), "{mode:?} out: {:?}", bs.weight);
                    flux_out += bs.weight.r as f64 / n as f64;
                }
            }
        }
        let expected = (1.0 - f) as f64;
        assert!((flux_in - expected * w_in as f64).abs() < 2e-4, "{mode:?}: {flux_in}");
        assert!((flux_out - expected * w_out as f64).abs() < 2e-3, "{mode:?}: {flux_out}");
        // Through the slab: (1 − F)² in both modes, with no η² left over.
        assert!((flux_in * flux_out - expected * expected).abs() < 1e-3, "{mode:?}: {}", flux_in * flux_out);
    }
}

/// Rough interface: with the same random numbers, importance-mode transmission weights are
/// (η_t/η_i)² times the radiance-mode ones, sample by sample and in the mean.
#[test]
fn rough_transmission_differs_by_eta_squared_between_modes() {
    for kind in [MicrofacetType::Beckmann, MicrofacetType::Ggx] {
        let bsdf = rough_dielectric(kind, 0.3, 1.5);
        for (wi, eta2) in [(dir(30.0, 0.0), 2.25f64), (dir(165.0, 40.0), 1.0 / 2.25)] {
            let si = interaction(wi);
            let mut s = Sampler::new(5, 0, 0, 0);
            let (mut sum_imp, mut sum_rad, mut count) = (0.0f64, 0.0f64, 0);
            for _ in 0..50_000 {
                let (u1, u2) = (s.next_1d(), s.next_2d());
                let a = bsdf.sample(TransportMode::Importance, &si, u1, u2);
                let b = bsdf.sample(TransportMode::Radiance, &si, u1, u2);
                let (Some(a), Some(b)) = (a, b) else {
                    assert!(a.is_none() && b.is_none());
                    continue;
                };
                assert_eq!(a.wo, b.wo);
                if a.flags.contains(BsdfFlags::GLOSSY_TRANSMISSION) {
                    count += 1;
                    sum_imp += a.weight.average() as f64;
                    sum_rad += b.weight.average() as f64;
                    assert!((a.eta as f64 * a.eta as f64 - eta2).abs() < 1e-5);
                } else {
                    assert!(close_color(a.weight, b.weight, 1e-6));
                }
            }
            assert!(count > 10_000, "{kind:?}: {count}");
            let ratio = sum_imp / sum_rad;
            assert!((ratio - eta2).abs() < 1e-4 * eta2, "{kind:?} wi {wi}: ratio {ratio}, want {eta2}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// (c) shading normals
// ---------------------------------------------------------------------------------------

#[test]
fn importance_mode_applies_the_shading_normal_correction() {
    let ng = Vec3::Z;
    let ns = dir(20.0, 0.0);
    let wi = dir(35.0, 150.0);
    let (eta, k) = gold();
    let bsdfs = [
        Bsdf::Diffuse(Diffuse::new(rgb())),
        Bsdf::RoughConductor(RoughConductor::new(MicrofacetType::Ggx, c(0.3), c(0.3), eta, k, c(1.0))),
        Bsdf::RoughPlastic(RoughPlastic::new(MicrofacetType::Beckmann, c(0.2), 1.5, 1.0, rgb(), c(1.0), false)),
        Bsdf::Phong(Phong::new(rgb(), c(0.5), 20.0)),
    ];
    let si = interaction_world(ng, ns, wi);
    let mut s = Sampler::new(3, 0, 0, 0);
    for bsdf in &bsdfs {
        let mut checked = 0;
        for _ in 0..2000 {
            let wo = uniform_sphere(&mut s);
            let rad = bsdf.eval(TransportMode::Radiance, &si, wo);
            let imp = bsdf.eval(TransportMode::Importance, &si, wo);
            let factor = (wi.dot(ns).abs() * wo.dot(ng).abs() / (wi.dot(ng).abs() * wo.dot(ns).abs()))
                .min(SHADING_CORRECTION_MAX);
            assert!(close_color(imp, rad * factor, 1e-4), "wo {wo}: {imp:?} vs {rad:?} × {factor}");
            if !rad.is_black() {
                checked += 1;
            }
        }
        assert!(checked > 500);
        // The same factor on sampled weights.
        for _ in 0..2000 {
            let (u1, u2) = (s.next_1d(), s.next_2d());
            let a = bsdf.sample(TransportMode::Radiance, &si, u1, u2);
            let b = bsdf.sample(TransportMode::Importance, &si, u1, u2);
            let (Some(a), Some(b)) = (a, b) else { continue };
            let factor = (wi.dot(ns).abs() * a.wo.dot(ng).abs() / (wi.dot(ng).abs() * a.wo.dot(ns).abs()))
                .min(SHADING_CORRECTION_MAX);
            assert!(close_color(b.weight, a.weight * factor, 1e-4));
        }
    }
}

/// Directions on other sides of the geometric and the shading surface are kept, as Mitsuba 3
/// keeps them (its BSDFs work in the shading frame only): Veach's consistency check, which
/// dropped them, darkened smooth-shaded meshes along their rims
/// (`tests/reference/media_lowpoly_glass.json`).
#[test]
fn inconsistent_sides_are_kept() {
    let ng = Vec3::Z;
    let ns = dir(20.0, 0.0);
    let bsdf = Bsdf::Diffuse(Diffuse::new(rgb()));
    // Below ng but above ns: wo·ng < 0, wo·ns > 0.
    let wo_across = dir(95.0, 0.0);
    assert!(wo_across.dot(ng) < 0.0 && wo_across.dot(ns) > 0.0);
    let si = interaction_world(ng, ns, dir(30.0, 0.0));
    for mode in MODES {
        assert!(!bsdf.eval(mode, &si, wo_across).is_black(), "{mode:?}");
        assert!(bsdf.pdf(mode, &si, wo_across) > 0.0, "{mode:?}");
    }
    // wi itself below ng but above ns: evaluated and sampled in the shading frame.
    let si_across = interaction_world(ng, ns, wo_across);
    let mut s = Sampler::new(4, 0, 0, 0);
    for mode in MODES {
        assert!(!bsdf.eval(mode, &si_across, dir(10.0, 0.0)).is_black(), "{mode:?}");
        let sampled = (0..100).filter(|_| bsdf.sample(mode, &si_across, s.next_1d(), s.next_2d()).is_some()).count();
        assert_eq!(sampled, 100, "{mode:?}");
    }
}

// ---------------------------------------------------------------------------------------
// (d) robustness
// ---------------------------------------------------------------------------------------

fn every_variant() -> Vec<Bsdf> {
    let (eta, k) = gold();
    let zero = || c(0.0);
    let normals = Arc::new(Bitmap::new(1, 1, vec![Color::new(0.9, 0.5, 0.6)]));
    let mut v = vec![
        Bsdf::Diffuse(Diffuse::new(rgb())),
        Bsdf::Diffuse(Diffuse::new(zero())),
        Bsdf::Dielectric(Dielectric::new(1.5, 1.0, c(1.0), c(1.0))),
        Bsdf::Dielectric(Dielectric::new(1.0, 1.0, zero(), zero())),
        Bsdf::ThinDielectric(ThinDielectric::new(1.5, 1.0, c(1.0), zero())),
        Bsdf::Conductor(Conductor::new(eta, k, c(1.0))),
        Bsdf::Conductor(Conductor::new(Color::BLACK, Color::BLACK, c(1.0))),
        Bsdf::Conductor(Conductor::mirror(zero())),
        Bsdf::Plastic(Plastic::new(1.5, 1.0, zero(), zero(), true)),
        Bsdf::Plastic(Plastic::new(1.5, 1.0, rgb(), c(1.0), false)),
        Bsdf::Mask(Mask::new(c(0.5), Bsdf::Dielectric(Dielectric::new(1.5, 1.0, c(1.0), c(1.0))))),
        Bsdf::Mask(Mask::new(c(f32::NAN), Bsdf::Diffuse(Diffuse::new(rgb())))),
        Bsdf::TwoSided(TwoSided::single(Bsdf::Diffuse(Diffuse::new(rgb())))),
        Bsdf::Phong(Phong::new(rgb(), c(0.5), 30.0)),
        Bsdf::Phong(Phong::new(zero(), zero(), 30.0)),
        Bsdf::Phong(Phong::new(zero(), c(1.0), 1e-4)),
        Bsdf::Phong(Phong::new(c(0.2), c(0.8), 1e6)),
        Bsdf::NormalMap(NormalMap::new(normals.clone(), Bsdf::Diffuse(Diffuse::new(rgb())))),
        Bsdf::NormalMap(NormalMap::new(
            Arc::new(Bitmap::new(1, 1, vec![Color::splat(0.5)])),
            Bsdf::Diffuse(Diffuse::new(rgb())),
        )),
    ];
    for kind in [MicrofacetType::Beckmann, MicrofacetType::Ggx] {
        for alpha in [0.0, 1e-6, 0.3, 50.0] {
            v.push(Bsdf::RoughConductor(RoughConductor::new(kind, c(alpha), c(alpha), eta, k, c(1.0))));
            v.push(Bsdf::RoughDielectric(RoughDielectric::new(kind, c(alpha), c(alpha), 1.5, 1.0, c(1.0), c(1.0))));
            v.push(Bsdf::RoughPlastic(RoughPlastic::new(kind, c(alpha), 1.5, 1.0, rgb(), c(1.0), false)));
        }
        v.push(Bsdf::RoughDielectric(RoughDielectric::new(kind, c(0.3), c(0.3), 1.0, 1.0, c(1.0), c(1.0))));
        v.push(Bsdf::RoughConductor(RoughConductor::mirror(kind, zero(), c(0.2), zero())));
        v.push(Bsdf::NormalMap(NormalMap::new(
            normals.clone(),
            Bsdf::RoughPlastic(RoughPlastic::new(kind, c(0.2), 1.5, 1.0, rgb(), c(1.0), true)),
        )));
    }
    v.extend(table::BSDFS.iter().map(|(_, xml)| xml_bsdf(xml)));
    for xml in [
        r#"<bsdf type="principled"><float name="roughness" value="0"/><float name="spec_trans" value="1"/>
           <float name="eta" value="1"/><rgb name="base_color" value="0"/></bsdf>"#,
        r#"<bsdf type="principled"><float name="roughness" value="1"/><float name="metallic" value="1"/>
           <float name="anisotropic" value="1"/><float name="clearcoat" value="1"/>
           <float name="clearcoat_gloss" value="1"/><float name="specular" value="0"/></bsdf>"#,
        r#"<bsdf type="principledthin"><float name="roughness" value="0"/><float name="spec_trans" value="1"/>
           <float name="eta" value="0.4"/><float name="diff_trans" value="2"/></bsdf>"#,
        r#"<bsdf type="principledthin"><float name="spec_trans" value="0.5"/><float name="eta" value="1"/>
           <float name="sheen" value="1"/><float name="sheen_tint" value="1"/><rgb name="base_color" value="0"/></bsdf>"#,
        r#"<bsdf type="blendbsdf"><float name="weight" value="1"/><bsdf type="null"/><bsdf type="dielectric"/></bsdf>"#,
    ] {
        v.push(xml_bsdf(xml));
    }
    v
}

#[test]
fn degenerate_inputs_never_produce_nan_or_inf() {
    let mut s = Sampler::new(8, 0, 0, 0);
    let eps = 1.0 - f32::EPSILON;
    let mut dirs = vec![
        Vec3::Z,
        -Vec3::Z,
        Vec3::X,
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(1.0, 0.0, 1e-8).normalize(),
        Vec3::new(0.0, -1.0, -1e-8).normalize(),
        Vec3::new(1.0, 1.0, 1e-30).normalize(),
        dir(89.999, 45.0),
        dir(90.001, 45.0),
    ];
    for _ in 0..6 {
        dirs.push(uniform_sphere(&mut s));
    }
    let us = [
        (0.0, Vec2::ZERO),
        (eps, Vec2::splat(eps)),
        (0.5, Vec2::new(0.0, eps)),
        (0.999, Vec2::new(0.5, 0.5)),
        (0.02, Vec2::new(eps, 0.0)),
    ];
    let valid = |col: Color| col.is_finite() && col.r >= 0.0 && col.g >= 0.0 && col.b >= 0.0;
    for (i, bsdf) in every_variant().iter().enumerate() {
        for &wi in &dirs {
            for ns in [Vec3::Z, dir(30.0, 0.0)] {
                let si = interaction_world(Vec3::Z, ns, wi);
                let mut wos = dirs.clone();
                wos.extend([wi, -wi, Vec3::new(-wi.x, -wi.y, wi.z), Vec3::splat(f32::NAN), Vec3::ZERO]);
                for &wo in &wos {
                    for mode in MODES {
                        let f = bsdf.eval(mode, &si, wo);
                        let p = bsdf.pdf(mode, &si, wo);
                        assert!(valid(f), "bsdf {i} {mode:?} wi {wi} wo {wo}: eval {f:?}");
                        assert!(p.is_finite() && p >= 0.0, "bsdf {i} {mode:?} wi {wi} wo {wo}: pdf {p}");
                    }
                }
                for &(u1, u2) in &us {
                    for mode in MODES {
                        if let Some(bs) = bsdf.sample(mode, &si, u1, u2) {
                            assert!(valid(bs.weight), "bsdf {i} {mode:?} wi {wi} u {u1} {u2}: {bs:?}");
                            assert!(bs.pdf.is_finite() && bs.pdf > 0.0, "bsdf {i} {mode:?} wi {wi}: {bs:?}");
                            assert!(
                                bs.wo.is_finite() && (bs.wo.length() - 1.0).abs() < 1e-3,
                                "bsdf {i} {mode:?} wi {wi}: {bs:?}"
                            );
                            assert!(bs.eta.is_finite() && bs.eta > 0.0);
                        }
                    }
                }
            }
        }
    }
}
