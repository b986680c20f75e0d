//! The BVH in its traversal layout: a 4-wide BVH (Wald et al. 2008, "Getting rid of packets";
//! Embree's BVH4) with the four child boxes of a node stored as SoA lanes, so one ray is tested
//! against all four with 4-wide SIMD (`glam::Vec4`, SSE2 on x86-64). Nodes are in depth-first
//! order, each node's first interior child right after it. Triangle leaves are copied in BVH
//! order into SoA blocks of four ([`Tri4`]) tested with one SIMD watertight test; leaves that
//! hold spheres or disks keep a list of primitives tested through [`Shape::intersect_primitive`].
//! Traversal is ordered (nearest child first, by entry distance) with a fixed-size stack.

use super::build::{build_binary, BinaryNode, BuildPrim, MAX_SAH_DEPTH};
use super::instance::{Group, Instance};
use super::memory::{huge_vec, with_huge_pages};
use super::triangle::{dominant_axis, Tri4, TriRay};
use crate::geometry::Ray;
use crate::math::prefetch;
use crate::shape::{Geometry, Shape};
use glam::{Vec3A, Vec4};
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// Traversal stack size: at most three entries are pushed per level and the tree is at most
/// `MAX_SAH_DEPTH + 32` levels deep (see the builder).
const STACK_SIZE: usize = 3 * (MAX_SAH_DEPTH + 32) + 1;

/// Conservative slab test: exits are scaled by 1 + 2γ₃ so that rounding never culls a box the
/// ray touches (Ize 2013, "Robust BVH ray traversal"; pbrt-v4's `Bounds3::IntersectP`).
const EXIT_SCALE: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// In a leaf's `count`: the leaf is a run of [`Bvh::mixed`] primitives, not of triangle blocks.
const MIXED: u32 = 1 << 31;

/// A 4-wide node (128 bytes, two cache lines). Lane `i` describes child `i`:
/// `bounds[2 * axis]` = min, `bounds[2 * axis + 1]` = max on `axis`; `count[i] == 0`: interior
/// child `nodes[child[i]]`; otherwise a leaf: triangle blocks `child[i] .. child[i] + count[i]`,
/// or with the [`MIXED`] bit, primitives `child[i] ..` of [`Bvh::mixed`].
/// Unused lanes have an empty box (min = +∞, max = −∞), which no finite ray hits, and are
/// marked as empty leaves, so that even a ray that did hit one could not loop.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Node4 {
    bounds: [[f32; 4]; 6],
    child: [u32; 4],
    count: [u32; 4],
}

impl Node4 {
    const EMPTY: Node4 = Node4 {
        bounds: [
            [f32::INFINITY; 4],
            [f32::NEG_INFINITY; 4],
            [f32::INFINITY; 4],
            [f32::NEG_INFINITY; 4],
            [f32::INFINITY; 4],
            [f32::NEG_INFINITY; 4],
        ],
        child: [0; 4],
        count: [MIXED; 4],
    };

    fn set_lane(&mut self, lane: usize, b: &BinaryNode) {
        for axis in 0..3 {
            self.bounds[2 * axis][lane] = b.min[axis];
            self.bounds[2 * axis + 1][lane] = b.max[axis];
        }
    }
}

/// In a [`PrimRef`]'s `shape`: the primitive is instance `shape & !INSTANCE_BIT` (of the
/// top-level BVH), not a shape's primitive.
pub const INSTANCE_BIT: u32 = 1 << 31;

/// No instance: a hit on a top-level shape.
pub const NO_INSTANCE: u32 = u32::MAX;

/// What a traversal tests primitives against: the scene's shapes, and the instances and
/// groups of a two-level BVH (empty for a group's own BVH: groups do not nest).
#[derive(Clone, Copy)]
pub struct Prims<'a> {
    pub shapes: &'a [Shape],
    pub instances: &'a [Instance],
    pub groups: &'a [Group],
}

/// A shape and one of its primitives.
#[derive(Clone, Copy, Debug, Default)]
pub struct PrimRef {
    pub shape: u32,
    pub prim: u32,
}

