//! Camera-path footprints for per-visible-point initial radii (issue 18).
//!
//! A camera ray carries the ray differential of its pixel ([`RayDifferential`], Igehy 1999):
//! the derivatives of its origin and direction with respect to the film position, one pixel
//! in x and one in y (finite differences of [`crate::camera::Camera::generate_ray`] with the
//! same lens sample, as pbrt-v4's `CameraBase::GenerateRayDifferential`). Through every
//! specular vertex of the eye path the differential is transferred to the hit and reflected
//! or refracted (Igehy eqs. 2–16, [`crate::geometry::differential`]), with the normal's
//! derivatives of the surface hit ([`surface_frame`]: exact for spheres and for meshes with
//! vertex normals, zero for flat faces, disks and cylinders). At the visible point the
//! footprint of one pixel is the parallelogram spanned by dp/dx and dp/dy; its side
//! √|dp/dx × dp/dy| is the *pixel footprint* w(x). A glass ball that focuses the view of the
//! floor makes it small, one that magnifies makes it large.
//!
//! The visible point's initial radius is then r₀(x) = `footprint_scale` · w(x), clamped to
//! [[`MIN_RADIUS_FRACTION`], [`MAX_RADIUS_FRACTION`]] × the scene's bounding-sphere radius
//! (what keeps a grazing or caustic-magnified footprint from taking a radius that no photon
//! reaches, or that covers the room). How the estimators shrink it is in [`super::engine`].
//!
//! Rough surfaces that the eye path follows as specular (roughness below
//! `specular_threshold`) are treated as their smooth counterparts: the differential reflects
//! about the half vector of the sampled directions, which is exact for smooth ones.

use crate::bsdf::Bsdf;
use crate::camera::Camera;
use crate::geometry::differential::{RayDifferential, SurfaceFrame};
use crate::geometry::SurfaceInteraction;
use crate::shape::Geometry;
use crate::shape::Shape;
use glam::{Vec2, Vec3};

/// Smallest initial radius, as a fraction of the scene's bounding-sphere radius.
pub const MIN_RADIUS_FRACTION: f32 = 1e-4;
/// Largest initial radius, as a fraction of the scene's bounding-sphere radius (Mitsuba 0.6's
/// global lookup radius).
pub const MAX_RADIUS_FRACTION: f32 = 0.05;

/// The camera ray through film position `film` (pixels) with its derivatives per pixel.
pub fn camera_differential(camera: &Camera, film: Vec2, lens: Vec2) -> RayDifferential {
    let r = camera.generate_ray(film, lens);
    let rx = camera.generate_ray(film + Vec2::X, lens);
    let ry = camera.generate_ray(film + Vec2::Y, lens);
    RayDifferential { o: r.o, d: r.d, do_dx: rx.o - r.o, do_dy: ry.o - r.o, dd_dx: rx.d - r.d, dd_dy: ry.d - r.d }
}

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

/// The pixel footprint √|dp/dx × dp/dy| of a differential transferred to a surface.
pub fn pixel_footprint(rd: &RayDifferential) -> f32 {
    rd.do_dx.cross(rd.do_dy).length().sqrt()
}

/// r₀(x) = scale · footprint, clamped to the scene-relative bounds (module documentation);
/// a non-finite footprint gives the largest radius.
pub fn initial_radius_from_footprint(footprint: f32, scale: f32, scene_radius: f32) -> f32 {
    let (lo, hi) = (MIN_RADIUS_FRACTION * scene_radius, MAX_RADIUS_FRACTION * scene_radius);
    let r = footprint * scale;
    if r.is_finite() {
        r.clamp(lo, hi)
    } else {
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::differential::sphere_frame;

    /// A ray family through a glass ball: the footprint the differential predicts on a plane
    /// behind the ball equals the finite difference of real refracted rays.
    #[test]
    fn scatter_through_a_ball_matches_traced_rays() {
        let c = Vec3::new(0.0, 0.0, 0.0);
        let r = 0.5f32;
        let eta = 1.5f32;
        let o = Vec3::new(0.05, 0.02, 3.0);
        let d0 = Vec3::new(0.0, 0.0, -1.0);
        let h = 1e-3f32;
        let dd = Vec3::new(1.0, 0.0, 0.0);
        let trace = |x: f32| -> Vec3 {
            let (mut o, mut d) = (o, (d0 + dd * x).normalize());
            for enter in [true, false] {
                let oc = o - c;
                let b = oc.dot(d);
                let disc = b * b - (oc.length_squared() - r * r);
                let t = if enter { -b - disc.sqrt() } else { -b + disc.sqrt() };
                o += d * t;
                let mut n = (o - c) / r;
                let rel = if enter { 1.0 / eta } else { eta };
                if d.dot(n) > 0.0 {
                    n = -n;
                }
                let cosi = -d.dot(n);
                let k = 1.0 - rel * rel * (1.0 - cosi * cosi);
                d = (rel * d + (rel * cosi - k.sqrt()) * n).normalize();
            }
            // To the plane z = −2.
            let t = (-2.0 - o.z) / d.z;
            o + d * t
        };
        let fd = (trace(h) - trace(-h)) / (2.0 * h);
        // The differential, with the same scattering rules as the eye path.
        let mut rd = RayDifferential { dd_dx: dd - d0 * d0.dot(dd), ..RayDifferential::new(o, d0) };
        let bsdf = Bsdf::Dielectric(crate::bsdf::Dielectric::new(
            eta,
            1.0,
            crate::texture::Texture::constant(1.0),
            crate::texture::Texture::constant(1.0),
        ));
        for enter in [true, false] {
            let oc = rd.o - c;
            let b = oc.dot(rd.d);
            let disc = b * b - (oc.length_squared() - r * r);
            let t = if enter { -b - disc.sqrt() } else { -b + disc.sqrt() };
            let p = rd.o + rd.d * t;
            let outward = (p - c) / r;
            rd = rd.transfer(t, outward);
            let frame = sphere_frame(p, c, r, rd.do_dx, rd.do_dy);
            // wi.z > 0 when arriving on the outward side (the dielectric's normal).
            let mut si =
                SurfaceInteraction::analytic(p, t, outward, outward.any_orthonormal_vector(), Vec3::ZERO, Vec2::ZERO);
            si.wi = si.to_local(-rd.d);
            let rel = if enter { 1.0 / eta } else { eta };
            let out = rd.refract(&frame, rel).unwrap();
            rd = scatter(&rd, &frame, &bsdf, &si, out.d);
        }
        let plane_n = Vec3::Z;
        let t = (-2.0 - rd.o.z) / rd.d.z;
        let at = rd.transfer(t, plane_n);
        let err = (at.do_dx - fd).length() / fd.length();
        assert!(err < 2e-2, "differential {:?} vs traced {:?}", at.do_dx, fd);
        // The ball focuses: the plane's footprint is not the unfocused one.
        assert!((fd.length() - 5.0).abs() > 0.5);
    }

    #[test]
    fn radius_bounds_are_scene_relative() {
        assert_eq!(initial_radius_from_footprint(1e-9, 2.0, 2.0), MIN_RADIUS_FRACTION * 2.0);
        assert_eq!(initial_radius_from_footprint(10.0, 2.0, 2.0), MAX_RADIUS_FRACTION * 2.0);
        assert_eq!(initial_radius_from_footprint(f32::NAN, 2.0, 2.0), MAX_RADIUS_FRACTION * 2.0);
        assert!((initial_radius_from_footprint(0.01, 2.0, 2.0) - 0.02).abs() < 1e-7);
    }
}
