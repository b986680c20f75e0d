//! The spatial layer of the volumetric estimators (issue 17): a bounding-volume hierarchy over
//! primitives with extent — photon spheres of the beam radiance estimate, photon beams — and the
//! exact geometric tests a query segment makes against them.
//!
//! * [`BoundsBvh`]: a BVH over axis-aligned boxes (binned SAH on the boxes' centroids, at most
//!   [`MAX_LEAF`] primitives a leaf), queried with a segment: every primitive whose box the
//!   segment `o + t d, t ∈ [0, t_max]` meets is handed to a callback (with the rest of its leaf),
//!   which applies the exact test.
//!   The box query is conservative (it never misses a primitive that the exact test accepts);
//!   the tests below compare it with a brute-force scan.
//! * [`point_on_segment`]: a photon point with its own radius r met by a query segment — the
//!   point × beam ("beam radiance estimate") geometry of Jarosz, Zwicker & Jensen 2008, §4:
//!   the photon counts if its perpendicular distance to the query's line is below r and the foot
//!   of the perpendicular lies on the segment (t ∈ [0, t_max]): photons behind the ray's origin
//!   or beyond the segment's end do not count, even when their spheres reach over the ends.
//! * [`beam_on_segment`]: a photon beam (a segment with radius r) met by a query segment — the
//!   beam × beam geometry with the 1D blur of Jarosz, Nowrouzezahrai, Sadeghi & Jensen 2011,
//!   §5.2 (eq. 26 there): the contribution is evaluated at the pair of closest points of the two
//!   lines, which must lie on both segments, at a distance below r; its kernel is the 1D kernel
//!   over the distance (`Kernel::weight_1d`) divided by sin θ, θ the angle between the two
//!   directions (the Jacobian of (t_query, t_beam, u) → ℝ³). Parallel lines (sin θ below
//!   [`MIN_SIN_THETA`]) are skipped: the set has measure zero, and 1/sin θ would be unbounded.
//!   A beam whose closest point lies beyond its end contributes nothing even when its end lies
//!   within r of the query (the kernel's boundary; the estimate stays consistent as r → 0).
//!
//! The kernels are normalised over their own domains (`spatial::density`): the disc for point ×
//! beam, the segment for beam × beam, the ball for point × point; the tests check that each
//! estimate's expectation over uniformly placed photons equals the photon density it estimates.

use crate::geometry::Aabb;
use glam::Vec3;

/// Largest leaf.
pub const MAX_LEAF: usize = 4;
/// Beams more parallel to the query than this (sin θ) are skipped.
pub const MIN_SIN_THETA: f32 = 1e-4;
const BINS: usize = 12;
/// Below this depth nodes split by SAH; deeper ones by count at the median, so that the depth
/// stays below 62 for any input (a traversal stack of 64 suffices).
const MAX_SAH_DEPTH: usize = 30;

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: index of the first primitive in `order`; inner node: index of the second child
    /// (the first child follows the node).
    offset: u32,
    /// Primitives of a leaf, 0 for an inner node.
    count: u32,
}

/// A BVH over boxes, queried with segments (module documentation).
#[derive(Clone, Debug, Default)]
pub struct BoundsBvh {
    nodes: Vec<Node>,
    /// Primitive indices in leaf order.
    order: Vec<u32>,
}

impl BoundsBvh {
    /// Builds the hierarchy over `bounds` (primitive `i` has box `bounds[i]`; empty boxes are
    /// left out, so no query ever reports them).
    pub fn build(bounds: &[Aabb]) -> BoundsBvh {
        let mut bvh = BoundsBvh::default();
        bvh.rebuild(bounds);
        bvh.nodes.shrink_to_fit();
        bvh.order.shrink_to_fit();
        bvh
    }

    /// Replaces every stored primitive index `i` by `code(i)`: queries then hand `code(i)` to
    /// their callback (a caller's own 32-bit key for the primitive, so that it needs no index
    /// array of its own).
    pub fn remap(&mut self, mut code: impl FnMut(u32) -> u32) {
        for i in &mut self.order {
            *i = code(*i);
        }
    }