/// A hit: the primitive, t and the shape's (u, v).
#[derive(Clone, Copy, Debug)]
pub struct BvhHit {
    pub prim: PrimRef,
    pub t: f32,
    pub u: f32,
    pub v: f32,
    /// The instance the hit is inside ([`NO_INSTANCE`] for a top-level shape).
    pub instance: u32,
}

#[derive(Clone, Default)]
pub struct Bvh {
    nodes: Vec<Node4>,
    /// Triangle leaves, four triangles per block, in BVH order.
    blocks: Vec<Tri4>,
    /// Primitives of leaves that hold a sphere or disk.
    mixed: Vec<PrimRef>,
}

/// A summary: the arrays can hold millions of entries.
impl std::fmt::Debug for Bvh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bvh")
            .field("nodes", &self.nodes.len())
            .field("triangle_blocks", &self.blocks.len())
            .field("mixed_prims", &self.mixed.len())
            .finish()
    }
}

/// A subtree still to visit: a node (`count == 0`) or a leaf, and the ray's entry distance.
#[derive(Clone, Copy, Debug)]
struct Entry {
    child: u32,
    count: u32,
    t_near: f32,
}

/// Per-ray data for the 4-wide box test.
#[derive(Clone, Copy)]
struct BoxRay {
    o: [Vec4; 3],
    inv_d: [Vec4; 3],
    /// Per axis, the `bounds` row of the entry plane (min for a positive direction, else max)
    /// and of the exit plane. Invariant: `near[a], far[a] ∈ {2a, 2a + 1}`, so both are < 6.
    near: [usize; 3],
    far: [usize; 3],
}

impl BoxRay {
    #[inline(always)]
    fn new(ray: &Ray) -> BoxRay {
        // A zero component gives ±∞, and 0 · ∞ = NaN in the slab test when the origin lies on
        // a slab plane; `max_slab` and `min_slab` ignore those NaNs (the ray lies in the
        // plane, so the slab does not restrict it), as pbrt's comparisons do.
        let inv = Vec3A::from(ray.d).recip();
        let neg = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0].map(usize::from);
        BoxRay {
            o: [Vec4::splat(ray.o.x), Vec4::splat(ray.o.y), Vec4::splat(ray.o.z)],
            inv_d: [Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z)],
            near: [neg[0], 2 + neg[1], 4 + neg[2]],
            far: [1 - neg[0], 3 - neg[1], 5 - neg[2]],
        }
    }

    /// Entry distances of the four child boxes and the mask of those the segment [0, tmax]
    /// overlaps (bit i = lane i).
    #[inline(always)]
    fn hits(&self, n: &Node4, tmax: f32) -> (Vec4, u32) {
        // SAFETY: `near[a]` and `far[a]` are below 6 = `n.bounds.len()` (invariant above; the
        // fields are private and only written by `BoxRay::new`).
        let row = |i: usize| Vec4::from_array(unsafe { *n.bounds.get_unchecked(i) });
        let tn = |a: usize| (row(self.near[a]) - self.o[a]) * self.inv_d[a];
        let tf = |a: usize| (row(self.far[a]) - self.o[a]) * self.inv_d[a];
        let t_near = max_slab(tn(0), max_slab(tn(1), max_slab(tn(2), Vec4::ZERO)));
        let t_far = min_slab(tf(0), min_slab(tf(1), min_slab(tf(2), Vec4::splat(tmax)))) * EXIT_SCALE;
        (t_near, t_near.cmple(t_far).bitmask())
    }
}

/// Lane-wise max(slab, acc), ignoring a NaN `slab`: `maxps` returns its second operand when
/// either is NaN.
#[inline(always)]
fn max_slab(slab: Vec4, acc: Vec4) -> Vec4 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::_mm_max_ps;
        // SAFETY: SSE is part of the x86-64 baseline, so the instruction always exists.
        Vec4::from(unsafe { _mm_max_ps(slab.into(), acc.into()) })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        Vec4::select(slab.cmpgt(acc), slab, acc)
    }
}

