//! Analytic cylinder: Mitsuba 3's `cylinder` — the open tube of radius 1 around the z axis
//! between z = 0 and z = 1 (no caps), placed by `to_world · translate(p0) · to_frame(p1 − p0)
//! · scale(radius, radius, |p1 − p0|)`. Normals point outwards (inwards with
//! `flip_normals`); uv = (φ / 2π, z), as Mitsuba's.

use super::PositionSample;
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{Frame, Transform, PI};
use glam::{Mat4, Vec2, Vec3, Vec4};

#[derive(Clone, Debug)]
pub struct Cylinder {
    /// Local (unit) cylinder to world.
    pub to_world: Transform,
    pub flip_normals: bool,
    area: f32,
}

impl Cylinder {
    /// Mitsuba's parameters; `None` when p0 = p1, the radius is not positive or the result is
    /// singular.
    pub fn new(to_world: &Transform, p0: Vec3, p1: Vec3, radius: f32, flip_normals: bool) -> Option<Cylinder> {
        let d = p1 - p0;
        let length = d.length();
        if !(length > 0.0) || !(radius > 0.0) {
            return None;
        }
        let f = Frame::from_normal(d / length);
        let frame = Mat4::from_cols(f.s.extend(0.0), f.t.extend(0.0), f.n.extend(0.0), Vec4::W);
        let local = Mat4::from_translation(p0) * frame * Mat4::from_scale(Vec3::new(radius, radius, length));
        let to_world = Transform::from_matrix(to_world.m * local)?;
        let r = to_world.vector(Vec3::X).length();
        let len = to_world.vector(Vec3::Z).length();
        Some(Cylinder { to_world, flip_normals, area: 2.0 * PI * r * len })
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for z in [0.0, 1.0] {
            for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                b.grow(self.to_world.point(Vec3::new(x, y, z)));
            }
        }
        b
    }

    pub fn surface_area(&self) -> f32 {
        self.area
    }

    /// The nearest hit with t in (0, tmax) on the tube between z = 0 and z = 1: (t, 0, 0) (the
    /// interaction recomputes the local point).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<(f32, f32, f32)> {
        let o = self.to_world.inv.transform_point3(ray.o).as_dvec3();
        let d = self.to_world.inv.transform_vector3(ray.d).as_dvec3();
        let a = d.x * d.x + d.y * d.y;
        if !(a > 0.0) {
            return None;
        }
        let b = 2.0 * (o.x * d.x + o.y * d.y);
        let c = o.x * o.x + o.y * o.y - 1.0;
        let disc = b * b - 4.0 * a * c;
        if !(disc >= 0.0) {
            return None;
        }
        // Numerically stable roots (pbrt's quadratic).
        let sq = disc.sqrt();
        let q = if b < 0.0 { -0.5 * (b - sq) } else { -0.5 * (b + sq) };
        let (mut t0, mut t1) = (q / a, if q != 0.0 { c / q } else { q / a });
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        for t in [t0, t1] {
            let tf = t as f32;
            if !(tf > 0.0 && tf < ray.tmax) {
                continue;
            }
            let z = o.z + t * d.z;
            if (0.0..=1.0).contains(&z) {
                return Some((tf, 0.0, 0.0));
            }
        }
        None
    }

    pub fn interaction(&self, ray: &Ray, t: f32, _u: f32, _v: f32) -> SurfaceInteraction {
        let mut local = self.to_world.inv.transform_point3(ray.at(t));
        let r = (local.x * local.x + local.y * local.y).sqrt();
        if r > 0.0 {
            local.x /= r;
            local.y /= r;
        }
        let p = self.to_world.point(local);
        let dp_du = self.to_world.vector(2.0 * PI * Vec3::new(-local.y, local.x, 0.0));
        let dp_dv = self.to_world.vector(Vec3::Z);
        let mut n = dp_du.cross(dp_dv).normalize_or(self.to_world.normal(Vec3::new(local.x, local.y, 0.0)).normalize());
        if self.flip_normals {
            n = -n;
        }
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        SurfaceInteraction::analytic(p, t, n, dp_du, dp_dv, Vec2::new(phi / (2.0 * PI), local.z.clamp(0.0, 1.0)))
    }

    /// Uniform in area (the local parametrisation is area-uniform up to `to_world`'s scale,
    /// which must be uniform across the tube, as Mitsuba requires).
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let (sin, cos) = (2.0 * PI * u.y).sin_cos();
        let p = self.to_world.point(Vec3::new(cos, sin, u.x));
        let mut n = self.to_world.normal(Vec3::new(cos, sin, 0.0)).normalize();
        if self.flip_normals {
            n = -n;
        }
        PositionSample { p, n, uv: Vec2::new(u.y, u.x), pdf: 1.0 / self.area, prim: 0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hits from outside land on the tube at radius r with the outward normal; rays past the
    /// ends or inside the radius miss; the area is 2π r length.
    #[test]
    fn cylinder_hits_the_tube_between_its_ends() {
        let c = Cylinder::new(&Transform::IDENTITY, Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 0.0, 2.0), 0.5, false)
            .unwrap();
        assert!((c.surface_area() - 2.0 * PI * 0.5 * 3.0).abs() < 1e-4);
        let ray = Ray::new(Vec3::new(3.0, 0.0, 0.5), Vec3::new(-1.0, 0.0, 0.0));
        let (t, u, v) = c.intersect(&ray).unwrap();
        assert!((t - 2.5).abs() < 1e-5);
        let si = c.interaction(&ray, t, u, v);
        assert!((si.p - Vec3::new(0.5, 0.0, 0.5)).length() < 1e-5 && (si.ng - Vec3::X).length() < 1e-5);
        assert!((si.uv.y - 0.5).abs() < 1e-5, "v = (z - z0) / length: {:?}", si.uv);
        // From inside, the far wall; past the ends, nothing.
        let inside = Ray::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0));
        let (t, _, _) = c.intersect(&inside).unwrap();
        assert!((t - 0.5).abs() < 1e-5);
        assert!(c.intersect(&Ray::new(Vec3::new(3.0, 0.0, 2.5), Vec3::new(-1.0, 0.0, 0.0))).is_none());
        assert!(c.intersect(&Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z)).is_none(), "along the axis: no wall");
        // Samples lie on the tube with outward normals.
        for i in 0..16 {
            let s = c.sample_position(Vec2::new(i as f32 / 16.0, (i * 7 % 16) as f32 / 16.0));
            let radial = Vec3::new(s.p.x, s.p.y, 0.0);
            assert!((radial.length() - 0.5).abs() < 1e-4 && (-1.0..=2.0).contains(&s.p.z));
            assert!((s.n - radial.normalize()).length() < 1e-4);
        }
    }
}
