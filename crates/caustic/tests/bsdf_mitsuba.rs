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
