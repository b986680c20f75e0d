//! A left-balanced kd-tree stored as an implicit heap (Jensen 2001, ch. 6; Jensen &
//! Christensen 2000, course 8): node `i` has children `2i + 1` and `2i + 2` (0-based), so the
//! tree is the point array itself, with no pointers and no padding. Each node is a point; its
//! split axis (the axis of largest extent of its subtree's bounds, split at the median) lives in
//! a spare byte of the point ([`KdPoint::split_axis`]).
//!
//! * [`KdTree::build`]: O(n log n) — `select_nth_unstable_by` at each level, subtrees above
//!   [`PARALLEL_BUILD_THRESHOLD`] points built in parallel with `rayon::join`, which leaves
//!   the points in in-order arrangement; a permutation applied in place, cycle by cycle, then
//!   moves them into heap order. The build works in the caller's array: its only extra memory
//!   is a bitset of n/8 bytes (tests/photon_memory.rs).
//! * [`KdTree::k_nearest`]: the k nearest points within a maximum radius, into a caller-owned
//!   [`KnnHeap`] (a fixed-capacity max-heap: no allocation per query). Once k points are found
//!   the search radius shrinks to the farthest of them (Jensen 2001, ch. 6).
//! * [`KdTree::for_each_within`]: every point within a fixed radius, through a callback.
//!
//! Both queries walk the tree iteratively with a fixed stack of at most 32 entries (the tree has
//! at most 32 levels because sizes are limited to `u32::MAX` points) and compare squared
//! distances `(query − p).length_squared()` exactly as a brute-force search would, so they
//! return exactly the brute-force answer (tests/photon_map.rs checks it bit for bit).

use crate::geometry::Aabb;
use glam::Vec3;

/// A point that a [`KdTree`] can store: it gives its position and keeps the split axis (0, 1
/// or 2) that the build writes into it. Types without a spare byte can add a `u8` field.
pub trait KdPoint: Clone + Send + Sync {
    fn position(&self) -> Vec3;
    /// The axis stored by [`set_split_axis`](KdPoint::set_split_axis); must return a value in
    /// 0..=2 (larger values are treated as 2).
    fn split_axis(&self) -> usize;
    fn set_split_axis(&mut self, axis: usize);
}

/// Subtrees with more points than this are built in parallel.
pub const PARALLEL_BUILD_THRESHOLD: usize = 16 * 1024;

/// Largest number of points in one tree (indices are `u32`).
pub const MAX_POINTS: usize = u32::MAX as usize;

/// Stack depth of the traversals: enough for `MAX_POINTS` (32 levels, one push per inner level).
const STACK_SIZE: usize = 32;

/// One result of a k-nearest-neighbour query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbor {
    /// Squared distance from the query point.
    pub dist2: f32,
    /// Index of the point in [`KdTree::points`].
    pub index: u32,
}

/// Caller-owned result buffer of [`KdTree::k_nearest`]: a max-heap of capacity `k` keyed on
/// squared distance. Allocate one per thread and reuse it for every query.
#[derive(Clone, Debug)]
pub struct KnnHeap {
    entries: Vec<Neighbor>,
    k: usize,
    /// Squared radius of the last query.
    max_dist2: f32,
    /// `entries` is a max-heap (set when it filled up); otherwise unordered or sorted.
    order: Order,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Order {
    Unordered,
    Heap,
    Sorted,
}

impl KnnHeap {
    /// A buffer for queries of the `k` nearest points. Memory for up to [`KnnHeap::PREALLOCATE`]
    /// results is reserved at once; a larger `k` (say, from a scene file) grows the buffer
    /// during the first queries only, so that an absurd `k` cannot abort at construction.
    pub fn new(k: usize) -> KnnHeap {
        KnnHeap { entries: Vec::with_capacity(k.min(Self::PREALLOCATE)), k, max_dist2: 0.0, order: Order::Unordered }
    }

    /// Largest capacity reserved up front.
    pub const PREALLOCATE: usize = 1 << 16;

    /// Changes `k` (allocates only when it grows past the capacity already held).
    pub fn set_k(&mut self, k: usize) {
        self.clear(0.0);
        self.k = k;
        self.entries.reserve(k.min(Self::PREALLOCATE));
    }

