//! Ray differentials (Igehy 1999, "Tracing ray differentials"), the footprint machinery of
//! issue 18: camera rays carry them to size the visible points' initial radii (pbrt-v4 does
//! the same for texture filtering), and photons carry them as photon differentials (Schjøth,
//! Frisvad, Erleben & Sporring 2007, "Photon differentials"), whose footprint at storage is the
//! ellipse spanned by the two position derivatives.
//!
//! A [`RayDifferential`] is a ray `o + t d` with the derivatives of its origin and (unit)
//! direction with respect to two parameters x and y: the image-plane offsets of a camera ray,
//! or the two emission parameters of a photon (position on the light, direction in its cone).
//! Through a specular chain the derivatives follow Igehy's transfer, reflection and refraction
//! equations (his §3, eqs. 2–16), which need the derivative of the surface normal along the
//! footprint (`dn_dx`, `dn_dy`: for a sphere of radius R with outward normal, dp/dx / R; for
//! a mesh, from its vertex normals). The tests check each operation against finite differences
//! of traced rays and the analytic focal lengths of a spherical mirror and a thick lens.
//!
//! The rules for non-specular scattering (where a derivative stops describing anything: a
//! diffuse bounce spreads a photon over the hemisphere) belong to the estimators that use the
//! footprints, and are documented there.

use glam::Vec3;

/// A ray with the derivatives of its origin and unit direction with respect to two parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayDifferential {
    pub o: Vec3,
    pub d: Vec3,
    pub do_dx: Vec3,
    pub do_dy: Vec3,
    pub dd_dx: Vec3,
    pub dd_dy: Vec3,
}

/// The surface a differential meets: the point's normal and the normal's derivatives along the
/// two parameters' footprint (any orientation of `n`: the operations below orient it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceFrame {
    pub n: Vec3,
    pub dn_dx: Vec3,
    pub dn_dy: Vec3,
}

impl RayDifferential {
    /// A ray without spread (derivatives zero).
    pub fn new(o: Vec3, d: Vec3) -> RayDifferential {
        RayDifferential { o, d, do_dx: Vec3::ZERO, do_dy: Vec3::ZERO, dd_dx: Vec3::ZERO, dd_dy: Vec3::ZERO }
    }

    /// The footprint's position derivatives at distance `t` along the ray, on the plane through
    /// `o + t d` with normal `n` (Igehy eqs. 2–5: the hit distance itself varies with x and y,
    /// dt/dx = −(dp/dx + t dd/dx)·n / (d·n)). The result starts at the hit point; `d` and the
    /// direction derivatives are unchanged. Grazing planes (d·n = 0) keep the unprojected
    /// derivative.
    pub fn transfer(&self, t: f32, n: Vec3) -> RayDifferential {
        let dn = self.d.dot(n);
        let project = |dp: Vec3, dd: Vec3| {
            let v = dp + dd * t;
            if dn.abs() > 1e-12 {
                v - self.d * (v.dot(n) / dn)
            } else {
                v
            }
        };
        RayDifferential {
            o: self.o + self.d * t,
            d: self.d,
            do_dx: project(self.do_dx, self.dd_dx),
            do_dy: project(self.do_dy, self.dd_dy),
            dd_dx: self.dd_dx,
            dd_dy: self.dd_dy,
        }
    }

    /// The derivatives of the reflected ray at a hit the differential was transferred to
    /// (Igehy eqs. 10–11): r = d − 2(d·n)n, dr/dx = dd/dx − 2[(d·n) dn/dx + (dd/dx·n + d·dn/dx) n].
    pub fn reflect(&self, s: &SurfaceFrame) -> RayDifferential {
        let (n, d) = (s.n, self.d);
        let dn = d.dot(n);
        let dr = |dd: Vec3, dndx: Vec3| dd - 2.0 * (dn * dndx + (dd.dot(n) + d.dot(dndx)) * n);
        RayDifferential {
            o: self.o,
            d: d - 2.0 * dn * n,
            do_dx: self.do_dx,
            do_dy: self.do_dy,
            dd_dx: dr(self.dd_dx, s.dn_dx),
            dd_dy: dr(self.dd_dy, s.dn_dy),
        }
    }

