//! Cross-check against Mitsuba 3.9.1 of the BSDFs added after `bsdf::mitsuba_reference`
//! (`principled`, `principledthin`, `blendbsdf`, `null`): each BSDF is given as Mitsuba XML,
//! loaded through caustic's scene loader (so parameter names, defaults, Mitsuba's lobe on/off
//! rule and the specular → η map are checked too), and its `eval` and `pdf` at fixed direction
//! pairs, in both transport modes, are compared with what Mitsuba's `scalar_rgb` variant returns
//! for the same XML (shading frame = identity, ng = +z, uv = (½, ½)). The table is written by
//! `bench/mitsuba_bsdf_reference.py`.

#[path = "bsdf_mitsuba/table.rs"]
mod table;

use caustic::bsdf::{Bsdf, TransportMode};
use caustic::geometry::SurfaceInteraction;
use caustic::scene::xml::{load_str, LoadOptions};
use glam::Vec3;
use std::path::Path;
use table::{BSDFS, REFERENCE};

/// The BSDF of a one-rectangle scene whose shape has the given `<bsdf>`.
pub fn load_bsdf(xml: &str) -> Bsdf {
    let scene = format!(r#"<scene version="3.0.0"><shape type="rectangle">{xml}</shape></scene>"#);
    match load_str(&scene, "bsdf.xml", Path::new("."), &LoadOptions::default()) {
        Ok(l) => l.scene.bsdfs[l.scene.shapes[0].bsdf as usize].clone(),
        Err(e) => panic!("{xml}: {e}"),
    }
}

/// Directions whose pdf Mitsuba reports but whose sampling it disables (module documentation
/// of `bsdf::principled`): the back side of a principled BSDF without transmission.
fn deliberate_difference(name: &str, wi: [f32; 3]) -> bool {
    let without_transmission = [
        "principled default",
        "principled flat sheen",
        "principled metal",
        "principled clearcoat rates",
        "principled lobes off",
    ];
    wi[2] < 0.0 && without_transmission.contains(&name)
}

#[test]
fn eval_and_pdf_match_mitsuba() {
    let bsdfs: Vec<Bsdf> = BSDFS.iter().map(|(_, xml)| load_bsdf(xml)).collect();
    let close = |a: f32, b: f32| (a - b).abs() <= 2e-3 * b.abs().max(a.abs()) + 1e-5;
    let mut failures = Vec::new();
    let (mut checked, mut nonzero) = (0, 0);
    for &(k, importance, wi, wo, value, pdf) in REFERENCE {
        let mode = if importance { TransportMode::Importance } else { TransportMode::Radiance };
        let si = SurfaceInteraction::with_local_frame(Vec3::from(wi));
        let f = bsdfs[k].eval(mode, &si, Vec3::from(wo));
        let p = bsdfs[k].pdf(mode, &si, Vec3::from(wo));
        let name = BSDFS[k].0;
        let pdf_ok = close(p, pdf) || (deliberate_difference(name, wi) && p == 0.0 && value == [0.0; 3]);
        let ok = close(f.r, value[0]) && close(f.g, value[1]) && close(f.b, value[2]) && pdf_ok;
        checked += 1;
        if value != [0.0; 3] {
            nonzero += 1;
        }
        if !ok {
            failures
                .push(format!("{name} {mode:?} wi {wi:?} wo {wo:?}: ours {f:?} pdf {p}, Mitsuba {value:?} pdf {pdf}"));
        }
    }
    assert!(checked > 200 && nonzero > 100, "{checked} checked, {nonzero} non-zero");
    assert!(failures.is_empty(), "{} mismatches:\n{}", failures.len(), failures.join("\n"));
}

/// `principled` with spec_trans = 1 and a sheen: the diffuse base's weight is 0, the sheen's
/// is not. Mitsuba 3.9.1's `llvm_ad_rgb` (the variant of the render references) keeps the
/// sheen there; its `scalar_rgb` (the table above) drops it, because its `eval` nests the
/// sheen under the diffuse lobe's branch (`bsdf::principled`'s module documentation). Values
/// from both variants at the table's front-side reflection pairs, radiance mode; caustic
/// follows llvm_ad_rgb.
#[test]
fn principled_sheen_without_diffuse_base_matches_mitsuba_llvm() {
    let bsdf = load_bsdf(
        r#"<bsdf type="principled"><float name="spec_trans" value="1"/><float name="sheen" value="0.8"/>
           <float name="roughness" value="0.6"/></bsdf>"#,
    );
    // (wi, wo, llvm_ad_rgb eval (grey), scalar_rgb eval, pdf (both)).
    type Case = ([f32; 3], [f32; 3], f32, f32, f32);
    #[rustfmt::skip]
    let cases: [Case; 6] = [
        ([0.3, 0.2, 0.9], [-0.4, -0.1, 0.8], 0.0237991, 0.0237954, 0.0239985),
        ([0.7, 0.0, 0.3], [-0.6, 0.2, 0.5], 0.0544825, 0.0430157, 0.0451406),
        ([0.1, -0.5, 0.6], [0.2, 0.6, 0.4], 0.0153843, 0.0140087, 0.0150639),
        ([0.5, 0.1, 0.86], [-0.48, -0.12, 0.87], 0.0289564, 0.028925, 0.0292251),
        ([0.99, 0.0, 0.03], [-0.2, 0.3, 0.9], 0.0159389, 0.0115146, 0.0115741),
        ([0.3, 0.1, 0.9], [0.98, -0.1, 0.012], 6.59681e-05, 6.35843e-05, 0.000971873),
    ];
    let close = |a: f32, b: f32| (a - b).abs() <= 2e-3 * b.abs().max(a.abs()) + 1e-7;
    for (wi, wo, llvm, scalar, pdf) in cases {
        let (wi, wo) = (Vec3::from(wi).normalize(), Vec3::from(wo).normalize());
        let si = SurfaceInteraction::with_local_frame(wi);
        let f = bsdf.eval(TransportMode::Radiance, &si, wo);
        let p = bsdf.pdf(TransportMode::Radiance, &si, wo);
        assert!(
            close(f.r, llvm) && close(f.g, llvm) && close(f.b, llvm),
            "wi {wi} wo {wo}: {f:?}, llvm_ad_rgb {llvm}, scalar_rgb {scalar}"
        );
        assert!(close(p, pdf), "wi {wi} wo {wo}: pdf {p}, Mitsuba {pdf}");
    }
}