    /// The capacity `k`.
    #[inline]
    pub fn k(&self) -> usize {
        self.k
    }

    /// Number of points found by the last query (at most `k`).
    #[inline]
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// True when the last query found `k` points (the search radius then shrank to the
    /// farthest of them).
    #[inline]
    pub fn is_full(&self) -> bool {
        self.k > 0 && self.entries.len() == self.k
    }

    /// The points found, in no particular order unless [`sort`](KnnHeap::sort) was called.
    #[inline]
    pub fn neighbors(&self) -> &[Neighbor] {
        &self.entries
    }

    /// Squared radius of the disc that the last query searched: the distance to the farthest
    /// point found when the heap is full, otherwise the query's maximum radius. This is the r²
    /// of the density estimate.
    #[inline]
    pub fn search_radius2(&self) -> f32 {
        if self.is_full() {
            self.entries[self.farthest_slot().unwrap_or(0)].dist2
        } else {
            self.max_dist2
        }
    }

    /// Position in [`neighbors`](KnnHeap::neighbors) of the farthest point found.
    pub fn farthest_slot(&self) -> Option<usize> {
        if self.entries.is_empty() {
            return None;
        }
        match self.order {
            Order::Heap => Some(0),
            Order::Sorted => Some(self.entries.len() - 1),
            Order::Unordered => {
                let mut best = 0;
                for (i, e) in self.entries.iter().enumerate() {
                    if e.dist2 > self.entries[best].dist2 {
                        best = i;
                    }
                }
                Some(best)
            }
        }
    }

    /// Sorts the points found by increasing distance (ties by index).
    pub fn sort(&mut self) {
        self.entries.sort_unstable_by(|a, b| a.dist2.total_cmp(&b.dist2).then(a.index.cmp(&b.index)));
        self.order = Order::Sorted;
    }

    #[inline]
    fn clear(&mut self, max_dist2: f32) {
        self.entries.clear();
        self.max_dist2 = max_dist2;
        self.order = Order::Unordered;
    }

    /// Adds a point closer than the current search radius and returns the new strict bound on
    /// squared distance: `limit` until the heap is full, then the farthest distance kept.
    #[inline(always)]
    fn push(&mut self, n: Neighbor, limit: f32) -> f32 {
        if self.order != Order::Heap {
            self.entries.push(n);
            if self.entries.len() < self.k {
                return limit;
            }
            // Full: build the heap once (Jensen 2001, ch. 6) and shrink the radius.
            for i in (0..self.entries.len() / 2).rev() {
                let e = self.entries[i];
                self.sift_down(i, e);
            }
            self.order = Order::Heap;
        } else {
            // `n` is closer than the root (the caller checked dist2 < root): replace the root.
            self.sift_down(0, n);
        }
        self.entries[0].dist2
    }

