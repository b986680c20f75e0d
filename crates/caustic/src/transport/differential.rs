//! Ray differentials through a vertex (Igehy 1999): the surface's normal derivatives along a
//! footprint ([`surface_frame`]) and the reflection or refraction of a differential by the
//! sampled direction ([`scatter`]). The camera paths' footprints (`progressive::footprint`)
//! and the photons' (`photon::differential`) both transport their differentials with these.

use crate::bsdf::Bsdf;
use crate::geometry::differential::{RayDifferential, SurfaceFrame};
use crate::geometry::SurfaceInteraction;
use crate::shape::Geometry;
use crate::shape::Shape;
use glam::Vec3;

/// The shading normal at `si` and its derivatives along the footprint `dp_dx`, `dp_dy`.
pub fn surface_frame(shape: &Shape, si: &SurfaceInteraction, dp_dx: Vec3, dp_dy: Vec3) -> SurfaceFrame {
    let n = si.ns();
    let zero = SurfaceFrame { n, dn_dx: Vec3::ZERO, dn_dy: Vec3::ZERO };
    match &shape.geometry {
        Geometry::Sphere(s) => {
            // Outward normal (p − c)/R: dn = dp/R; flip with the shading normal's side.
            let outward = (si.p - s.center) / s.radius;
            let sign = if outward.dot(n) < 0.0 { -1.0 } else { 1.0 };
            SurfaceFrame { n, dn_dx: dp_dx * (sign / s.radius), dn_dy: dp_dy * (sign / s.radius) }
        }
        Geometry::Mesh(m) if !m.normals.is_empty() => {
            let Some(tri) = m.indices.get(si.prim as usize) else { return zero };
            let [p0, p1, p2] = tri.map(|i| m.positions[i as usize]);
            let [n0, n1, n2] = tri.map(|i| m.normals[i as usize]);
            let (e1, e2) = (p1 - p0, p2 - p0);
            let (a, b, c) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
            let det = a * c - b * b;
            if !(det.abs() > 1e-20) {
                return zero;
            }
            // Barycentrics of p: p − p0 = b1 e1 + b2 e2 (least squares in the plane).
            let bary = |v: Vec3| {
                let (r1, r2) = (e1.dot(v), e2.dot(v));
                ((c * r1 - b * r2) / det, (a * r2 - b * r1) / det)
            };
            let (b1, b2) = bary(si.p - p0);
            let big_n = n0 * (1.0 - b1 - b2) + n1 * b1 + n2 * b2;
            let l = big_n.length();
            if !(l > 0.0) {
                return zero;
            }
            let nh = big_n / l;
            let sign = if nh.dot(n) < 0.0 { -1.0 } else { 1.0 };
            let dn = |dp: Vec3| {
                let (d1, d2) = bary(dp);
                let d_big = (n1 - n0) * d1 + (n2 - n0) * d2;
                (d_big - nh * nh.dot(d_big)) / l * sign
            };
            SurfaceFrame { n, dn_dx: dn(dp_dx), dn_dy: dn(dp_dy) }
        }
        _ => zero,
    }
}

/// The differential after the specular scattering at `si` that sent the path from direction
/// `d_in` (the differential's, transferred to `si`) to `d_out`. Reflection when `d_out` stays
/// on the incident side of the surface, refraction otherwise (with the relative index of the
/// dielectric, or the one Snell's law gives for the two directions for other transmissive
/// BSDFs; a thin dielectric's transmission keeps the direction and its derivatives).
pub fn scatter(
    rd: &RayDifferential,
    frame: &SurfaceFrame,
    bsdf: &Bsdf,
    si: &SurfaceInteraction,
    d_out: Vec3,
) -> RayDifferential {
    let d_in = rd.d;
    let n = frame.n;
    let reflected = d_in.dot(n) * d_out.dot(n) < 0.0;
    let out = if reflected {
        // About the half vector (the normal for a smooth surface).
        // On the normal's side, so that the normal's derivatives keep their sign.
        let h = (d_out - d_in).normalize_or_zero();
        let h = if h == Vec3::ZERO {
            n
        } else if h.dot(n) < 0.0 {
            -h
        } else {
            h
        };
        rd.reflect(&SurfaceFrame { n: h, ..*frame })
    } else {
        // η_incident / η_transmitted; `si.wi.z > 0`: the path arrives on the normal's side.
        let entering = si.wi.z > 0.0;
        let eta = match bsdf {
            Bsdf::Dielectric(b) => Some(b.eta),
            Bsdf::RoughDielectric(b) => Some(b.eta),
            Bsdf::ThinDielectric(_) | Bsdf::Null(_) => None,
            _ => {
                // Snell: the tangential components scale by the relative index.
                let (ti, to) = ((d_in - n * d_in.dot(n)).length(), (d_out - n * d_out.dot(n)).length());
                (ti > 1e-3).then(|| if entering { ti / to.max(1e-6) } else { to / ti })
            }
        };
        match eta {
            Some(eta) if eta > 0.0 && (eta - 1.0).abs() > 1e-6 => {
                let rel = if entering { 1.0 / eta } else { eta };
                rd.refract(frame, rel).unwrap_or(*rd)
            }
            _ => *rd,
        }
    };
    RayDifferential { d: d_out, ..out }
}
