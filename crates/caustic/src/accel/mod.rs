//! Ray-scene acceleration: a BVH over every primitive of every shape, and instancing
//! (`instance`: a two-level BVH whose top level holds instances of shape groups).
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
pub mod instance;
mod memory;
mod triangle;

use crate::geometry::{Aabb, Ray};
use crate::shape::Shape;
pub use bvh::NO_INSTANCE;
use bvh::{Bvh, Prims};
pub use instance::{Group, Instance, Instancing};

/// The closest hit found by the accelerator (full interaction is built afterwards).
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub shape: u32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
    /// The instance hit ([`NO_INSTANCE`]: a top-level shape); `shape` is then the group's
    /// shape, in group space ([`Accel::instance`] carries it to world space).
    pub instance: u32,
}

#[derive(Clone, Debug, Default)]
pub struct Accel {
    bvh: Bvh,
    bounds: Aabb,
    groups: Vec<Group>,
    instances: Vec<Instance>,
}

impl Accel {
    /// Builds the BVH (in parallel on the rayon pool for large scenes).
    pub fn build(shapes: &[Shape]) -> Accel {
        Accel::build_instanced(shapes, &Instancing::default(), |_| true)
    }

    /// Builds the BVH over the shapes `visible(index)` accepts only (the others can never be
    /// hit; shape indices stay those of `shapes`). The bounds are the visible shapes' bounds.
    pub fn build_visible(shapes: &[Shape], visible: impl Fn(usize) -> bool + Sync) -> Accel {
        Accel::build_instanced(shapes, &Instancing::default(), visible)
    }

    /// Builds a two-level BVH: one BVH per group (over its range of `shapes`, in group space)
    /// and the top-level BVH over the other shapes and the instances. Group ranges must be
    /// disjoint and inside `shapes`; instances must name existing groups (the scene loader
    /// builds them so; a violation is a bug, not an input error). Shapes `visible` rejects
    /// (null surfaces) are left out of every level.
    pub fn build_instanced(shapes: &[Shape], instancing: &Instancing, visible: impl Fn(usize) -> bool + Sync) -> Accel {
        let groups: Vec<Group> = instancing
            .groups
            .iter()
            .map(|r| {
                let list: Vec<u32> = r.clone().filter(|&i| visible(i as usize)).collect();
                let bounds = list.iter().fold(Aabb::EMPTY, |b, &i| b.union(&shapes[i as usize].bounds()));
                Group { shapes: r.clone(), bvh: Bvh::build_list(shapes, &list, &[]), bounds }
            })
            .collect();
        let instances: Vec<Instance> =
            instancing.instances.iter().map(|(g, t)| Instance::new(*g, *t, &groups[*g as usize].bounds)).collect();
        let mut in_group = vec![false; shapes.len()];
        for r in &instancing.groups {
            in_group[r.start as usize..r.end as usize].iter_mut().for_each(|f| *f = true);
        }
        // The top level: every shape outside the groups (ranges of them), then the instances.
        let mut top = Vec::new();
        let mut bounds = Aabb::EMPTY;
        for (i, s) in shapes.iter().enumerate() {
            if !in_group[i] && visible(i) {
                top.push(i as u32);
                bounds = bounds.union(&s.bounds());
            }
        }
        for inst in &instances {
            bounds = bounds.union(&inst.bounds);
        }
        let bvh = Bvh::build_list(shapes, &top, &instances);
        Accel { bvh, bounds, groups, instances }
    }

    /// Instance `i` (of a hit's [`Hit::instance`]).
    #[inline]
    pub fn instance(&self, i: u32) -> &Instance {
        &self.instances[i as usize]
    }

    /// Number of instances and groups (for statistics).
    pub fn instance_counts(&self) -> (usize, usize) {
        (self.instances.len(), self.groups.len())
    }

    fn prims<'a>(&'a self, shapes: &'a [Shape]) -> Prims<'a> {
        Prims { shapes, instances: &self.instances, groups: &self.groups }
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
        let h = self.bvh.intersect(self.prims(shapes), ray)?;
        Some(Hit { t: h.t, shape: h.prim.shape, prim: h.prim.prim, u: h.u, v: h.v, instance: h.instance })
    }

    /// Whether anything is hit with t in (0, ray.tmax); stops at the first hit found.
    #[inline]
    pub fn occluded(&self, shapes: &[Shape], ray: &Ray) -> bool {
        self.bvh.occluded(self.prims(shapes), ray)
    }
}