    /// [`BoundsBvh::build`] into this hierarchy's buffers (reused: a per-pass rebuild
    /// allocates only when a pass holds more primitives than any before it).
    pub fn rebuild(&mut self, bounds: &[Aabb]) {
        self.order.clear();
        self.order.extend((0..bounds.len() as u32).filter(|&i| !bounds[i as usize].is_empty()));
        self.nodes.clear();
        self.nodes.reserve(2 * self.order.len() / MAX_LEAF + 1);
        if !self.order.is_empty() {
            let n = self.order.len();
            build_node(bounds, &mut self.order, 0, n, 0, &mut self.nodes);
        }
    }

    /// Number of primitives held.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// Bytes held by the hierarchy (nodes and the primitive order, their capacity).
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>() + self.order.capacity() * 4
    }

    /// Calls `f` with every primitive whose box the segment `o + t d, t ∈ [0, t_max]` meets,
    /// each once (`d` need not be unit; `t_max` may be infinite); the other primitives of a leaf
    /// whose box is met come too, so the caller's exact test decides. Allocation-free.
    pub fn for_each_on_segment(&self, o: Vec3, d: Vec3, t_max: f32, mut f: impl FnMut(u32)) {
        if self.nodes.is_empty() || !(t_max >= 0.0) {
            return;
        }
        let inv = d.recip();
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let current = stack[top];
            let node = &self.nodes[current as usize];
            if !slab(&node.bounds, o, inv, t_max) {
                continue;
            }
            if node.count > 0 {
                let start = node.offset as usize;
                for &p in &self.order[start..start + node.count as usize] {
                    f(p);
                }
            } else {
                // The build bounds the depth by 62 (`MAX_SAH_DEPTH`, then median splits), and
                // a depth-first walk holds at most depth + 1 entries.
                stack[top] = node.offset;
                stack[top + 1] = current + 1;
                top += 2;
            }
        }
    }
}

/// Slab test of a box against the segment [0, t_max] (inclusive, so that boxes of zero extent
/// and segments that end on a face are met).
#[inline]
fn slab(b: &Aabb, o: Vec3, inv: Vec3, t_max: f32) -> bool {
    let t0 = (b.min - o) * inv;
    let t1 = (b.max - o) * inv;
    // NaN (0 · ∞ when the segment lies in a face's plane) is dropped by max/min.
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element().min(t_max);
    near <= far
}

fn build_node(bounds: &[Aabb], order: &mut [u32], start: usize, end: usize, depth: usize, nodes: &mut Vec<Node>) {
    let here = nodes.len();
    let mut b = Aabb::EMPTY;
    let mut cb = Aabb::EMPTY;
    for &i in &order[start..end] {
        b = b.union(&bounds[i as usize]);
        cb.grow(bounds[i as usize].center());
    }
    nodes.push(Node { bounds: b, offset: start as u32, count: (end - start) as u32 });
    let n = end - start;
    if n <= MAX_LEAF {
        return;
    }
    let axis = cb.max_axis();
    let (lo, hi) = (cb.min[axis], cb.max[axis]);
    if !(hi > lo) {
        // Every centroid in one place: split by count, so that no leaf grows without bound.
        let mid = start + n / 2;
        split(bounds, order, start, mid, end, here, depth, nodes);
        return;
    }
    if depth >= MAX_SAH_DEPTH {
        median_split(bounds, order, start, end, axis, here, depth, nodes);
        return;
    }
    // Binned SAH (Wald 2007): cost of each of the BINS − 1 planes.
    let scale = BINS as f32 / (hi - lo);
    let bin_of = |i: u32| (((bounds[i as usize].center()[axis] - lo) * scale) as usize).min(BINS - 1);
    let mut bin_bounds = [Aabb::EMPTY; BINS];
    let mut bin_count = [0usize; BINS];
    for &i in &order[start..end] {
        let k = bin_of(i);
        bin_bounds[k] = bin_bounds[k].union(&bounds[i as usize]);
        bin_count[k] += 1;
    }
    let mut right_area = [0.0f32; BINS];
    let mut right_count = [0usize; BINS];
    let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
    for k in (1..BINS).rev() {
        acc = acc.union(&bin_bounds[k]);
        cnt += bin_count[k];
        right_area[k] = acc.surface_area();
        right_count[k] = cnt;
    }
    let (mut best, mut best_cost) = (0usize, f32::INFINITY);
    let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
    for k in 1..BINS {
        acc = acc.union(&bin_bounds[k - 1]);
        cnt += bin_count[k - 1];
        if cnt == 0 || right_count[k] == 0 {
            continue;
        }
        let cost = acc.surface_area() * cnt as f32 + right_area[k] * right_count[k] as f32;
        if cost < best_cost {
            best_cost = cost;
            best = k;
        }
    }
    if best == 0 {
        median_split(bounds, order, start, end, axis, here, depth, nodes);
        return;
    }
    // Partition in place by bin.
    let slice = &mut order[start..end];
    let mut left = 0;
    for j in 0..slice.len() {
        if bin_of(slice[j]) < best {
            slice.swap(left, j);
            left += 1;
        }
    }
    split(bounds, order, start, start + left, end, here, depth, nodes);
}