/// Lane-wise min(slab, acc), ignoring a NaN `slab` (see [`max_slab`]).
#[inline(always)]
fn min_slab(slab: Vec4, acc: Vec4) -> Vec4 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::_mm_min_ps;
        // SAFETY: SSE is part of the x86-64 baseline, so the instruction always exists.
        Vec4::from(unsafe { _mm_min_ps(slab.into(), acc.into()) })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        Vec4::select(slab.cmplt(acc), slab, acc)
    }
}

impl Bvh {
    /// The BVH over every primitive of `shapes` (tests; the accelerator lists its shapes).
    #[cfg(test)]
    pub fn build(shapes: &[Shape]) -> Bvh {
        let all: Vec<u32> = (0..shapes.len() as u32).collect();
        Bvh::build_list(shapes, &all, &[])
    }

    /// The BVH over the primitives of the listed shapes and over `instances`.
    pub fn build_list(shapes: &[Shape], list: &[u32], instances: &[Instance]) -> Bvh {
        let mut refs = Vec::new();
        for &s in list {
            let shape = &shapes[s as usize];
            refs.extend((0..shape.primitive_count() as u32).map(|prim| PrimRef { shape: s, prim }));
        }
        refs.extend((0..instances.len() as u32).map(|i| PrimRef { shape: INSTANCE_BIT | i, prim: 0 }));
        let mut prims: Vec<BuildPrim> = refs
            .par_iter()
            .enumerate()
            .map(|(i, r)| {
                if r.shape & INSTANCE_BIT != 0 {
                    let b = instances[(r.shape & !INSTANCE_BIT) as usize].bounds;
                    return BuildPrim::new_other(b.min.into(), b.max.into(), i as u32);
                }
                let shape = &shapes[r.shape as usize];
                let b = shape.primitive_bounds(r.prim);
                if matches!(shape.geometry, Geometry::Mesh(_)) {
                    BuildPrim::new(b.min.into(), b.max.into(), i as u32)
                } else {
                    BuildPrim::new_other(b.min.into(), b.max.into(), i as u32)
                }
            })
            // NaN bounds come from NaN parameters; such primitives can never be hit.
            .filter(|p| !(p.min().is_nan_mask().any() || p.max().is_nan_mask().any()))
            .collect();
        let binary = build_binary(&mut prims);
        let mut bvh = Bvh::default();
        let ordered: Vec<PrimRef> = prims.iter().map(|p| refs[p.id() as usize]).collect();
        Packer { binary: &binary, ordered: &ordered, shapes, bvh: &mut bvh }.pack();
        bvh.nodes = with_huge_pages(bvh.nodes);
        bvh.check_links();
        bvh
    }

