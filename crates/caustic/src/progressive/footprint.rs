//! Camera-path footprints for per-visible-point initial radii (issue 18).
//!
//! A camera ray carries the ray differential of its pixel ([`RayDifferential`], Igehy 1999):
//! the derivatives of its origin and direction with respect to the film position, one pixel
//! in x and one in y (finite differences of [`crate::camera::Camera::generate_ray`] with the
//! same lens sample, as pbrt-v4's `CameraBase::GenerateRayDifferential`). Through every
//! specular vertex of the eye path the differential is transferred to the hit and reflected
//! or refracted (Igehy eqs. 2–16, [`crate::geometry::differential`]), with the normal's
//! derivatives of the surface hit ([`surface_frame`], in `transport::differential`: exact for spheres and for meshes with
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

use crate::camera::Camera;
use crate::geometry::differential::{RayDifferential, SurfaceFrame};
use crate::geometry::SurfaceInteraction;
use crate::scene::Scene;
use glam::{Vec2, Vec3};

/// The differential's transport through a specular vertex, shared with photon differentials
/// (`photon::differential`), lives in the transport layer.
pub use crate::transport::differential::{scatter, surface_frame};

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

/// The pixel footprint √|dp/dx × dp/dy| of a differential transferred to a surface.
pub fn pixel_footprint(rd: &RayDifferential) -> f32 {
    rd.do_dx.cross(rd.do_dy).length().sqrt()
}

/// A camera ray's differential carried along the delta chain of an eye path, for a walk's
/// vertex callback (the bidirectional family's footprint radii, `integrator::vcm`; the
/// progressive engine's `trace_eye` does the same inline): [`EyeDifferential::at_vertex`]
/// first scatters it at the previous specular vertex by the direction the walk chose there,
/// then transfers it to the hit; [`EyeDifferential::leave_specular`] remembers a specular
/// vertex's frame for that scattering.
#[derive(Clone, Copy, Debug)]
pub struct EyeDifferential {
    rd: RayDifferential,
    pending: Option<(SurfaceFrame, SurfaceInteraction)>,
}

impl EyeDifferential {
    /// The differential of the camera ray through `film` with lens sample `lens`.
    pub fn new(camera: &Camera, film: Vec2, lens: Vec2) -> EyeDifferential {
        EyeDifferential { rd: camera_differential(camera, film, lens), pending: None }
    }

    /// Brings the differential to `si`, reached along `dir`, and returns the pixel footprint
    /// there (0 when it is not finite).
    pub fn at_vertex(&mut self, scene: &Scene, si: &SurfaceInteraction, dir: Vec3) -> f32 {
        if let Some((frame, prev)) = self.pending.take() {
            let prev_bsdf = &scene.bsdfs[scene.shapes[prev.shape as usize].bsdf as usize];
            self.rd = scatter(&self.rd, &frame, prev_bsdf, &prev, dir);
        }
        self.transfer_to(si)
    }

    /// The transfer to `si` along the differential's own ray, and the footprint there.
    fn transfer_to(&mut self, si: &SurfaceInteraction) -> f32 {
        let t = (si.p - self.rd.o).dot(self.rd.d);
        self.rd = self.rd.transfer(t, si.ng);
        self.rd.o = si.p;
        let w = pixel_footprint(&self.rd);
        if w.is_finite() {
            w
        } else {
            0.0
        }
    }

    /// The path leaves `si` by a specular scattering (its direction comes with the next
    /// [`EyeDifferential::at_vertex`]).
    pub fn leave_specular(&mut self, scene: &Scene, si: &SurfaceInteraction) {
        let shape = &scene.shapes[si.shape as usize];
        self.pending = Some((surface_frame(shape, si, self.rd.do_dx, self.rd.do_dy), *si));
    }
}

/// The pixel footprint at `si` of the camera ray through `film` (lens sample `lens`) that
/// reaches it directly: what [`EyeDifferential::at_vertex`] gives at a camera path's first
/// vertex, for a light subpath's vertex connected to the camera.
pub fn direct_footprint(camera: &Camera, film: Vec2, lens: Vec2, si: &SurfaceInteraction) -> f32 {
    EyeDifferential::new(camera, film, lens).transfer_to(si)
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
    use crate::bsdf::Bsdf;
    use crate::geometry::differential::sphere_frame;
    use crate::geometry::SurfaceInteraction;
    use glam::Vec3;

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
