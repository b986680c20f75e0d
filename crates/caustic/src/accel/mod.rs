//! Ray-scene acceleration: a binned-SAH BVH over every primitive of every shape.
//!
//! Triangles are copied into the BVH in traversal order and tested with the watertight test;
//! spheres and disks go through [`Shape::intersect_primitive`]. Hits are the same as a
//! brute-force loop over [`Shape::intersect_primitive`] (bit-identical t, equal (u, v)), up to
//! the choice among exactly tied primitives.

mod build;
mod bvh;
mod memory;
mod triangle;

use crate::geometry::{Aabb, Ray};
use crate::shape::Shape;
use bvh::Bvh;

/// The closest hit found by the accelerator (full interaction is built afterwards).
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub shape: u32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
}

#[derive(Clone, Debug, Default)]
pub struct Accel {
    bvh: Bvh,
    bounds: Aabb,
}

impl Accel {
    /// Builds the BVH (in parallel on the rayon pool for large scenes).
    pub fn build(shapes: &[Shape]) -> Accel {
        let bounds = shapes.iter().fold(Aabb::EMPTY, |b, s| b.union(&s.bounds()));
        Accel { bvh: Bvh::build(shapes), bounds }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Number of BVH nodes (for statistics).
    pub fn node_count(&self) -> usize {
        self.bvh.node_count()
    }

    /// Closest hit with t in (0, ray.tmax). `shapes` must be the slice the BVH was built on.
    #[inline]
    pub fn intersect(&self, shapes: &[Shape], ray: &Ray) -> Option<Hit> {
        let h = self.bvh.intersect(shapes, ray)?;
        Some(Hit { t: h.t, shape: h.prim.shape, prim: h.prim.prim, u: h.u, v: h.v })
    }

    /// Whether anything is hit with t in (0, ray.tmax); stops at the first hit found.
    #[inline]
    pub fn occluded(&self, shapes: &[Shape], ray: &Ray) -> bool {
        self.bvh.occluded(shapes, ray)
    }
}
