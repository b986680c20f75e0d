//! The BVH: compact 32-byte nodes in depth-first order (the first child follows its parent),
//! triangles copied in BVH order, ordered traversal with a fixed-size stack.

use super::build::{build_binary, BinaryNode, BuildPrim, MAX_SAH_DEPTH};
use super::triangle::{dominant_axis, TriRay, TriVerts};
use crate::geometry::Ray;
use crate::shape::{Geometry, Shape};
use glam::Vec3A;
use rayon::prelude::*;

/// Traversal stack size; the tree depth is at most `MAX_SAH_DEPTH + 32` (see the builder).
const STACK_SIZE: usize = MAX_SAH_DEPTH + 48;

/// Conservative slab test: exits are scaled by 1 + 2γ₃ so that rounding never culls a box the
/// ray touches (Ize 2013, "Robust BVH ray traversal"; pbrt-v4's `Bounds3::IntersectP`).
const EXIT_SCALE: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Direction components smaller than this are replaced by it (keeping the sign) before taking
/// the reciprocal, so that the slab test never computes 0 · ∞ (as Embree's `rcp_safe`).
const MIN_DIRECTION: f32 = 1e-18;

/// Marks a primitive that is not a triangle (tested through [`Shape::intersect_primitive`]).
const ANALYTIC: u32 = 1 << 31;

/// A 32-byte node. Interior: `count == 0`, children `self + 1` and `offset`, `axis` = split
/// axis. Leaf: primitives `offset .. offset + count` in BVH order.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub struct Node {
    min: [f32; 3],
    offset: u32,
    max: [f32; 3],
    count: u16,
    axis: u16,
}

/// Which shape and primitive a BVH-order primitive is; `shape` carries [`ANALYTIC`].
#[derive(Clone, Copy, Debug)]
struct PrimRef {
    shape: u32,
    prim: u32,
}

/// A hit in BVH terms: BVH-order primitive index, t and the shape's (u, v).
#[derive(Clone, Copy, Debug)]
pub struct BvhHit {
    pub index: u32,
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangle vertices in BVH order (zeros for analytic primitives).
    tris: Vec<TriVerts>,
    refs: Vec<PrimRef>,
}

/// Per-ray data for the box tests.
#[derive(Clone, Copy)]
struct BoxRay {
    o: Vec3A,
    inv_d: Vec3A,
    /// Per axis: 1 when the direction is negative (visit the second child first).
    neg: [bool; 3],
}

impl BoxRay {
    #[inline]
    fn new(ray: &Ray) -> BoxRay {
        let d = Vec3A::from(ray.d);
        let safe = Vec3A::select(d.abs().cmplt(Vec3A::splat(MIN_DIRECTION)), Vec3A::splat(MIN_DIRECTION).copysign(d), d);
        BoxRay { o: ray.o.into(), inv_d: safe.recip(), neg: [d.x < 0.0, d.y < 0.0, d.z < 0.0] }
    }

    /// Whether the ray segment [0, tmax] overlaps the node's box.
    #[inline(always)]
    fn hits(&self, n: &Node, tmax: f32) -> bool {
        let t0 = (Vec3A::from(n.min) - self.o) * self.inv_d;
        let t1 = (Vec3A::from(n.max) - self.o) * self.inv_d;
        let near = t0.min(t1).max_element().max(0.0);
        let far = (t0.max(t1).min_element() * EXIT_SCALE).min(tmax);
        near <= far
    }
}

