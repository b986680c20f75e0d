//! Per-ray precomputation for the watertight ray–triangle test (Woop, Benthin, Wald 2013) and
//! the test itself on triangles stored in BVH order. It performs exactly the floating-point
//! operations of [`crate::shape::mesh::intersect_triangle_watertight`], so hits are bit-identical;
//! only the axis permutation is hoisted out (a const generic, so vertex loads are direct).
//!
//! The paper swaps kx and ky when `d[kz] < 0` to keep the winding; that only negates u, v, w,
//! det and t·det (IEEE negation is exact), so t and the barycentrics are unchanged and the
//! swap is dropped here.

use crate::geometry::Ray;

/// A triangle's vertices `[p0, p1, p2]`, each `[x, y, z]`, in BVH order.
pub type TriVerts = [[f32; 3]; 3];

/// Ray data shared by every triangle test of one traversal.
#[derive(Clone, Copy, Debug)]
pub struct TriRay {
    pub o: [f32; 3],
    /// Shear constants (paper, section 3): sx = d[kx]/d[kz], sy = d[ky]/d[kz], sz = 1/d[kz].
    pub sx: f32,
    pub sy: f32,
    pub sz: f32,
}

/// The axis along which the ray direction is largest (the paper's kz, same tie-breaking as
/// the reference implementation).
#[inline]
pub fn dominant_axis(ray: &Ray) -> usize {
    let ad = ray.d.abs();
    if ad.x > ad.y {
        if ad.x > ad.z {
            0
        } else {
            2
        }
    } else if ad.y > ad.z {
        1
    } else {
        2
    }
}

impl TriRay {
    #[inline]
    pub fn new<const KZ: usize>(ray: &Ray) -> TriRay {
        let d = ray.d.to_array();
        let sz = 1.0 / d[KZ];
        TriRay { o: ray.o.to_array(), sx: d[(KZ + 1) % 3] * sz, sy: d[(KZ + 2) % 3] * sz, sz }
    }

    /// Returns (t, b1, b2) for a hit with t in (0, tmax); b1 weights p1, b2 weights p2.
    #[inline(always)]
    pub fn intersect<const KZ: usize>(&self, p: &TriVerts, tmax: f32) -> Option<(f32, f32, f32)> {
        let kx = (KZ + 1) % 3;
        let ky = (KZ + 2) % 3;
        let o = &self.o;
        // Vertices relative to the origin, sheared so that the ray is the +z axis.
        let (a_x, a_y, a_z) = (p[0][kx] - o[kx], p[0][ky] - o[ky], p[0][KZ] - o[KZ]);
        let (b_x, b_y, b_z) = (p[1][kx] - o[kx], p[1][ky] - o[ky], p[1][KZ] - o[KZ]);
        let (c_x, c_y, c_z) = (p[2][kx] - o[kx], p[2][ky] - o[ky], p[2][KZ] - o[KZ]);
        let ax = a_x - self.sx * a_z;
        let ay = a_y - self.sy * a_z;
        let bx = b_x - self.sx * b_z;
        let by = b_y - self.sy * b_z;
        let cx = c_x - self.sx * c_z;
        let cy = c_y - self.sy * c_z;
        // Scaled barycentrics: 2D edge functions (paper, eq. 4).
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            // On an edge: recompute in double precision (paper, section 4.1).
            let (axd, ayd, bxd, byd, cxd, cyd) = (ax as f64, ay as f64, bx as f64, by as f64, cx as f64, cy as f64);
            u = (cxd * byd - cyd * bxd) as f32;
            v = (axd * cyd - ayd * cxd) as f32;
            w = (bxd * ayd - byd * axd) as f32;
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = u * (self.sz * a_z) + v * (self.sz * b_z) + w * (self.sz * c_z);
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if !(t > 0.0 && t < tmax) {
            return None;
        }
        Some((t, v * inv_det, w * inv_det))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;
    use crate::shape::mesh::intersect_triangle_watertight;
    use glam::Vec3;

    fn test_one(ray: &Ray, p: &TriVerts) -> Option<(f32, f32, f32)> {
        match dominant_axis(ray) {
            0 => TriRay::new::<0>(ray).intersect::<0>(p, ray.tmax),
            1 => TriRay::new::<1>(ray).intersect::<1>(p, ray.tmax),
            _ => TriRay::new::<2>(ray).intersect::<2>(p, ray.tmax),
        }
    }

    /// Bitwise the same answers as the reference test, for all six axis permutations.
    #[test]
    fn bit_identical_to_reference() {
        let mut rng = Sampler::new(3, 0, 0, 0);
        let mut v3 = |s: f32| Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, rng.next_1d() - 0.5) * s;
        let mut hits = 0;
        for i in 0..20000 {
            let (p0, p1, p2) = (v3(2.0), v3(2.0), v3(2.0));
            let o = v3(6.0);
            // Aim at the triangle (sometimes exactly at a vertex or edge midpoint).
            let target = match i % 4 {
                0 => p0,
                1 => 0.5 * (p1 + p2),
                _ => (p0 + p1 + p2) / 3.0 + v3(0.5),
            };
            let ray = Ray::with_tmax(o, target - o, if i % 3 == 0 { 0.7 } else { f32::INFINITY });
            let p = [p0.to_array(), p1.to_array(), p2.to_array()];
            let a = intersect_triangle_watertight(&ray, p0, p1, p2);
            let b = test_one(&ray, &p);
            let bits = |h: Option<(f32, f32, f32)>| h.map(|(t, u, v)| (t.to_bits(), u.to_bits(), v.to_bits()));
            assert_eq!(bits(a), bits(b), "ray {ray:?} triangle {p:?}");
            hits += a.is_some() as u32;
        }
        assert!(hits > 5000, "{hits}");
    }
}