    /// Checks the invariant the traversal's unchecked indexing relies on: every interior lane
    /// points to a later node, every leaf lane to a range inside `blocks` or `mixed`. A
    /// failure is a bug in the packer, never a property of the input.
    fn check_links(&self) {
        for (i, n) in self.nodes.iter().enumerate() {
            for (&child, &count) in n.child.iter().zip(&n.count) {
                let (first, len) = (child as usize, (count & !MIXED) as usize);
                let ok = match (count, count & MIXED) {
                    (0, _) => first > i && first < self.nodes.len(),
                    (_, 0) => first + len <= self.blocks.len(),
                    _ => first + len <= self.mixed.len(),
                };
                assert!(ok, "BVH packer bug: node {i} links to {child} (count {count:#x})");
            }
        }
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Closest hit with t in (0, ray.tmax).
    #[inline]
    pub fn intersect(&self, shapes: Prims, ray: &Ray) -> Option<BvhHit> {
        // Non-finite rays hit nothing (neither does the brute-force loop).
        if self.nodes.is_empty() || !(ray.o.is_finite() && ray.d.is_finite()) {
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
    pub fn occluded(&self, shapes: Prims, ray: &Ray) -> bool {
        if self.nodes.is_empty() || !(ray.o.is_finite() && ray.d.is_finite()) {
            return false;
        }
        match dominant_axis(ray) {
            0 => self.traverse::<0, true>(shapes, ray),
            1 => self.traverse::<1, true>(shapes, ray),
            _ => self.traverse::<2, true>(shapes, ray),
        }
        .is_some()
    }

    /// Depth-first traversal, nearest child first. `ANY`: stop at the first hit (shadow rays).
    #[inline(always)]
    fn traverse<const KZ: usize, const ANY: bool>(&self, shapes: Prims, ray: &Ray) -> Option<BvhHit> {
        let box_ray = BoxRay::new(ray);
        let tri_ray = TriRay::new::<KZ>(ray);
        let mut tmax = ray.tmax;
        let mut best: Option<BvhHit> = None;
        // Only `stack[..sp]` is ever read, and every entry below `sp` has been written.
        let mut stack = [const { MaybeUninit::<Entry>::uninit() }; STACK_SIZE];
        let mut sp = 0usize;
        let mut cur = Entry { child: 0, count: 0, t_near: 0.0 };
        'visit: loop {
            if cur.count == 0 {
                // SAFETY: `cur.child` is 0 (the root; `nodes` is not empty) or the child of an
                // interior lane, which `check_links` proved to be in range.
                let node = unsafe { self.nodes.get_unchecked(cur.child as usize) };
                let (t_near, mut mask) = box_ray.hits(node, tmax);
                if mask != 0 {
                    let t_near = t_near.to_array();
                    let entry =
                        |lane: usize| Entry { child: node.child[lane], count: node.count[lane], t_near: t_near[lane] };
                    let first = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if mask == 0 {
                        cur = entry(first);
                        continue 'visit;
                    }
                    // Push every hit child, sorting the pushed run by decreasing distance so
                    // that the nearest is popped first (at most four: insertion sort), and
                    // prefetch them so that their loads overlap.
                    let base = sp;
                    let e = entry(first);
                    self.prefetch(&e);
                    stack[sp].write(e);
                    sp += 1;
                    while mask != 0 {
                        let lane = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        let e = entry(lane);
                        self.prefetch(&e);
                        let mut j = sp;
                        // SAFETY: base <= j - 1 < sp, written.
                        while j > base && unsafe { stack[j - 1].assume_init() }.t_near < e.t_near {
                            stack[j] = stack[j - 1];
                            j -= 1;
                        }
                        stack[j].write(e);
                        sp += 1;
                    }
                    sp -= 1;
                    // SAFETY: sp < the old sp, written.
                    cur = unsafe { stack[sp].assume_init() };
                    continue 'visit;
                }
            } else if cur.count & MIXED == 0 {
                let first = cur.child as usize;
                for b in first..first + cur.count as usize {
                    // SAFETY: a leaf lane's block range lies inside `blocks` (`check_links`).
                    let block = unsafe { self.blocks.get_unchecked(b) };
                    if let Some(h) = tri_ray.intersect4::<KZ>(block, tmax) {
                        let prim = PrimRef { shape: block.shape[h.lane], prim: block.prim[h.lane] };
                        best = Some(BvhHit { prim, t: h.t, u: h.b1, v: h.b2, instance: NO_INSTANCE });
                        if ANY {
                            return best;
                        }
                        tmax = h.t;
                    }
                }
            } else {
                let first = cur.child as usize;
                // SAFETY: a mixed leaf's range lies inside `mixed` (`check_links`).
                let prims = unsafe { self.mixed.get_unchecked(first..first + (cur.count & !MIXED) as usize) };
                for &prim in prims {
                    let r = Ray { tmax, ..*ray };
                    if prim.shape & INSTANCE_BIT != 0 {
                        if let Some(h) = Self::intersect_instance::<ANY>(shapes, prim.shape & !INSTANCE_BIT, &r) {
                            tmax = h.t;
                            best = Some(h);
                            if ANY {
                                return best;
                            }
                        }
                        continue;
                    }
                    if let Some((t, u, v)) = shapes.shapes[prim.shape as usize].intersect_primitive(prim.prim, &r) {
                        best = Some(BvhHit { prim, t, u, v, instance: NO_INSTANCE });
                        if ANY {
                            return best;
                        }
                        tmax = t;
                    }
                }
            }
            // Pop the nearest pending subtree that can still hold a closer hit.
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                // SAFETY: sp < the old sp, written.
                cur = unsafe { stack[sp].assume_init() };
                if cur.t_near <= tmax * EXIT_SCALE {
                    continue 'visit;
                }
            }
        }
    }

    /// The closest hit (`ANY`: any hit) inside instance `index`, found by its group's BVH on
    /// the ray carried into group space; `t` is the world ray's. Not inlined: it is the
    /// second level of the traversal, which must not inline into itself.
    #[inline(never)]
    fn intersect_instance<const ANY: bool>(prims: Prims, index: u32, ray: &Ray) -> Option<BvhHit> {
        let inst = &prims.instances[index as usize];
        let (local, s) = inst.to_group(ray)?;
        let group = &prims.groups[inst.group as usize];
        let inner = Prims { shapes: prims.shapes, instances: &[], groups: &[] };
        let h = if ANY {
            group.bvh.occluded(inner, &local).then_some(BvhHit {
                prim: PrimRef::default(),
                t: ray.tmax,
                u: 0.0,
                v: 0.0,
                instance: index,
            })
        } else {
            group.bvh.intersect(inner, &local)
        }?;
        // Rounding in the rescale must not report a hit beyond the world ray's extent.
        let t = (h.t / s).min(ray.tmax * (1.0 - f32::EPSILON));
        Some(BvhHit { t, instance: index, ..h })
    }

    /// Asks the cache for the node or first triangle block of `e` (a hint; never faults).
    #[inline(always)]
    fn prefetch(&self, e: &Entry) {
        // `wrapping_add` keeps the pointer arithmetic defined whatever the entry.
        let p = if e.count == 0 {
            self.nodes.as_ptr().wrapping_add(e.child as usize) as *const u8
        } else {
            self.blocks.as_ptr().wrapping_add(e.child as usize) as *const u8
        };
        prefetch(p);
        prefetch(p.wrapping_add(64));
        if e.count != 0 {
            prefetch(p.wrapping_add(128));
        }
    }
}

/// Packs the binary tree into 4-wide nodes: each node takes its two children and keeps
/// opening the interior child with the largest surface area until it has four (Wald et al.
/// 2008). Depth-first output, so the first interior child follows its parent.
struct Packer<'a> {
    binary: &'a [BinaryNode],
    /// Primitives in the order of the binary tree's leaves.
    ordered: &'a [PrimRef],
    shapes: &'a [Shape],
    bvh: &'a mut Bvh,
}