    /// The derivatives of the refracted ray at a hit the differential was transferred to, for
    /// the relative index `eta` = η_incident / η_transmitted (Igehy eqs. 12–16, with the
    /// normal turned towards the incident side): t = η d − μ n, μ = η (d·n) − (t·n),
    /// t·n = −√(1 − η² (1 − (d·n)²)), dt/dx = η dd/dx − (μ dn/dx + dμ/dx n),
    /// dμ/dx = (η − η² (d·n)/(t·n)) d(d·n)/dx. `None` at total internal reflection.
    pub fn refract(&self, s: &SurfaceFrame, eta: f32) -> Option<RayDifferential> {
        let d = self.d;
        // Orient the normal (and its derivatives) against the ray.
        let sign = if d.dot(s.n) > 0.0 { -1.0 } else { 1.0 };
        let (n, dn_dx, dn_dy) = (s.n * sign, s.dn_dx * sign, s.dn_dy * sign);
        let dn = d.dot(n);
        let k = 1.0 - eta * eta * (1.0 - dn * dn);
        if !(k > 0.0) {
            return None;
        }
        let tn = -k.sqrt();
        let mu = eta * dn - tn;
        let t = eta * d - mu * n;
        let dt = |dd: Vec3, dndx: Vec3| {
            let ddn = dd.dot(n) + d.dot(dndx);
            let dmu = (eta - eta * eta * dn / tn) * ddn;
            eta * dd - (mu * dndx + dmu * n)
        };
        Some(RayDifferential {
            o: self.o,
            d: t,
            do_dx: self.do_dx,
            do_dy: self.do_dy,
            dd_dx: dt(self.dd_dx, dn_dx),
            dd_dy: dt(self.dd_dy, dn_dy),
        })
    }

    /// The footprint's position derivatives after travelling a further `t` (no surface: the
    /// plane perpendicular to the ray), e.g. to find where a focused beam converges.
    pub fn position_derivatives_at(&self, t: f32) -> (Vec3, Vec3) {
        let project = |v: Vec3| v - self.d * v.dot(self.d);
        (project(self.do_dx + self.dd_dx * t), project(self.do_dy + self.dd_dy * t))
    }
}

