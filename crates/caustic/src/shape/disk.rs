//! Analytic disk: Mitsuba's unit disk in the xy-plane facing +z, under an affine `to_world`.

use super::PositionSample;
use crate::geometry::{Aabb, Ray, SurfaceInteraction};
use crate::math::{warp, Transform, PI};
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct Disk {
    pub to_world: Transform,
    pub flip_normals: bool,
    normal: Vec3,
    area: f32,
}

impl Disk {
    pub fn new(to_world: Transform, flip_normals: bool) -> Disk {
        let dx = to_world.vector(Vec3::X);
        let dy = to_world.vector(Vec3::Y);
        let area = PI * dx.cross(dy).length();
        let mut normal = to_world.normal(Vec3::Z).normalize();
        if flip_normals {
            normal = -normal;
        }
        Disk { to_world, flip_normals, normal, area }
    }

    /// The unit normal on the emitting side (after `flip_normals`).
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            b.grow(self.to_world.point(Vec3::new(x, y, 0.0)));
        }
        b
    }

    pub fn surface_area(&self) -> f32 {
        self.area
    }

    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<(f32, f32, f32)> {
        let o = self.to_world.inverse().point(ray.o);
        let d = self.to_world.inv.transform_vector3(ray.d);
        if d.z == 0.0 {
            return None;
        }
        let t = -o.z / d.z;
        if !(t > 0.0 && t < ray.tmax) {
            return None;
        }
        let x = o.x + t * d.x;
        let y = o.y + t * d.y;
        if x * x + y * y <= 1.0 {
            Some((t, x, y))
        } else {
            None
        }
    }

    pub fn interaction(&self, _ray: &Ray, t: f32, x: f32, y: f32) -> SurfaceInteraction {
        let p = self.to_world.point(Vec3::new(x, y, 0.0));
        let r = (x * x + y * y).sqrt();
        let mut phi = y.atan2(x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        // Mitsuba 3's disk: u = r, v = φ/2π.
        let radial = Vec3::new(x, y, 0.0).normalize_or(Vec3::X);
        let dp_du = self.to_world.vector(radial);
        let dp_dv = self.to_world.vector(Vec3::new(-radial.y, radial.x, 0.0) * (2.0 * PI * r));
        SurfaceInteraction::analytic(p, t, self.normal, dp_du, dp_dv, Vec2::new(r, phi / (2.0 * PI)))
    }

    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let d = warp::square_to_uniform_disk_concentric(u);
        let p = self.to_world.point(Vec3::new(d.x, d.y, 0.0));
        let mut phi = d.y.atan2(d.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        PositionSample { p, n: self.normal, uv: Vec2::new(d.length(), phi / (2.0 * PI)), pdf: 1.0 / self.area, prim: 0 }
    }
}