    /// Places `n` at `pos` and moves it down until the max-heap property holds.
    #[inline(always)]
    fn sift_down(&mut self, mut pos: usize, n: Neighbor) {
        let e = &mut self.entries[..];
        let len = e.len();
        loop {
            let left = 2 * pos + 1;
            if left >= len {
                break;
            }
            let right = left + 1;
            let child = if right < len && e[right].dist2 > e[left].dist2 { right } else { left };
            if e[child].dist2 <= n.dist2 {
                break;
            }
            e[pos] = e[child];
            pos = child;
        }
        e[pos] = n;
    }
}

/// A left-balanced kd-tree over points of type `T`, stored as an implicit heap.
#[derive(Clone, Debug)]
pub struct KdTree<T> {
    nodes: Vec<T>,
    bounds: Aabb,
}

impl<T> Default for KdTree<T> {
    fn default() -> Self {
        KdTree { nodes: Vec::new(), bounds: Aabb::EMPTY }
    }
}

/// Size of the left subtree of a complete (left-balanced) binary tree of `m ≥ 2` nodes: the full
/// levels above the last contribute 2^(h−1) − 1 nodes, and the last level fills the left half
/// first.
#[inline]
fn left_subtree_size(m: usize) -> usize {
    debug_assert!(m >= 2);
    let h = (usize::BITS - 1 - m.leading_zeros()) as usize; // floor(log2 m) ≥ 1
    let half = 1usize << (h - 1);
    let last = m - ((1usize << h) - 1);
    half - 1 + last.min(half)
}

/// In-order position of heap node `i` in a complete binary tree of `n` nodes (the position of
/// its point in the array after [`partition`]), in O(1): in the perfect tree with the same
/// number of levels H, the node at depth d and offset o on its level has rank
/// (2o + 1)·2^(H−1−d) − 1, and the last level's k-th slot rank 2k. The complete tree keeps only
/// the first `last` slots of the last level, so a node above it loses one rank per missing
/// leaf before it: of the ⌈r/2⌉ leaf slots left of rank r, all but `last` are missing.
#[inline]
fn in_order_rank(i: usize, n: usize) -> usize {
    debug_assert!(i < n);
    let levels = usize::BITS - n.leading_zeros(); // H = floor(log2 n) + 1
    let path = i + 1;
    let depth = usize::BITS - 1 - path.leading_zeros();
    let offset = path - (1usize << depth);
    if depth + 1 == levels {
        return 2 * offset;
    }
    let last = n + 1 - (1usize << (levels - 1));
    let r = ((2 * offset + 1) << (levels - 1 - depth)) - 1;
    r - r.div_ceil(2).saturating_sub(last)
}

/// Moves the points from the in-order arrangement left by [`partition`] into heap order, in
/// place: heap slot i receives the point at in-order position [`in_order_rank`]`(i, n)`. The
/// permutation is applied cycle by cycle with swaps; a bitset (n/8 bytes, 1/192 of the 24-byte
/// photons) marks the slots already placed. O(n log n) for the ranks.
fn in_order_to_heap<T>(points: &mut [T]) {
    let n = points.len();
    let mut placed = vec![0u64; n.div_ceil(64)];
    let is_placed = |placed: &[u64], i: usize| (placed[i / 64] >> (i % 64)) & 1 != 0;
    for start in 0..n {
        if is_placed(&placed, start) {
            continue;
        }
        // Slot i takes the point at rank(i); after the swap, slot rank(i) holds the point that
        // started the cycle, which the last slot of the cycle receives.
        let mut i = start;
        loop {
            placed[i / 64] |= 1 << (i % 64);
            let src = in_order_rank(i, n);
            if src == start {
                break;
            }
            points.swap(i, src);
            i = src;
        }
    }
}

/// Asks the CPU to start loading the four grandchildren of node `i` (contiguous in the heap):
/// the descent is a chain of dependent loads, and this overlaps two levels of it.
#[inline(always)]
fn prefetch_grandchildren<T>(nodes: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let first = 4 * i + 3;
        if first < nodes.len() {
            let base = nodes.as_ptr() as *const i8;
            let size = std::mem::size_of::<T>();
            // The addresses are only computed (wrapping) and prefetched, never dereferenced, so
            // they may lie past the end of the slice.
            let lo = base.wrapping_add(first * size);
            let hi = base.wrapping_add((first + 4) * size - 1);
            // SAFETY: a prefetch is a hint that cannot fault, whatever the address.
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(lo);
                _mm_prefetch::<_MM_HINT_T0>(lo.wrapping_add(64));
                _mm_prefetch::<_MM_HINT_T0>(hi);
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (nodes, i);
}

#[inline(always)]
fn coord(v: Vec3, axis: usize) -> f32 {
    match axis {
        0 => v.x,
        1 => v.y,
        _ => v.z,
    }
}

/// Arranges `points` in place so that each subrange's median (on the axis of largest extent)
/// sits at the in-order position of a left-balanced tree, and records the axis in it.
fn partition<T: KdPoint>(points: &mut [T]) {
    let m = points.len();
    if m < 2 {
        return;
    }
    // Tight bounds of the subrange: splitting the parent's box at the median instead (Jensen's
    // shortcut) builds 25 % faster but halves k-NN speed on surface-like photon distributions,
    // where loose boxes pick split axes across the surface.
    let mut b = Aabb::EMPTY;
    for p in points.iter() {
        b.grow(p.position());
    }
    let axis = b.max_axis();
    let median = left_subtree_size(m);
    match axis {
        0 => points.select_nth_unstable_by(median, |a, b| a.position().x.total_cmp(&b.position().x)),
        1 => points.select_nth_unstable_by(median, |a, b| a.position().y.total_cmp(&b.position().y)),
        _ => points.select_nth_unstable_by(median, |a, b| a.position().z.total_cmp(&b.position().z)),
    };
    points[median].set_split_axis(axis);
    let (left, rest) = points.split_at_mut(median);
    let right = &mut rest[1..];
    if m > PARALLEL_BUILD_THRESHOLD {
        rayon::join(|| partition(left), || partition(right));
    } else {
        partition(left);
        partition(right);
    }
}

impl<T: KdPoint> KdTree<T> {
    /// Builds the tree. Points with a non-finite coordinate are dropped (a NaN would break
    /// the ordering that pruning relies on); at most [`MAX_POINTS`] points are kept.
    pub fn build(mut points: Vec<T>) -> KdTree<T> {
        points.retain(|p| p.position().is_finite());
        points.truncate(MAX_POINTS);
        let mut bounds = Aabb::EMPTY;
        for p in &points {
            bounds.grow(p.position());
        }
        partition(&mut points);
        in_order_to_heap(&mut points);
        KdTree { nodes: points, bounds }
    }

    /// Number of points.
    #[inline]
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The points in heap order; [`Neighbor::index`] indexes this slice.
    #[inline]
    pub fn points(&self) -> &[T] {
        &self.nodes
    }

    /// Bounds of all points.
    #[inline]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Heap memory of the tree in bytes (the points themselves; there is nothing else).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<T>()
    }

    /// The points and squared distances that the last [`k_nearest`](KdTree::k_nearest) query
    /// into `found` returned (indices not in this tree, from another tree's query, are skipped).
    pub fn found<'a>(&'a self, found: &'a KnnHeap) -> impl Iterator<Item = (&'a T, f32)> + 'a {
        found.neighbors().iter().filter_map(move |n| self.nodes.get(n.index as usize).map(|p| (p, n.dist2)))
    }

    /// The `found.k()` points nearest to `query` with squared distance at most `max_dist2`,
    /// written into `found` (its previous content is discarded). Ties at the k-th distance are
    /// broken arbitrarily. Use [`KnnHeap::search_radius2`] for the r² of a density estimate.
    #[inline]
    pub fn k_nearest(&self, query: Vec3, max_dist2: f32, found: &mut KnnHeap) {
        self.k_nearest_where(query, max_dist2, found, |_| true);
    }

    /// As [`k_nearest`](KdTree::k_nearest), counting only the points for which `accept` is
    /// true, so that the search radius adapts to them. For photons, accepting only those whose
    /// normal agrees with the query's ([`EstimateSettings::accepts`]) keeps photons on the
    /// back of a thin wall from taking slots of the k (the estimate then uses k − 1 photons of
    /// the right side instead of a fraction of them).
    ///
    /// [`EstimateSettings::accepts`]: crate::photon::EstimateSettings::accepts
    pub fn k_nearest_where(
        &self,
        query: Vec3,
        max_dist2: f32,
        found: &mut KnnHeap,
        mut accept: impl FnMut(&T) -> bool,
    ) {
        found.clear(max_dist2.max(0.0));
        let nodes = &self.nodes[..];
        let n = nodes.len();
        if found.k == 0 || n == 0 || !query.is_finite() || !(max_dist2 >= 0.0) {
            return;
        }
        // Accept d² < limit; before the heap fills that means d² ≤ max_dist2.
        let mut limit = max_dist2.next_up();
        // Pending far children with the squared distance to their parent's split plane. A
        // node's own point is tested only after its near subtree (in-order, as Jensen's
        // post-order recursion): the leaves near the query fill the heap first, so the radius
        // shrinks before the nodes high up, far from the query, are considered.
        // One push per inner level: at most 31 < STACK_SIZE entries (n ≤ u32::MAX).
        let mut stack = [(0u32, 0f32); STACK_SIZE];
        let mut sp = 0usize;
        let mut i = 0usize;
        loop {
            // Descend towards the query, remembering the far children (`i < n` makes the
            // indexing below check-free).
            while i < n {
                let node = &nodes[i];
                let left = 2 * i + 1;
                if left >= n {
                    // A leaf.
                    let d2 = (query - node.position()).length_squared();
                    if d2 < limit && accept(node) {
                        limit = found.push(Neighbor { dist2: d2, index: i as u32 }, limit);
                    }
                    break;
                }
                prefetch_grandchildren(nodes, i);
                let d = coord(query - node.position(), node.split_axis());
                let (near, far) = if d < 0.0 { (left, left + 1) } else { (left + 1, left) };
                stack[sp] = (far as u32, d * d);
                sp += 1;
                i = near;
            }
            // Resume at the deepest pending node whose split plane is within the radius.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                let (far, plane2) = stack[sp];
                // The parent's point and everything beyond its plane are at least |d| away
                // (rounding is monotone, so fl(d)² never exceeds their computed d²): exact.
                if plane2 < limit {
                    let parent = (far as usize - 1) / 2;
                    let node = &nodes[parent];
                    let d2 = (query - node.position()).length_squared();
                    if d2 < limit && accept(node) {
                        limit = found.push(Neighbor { dist2: d2, index: parent as u32 }, limit);
                    }
                    i = far as usize;
                    break;
                }
            }
        }
    }

    /// Calls `f(index, squared distance)` for every point with squared distance at most
    /// `max_dist2` from `query`, in no particular order.
    pub fn for_each_index_within(&self, query: Vec3, max_dist2: f32, mut f: impl FnMut(u32, f32)) {
        let nodes = &self.nodes[..];
        let n = nodes.len();
        if n == 0 || !(max_dist2 >= 0.0) || !query.is_finite() {
            return;
        }
        let mut stack = [0u32; STACK_SIZE];
        let mut sp = 0usize;
        let mut i = 0usize;
        loop {
            while i < n {
                let node = &nodes[i];
                let diff = query - node.position();
                let d2 = diff.length_squared();
                if d2 <= max_dist2 {
                    f(i as u32, d2);
                }
                let left = 2 * i + 1;
                if left >= n {
                    break;
                }
                prefetch_grandchildren(nodes, i);
                let d = coord(diff, node.split_axis());
                let (near, far) = if d < 0.0 { (left, left + 1) } else { (left + 1, left) };
                if far < n && d * d <= max_dist2 {
                    stack[sp] = far as u32;
                    sp += 1;
                }
                i = near;
            }
            if sp == 0 {
                return;
            }
            sp -= 1;
            i = stack[sp] as usize;
        }
    }

    /// Calls `f(point, squared distance)` for every point with squared distance at most
    /// `max_dist2` from `query`, in no particular order.
    #[inline]
    pub fn for_each_within(&self, query: Vec3, max_dist2: f32, mut f: impl FnMut(&T, f32)) {
        let nodes = &self.nodes[..];
        self.for_each_index_within(query, max_dist2, |i, d2| f(&nodes[i as usize], d2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Heap index → in-order rank, computed by an explicit in-order walk.
    fn ranks_by_walk(n: usize) -> Vec<usize> {
        fn walk(i: usize, n: usize, next: &mut usize, out: &mut [usize]) {
            if i >= n {
                return;
            }
            walk(2 * i + 1, n, next, out);
            out[i] = *next;
            *next += 1;
            walk(2 * i + 2, n, next, out);
        }
        let mut out = vec![0; n];
        walk(0, n, &mut 0, &mut out);
        out
    }

    #[test]
    fn left_subtree_sizes_match_complete_trees() {
        for n in 1..600 {
            let walk = ranks_by_walk(n);
            for (i, &r) in walk.iter().enumerate() {
                assert_eq!(in_order_rank(i, n), r, "n {n}, node {i}");
            }
        }
        assert_eq!(left_subtree_size(2), 1);
        assert_eq!(left_subtree_size(3), 1);
        assert_eq!(left_subtree_size(4), 2);
        assert_eq!(left_subtree_size(7), 3);
        assert_eq!(left_subtree_size(8), 4);
        assert_eq!(left_subtree_size(1 << 20), (1 << 19));
    }

    #[derive(Clone, Debug)]
    struct P(Vec3, u8);
    impl KdPoint for P {
        fn position(&self) -> Vec3 {
            self.0
        }
        fn split_axis(&self) -> usize {
            self.1 as usize
        }
        fn set_split_axis(&mut self, axis: usize) {
            self.1 = axis as u8;
        }
    }

    /// Every node separates its subtrees on its axis, and the axis is that of largest extent.
    fn assert_is_kd_heap(t: &KdTree<P>) {
        let nodes = t.points();
        fn subtree(i: usize, n: usize, out: &mut Vec<usize>) {
            if i < n {
                out.push(i);
                subtree(2 * i + 1, n, out);
                subtree(2 * i + 2, n, out);
            }
        }
        for i in 0..nodes.len() {
            if 2 * i + 1 >= nodes.len() {
                continue;
            }
            let a = nodes[i].split_axis();
            let s = coord(nodes[i].0, a);
            let (mut l, mut r) = (vec![], vec![]);
            subtree(2 * i + 1, nodes.len(), &mut l);
            subtree(2 * i + 2, nodes.len(), &mut r);
            let mut b = Aabb::from_point(nodes[i].0);
            for &j in l.iter().chain(&r) {
                b.grow(nodes[j].0);
            }
            assert_eq!(b.max_axis(), a);
            assert!(l.iter().all(|&j| coord(nodes[j].0, a) <= s));
            assert!(r.iter().all(|&j| coord(nodes[j].0, a) >= s));
        }
    }

    #[test]
    fn build_yields_a_valid_kd_heap() {
        let mut s = crate::math::Sampler::new(3, 0, 0, 0);
        for n in [0, 1, 2, 3, 5, 16, 17, 100, 1000, 40_000] {
            let pts: Vec<P> =
                (0..n).map(|_| P(Vec3::new(s.next_1d(), 2.0 * s.next_1d(), 0.5 * s.next_1d()), 0)).collect();
            let t = KdTree::build(pts);
            assert_eq!(t.len(), n);
            if n <= 1000 {
                assert_is_kd_heap(&t);
            }
        }
    }

    #[test]
    fn non_finite_points_are_dropped() {
        let pts = vec![P(Vec3::ZERO, 0), P(Vec3::NAN, 0), P(Vec3::new(f32::INFINITY, 0.0, 0.0), 0), P(Vec3::ONE, 0)];
        let t = KdTree::build(pts);
        assert_eq!(t.len(), 2);
        let mut h = KnnHeap::new(4);
        t.k_nearest(Vec3::NAN, f32::INFINITY, &mut h);
        assert!(h.is_empty());
        t.k_nearest(Vec3::ZERO, f32::NAN, &mut h);
        assert!(h.is_empty());
        t.k_nearest(Vec3::ZERO, f32::INFINITY, &mut h);
        assert_eq!(h.len(), 2);
        let mut count = 0;
        t.for_each_within(Vec3::ZERO, f32::NAN, |_, _| count += 1);
        t.for_each_within(Vec3::NAN, 1.0, |_, _| count += 1);
        assert_eq!(count, 0);
    }

    #[test]
    fn knn_heap_tracks_the_farthest() {
        let mut h = KnnHeap::new(3);
        let mut limit = 10.0;
        for (i, d2) in [5.0, 1.0, 4.0].into_iter().enumerate() {
            limit = h.push(Neighbor { dist2: d2, index: i as u32 }, limit);
        }
        assert!(h.is_full());
        assert_eq!(limit, 5.0);
        limit = h.push(Neighbor { dist2: 2.0, index: 3 }, limit);
        assert_eq!(limit, 4.0);
        assert_eq!(h.search_radius2(), 4.0);
        h.sort();
        let d: Vec<f32> = h.neighbors().iter().map(|n| n.dist2).collect();
        assert_eq!(d, vec![1.0, 2.0, 4.0]);
        assert_eq!(h.farthest_slot(), Some(2));
        assert_eq!(h.search_radius2(), 4.0);
        // A huge k does not reserve memory for it; queries still return everything.
        let mut huge = KnnHeap::new(usize::MAX);
        let t = KdTree::build((0..10).map(|i| P(Vec3::splat(i as f32), 0)).collect());
        t.k_nearest(Vec3::ZERO, f32::INFINITY, &mut huge);
        assert_eq!((huge.len(), huge.is_full(), huge.search_radius2()), (10, false, f32::INFINITY));
        // k = 0 finds nothing.
        let mut none = KnnHeap::new(0);
        t.k_nearest(Vec3::ZERO, f32::INFINITY, &mut none);
        assert!(none.is_empty() && !none.is_full());
    }
}