impl Bvh {
    pub fn build(shapes: &[Shape]) -> Bvh {
        let mut refs = Vec::new();
        for (s, shape) in shapes.iter().enumerate() {
            let tag = if matches!(shape.geometry, Geometry::Mesh(_)) { 0 } else { ANALYTIC };
            for p in 0..shape.primitive_count() {
                refs.push(PrimRef { shape: s as u32 | tag, prim: p as u32 });
            }
        }
        let mut prims: Vec<BuildPrim> = refs
            .par_iter()
            .enumerate()
            .map(|(i, r)| {
                let b = shapes[(r.shape & !ANALYTIC) as usize].primitive_bounds(r.prim);
                BuildPrim { min: b.min.into(), max: b.max.into(), id: i as u32 }
            })
            // NaN bounds come from NaN parameters; such primitives can never be hit.
            .filter(|p| !(p.min.is_nan_mask().any() || p.max.is_nan_mask().any()))
            .collect();
        let binary = build_binary(&mut prims);
        let nodes = binary.iter().map(pack_node).collect();
        let refs: Vec<PrimRef> = prims.iter().map(|p| refs[p.id as usize]).collect();
        let tris = refs
            .par_iter()
            .map(|r| match &shapes[(r.shape & !ANALYTIC) as usize].geometry {
                Geometry::Mesh(m) if r.shape & ANALYTIC == 0 => m.triangle(r.prim).map(|v| v.to_array()),
                _ => [[0.0; 3]; 3],
            })
            .collect();
        Bvh { nodes, tris, refs }
    }

    /// (shape, primitive) of a BVH-order primitive.
    #[inline]
    pub fn prim_ref(&self, index: u32) -> (u32, u32) {
        let r = self.refs[index as usize];
        (r.shape & !ANALYTIC, r.prim)
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Closest hit with t in (0, ray.tmax).
    #[inline]
    pub fn intersect(&self, shapes: &[Shape], ray: &Ray) -> Option<BvhHit> {
        if self.nodes.is_empty() {
            return None;
        }
        match dominant_axis(ray) {
            0 => self.traverse::<0, false>(shapes, ray),
            1 => self.traverse::<1, false>(shapes, ray),
            _ => self.traverse::<2, false>(shapes, ray),
        }
    }

    /// Whether anything is hit with t in (0, ray.tmax).
    #[inline]
    pub fn occluded(&self, shapes: &[Shape], ray: &Ray) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        match dominant_axis(ray) {
            0 => self.traverse::<0, true>(shapes, ray),
            1 => self.traverse::<1, true>(shapes, ray),
            _ => self.traverse::<2, true>(shapes, ray),
        }
        .is_some()
    }

    /// Depth-first traversal, nearer child first by the sign of the ray direction on the
    /// split axis. `ANY`: stop at the first hit (shadow rays).
    #[inline(always)]
    fn traverse<const KZ: usize, const ANY: bool>(&self, shapes: &[Shape], ray: &Ray) -> Option<BvhHit> {
        let box_ray = BoxRay::new(ray);
        let tri_ray = TriRay::new::<KZ>(ray);
        let mut tmax = ray.tmax;
        let mut best: Option<BvhHit> = None;
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0usize;
        let mut index = 0usize;
        loop {
            let node = &self.nodes[index];
            if box_ray.hits(node, tmax) {
                if node.count == 0 {
                    let (near, far) =
                        if box_ray.neg[node.axis as usize] { (node.offset as usize, index + 1) } else { (index + 1, node.offset as usize) };
                    stack[sp] = far as u32;
                    sp += 1;
                    index = near;
                    continue;
                }
                let first = node.offset as usize;
                for i in first..first + node.count as usize {
                    let r = self.refs[i];
                    let hit = if r.shape & ANALYTIC == 0 {
                        tri_ray.intersect::<KZ>(&self.tris[i], tmax)
                    } else {
                        shapes[(r.shape & !ANALYTIC) as usize].intersect_primitive(r.prim, &Ray { tmax, ..*ray })
                    };
                    if let Some((t, u, v)) = hit {
                        best = Some(BvhHit { index: i as u32, t, u, v });
                        if ANY {
                            return best;
                        }
                        tmax = t;
                    }
                }
            }
            if sp == 0 {
                return best;
            }
            sp -= 1;
            index = stack[sp] as usize;
        }
    }
}

fn pack_node(b: &BinaryNode) -> Node {
    Node { min: b.min.to_array(), offset: b.offset, max: b.max.to_array(), count: b.count as u16, axis: b.axis as u16 }
}