#[allow(clippy::too_many_arguments)]
fn median_split(
    bounds: &[Aabb],
    order: &mut [u32],
    start: usize,
    end: usize,
    axis: usize,
    here: usize,
    depth: usize,
    nodes: &mut Vec<Node>,
) {
    let mid = start + (end - start) / 2;
    order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
        bounds[a as usize].center()[axis].total_cmp(&bounds[b as usize].center()[axis])
    });
    split(bounds, order, start, mid, end, here, depth, nodes);
}

#[allow(clippy::too_many_arguments)]
fn split(
    bounds: &[Aabb],
    order: &mut [u32],
    start: usize,
    mid: usize,
    end: usize,
    here: usize,
    depth: usize,
    nodes: &mut Vec<Node>,
) {
    nodes[here].count = 0;
    build_node(bounds, order, start, mid, depth + 1, nodes);
    nodes[here].offset = nodes.len() as u32;
    build_node(bounds, order, mid, end, depth + 1, nodes);
}

/// The box of a sphere (a photon point of radius `r`).
#[inline]
pub fn sphere_bounds(center: Vec3, r: f32) -> Aabb {
    Aabb { min: center - Vec3::splat(r), max: center + Vec3::splat(r) }
}

/// The box of a beam: the segment `o + t d, t ∈ [0, length]` (unit `d`) widened by `r`.
#[inline]
pub fn beam_bounds(o: Vec3, d: Vec3, length: f32, r: f32) -> Aabb {
    let e = o + d * length;
    Aabb { min: o.min(e) - Vec3::splat(r), max: o.max(e) + Vec3::splat(r) }
}

/// A photon point met by a query segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointHit {
    /// Distance along the query to the foot of the perpendicular.
    pub t: f32,
    /// Squared perpendicular distance (for the 2D kernel).
    pub d2: f32,
}

/// A photon at `p` with radius `r` against the query `o + t d`, `t ∈ [0, t_max]`, unit `d`
/// (module documentation): `Some` when the foot of the perpendicular lies on the segment and
/// the perpendicular distance is below `r`.
#[inline]
pub fn point_on_segment(p: Vec3, r: f32, o: Vec3, d: Vec3, t_max: f32) -> Option<PointHit> {
    let op = p - o;
    let t = op.dot(d);
    if !(t >= 0.0 && t <= t_max) {
        return None;
    }
    let d2 = (op - d * t).length_squared();
    if d2 < r * r {
        Some(PointHit { t, d2 })
    } else {
        None
    }
}

