//! Analytic sphere.

use super::{DirectionSample, PositionSample};
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{warp, Frame, PI};
use glam::{Mat3, Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    pub flip_normals: bool,
    /// The rotation (orthonormal, possibly a mirror) of the sphere's `to_world`, which turns
    /// its (u, v) parameterisation and tangent with it, as in Mitsuba 3 (which computes them
    /// in object space). None: the identity.
    pub rotation: Option<Mat3>,
}

impl Sphere {
    /// A sphere with the identity rotation.
    pub fn new(center: Vec3, radius: f32, flip_normals: bool) -> Sphere {
        Sphere { center, radius, flip_normals, rotation: None }
    }

    /// dp/du and dp/dv (world space, Mitsuba 3's magnitudes: 2π·radius and π·radius factors)
    /// of the point with outward unit normal `n` (world space).
    #[inline]
    fn tangents(&self, n: Vec3) -> (Vec3, Vec3) {
        match &self.rotation {
            None => {
                let (du, dv) = sphere_tangents(n);
                (du * self.radius, dv * self.radius)
            }
            Some(r) => {
                let (du, dv) = sphere_tangents(r.transpose() * n);
                (*r * du * self.radius, *r * dv * self.radius)
            }
        }
    }

    /// (u, v) of the point with outward unit normal `n` (world space).
    #[inline]
    fn uv(&self, n: Vec3) -> Vec2 {
        match &self.rotation {
            None => sphere_uv(n),
            Some(r) => sphere_uv(r.transpose() * n),
        }
    }

    /// [`Sphere::uv`] where `with_uv`, else zero: the atan2 and acos are a large part of a
    /// hit's cost, and most hits (media boundaries, untextured glass) never read it.
    #[inline]
    fn uv_if(&self, n: Vec3, with_uv: bool) -> Vec2 {
        if with_uv {
            self.uv(n)
        } else {
            Vec2::ZERO
        }
    }

    pub fn bounds(&self) -> Aabb {
        Aabb { min: self.center - Vec3::splat(self.radius), max: self.center + Vec3::splat(self.radius) }
    }