/// The normal's derivatives on a sphere of radius `r` (outward normal (p − c)/r) along the
/// footprint's position derivatives: dn/dx = dp/dx / r.
pub fn sphere_frame(p: Vec3, center: Vec3, r: f32, do_dx: Vec3, do_dy: Vec3) -> SurfaceFrame {
    SurfaceFrame { n: (p - center) / r, dn_dx: do_dx / r, dn_dy: do_dy / r }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance along the unit ray (o, d) to the sphere (c, r): the nearer positive root.
    fn hit_sphere(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
        let oc = o - c;
        let b = oc.dot(d);
        let disc = b * b - (oc.length_squared() - r * r);
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        [-b - s, -b + s].into_iter().find(|&t| t > 1e-4)
    }

    fn reflect(d: Vec3, n: Vec3) -> Vec3 {
        d - 2.0 * d.dot(n) * n
    }

    fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
        let n = if d.dot(n) > 0.0 { -n } else { n };
        let dn = d.dot(n);
        let k = 1.0 - eta * eta * (1.0 - dn * dn);
        (k > 0.0).then(|| eta * d - (eta * dn + k.sqrt()) * n)
    }

    /// A family of rays parametrised by x (origin and direction linear in x), traced to a
    /// sphere and scattered: the finite difference of the scattered rays' hit point and
    /// direction must equal the differential's derivatives.
    #[test]
    fn reflection_and_refraction_match_finite_differences() {
        let c = Vec3::new(0.1, -0.2, 0.0);
        let r = 1.3f32;
        let o0 = Vec3::new(0.3, 0.4, 5.0);
        let d0 = (Vec3::new(0.2, -0.1, 0.0) - o0).normalize();
        let do_dx = Vec3::new(0.7, 0.2, -0.1);
        let dd_dx_raw = Vec3::new(0.05, -0.3, 0.02);
        // The derivative of the normalised direction.
        let dd_dx = dd_dx_raw - d0 * d0.dot(dd_dx_raw);
        let ray_at = |x: f32| (o0 + do_dx * x, (d0 + dd_dx_raw * x).normalize());
        for (mode, eta) in [("reflect", 1.0f32), ("refract", 1.0 / 1.5), ("refract", 1.33)] {
            let scatter = |x: f32| {
                let (o, d) = ray_at(x);
                let t = hit_sphere(o, d, c, r).unwrap();
                let p = o + d * t;
                let n = (p - c) / r;
                let w = if mode == "reflect" { reflect(d, n) } else { refract(d, n, eta).unwrap() };
                (p, w)
            };
            let h = 1e-3;
            let (p_plus, w_plus) = scatter(h);
            let (p_minus, w_minus) = scatter(-h);
            let fd_p = (p_plus - p_minus) / (2.0 * h);
            let fd_w = (w_plus - w_minus) / (2.0 * h);

            let mut rd = RayDifferential::new(o0, d0);
            rd.do_dx = do_dx;
            rd.dd_dx = dd_dx;
            let t = hit_sphere(o0, d0, c, r).unwrap();
            let p = o0 + d0 * t;
            let at = rd.transfer(t, (p - c) / r);
            let frame = sphere_frame(at.o, c, r, at.do_dx, at.do_dy);
            let out = if mode == "reflect" { at.reflect(&frame) } else { at.refract(&frame, eta).unwrap() };
            assert!(
                (out.do_dx - fd_p).length() < 2e-3 * fd_p.length().max(1.0),
                "{mode} {eta}: dp {:?} vs {fd_p:?}",
                out.do_dx
            );
            assert!(
                (out.dd_dx - fd_w).length() < 2e-3 * fd_w.length().max(1.0),
                "{mode} {eta}: dd {:?} vs {fd_w:?}",
                out.dd_dx
            );
            // A wrong sign of the curvature term is far outside the tolerance.
            let flat = SurfaceFrame { n: frame.n, dn_dx: Vec3::ZERO, dn_dy: Vec3::ZERO };
            let wrong = if mode == "reflect" { at.reflect(&flat) } else { at.refract(&flat, eta).unwrap() };
            assert!((wrong.dd_dx - fd_w).length() > 0.05, "{mode}: the test cannot see the curvature");
        }
    }

    /// A parallel beam along the axis of a concave spherical mirror of radius R converges at
    /// the focal length R/2 (paraxial).
    #[test]
    fn spherical_mirror_focuses_a_parallel_beam_at_half_its_radius() {
        let r = 2.0f32;
        let center = Vec3::new(0.0, 0.0, r); // concave side towards +z, vertex at the origin
        let mut rd = RayDifferential::new(Vec3::new(0.0, 0.0, 10.0), -Vec3::Z);
        rd.do_dx = Vec3::X;
        rd.do_dy = Vec3::Y;
        let at = rd.transfer(10.0, Vec3::Z);
        let out = at.reflect(&sphere_frame(at.o, center, r, at.do_dx, at.do_dy));
        assert!((out.d - Vec3::Z).length() < 1e-6);
        let (dx, dy) = out.position_derivatives_at(r / 2.0);
        assert!(dx.length() < 1e-6 && dy.length() < 1e-6, "{dx:?} {dy:?}");
        // Before and after the focus the footprint is not zero, and flips.
        let (before, _) = out.position_derivatives_at(0.4 * r);
        let (after, _) = out.position_derivatives_at(0.6 * r);
        assert!(before.x > 0.1 && after.x < -0.1);
    }

    /// A thick biconvex glass lens (radii R and −R, thickness d, index n) focuses a parallel
    /// beam at its back focal length f (1 − (n − 1) d / (n R)), 1/f = (n − 1)(2/R − (n − 1) d / (n R²)).
    #[test]
    fn thick_lens_focuses_at_its_back_focal_length() {
        let (r, thickness, n_glass) = (1.0f32, 0.3f32, 1.5f32);
        let inv_f = (n_glass - 1.0) * (2.0 / r - (n_glass - 1.0) * thickness / (n_glass * r * r));
        let f = 1.0 / inv_f;
        let bfl = f * (1.0 - (n_glass - 1.0) * thickness / (n_glass * r));
        // The ray travels along −z; front vertex at z = +d/2 (sphere centred below it), back
        // vertex at z = −d/2 (sphere centred above it).
        let front = Vec3::new(0.0, 0.0, thickness / 2.0 - r);
        let back = Vec3::new(0.0, 0.0, -thickness / 2.0 + r);
        let mut rd = RayDifferential::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
        rd.do_dx = Vec3::X;
        rd.do_dy = Vec3::Y;
        let at = rd.transfer(5.0 - thickness / 2.0, Vec3::Z);
        let inside = at.refract(&sphere_frame(at.o, front, r, at.do_dx, at.do_dy), 1.0 / n_glass).unwrap();
        let at = inside.transfer(thickness, Vec3::Z);
        let out = at.refract(&sphere_frame(at.o, back, r, at.do_dx, at.do_dy), n_glass).unwrap();
        let (dx, dy) = out.position_derivatives_at(bfl);
        assert!(dx.length() < 1e-5 && dy.length() < 1e-5, "at the back focal length {bfl}: {dx:?} {dy:?}");
        // Without the curvature of the second surface the focus moves (the test sees it).
        let flat = SurfaceFrame { n: -Vec3::Z, dn_dx: Vec3::ZERO, dn_dy: Vec3::ZERO };
        let (wrong, _) = at.refract(&flat, n_glass).unwrap().position_derivatives_at(bfl);
        assert!(wrong.length() > 0.1);
    }

    #[test]
    fn transfer_projects_onto_the_hit_plane_and_total_internal_reflection_is_none() {
        // An oblique plane: the transferred footprint lies in it.
        let n = Vec3::new(0.0, 1.0, 1.0).normalize();
        let mut rd = RayDifferential::new(Vec3::new(0.0, 2.0, 0.0), -Vec3::Y);
        rd.do_dx = Vec3::Z;
        rd.dd_dx = Vec3::X * 0.1;
        let at = rd.transfer(2.0, n);
        assert!(at.do_dx.dot(n).abs() < 1e-6, "{:?}", at.do_dx);
        assert!((at.do_dx.x - 0.2).abs() < 1e-6);
        // Glass to air beyond the critical angle.
        let d = Vec3::new(0.9, -(1.0f32 - 0.81).sqrt(), 0.0);
        let frame = SurfaceFrame { n: Vec3::Y, dn_dx: Vec3::ZERO, dn_dy: Vec3::ZERO };
        assert!(RayDifferential::new(Vec3::ZERO, d).refract(&frame, 1.5).is_none());
    }
}