/// A photon beam met by a query segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamHit {
    /// Distance along the query to its closest point to the beam's line.
    pub t_query: f32,
    /// Distance along the beam from its start to its closest point to the query's line.
    pub t_beam: f32,
    /// Distance between the two closest points (for the 1D kernel).
    pub distance: f32,
    /// sin θ of the angle between the two directions (the kernel divides by it).
    pub sin_theta: f32,
}

/// The beam `b_o + s b_d`, `s ∈ [0, b_len]` with radius `r` against the query `o + t d`,
/// `t ∈ [0, t_max]` (both directions unit; module documentation).
#[inline]
pub fn beam_on_segment(b_o: Vec3, b_d: Vec3, b_len: f32, r: f32, o: Vec3, d: Vec3, t_max: f32) -> Option<BeamHit> {
    let cross = d.cross(b_d);
    let sin2 = cross.length_squared();
    if !(sin2 > MIN_SIN_THETA * MIN_SIN_THETA) {
        return None;
    }
    // Closest points of two lines: with w = o − b_o, b = d·b_d,
    // t = (b (b_d·w) − d·w) / (1 − b²), s = ((b_d·w) − b (d·w)) / (1 − b²); 1 − b² = |d × b_d|².
    let w = o - b_o;
    let b = d.dot(b_d);
    let dw = d.dot(w);
    let ew = b_d.dot(w);
    let t = (b * ew - dw) / sin2;
    let s = (ew - b * dw) / sin2;
    if !(t >= 0.0 && t <= t_max && s >= 0.0 && s <= b_len) {
        return None;
    }
    // The distance along the common perpendicular: |w · (d × b_d)| / |d × b_d|, exact for the
    // closest points and better conditioned than subtracting them.
    let sin_theta = sin2.sqrt();
    let distance = w.dot(cross).abs() / sin_theta;
    if distance < r {
        Some(BeamHit { t_query: t, t_beam: s, distance, sin_theta })
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::warp::square_to_uniform_sphere;
    use crate::math::Sampler;
    use crate::spatial::Kernel;

    fn rand3(s: &mut Sampler, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(s.next_1d(), s.next_1d(), s.next_1d()) * (hi - lo) + Vec3::splat(lo)
    }

    #[test]
    fn segment_query_reports_exactly_the_boxes_it_meets() {
        let mut s = Sampler::from_seed(7, 1);
        let boxes: Vec<Aabb> = (0..3000)
            .map(|i| {
                if i % 97 == 0 {
                    return Aabb::EMPTY;
                }
                let c = rand3(&mut s, -4.0, 4.0);
                let e = rand3(&mut s, 0.0, 0.3) * if i % 5 == 0 { 6.0 } else { 1.0 };
                Aabb { min: c - e, max: c + e }
            })
            .collect();
        let bvh = BoundsBvh::build(&boxes);
        assert_eq!(bvh.len(), boxes.iter().filter(|b| !b.is_empty()).count());
        let mut total = 0;
        for q in 0..400 {
            let o = rand3(&mut s, -5.0, 5.0);
            let mut d = square_to_uniform_sphere(s.next_2d());
            if q % 7 == 0 {
                d = Vec3::X; // axis-aligned: infinite reciprocals in two axes
            }
            let t_max = if q % 11 == 0 { f32::INFINITY } else { 6.0 * s.next_1d() };
            let mut got = Vec::new();
            bvh.for_each_on_segment(o, d, t_max, |p| got.push(p));
            got.sort_unstable();
            let inv = d.recip();
            let want: Vec<u32> = (0..boxes.len() as u32)
                .filter(|&i| !boxes[i as usize].is_empty() && slab(&boxes[i as usize], o, inv, t_max))
                .collect();
            // Conservative: every box the segment meets is reported (the rest of its leaf may
            // come too; the exact test follows), each once.
            let mut dedup = got.clone();
            dedup.dedup();
            assert_eq!(dedup.len(), got.len(), "query {q}: a primitive reported twice");
            assert!(want.iter().all(|w| got.binary_search(w).is_ok()), "query {q}: a met box was not reported");
            assert!(
                got.len() <= want.len() * MAX_LEAF + 8 * MAX_LEAF,
                "query {q}: {} reported for {} met",
                got.len(),
                want.len()
            );
            total += want.len();
        }
        assert!(total > 1000, "the queries met too few boxes to test anything: {total}");
    }

    #[test]
    fn coincident_boxes_still_build_bounded_leaves() {
        let boxes = vec![sphere_bounds(Vec3::ONE, 0.1); 1000];
        let bvh = BoundsBvh::build(&boxes);
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= MAX_LEAF));
        let mut n = 0;
        bvh.for_each_on_segment(Vec3::ZERO, Vec3::ONE.normalize(), 10.0, |_| n += 1);
        assert_eq!(n, 1000);
        assert!(BoundsBvh::build(&[]).is_empty());
    }

    #[test]
    fn points_behind_the_origin_or_beyond_the_end_do_not_count() {
        let (o, d) = (Vec3::ZERO, Vec3::X);
        // Sphere reaching over the origin, centre behind it.
        assert_eq!(point_on_segment(Vec3::new(-0.05, 0.0, 0.0), 0.1, o, d, 1.0), None);
        // Centre beyond the segment's end, sphere reaching over it.
        assert_eq!(point_on_segment(Vec3::new(1.05, 0.0, 0.0), 0.1, o, d, 1.0), None);
        // On the segment, inside and outside the radius.
        let h = point_on_segment(Vec3::new(0.5, 0.06, 0.0), 0.1, o, d, 1.0).unwrap();
        assert!((h.t - 0.5).abs() < 1e-6 && (h.d2 - 0.0036).abs() < 1e-6);
        assert_eq!(point_on_segment(Vec3::new(0.5, 0.0, 0.11), 0.1, o, d, 1.0), None);
        // An infinite segment takes everything in front.
        assert!(point_on_segment(Vec3::new(1e6, 0.0, 0.0), 0.1, o, d, f32::INFINITY).is_some());
    }

    #[test]
    fn beam_geometry_parallel_ending_inside_and_oblique() {
        let (o, d) = (Vec3::ZERO, Vec3::X);
        // Perpendicular beam crossing the query at x = 0.5, 0.04 above it.
        let b_o = Vec3::new(0.5, -1.0, 0.04);
        let h = beam_on_segment(b_o, Vec3::Y, 2.0, 0.1, o, d, 1.0).unwrap();
        assert!((h.t_query - 0.5).abs() < 1e-6 && (h.t_beam - 1.0).abs() < 1e-6);
        assert!((h.distance - 0.04).abs() < 1e-6 && (h.sin_theta - 1.0).abs() < 1e-6);
        // Parallel beam within the radius: skipped (measure zero, unbounded 1/sin θ).
        assert_eq!(beam_on_segment(Vec3::new(0.0, 0.01, 0.0), Vec3::X, 1.0, 0.1, o, d, 1.0), None);
        assert_eq!(beam_on_segment(Vec3::new(0.0, 0.01, 0.0), -Vec3::X, 1.0, 0.1, o, d, 1.0), None);
        // A beam ending inside the kernel, before its closest point: no contribution.
        assert_eq!(beam_on_segment(b_o, Vec3::Y, 0.97, 0.1, o, d, 1.0), None);
        // A beam starting after the query's end or crossing behind its origin.
        assert_eq!(beam_on_segment(Vec3::new(1.05, -1.0, 0.0), Vec3::Y, 2.0, 0.1, o, d, 1.0), None);
        assert_eq!(beam_on_segment(Vec3::new(-0.05, -1.0, 0.0), Vec3::Y, 2.0, 0.1, o, d, 1.0), None);
        // Oblique: 30° to the query, crossing at x = 0.3, 0.05 off the query's line.
        let bd = Vec3::new(30f32.to_radians().cos(), 30f32.to_radians().sin(), 0.0);
        let b_o = Vec3::new(0.3, 0.0, 0.05) - bd * 0.5;
        let h = beam_on_segment(b_o, bd, 1.0, 0.1, o, d, 1.0).unwrap();
        assert!((h.sin_theta - 0.5).abs() < 1e-5, "{h:?}");
        assert!((h.t_query - 0.3).abs() < 1e-5 && (h.t_beam - 0.5).abs() < 1e-5 && (h.distance - 0.05).abs() < 1e-5);
    }

    /// Mean and standard error of the mean of `n` independent values.
    fn mean_sem(v: &[f64]) -> (f64, f64) {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
        (m, (var / n).sqrt())
    }

    /// The beam radiance estimate's kernel: over photons placed uniformly with density ρ, the
    /// expectation of Σ K₂(d_i) over the photons met by a segment of length s is ρ s.
    #[test]
    fn point_beam_estimate_of_a_uniform_density_is_unbiased() {
        let (n, r, s_len) = (50_000usize, 0.2f32, 1.0f32);
        let rho = n as f64 / 8.0; // photons in [−1, 1]³
        let mut trials = Vec::new();
        let mut s = Sampler::from_seed(11, 3);
        for _ in 0..40 {
            let pts: Vec<Vec3> = (0..n).map(|_| rand3(&mut s, -1.0, 1.0)).collect();
            let bvh = BoundsBvh::build(&pts.iter().map(|&p| sphere_bounds(p, r)).collect::<Vec<_>>());
            let o = Vec3::new(-0.5, 0.0, 0.0);
            let mut sum = 0.0f64;
            bvh.for_each_on_segment(o, Vec3::X, s_len, |i| {
                if let Some(h) = point_on_segment(pts[i as usize], r, o, Vec3::X, s_len) {
                    sum += Kernel::Gaussian.weight(h.d2, r * r) as f64;
                }
            });
            trials.push(sum / (rho * s_len as f64));
        }
        let (m, sem) = mean_sem(&trials);
        assert!((m - 1.0).abs() < 4.0 * sem + 1e-3, "E[estimate]/truth = {m} ± {sem}");
        // The same sum with the 3D kernel in place of the 2D one is off by far more than the
        // noise: the test sees a wrong normalisation.
        assert!(sem < 0.012, "noise too large to judge a normalisation: {sem}");
    }

    /// The beam × beam estimate's kernel: over beams placed uniformly (length per volume L_V),
    /// the expectation of Σ k₁(u)/sin θ over the beams met by a segment of length s is L_V s.
    #[test]
    fn beam_beam_estimate_of_a_uniform_density_is_unbiased() {
        let (n, r, len, s_len) = (16_000usize, 0.2f32, 1.0f32, 1.0f32);
        // Beam starts uniform in [−2, 2]³; the query lies more than one beam length inside.
        let l_v = n as f64 * len as f64 / 64.0;
        let mut trials = Vec::new();
        let mut s = Sampler::from_seed(5, 9);
        for _ in 0..60 {
            let beams: Vec<(Vec3, Vec3)> =
                (0..n).map(|_| (rand3(&mut s, -2.0, 2.0), square_to_uniform_sphere(s.next_2d()))).collect();
            let bvh = BoundsBvh::build(&beams.iter().map(|&(bo, bd)| beam_bounds(bo, bd, len, r)).collect::<Vec<_>>());
            let o = Vec3::new(-0.5, 0.0, 0.0);
            let mut sum = 0.0f64;
            bvh.for_each_on_segment(o, Vec3::X, s_len, |i| {
                let (bo, bd) = beams[i as usize];
                if let Some(h) = beam_on_segment(bo, bd, len, r, o, Vec3::X, s_len) {
                    sum += (Kernel::Constant.weight_1d(h.distance, r) / h.sin_theta) as f64;
                }
            });
            trials.push(sum / (l_v * s_len as f64));
        }
        let (m, sem) = mean_sem(&trials);
        assert!((m - 1.0).abs() < 4.0 * sem + 1e-3, "E[estimate]/truth = {m} ± {sem}");
        assert!(sem < 0.02, "noise too large to judge a normalisation: {sem}");
    }
}