    pub fn surface_area(&self) -> f32 {
        4.0 * PI * self.radius * self.radius
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<(f32, f32, f32)> {
        // Numerically robust quadratic (pbrt-v4 style: discriminant via the distance vector).
        let f = ray.o - self.center;
        let a = ray.d.length_squared();
        let b_half = f.dot(ray.d);
        let c = f.length_squared() - self.radius * self.radius;
        let l = f - (b_half / a) * ray.d;
        let disc = a * (self.radius * self.radius - l.length_squared());
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let q = if b_half < 0.0 { -b_half + root } else { -b_half - root };
        let mut t0 = q / a;
        let mut t1 = if q != 0.0 { c / q } else { t0 };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let eps = 1e-5 * self.radius.max(1e-3);
        let t = if t0 > eps && t0 < ray.tmax {
            t0
        } else if t1 > eps && t1 < ray.tmax {
            t1
        } else {
            return None;
        };
        Some((t, 0.0, 0.0))
    }

    /// The hit at `t`; its `uv` is zero unless `with_uv` (the tangents and the shading frame,
    /// which do not need it, are always computed).
    pub fn interaction(&self, ray: &Ray, t: f32, _u: f32, _v: f32, with_uv: bool) -> SurfaceInteraction {
        let hit = ray.at(t);
        let mut n = (hit - self.center).normalize();
        // Re-project onto the surface for accuracy.
        let p = self.center + n * self.radius;
        let (dp_du, dp_dv) = self.tangents(n);
        let uv = self.uv_if(n, with_uv);
        if self.flip_normals {
            n = -n;
        }
        SurfaceInteraction::analytic(p, t, n, dp_du, dp_dv, uv)
    }

    /// Uniform point on the sphere; `uv` zero unless `with_uv`.
    pub fn sample_position(&self, u: Vec2, with_uv: bool) -> PositionSample {
        let d = warp::square_to_uniform_sphere(u);
        let p = self.center + d * self.radius;
        let n = if self.flip_normals { -d } else { d };
        PositionSample { p, n, uv: self.uv_if(d, with_uv), pdf: 1.0 / self.surface_area(), prim: 0 }
    }

    /// Cone of directions the sphere subtends from `ref_p`: (distance to the centre, sin²θmax,
    /// 1 − cos θmax), or `None` from inside or on it. 1 − cos θmax is computed as
    /// sin²θmax / (1 + cos θmax): the direct difference loses all but a few bits in f32 for a
    /// small or distant sphere (θmax = 1° leaves 1 − cos θmax ≈ 1.5·10⁻⁴).
    #[inline]
    fn cone(&self, ref_p: Vec3) -> Option<(f32, f32, f32)> {
        let dc2 = (self.center - ref_p).length_squared();
        let r2 = self.radius * self.radius;
        if !(dc2 > r2 * 1.0001) || !dc2.is_finite() {
            return None;
        }
        let sin2_max = r2 / dc2;
        let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
        let one_minus_cos_max = sin2_max / (1.0 + cos_max);
        if !(one_minus_cos_max > 0.0) {
            return None;
        }
        Some((dc2.sqrt(), sin2_max, one_minus_cos_max))
    }

    /// Samples the cone of directions subtended by the sphere uniformly; `None` from inside.
    /// The point on the sphere comes from the angle it makes at the centre (pbrt-v4's
    /// `Sphere::Sample`, after Shirley & Wang), not from a ray–sphere intersection, whose
    /// discriminant cancels at the silhouette. `uv` is zero unless `with_uv`.
    pub fn sample_direction(&self, ref_p: Vec3, u: Vec2, with_uv: bool) -> Option<DirectionSample> {
        let (dc, sin2_max, one_minus_cos_max) = self.cone(ref_p)?;
        // 1 − cos θ uniform in [0, 1 − cos θmax]; sin²θ = (1 − cos θ)(1 + cos θ) without cancellation.
        let one_minus_cos = u.x * one_minus_cos_max;
        let cos_theta = 1.0 - one_minus_cos;
        let sin2_theta = one_minus_cos * (2.0 - one_minus_cos);
        // Angle α at the centre between the direction to ref_p and the sampled point.
        let cos_alpha = sin2_theta / sin2_max.sqrt() + cos_theta * (1.0 - sin2_theta / sin2_max).max(0.0).sqrt();
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        let (sin_phi, cos_phi) = warp::sin_cos_turns(u.y);
        let to_ref = (ref_p - self.center) / dc;
        let frame = Frame::from_normal(to_ref);
        let outward = frame.to_world(Vec3::new(sin_alpha * cos_phi, sin_alpha * sin_phi, cos_alpha)).normalize();
        let p = self.center + outward * self.radius;
        let to = p - ref_p;
        let dist = to.length();
        if !(dist > 0.0) {
            return None;
        }
        let d = to / dist;
        let n = if self.flip_normals { -outward } else { outward };
        let pdf = 1.0 / (2.0 * PI * one_minus_cos_max);
        Some(DirectionSample { p, n, uv: self.uv_if(outward, with_uv), d, dist, pdf, prim: 0 })
    }

    /// Cone pdf when `ref_p` is outside (matches [`Sphere::sample_direction`]).
    pub fn pdf_direction(&self, ref_p: Vec3) -> Option<f32> {
        let (_, _, one_minus_cos_max) = self.cone(ref_p)?;
        Some(1.0 / (2.0 * PI * one_minus_cos_max))
    }
}

/// Mitsuba's sphere parameterisation: u = φ/2π, v = θ/π (Mitsuba's `sphere.cpp`), of the
/// unit sphere's point `n`.
fn sphere_uv(n: Vec3) -> Vec2 {
    let mut phi = n.y.atan2(n.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let theta = n.z.clamp(-1.0, 1.0).acos();
    Vec2::new(phi / (2.0 * PI), theta / PI)
}

/// dp/du and dp/dv of the unit sphere at `n` (Mitsuba's `sphere.cpp`: dp/du = 2π(−y, x, 0),
/// dp/dv = π(z cos φ, z sin φ, −r_xy), (π, 0, 0) at the poles; dp/du falls back to 2π·x̂
/// there, where Mitsuba's is zero, so that the shading frame keeps a tangent).
fn sphere_tangents(n: Vec3) -> (Vec3, Vec3) {
    let rd = (n.x * n.x + n.y * n.y).sqrt();
    let dp_du = Vec3::new(-n.y, n.x, 0.0) * (2.0 * PI);
    let dp_du = if dp_du.length_squared() > 0.0 { dp_du } else { Vec3::X * (2.0 * PI) };
    let dp_dv = if rd > 0.0 { Vec3::new(n.z * n.x / rd, n.z * n.y / rd, -rd) * PI } else { Vec3::X * PI };
    (dp_du, dp_dv)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn hits_from_outside_and_inside() {
        let s = Sphere { center: Vec3::new(0.0, 0.0, 5.0), radius: 1.0, flip_normals: false, rotation: None };
        let (t, _, _) = s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z)).unwrap();
        assert!((t - 4.0).abs() < 1e-5);
        let (t, _, _) = s.intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::Z)).unwrap();
        assert!((t - 1.0).abs() < 1e-5);
        assert!(s.intersect(&Ray::new(Vec3::ZERO, -Vec3::Z)).is_none());
    }
    #[test]
    fn cone_sample_lies_on_sphere() {
        let s = Sphere { center: Vec3::new(1.0, 2.0, 5.0), radius: 0.7, flip_normals: false, rotation: None };
        let mut rng = crate::math::Sampler::new(1, 0, 0, 0);
        for _ in 0..1000 {
            let ds = s.sample_direction(Vec3::ZERO, rng.next_2d(), true).unwrap();
            assert!(((ds.p - s.center).length() - 0.7).abs() < 1e-4);
            assert!(ds.n.dot(-ds.d) >= -1e-4, "sampled point must be on the visible side");
        }
    }
}
