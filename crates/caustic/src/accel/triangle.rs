//! Per-ray precomputation for the watertight ray–triangle test (Woop, Benthin, Wald 2013) and
//! the test itself on four triangles at a time, stored in BVH order as SoA blocks. Each lane
//! performs exactly the floating-point operations of
//! [`crate::shape::mesh::intersect_triangle_watertight`], so hits and their t are bit-identical;
//! the axis permutation is hoisted out of the test (a const generic, so vertex loads are
//! direct).
//!
//! The paper swaps kx and ky when `d[kz] < 0` to keep the winding; that only negates u, v, w,
//! det and t·det (IEEE negation is exact), so t and the barycentrics are unchanged (but for
//! the sign of a zero barycentric) and the swap is dropped here.

use crate::geometry::Ray;
use glam::Vec4;

/// Four triangles in SoA layout, `v[vertex][axis][lane]`, with the shape and primitive index
/// of each lane (192 bytes: three whole cache lines, so a hit costs no further miss). Unused
/// lanes are NaN, which never hits (every comparison that accepts a hit is false for NaN).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Tri4 {
    pub v: [[[f32; 4]; 3]; 3],
    pub shape: [u32; 4],
    pub prim: [u32; 4],
}

impl Tri4 {
    pub const EMPTY: Tri4 = Tri4 { v: [[[f32::NAN; 4]; 3]; 3], shape: [0; 4], prim: [0; 4] };

    pub fn set_lane(&mut self, lane: usize, p: [glam::Vec3; 3]) {
        for (vertex, q) in p.iter().enumerate() {
            for axis in 0..3 {
                self.v[vertex][axis][lane] = q[axis];
            }
        }
    }
}

/// Ray data shared by every triangle test of one traversal, splatted over four lanes.
#[derive(Clone, Copy, Debug)]
pub struct TriRay {
    o: [Vec4; 3],
    /// Shear constants (paper, section 3): sx = d[kx]/d[kz], sy = d[ky]/d[kz], sz = 1/d[kz].
    sx: Vec4,
    sy: Vec4,
    sz: Vec4,
}

/// A hit in a [`Tri4`]: lane, t and the barycentrics (b1, b2) weighting p1 and p2.
#[derive(Clone, Copy, Debug)]
pub struct LaneHit {
    pub lane: usize,
    pub t: f32,
    pub b1: f32,
    pub b2: f32,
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
    /// `KZ` must be [`dominant_axis`] of the ray (any axis gives correct hits, but only that
    /// one reproduces the reference test exactly).
    #[inline]
    pub fn new<const KZ: usize>(ray: &Ray) -> TriRay {
        let d = ray.d.to_array();
        let sz = 1.0 / d[KZ];
        TriRay {
            o: [Vec4::splat(ray.o.x), Vec4::splat(ray.o.y), Vec4::splat(ray.o.z)],
            sx: Vec4::splat(d[(KZ + 1) % 3] * sz),
            sy: Vec4::splat(d[(KZ + 2) % 3] * sz),
            sz: Vec4::splat(sz),
        }
    }

