//! Ray-scene acceleration: a BVH over every primitive of every shape.
//!
//! * `build`: binned SAH (32 bins, leaves of up to 8 primitives costed in blocks of four),
//!   parallel binning and recursion on the rayon pool, into a binary tree; trees small enough
//!   to stay in cache (≤ 4096 primitives) use a cheaper traversal step and value split sides
//!   fractionally, which gives each wall of a room its own leaf;
//! * `bvh`: the traversal layout, a 4-wide BVH with SoA child boxes (one SSE test per node),
//!   depth-first, triangles copied in BVH order into SoA blocks of four (`triangle`: the
//!   watertight test, four triangles at a time), big arrays on huge pages (`memory`);
//!   ordered traversal with a fixed-size stack, early exit for [`Accel::occluded`].
//!
//! Hits are those of a brute-force loop over [`Shape::intersect_primitive`] (bit-identical t,
//! equal (u, v)), up to the choice among exactly tied primitives (and among hits closer to
//! each other than the triangle test's rounding error). Spheres and disks are tested through
//! [`Shape::intersect_primitive`] itself.
//!
//! On the 1 M-triangle bumpy sphere, one thread of the 2-core machine (same run as Embree 4
//! through `bench/embree_compare.py`): about 0.85–0.9× Embree's rays/s on incoherent rays,
//! 0.6–0.65× on coherent camera rays, and a build as fast as Embree's (`cargo bench --bench
//! bvh` for our own numbers).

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
        Accel::build_visible(shapes, |_| true)
    }

    /// Builds the BVH over the shapes `visible(index)` accepts only (the others can never be
    /// hit; shape indices stay those of `shapes`). The bounds are the visible shapes' bounds.
    pub fn build_visible(shapes: &[Shape], visible: impl Fn(usize) -> bool + Sync) -> Accel {
        let bounds =
            shapes.iter().enumerate().filter(|(i, _)| visible(*i)).fold(Aabb::EMPTY, |b, (_, s)| b.union(&s.bounds()));
        Accel { bvh: Bvh::build(shapes, &visible), bounds }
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
