//! A bounding-volume hierarchy over footprints: records that cover a ball (centre, radius),
//! queried for every record whose ball contains a point. The photon-differential caustic
//! estimate ([`crate::photon::differential`]) gathers with it every photon whose elliptical
//! footprint may cover a shading point: each photon's ball is the one its ellipse's major
//! semi-axis spans, so unlike a k-nearest or fixed-radius query the search radius is the
//! *record's*, not the query's.
//!
//! Layout: the records are reordered at build time; nodes (32 bytes) hold their box and either
//! the range of their records (a leaf of at most [`LEAF_SIZE`]) or the index of their second
//! child (the first follows the node). Splits are at the median of the centres along the
//! longest axis of the centres' box, so the depth is ⌈log₂(n / LEAF_SIZE)⌉ and a query's
//! stack (fixed, [`MAX_DEPTH`]) needs no allocation. About 0.5 nodes per record:
//! 16 bytes per record on top of the records.

use crate::math::capacity_with_headroom;
use glam::Vec3;

/// A record covering a ball.
pub trait Footprint {
    fn center(&self) -> Vec3;
    /// Radius of the ball the record may cover (≥ 0, finite).
    fn radius(&self) -> f32;
}

/// Records per leaf, at most.
pub const LEAF_SIZE: usize = 4;
/// Deepest node (median splits halve the records: 2⁶⁰ records would be needed to reach it).
pub const MAX_DEPTH: usize = 60;

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: Vec3,
    /// Leaf: first record. Inner node: index of the second child.
    first: u32,
    hi: Vec3,
    /// Leaf: record count (> 0). Inner node: 0.
    count: u32,
}

/// The hierarchy (module documentation).
#[derive(Clone, Debug, Default)]
pub struct FootprintBvh<T> {
    items: Vec<T>,
    nodes: Vec<Node>,
}

impl<T: Footprint> FootprintBvh<T> {
    pub fn build(mut items: Vec<T>) -> FootprintBvh<T> {
        let mut nodes = Vec::with_capacity(items.len() / 2 + 1);
        if !items.is_empty() {
            build_node(&mut items, 0, &mut nodes, 0);
        }
        FootprintBvh { items, nodes }
    }

    /// Rebuilds the hierarchy over `items`, taking them without a copy: `items` gets this
    /// hierarchy's old record buffer back, emptied, so a progressive pass that refills it and
    /// rebuilds every pass allocates nothing once both buffers have reached their peak size
    /// (the node array grows with [`capacity_with_headroom`]).
    pub fn rebuild(&mut self, items: &mut Vec<T>) {
        std::mem::swap(&mut self.items, items);
        items.clear();
        self.nodes.clear();
        let want = self.items.len() / 2 + 1;
        if want > self.nodes.capacity() {
            self.nodes.reserve_exact(capacity_with_headroom(want));
        }
        if !self.items.is_empty() {
            build_node(&mut self.items, 0, &mut self.nodes, 0);
        }
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The records in build order.
    pub fn items(&self) -> &[T] {
        &self.items
    }

    /// Heap bytes held (capacity).
    pub fn memory_bytes(&self) -> usize {
        self.items.capacity() * std::mem::size_of::<T>() + self.nodes.capacity() * std::mem::size_of::<Node>()
    }

    /// Calls `f` for every record whose ball contains `x` (boundary included), in no
    /// particular but a fixed order.
    #[inline]
    pub fn for_each_covering(&self, x: Vec3, mut f: impl FnMut(&T)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; MAX_DEPTH + 2];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let i = stack[top];
            let node = &self.nodes[i as usize];
            if x.cmplt(node.lo).any() || x.cmpgt(node.hi).any() {
                continue;
            }
            if node.count > 0 {
                let first = node.first as usize;
                for item in &self.items[first..first + node.count as usize] {
                    let r = item.radius();
                    if (x - item.center()).length_squared() <= r * r {
                        f(item);
                    }
                }
            } else {
                // Children: this node + 1 and `first`; the build bounds the depth, so the
                // stack (MAX_DEPTH + 2 entries) cannot overflow.
                stack[top] = node.first;
                stack[top + 1] = i + 1;
                top += 2;
            }
        }
    }
}

/// Builds the node for `items` (records `offset ..` of the whole array) and its subtree;
/// returns the node's index.
fn build_node<T: Footprint>(items: &mut [T], offset: usize, nodes: &mut Vec<Node>, depth: usize) -> usize {
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let (mut clo, mut chi) = (lo, hi);
    for it in items.iter() {
        let (c, r) = (it.center(), it.radius());
        lo = lo.min(c - Vec3::splat(r));
        hi = hi.max(c + Vec3::splat(r));
        clo = clo.min(c);
        chi = chi.max(c);
    }
    let index = nodes.len();
    nodes.push(Node { lo, first: offset as u32, hi, count: items.len() as u32 });
    if items.len() <= LEAF_SIZE || depth >= MAX_DEPTH {
        return index;
    }
    let extent = chi - clo;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| a.center()[axis].total_cmp(&b.center()[axis]));
    let (left, right) = items.split_at_mut(mid);
    build_node(left, offset, nodes, depth + 1);
    let second = build_node(right, offset + mid, nodes, depth + 1);
    nodes[index].first = second as u32;
    nodes[index].count = 0;
    index
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    #[derive(Clone, Copy, Debug, PartialEq)]
    struct Ball(Vec3, f32, u32);
    impl Footprint for Ball {
        fn center(&self) -> Vec3 {
            self.0
        }
        fn radius(&self) -> f32 {
            self.1
        }
    }

    /// Every query finds exactly the balls a brute-force scan finds.
    #[test]
    fn finds_exactly_the_covering_balls() {
        let mut rng = Sampler::new(3, 0, 0, 0);
        let balls: Vec<Ball> = (0..2000)
            .map(|i| {
                let c = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d() * 0.1);
                Ball(c, 0.002 + 0.05 * rng.next_1d().powi(4), i)
            })
            .collect();
        let bvh = FootprintBvh::build(balls.clone());
        assert_eq!(bvh.len(), balls.len());
        let mut total = 0;
        for _ in 0..500 {
            let x = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d() * 0.1);
            let mut found = Vec::new();
            bvh.for_each_covering(x, |b| found.push(b.2));
            found.sort_unstable();
            let mut want: Vec<u32> =
                balls.iter().filter(|b| (x - b.0).length_squared() <= b.1 * b.1).map(|b| b.2).collect();
            want.sort_unstable();
            assert_eq!(found, want);
            total += want.len();
        }
        assert!(total > 100, "the test must exercise hits ({total})");
        let empty: FootprintBvh<Ball> = FootprintBvh::build(Vec::new());
        empty.for_each_covering(Vec3::ZERO, |_| panic!("empty"));
        // A rebuild over other records is the hierarchy built afresh over them.
        let mut again = bvh.clone();
        let mut some = balls[..700].to_vec();
        again.rebuild(&mut some);
        assert!(some.is_empty(), "the old records come back emptied");
        let fresh = FootprintBvh::build(balls[..700].to_vec());
        assert_eq!(again.items(), fresh.items());
        for _ in 0..100 {
            let x = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d() * 0.1);
            let (mut a, mut b) = (Vec::new(), Vec::new());
            again.for_each_covering(x, |r| a.push(r.2));
            fresh.for_each_covering(x, |r| b.push(r.2));
            assert_eq!(a, b);
        }
        again.rebuild(&mut Vec::new());
        again.for_each_covering(Vec3::ZERO, |_| panic!("empty after rebuild"));
    }
}