impl Packer<'_> {
    fn pack(&mut self) {
        // At most one 4-wide node per binary interior node (about a third are needed); the
        // blocks are counted exactly, so that they are written once into huge pages.
        self.bvh.nodes.reserve(self.binary.len() / 3 + 1);
        let blocks = self.binary.iter().map(|b| (b.count as usize).div_ceil(4)).sum();
        self.bvh.blocks = huge_vec(blocks);
        match self.binary.first() {
            None => {}
            Some(root) if root.count > 0 => {
                let mut n = Node4::EMPTY;
                n.set_lane(0, root);
                (n.child[0], n.count[0]) = self.leaf(root);
                self.bvh.nodes.push(n);
            }
            Some(_) => {
                self.node(0);
            }
        }
    }

    /// Emits the 4-wide node for binary interior node `index` and its subtree.
    fn node(&mut self, index: usize) -> u32 {
        let binary = self.binary;
        let me = self.bvh.nodes.len();
        self.bvh.nodes.push(Node4::EMPTY);
        let mut kids = [index + 1, binary[index].offset as usize, 0, 0];
        let mut n = 2;
        let area = |i: usize| {
            let e = (binary[i].max - binary[i].min).max(Vec3A::ZERO);
            e.x * e.y + e.y * e.z + e.z * e.x
        };
        while n < 4 {
            let interior = (0..n).filter(|&k| binary[kids[k]].count == 0);
            let Some(open) = interior.max_by(|&a, &b| area(kids[a]).total_cmp(&area(kids[b]))) else {
                break;
            };
            let b = kids[open];
            kids[open] = b + 1;
            kids[n] = binary[b].offset as usize;
            n += 1;
        }
        let mut node = Node4::EMPTY;
        for (lane, &k) in kids[..n].iter().enumerate() {
            let b = &binary[k];
            node.set_lane(lane, b);
            (node.child[lane], node.count[lane]) = if b.count > 0 { self.leaf(b) } else { (self.node(k), 0) };
        }
        self.bvh.nodes[me] = node;
        me as u32
    }

    /// Emits a leaf's primitives; returns its (child, count) lane entry.
    fn leaf(&mut self, b: &BinaryNode) -> (u32, u32) {
        let prims = &self.ordered[b.offset as usize..(b.offset + b.count) as usize];
        let shapes = self.shapes;
        let mesh = |p: &PrimRef| match &shapes.get(p.shape as usize)?.geometry {
            Geometry::Mesh(m) => Some(m),
            _ => None,
        };
        let bvh = &mut *self.bvh;
        if prims.iter().all(|p| mesh(p).is_some()) {
            let first = bvh.blocks.len() as u32;
            for chunk in prims.chunks(4) {
                let mut block = Tri4::EMPTY;
                for (lane, p) in chunk.iter().enumerate() {
                    if let Some(m) = mesh(p) {
                        block.set_lane(lane, m.triangle(p.prim));
                    }
                    (block.shape[lane], block.prim[lane]) = (p.shape, p.prim);
                }
                bvh.blocks.push(block);
            }
            (first, bvh.blocks.len() as u32 - first)
        } else {
            let first = bvh.mixed.len() as u32;
            bvh.mixed.extend_from_slice(prims);
            (first, MIXED | prims.len() as u32)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Transform;
    use crate::shape::TriangleMesh;
    use glam::{Mat4, Vec3, Vec4 as V4};

    /// The five walls of an open box (SmallVCM's Cornell box without its front), as
    /// rectangles: columns of `m` are the half edges, the normal and the centre.
    fn walls() -> Vec<Shape> {
        let faces = [
            (Vec3::X, Vec3::Y, Vec3::new(0.0, 0.0, -1.0)),
            (Vec3::X, -Vec3::Y, Vec3::new(0.0, 0.0, 1.0)),
            (Vec3::X, Vec3::Z, Vec3::new(0.0, 1.0, 0.0)),
            (Vec3::Y, Vec3::Z, Vec3::new(-1.0, 0.0, 0.0)),
            (Vec3::Z, Vec3::Y, Vec3::new(1.0, 0.0, 0.0)),
        ];
        faces
            .iter()
            .enumerate()
            .map(|(i, &(a, b, c))| {
                let m =
                    Mat4::from_cols(a.extend(0.0), b.extend(0.0), a.cross(b).extend(0.0), V4::new(c.x, c.y, c.z, 1.0));
                let t = Transform::from_matrix(m).expect("invertible");
                Shape::new(Geometry::Mesh(TriangleMesh::rectangle(&t, false)), 0, format!("wall{i}"))
            })
            .collect()
    }

    /// In a small scene (`SahCosts::CACHED`), the walls of a room each get a leaf of their own,
    /// so that a ray inside the room tests only the wall it hits: with the large-scene costs
    /// the greedy sweep keeps four walls in one leaf whose box is the whole room (the control).
    #[test]
    fn small_scenes_give_each_wall_of_a_room_its_own_leaf() {
        let shapes = walls();
        let bvh = Bvh::build(&shapes);
        assert_eq!(bvh.blocks.len(), 5, "{bvh:?}");
        for block in &bvh.blocks {
            let lanes: Vec<u32> = (0..4).filter(|&l| !block.v[0][0][l].is_nan()).map(|l| block.shape[l]).collect();
            assert_eq!(lanes.len(), 2, "one rectangle per block: {block:?}");
            assert_eq!(lanes[0], lanes[1], "one rectangle per block: {block:?}");
        }
        // Control: the same walls with the costs of large trees share blocks.
        let mut prims: Vec<BuildPrim> = (0..10u32)
            .map(|i| {
                let b = shapes[(i / 2) as usize].primitive_bounds(i % 2);
                BuildPrim::new(b.min.into(), b.max.into(), i)
            })
            .collect();
        let nodes = super::super::build::build_binary_with_large_tree_costs(&mut prims);
        let leaves = nodes.iter().filter(|n| n.count > 0).count();
        assert!(leaves < 5, "large-tree costs split the walls too: {leaves} leaves");
    }
}