    /// The watertight test on four triangles at once; returns the closest lane hit with t in
    /// (0, tmax) (the lowest lane on a tie).
    #[inline(always)]
    pub fn intersect4<const KZ: usize>(&self, tri: &Tri4, tmax: f32) -> Option<LaneHit> {
        let kx = (KZ + 1) % 3;
        let ky = (KZ + 2) % 3;
        let rel = |vertex: usize, axis: usize| Vec4::from_array(tri.v[vertex][axis]) - self.o[axis];
        // Vertices relative to the origin, sheared so that the ray is the +z axis.
        let (a_z, b_z, c_z) = (rel(0, KZ), rel(1, KZ), rel(2, KZ));
        let ax = rel(0, kx) - self.sx * a_z;
        let ay = rel(0, ky) - self.sy * a_z;
        let bx = rel(1, kx) - self.sx * b_z;
        let by = rel(1, ky) - self.sy * b_z;
        let cx = rel(2, kx) - self.sx * c_z;
        let cy = rel(2, ky) - self.sy * c_z;
        // Scaled barycentrics: 2D edge functions (paper, eq. 4).
        let mut u = cx * by - cy * bx;
        let mut v = ax * cy - ay * cx;
        let mut w = bx * ay - by * ax;
        let zero = u.cmpeq(Vec4::ZERO) | v.cmpeq(Vec4::ZERO) | w.cmpeq(Vec4::ZERO);
        if zero.any() {
            // On an edge: recompute those lanes in double precision (paper, section 4.1).
            let [ax, ay, bx, by, cx, cy] = [ax, ay, bx, by, cx, cy].map(|x| x.to_array().map(f64::from));
            let (mut ua, mut va, mut wa) = (u.to_array(), v.to_array(), w.to_array());
            for l in 0..4 {
                if ua[l] == 0.0 || va[l] == 0.0 || wa[l] == 0.0 {
                    ua[l] = (cx[l] * by[l] - cy[l] * bx[l]) as f32;
                    va[l] = (ax[l] * cy[l] - ay[l] * cx[l]) as f32;
                    wa[l] = (bx[l] * ay[l] - by[l] * ax[l]) as f32;
                }
            }
            (u, v, w) = (Vec4::from_array(ua), Vec4::from_array(va), Vec4::from_array(wa));
        }
        let negative = u.cmplt(Vec4::ZERO) | v.cmplt(Vec4::ZERO) | w.cmplt(Vec4::ZERO);
        let positive = u.cmpgt(Vec4::ZERO) | v.cmpgt(Vec4::ZERO) | w.cmpgt(Vec4::ZERO);
        let det = u + v + w;
        let inside = !(negative & positive) & det.cmpne(Vec4::ZERO);
        // Most blocks a ray tests hold no triangle it passes through: leave before the
        // division (the lanes that go on compute exactly what they did before).
        if inside.bitmask() == 0 {
            return None;
        }
        let t_scaled = u * (self.sz * a_z) + v * (self.sz * b_z) + w * (self.sz * c_z);
        let inv_det = det.recip();
        let t = t_scaled * inv_det;
        let mut mask = (inside & t.cmpgt(Vec4::ZERO) & t.cmplt(Vec4::splat(tmax))).bitmask();
        if mask == 0 {
            return None;
        }
        let ts = t.to_array();
        let mut lane = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        while mask != 0 {
            let l = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if ts[l] < ts[lane] {
                lane = l;
            }
        }
        let b1 = (v * inv_det).to_array()[lane];
        let b2 = (w * inv_det).to_array()[lane];
        Some(LaneHit { lane, t: ts[lane], b1, b2 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;
    use crate::shape::mesh::intersect_triangle_watertight;
    use glam::Vec3;

    fn test_one(ray: &Ray, p: [Vec3; 3], lane: usize) -> Option<(f32, f32, f32)> {
        let mut tri = Tri4::EMPTY;
        tri.set_lane(lane, p);
        let h = match dominant_axis(ray) {
            0 => TriRay::new::<0>(ray).intersect4::<0>(&tri, ray.tmax),
            1 => TriRay::new::<1>(ray).intersect4::<1>(&tri, ray.tmax),
            _ => TriRay::new::<2>(ray).intersect4::<2>(&tri, ray.tmax),
        }?;
        assert_eq!(h.lane, lane);
        Some((h.t, h.b1, h.b2))
    }

    /// The same answers as the reference test, for all six axis permutations.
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
            let a = intersect_triangle_watertight(&ray, p0, p1, p2);
            let b = test_one(&ray, [p0, p1, p2], i % 4);
            // t bit for bit; barycentrics equal (a zero may differ in sign, see the module doc).
            let t_bits = |h: Option<(f32, f32, f32)>| h.map(|(t, _, _)| t.to_bits());
            assert_eq!(t_bits(a), t_bits(b), "ray {ray:?} triangle {p0} {p1} {p2}");
            assert_eq!(a.map(|h| (h.1, h.2)), b.map(|h| (h.1, h.2)), "ray {ray:?} triangle {p0} {p1} {p2}");
            hits += a.is_some() as u32;
        }
        assert!(hits > 5000, "{hits}");
    }
}
