//! A spatial hash grid for fixed-radius queries over points (visible points or photons):
//! shared by every progressive method and later by VCM's vertex merging (SmallVCM's
//! `hashgrid.hxx`: cells of one edge, cell → bucket by hashing, queries through a callback).
//!
//! * **Layout.** The points are copied in bucket order — each position next to its original
//!   index, as four arrays x, y, z, index (16 bytes a point) — so a query streams through
//!   contiguous memory and tests four points at once with SIMD. `cell_start[b]` is the first slot
//!   of bucket `b` (`cell_start[b + 1]` its end); the table has a power-of-two length ≥ the
//!   number of points, so memory is proportional to the points.
//! * **Cells.** Integer cell coordinates are `trunc((p − min) / cell_size)` relative to the
//!   bounds' minimum, clamped to `[0, max_cell]` (so huge coordinates saturate at the i32 range
//!   instead of overflowing). Large tables hash 4×4×4 *bricks* of cells (Teschner et al. 2003,
//!   "Optimized spatial hashing for collision detection of deformable objects", finished by a
//!   Fibonacci multiply) and give the cells of a brick consecutive buckets, so the cells of one
//!   query sit in a few runs of memory rather than one random place each.
//! * **Build.** A counting sort by bucket, stable in the original index: hash per point →
//!   counts → prefix sums → scatter. Above [`PARALLEL_BUILD_THRESHOLD`] points it runs in two
//!   parallel passes (an MSD radix step): each chunk of the input is partitioned, with its
//!   buckets, by the top bits of the bucket into super-buckets; then each super-bucket (a
//!   contiguous table slice and run of slots, which fit in cache) is counting-sorted on its own,
//!   reading its part of every chunk in chunk order. A stable sort has one result, so the order
//!   is the same for any thread count. Rebuilding reuses every buffer (their capacity only grows
//!   to the largest build seen).
//! * **No double reports.** Two cells of one query box may hash to the same bucket. A bucket
//!   whose points all lie in one cell (the common case: far fewer occupied cells than buckets) is
//!   flagged *pure* at build time; visiting cell `c`, a pure bucket is scanned only if its first
//!   point's cell is `c` (one cell computation per bucket, none per point), so it is scanned at
//!   most once. In a *mixed* bucket each point that passes the distance test is reported only if
//!   its own cell is `c`. This beats storing a cell key per point: no extra bytes per point
//!   (16 instead of 20–28) and no per-candidate comparison in pure buckets.
//! * **Queries.** Every cell of the sphere's bounding box is visited (for radii above ~1.5 cells
//!   only the rows that can reach the sphere, and the x-range of each row that can); when the
//!   box holds more cells than a quarter of the points, all points are scanned linearly instead,
//!   so a query costs at most O(n) however large the radius. Squared distances are computed as
//!   `(p − query).length_squared()` would and compared with `d² < radius²`, so the answer is the
//!   brute-force answer. [`HashGrid::for_each_within`] reports original indices;
//!   [`HashGrid::for_each_slot_within`] reports slots, for data gathered into slot order by
//!   [`HashGrid::gather`] — a callback that reads each point's data (a photon's flux) then reads
//!   memory next to the last point's instead of one random place per point, which on 10⁶
//!   photons is most of a query's time (`benches/hash_grid.rs`).
//! * **Latency.** A query box of at most 2×2×2 cells (the usual one) reads every cell's bucket
//!   range first and prefetches each non-empty bucket's first point, then scans, so the cache
//!   misses of its cells overlap; [`HashGrid::for_each_slot_within_hinted`] also names each
//!   bucket's first slot to the caller, which prefetches its own slot-order data (VCM's merge
//!   records).
//! * **Cell size.** Cells of 2r (SmallVCM) visit 2×2×2 cells, of r 3×3×3 with fewer candidates;
//!   on 10⁶ photons both run at about the same speed (`bench/RESULTS.md`, "Hash grid").
//!
//! Files: this one (layout, cells and hashing, the grid's state and accessors),
//! `hashgrid/build.rs` (bounds, the counting sort, `gather`) and `hashgrid/query.rs` (queries).

mod build;
mod query;

use crate::math::{capacity_with_headroom, prefetch};
use glam::{IVec3, Vec3, Vec4};
use rayon::prelude::*;

/// Inputs with more points than this are built in parallel.
pub const PARALLEL_BUILD_THRESHOLD: usize = 1 << 16;

/// Largest number of points in one grid (the top bit of a table entry is the mixed flag); points
/// beyond it are ignored.
pub const MAX_POINTS: usize = (1 << 31) - 1;

const MIXED: u32 = 1 << 31;
const START_MASK: u32 = !MIXED;

/// Super-buckets of the parallel build hold at least this many buckets (a 16 KiB table slice)…
const MIN_BUCKETS_PER_SUPER: u32 = 12;
/// …and there are at most 2¹⁰ of them.
const MAX_SUPER_BITS: u32 = 10;
/// Points per chunk of the parallel partition (at least), and the most chunks.
const MIN_CHUNK: usize = 1 << 14;
const MAX_CHUNKS: usize = 64;

/// A query box with more than `len / LINEAR_SCAN_DIVISOR` cells scans all points instead.
const LINEAR_SCAN_DIVISOR: u64 = 4;

/// Query boxes of at most this many cells are visited in two passes
/// ([`HashGrid::query_small_box`]).
const SMALL_BOX_CELLS: usize = 8;

/// Relative widening of the query box: a point with computed d² < r² has |p − q| ≤ r(1 + 2⁻²¹)
/// per axis, and the box corners q ± r are rounded by at most 2⁻²⁴ · (|q| + r); 2⁻¹⁹ covers both.
const BOX_SLACK: f32 = 1.0 / (1 << 19) as f32;

/// A point in bucket order: its position and its index in the slice given to the build.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Entry {
    pub position: Vec3,
    pub index: u32,
}

/// Entries tested at once by a query (one SIMD lane each).
const LANES: usize = 4;

/// The stored points, structure of arrays (x, y, z and original index per slot), each padded
/// with `LANES − 1` dummies (NaN positions) so that a query can load `LANES` slots from any slot
/// below the length; plus the same data as one 16-byte record per slot (`aos`: x, y, z and the
/// index's bits), so that a bucket of a few points — the common case with cells of two radii —
/// costs one cache line instead of one per array.
#[derive(Clone, Debug, Default)]
struct Points {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    index: Vec<u32>,
    aos: Vec<[f32; 4]>,
}

impl Points {
    /// Makes room for `n` points: the build writes every one of the first `n` slots, so only
    /// the `LANES − 1` dummies after them are (re)written here, not the whole arrays.
    fn reset(&mut self, n: usize) {
        const DUMMY: [f32; 4] = [f32::NAN, f32::NAN, f32::NAN, f32::from_bits(u32::MAX)];
        for v in [&mut self.x, &mut self.y, &mut self.z] {
            resize_uncleared(v, n + LANES - 1, f32::NAN);
            v[n..].fill(f32::NAN);
        }
        resize_uncleared(&mut self.index, n + LANES - 1, u32::MAX);
        self.index[n..].fill(u32::MAX);
        resize_uncleared(&mut self.aos, n + LANES - 1, DUMMY);
        self.aos[n..].fill(DUMMY);
    }

    fn view(&mut self, n: usize) -> PointsMut<'_> {
        PointsMut {
            x: &mut self.x[..n],
            y: &mut self.y[..n],
            z: &mut self.z[..n],
            index: &mut self.index[..n],
            aos: &mut self.aos[..n],
        }
    }

    #[inline(always)]
    fn position(&self, slot: usize) -> Vec3 {
        let a = &self.aos[slot];
        Vec3::new(a[0], a[1], a[2])
    }

    #[inline(always)]
    fn index_of(&self, slot: usize) -> u32 {
        self.aos[slot][3].to_bits()
    }

    fn capacity_bytes(&self) -> usize {
        (self.x.capacity() + self.y.capacity() + self.z.capacity() + self.index.capacity()) * 4
            + self.aos.capacity() * 16
    }
}

/// A mutable range of [`Points`] (one super-bucket's slots during a build).
struct PointsMut<'a> {
    x: &'a mut [f32],
    y: &'a mut [f32],
    z: &'a mut [f32],
    index: &'a mut [u32],
    aos: &'a mut [[f32; 4]],
}

impl<'a> PointsMut<'a> {
    fn split_at(self, mid: usize) -> (PointsMut<'a>, PointsMut<'a>) {
        let (x0, x1) = self.x.split_at_mut(mid);
        let (y0, y1) = self.y.split_at_mut(mid);
        let (z0, z1) = self.z.split_at_mut(mid);
        let (i0, i1) = self.index.split_at_mut(mid);
        let (a0, a1) = self.aos.split_at_mut(mid);
        (PointsMut { x: x0, y: y0, z: z0, index: i0, aos: a0 }, PointsMut { x: x1, y: y1, z: z1, index: i1, aos: a1 })
    }

    fn empty() -> PointsMut<'a> {
        PointsMut { x: &mut [], y: &mut [], z: &mut [], index: &mut [], aos: &mut [] }
    }

    #[inline(always)]
    fn set(&mut self, slot: usize, e: Entry) {
        self.x[slot] = e.position.x;
        self.y[slot] = e.position.y;
        self.z[slot] = e.position.z;
        self.index[slot] = e.index;
        self.aos[slot] = [e.position.x, e.position.y, e.position.z, f32::from_bits(e.index)];
    }

    #[inline(always)]
    fn position(&self, slot: usize) -> Vec3 {
        Vec3::new(self.x[slot], self.y[slot], self.z[slot])
    }

    fn len(&self) -> usize {
        self.x.len()
    }
}

/// Points bucketed by the hash of their cell (cell edge set at build time). Rebuilding reuses
/// every allocation; queries allocate nothing.
#[derive(Clone, Debug, Default)]
pub struct HashGrid {
    /// Points in bucket order.
    points: Points,
    len: usize,
    /// Table length + 1 prefix sums; bit 31 of `cell_start[b]` flags a mixed bucket `b`.
    cell_start: Vec<u32>,
    /// log2 of the table length.
    table_bits: u32,
    /// Cap on the table length (0: none); a small cap forces collisions.
    max_table_len: usize,
    origin: Vec3,
    inv_cell: f32,
    cell_size: f32,
    max_cell: IVec3,
    /// Bounds of the finite points (empty when there are none).
    lower: Vec3,
    upper: Vec3,
    // Build scratch, kept for reuse: each point's bucket (aligned with `scratch` in a parallel
    // build), the points partitioned by super-bucket, per-chunk super-bucket starts.
    bucket: Vec<u32>,
    scratch: Vec<Entry>,
    histogram: Vec<u32>,
    super_start: Vec<u32>,
}

/// Grows `v` to `len` elements of `value` without ever shrinking its allocation. When it must
/// grow, it reserves [`capacity_with_headroom`]: point counts fluctuate from pass to pass.
fn reset<T: Clone>(v: &mut Vec<T>, len: usize, value: T) {
    v.clear();
    if v.capacity() < len {
        v.reserve_exact(capacity_with_headroom(len));
    }
    v.resize(len, value);
}

/// [`reset`] for a buffer whose first `len` elements the build overwrites all: the length is
/// set (with the same headroom on growth) but the elements kept are not rewritten, which for
/// the point arrays and the build scratch saves writing ~56 bytes a point per build.
fn resize_uncleared<T: Clone>(v: &mut Vec<T>, len: usize, value: T) {
    if v.capacity() < len {
        v.reserve_exact(capacity_with_headroom(len) - v.len());
    }
    v.truncate(len);
    v.resize(len, value);
}

/// Cells per brick edge, as a shift: bricks of 4×4×4 cells.
const BRICK_SHIFT: i32 = 2;
const BRICK_MASK: i32 = (1 << BRICK_SHIFT) - 1;
/// Bits of the bucket taken by the cell's place in its brick.
const LOCAL_BITS: u32 = 3 * BRICK_SHIFT as u32;
/// Tables smaller than 2^MIN_BRICK_TABLE_BITS hash single cells.
const MIN_BRICK_TABLE_BITS: u32 = 12;

/// The bucket of cell `c` in a table of 2^bits buckets (`bits` ≤ 31). Large tables hash 4×4×4
/// *bricks* of cells and give the 64 cells of a brick 64 consecutive buckets (x fastest): the
/// cells of one query then lie in a few contiguous runs of memory instead of one random place
/// each, which is what a query's time is made of. Collisions only happen between bricks, so the
/// load per bucket is the same as hashing cells.
#[inline(always)]
fn bucket_of_cell(c: IVec3, bits: u32) -> usize {
    if bits < MIN_BRICK_TABLE_BITS {
        return hash_cell(c, bits);
    }
    let local = (c.x & BRICK_MASK) | (c.y & BRICK_MASK) << BRICK_SHIFT | (c.z & BRICK_MASK) << (2 * BRICK_SHIFT);
    (hash_cell(c >> BRICK_SHIFT, bits - LOCAL_BITS) << LOCAL_BITS) | local as usize
}

/// Teschner et al. 2003 cell hash, then a Fibonacci multiply; the top `bits` bits index a table
/// of 2^bits buckets (`bits` ≤ 31).
#[inline(always)]
fn hash_cell(c: IVec3, bits: u32) -> usize {
    let h = (c.x as u32).wrapping_mul(73_856_093)
        ^ (c.y as u32).wrapping_mul(19_349_663)
        ^ (c.z as u32).wrapping_mul(83_492_791);
    let m = h.wrapping_mul(0x9E37_79B9);
    (((m as u64) << bits) >> 32) as usize
}

/// Smallest `bits` with 2^bits ≥ n (n ≥ 1).
fn table_bits_for(n: usize) -> u32 {
    n.max(1).next_power_of_two().trailing_zeros()
}

/// The cell parameters of a build, shared (by reference) with the build's parallel tasks.
#[derive(Clone, Copy, Debug)]
struct CellMap {
    origin: Vec3,
    inv_cell: f32,
    max_cell: IVec3,
    table_bits: u32,
}

impl CellMap {
    /// Integer cell of `p`: trunc((p − origin) · inv_cell), clamped to [0, max_cell]. Monotone in
    /// each coordinate (so the cells of a query box's corners bound the cells of its points);
    /// `as` saturates huge values and maps NaN to 0, so it never fails.
    #[inline(always)]
    fn cell_of(&self, p: Vec3) -> IVec3 {
        let u = (p - self.origin) * self.inv_cell;
        IVec3::new(u.x as i32, u.y as i32, u.z as i32).clamp(IVec3::ZERO, self.max_cell)
    }

    #[inline(always)]
    fn bucket_of_cell(&self, c: IVec3) -> usize {
        bucket_of_cell(c, self.table_bits)
    }
}

impl HashGrid {
    pub fn new() -> HashGrid {
        HashGrid::default()
    }

    /// A grid whose table never has more than `max_table_len` buckets (rounded down to a power of
    /// two, at least 1) instead of the default next power of two ≥ the number of points. Small
    /// tables force hash collisions: this is for tests and tuning.
    pub fn with_max_table_len(max_table_len: usize) -> HashGrid {
        HashGrid { max_table_len: max_table_len.max(1), ..HashGrid::default() }
    }

    fn cell_map(&self) -> CellMap {
        CellMap { origin: self.origin, inv_cell: self.inv_cell, max_cell: self.max_cell, table_bits: self.table_bits }
    }

    /// Number of points (including any with non-finite coordinates).
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Heap bytes held (capacity, not length).
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.points.capacity_bytes()
            + self.scratch.capacity() * size_of::<Entry>()
            + (self.cell_start.capacity()
                + self.bucket.capacity()
                + self.histogram.capacity()
                + self.super_start.capacity())
                * size_of::<u32>()
    }

    /// Cell edge given to the last build.
    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    /// Number of buckets of the table (a power of two).
    pub fn table_len(&self) -> usize {
        self.cell_start.len().saturating_sub(1)
    }

    /// The bucket that a point at `p` falls into (diagnostics and tests).
    pub fn bucket_of(&self, p: Vec3) -> usize {
        let map = self.cell_map();
        map.bucket_of_cell(map.cell_of(p))
    }

    /// The integer cell of `p` (relative to the bounds' minimum, clamped to the grid).
    pub fn cell_of(&self, p: Vec3) -> IVec3 {
        self.cell_map().cell_of(p)
    }

    /// The stored points in slot order (stable: by bucket, then by original index).
    pub fn entries(&self) -> impl ExactSizeIterator<Item = Entry> + '_ {
        (0..self.len).map(|slot| Entry { position: self.points.position(slot), index: self.points.index[slot] })
    }

    /// Number of non-empty buckets and how many of them hold points of more than one cell.
    pub fn bucket_stats(&self) -> (usize, usize) {
        let t = self.table_len();
        let mut occupied = 0;
        let mut mixed = 0;
        for b in 0..t {
            let (s, e) = (self.cell_start[b] & START_MASK, self.cell_start[b + 1] & START_MASK);
            if e > s {
                occupied += 1;
                mixed += (self.cell_start[b] & MIXED != 0) as usize;
            }
        }
        (occupied, mixed)
    }
}

#[cfg(test)]
mod tests {
    use super::build::exclusive_scan;
    use super::query::RowCull;
    use super::*;
    use crate::math::Sampler;

    #[test]
    fn hash_stays_in_the_table() {
        let mut s = Sampler::new(5, 0, 0, 0);
        for bits in 0..=31 {
            for _ in 0..1000 {
                let c = IVec3::new(s.next_u32() as i32, s.next_u32() as i32, s.next_u32() as i32).abs();
                assert!(hash_cell(c, bits) < 1usize << bits, "bits {bits}");
            }
        }
        assert_eq!(hash_cell(IVec3::new(7, 8, 9), 0), 0);
        for bits in 0..=31 {
            for _ in 0..1000 {
                let c = IVec3::new(s.next_u32() as i32, s.next_u32() as i32, s.next_u32() as i32).abs();
                assert!(bucket_of_cell(c, bits) < 1usize << bits, "bits {bits}");
            }
        }
    }

    #[test]
    fn hash_spreads_a_dense_block_of_cells() {
        // 32³ cells into 2^15 buckets (load 1): a random map leaves e⁻¹ ≈ 36.8 % of them empty.
        let bits = 15;
        let mut used = vec![0u32; 1 << bits];
        for z in 0..32 {
            for y in 0..32 {
                for x in 0..32 {
                    used[hash_cell(IVec3::new(x, y, z), bits)] += 1;
                }
            }
        }
        let empty = used.iter().filter(|&&u| u == 0).count() as f64 / used.len() as f64;
        assert!((empty - (-1f64).exp()).abs() < 0.02, "empty fraction {empty}");
    }

    #[test]
    fn bricks_of_cells_get_consecutive_buckets() {
        let bits = 16;
        let base = IVec3::new(40, 8, 1000);
        let first = bucket_of_cell(base, bits);
        assert_eq!(first % 64, 0);
        for z in 0..4 {
            for y in 0..4 {
                for x in 0..4 {
                    assert_eq!(bucket_of_cell(base + IVec3::new(x, y, z), bits), first + (x + 4 * y + 16 * z) as usize);
                }
            }
        }
        // Bricks themselves are spread: a dense block of 64³ cells (4096 bricks) into 2^18
        // buckets leaves ≈ e⁻¹ of the 4096 brick slots empty.
        let bits = 18;
        let mut used = vec![false; 1 << (bits - LOCAL_BITS)];
        for z in 0..16 {
            for y in 0..16 {
                for x in 0..16 {
                    used[bucket_of_cell(IVec3::new(x, y, z) * 4, bits) >> LOCAL_BITS] = true;
                }
            }
        }
        let empty = used.iter().filter(|&&u| !u).count() as f64 / used.len() as f64;
        assert!((empty - (-1f64).exp()).abs() < 0.03, "empty fraction {empty}");
        // Small tables hash single cells.
        assert_eq!(bucket_of_cell(base, 8), hash_cell(base, 8));
    }

    #[test]
    fn table_bits_are_the_next_power_of_two() {
        assert_eq!(table_bits_for(0), 0);
        assert_eq!(table_bits_for(1), 0);
        assert_eq!(table_bits_for(2), 1);
        assert_eq!(table_bits_for(3), 2);
        assert_eq!(table_bits_for(1 << 20), 20);
        assert_eq!(table_bits_for((1 << 20) + 1), 21);
    }

    #[test]
    fn exclusive_scan_starts_at_base() {
        let mut c = [3, 0, 2, 5];
        assert_eq!(exclusive_scan(&mut c, 10), 20);
        assert_eq!(c, [10, 13, 13, 15]);
    }

    #[test]
    fn cells_are_clamped_and_monotone() {
        let map = CellMap { origin: Vec3::ZERO, inv_cell: 2.0, max_cell: IVec3::new(3, 0, 1_000_000), table_bits: 4 };
        assert_eq!(map.cell_of(Vec3::new(0.49, 0.7, 0.0)), IVec3::new(0, 0, 0));
        assert_eq!(map.cell_of(Vec3::new(0.5, 0.0, 1.0)), IVec3::new(1, 0, 2));
        assert_eq!(map.cell_of(Vec3::new(-5.0, 9.0, f32::MAX)), IVec3::new(0, 0, 1_000_000));
        assert_eq!(map.cell_of(Vec3::new(f32::NAN, f32::INFINITY, f32::NEG_INFINITY)), IVec3::new(0, 0, 0));
        let huge = CellMap { max_cell: IVec3::splat(i32::MAX), ..map };
        assert_eq!(huge.cell_of(Vec3::splat(1e30)), IVec3::splat(i32::MAX));
        let mut last = 0;
        for i in 0..10_000 {
            let c = map.cell_of(Vec3::new(0.0, 0.0, i as f32 * 0.37)).z;
            assert!(c >= last);
            last = c;
        }
    }

    #[test]
    fn row_cull_keeps_every_row_that_reaches_the_sphere() {
        let map = CellMap { origin: Vec3::ZERO, inv_cell: 1.0, max_cell: IVec3::splat(100), table_bits: 4 };
        let c = RowCull::new(&map, Vec3::new(50.5, 50.5, 50.5), 10.0).expect("well-conditioned");
        // The query's own row spans ±(10 + a bit) cells; a row 10 cells away in y touches it.
        let (x0, x1) = c.x_range(50, 50, 0, 100).expect("centre row");
        assert!(x0 <= 40 && x1 >= 60 && x0 >= 38 && x1 <= 62, "{x0}..{x1}");
        assert!(c.x_range(60, 50, 0, 100).is_some());
        assert!(c.x_range(40, 50, 0, 100).is_some());
        // Rows whose gap exceeds the radius are skipped: (8, 8) cells away is 11.3 > 10.
        assert!(c.x_range(59, 59, 0, 100).is_none());
        assert!(c.x_range(50, 62, 0, 100).is_none());
        assert!(c.x_range(50, 50, 70, 100).is_none());
        let huge = CellMap { max_cell: IVec3::splat(i32::MAX), ..map };
        assert!(RowCull::new(&huge, Vec3::ZERO, 1.0).is_none());
        assert!(RowCull::new(&CellMap { inv_cell: 4.0, ..map }, Vec3::splat(f32::MAX), 1.0).is_none());
        assert_eq!(RowCull::gap(3, 3.5), 0.0);
        assert_eq!(RowCull::gap(5, 3.5), 1.5);
        assert_eq!(RowCull::gap(1, 3.5), 1.5);
    }

    fn random_points(n: usize, seed: u64) -> Vec<Vec3> {
        let mut s = Sampler::new(seed, 0, 0, 0);
        (0..n).map(|_| Vec3::new(s.next_1d(), s.next_1d(), 0.3 * s.next_1d())).collect()
    }

    #[test]
    fn parallel_and_sequential_builds_agree() {
        for (n, max_table) in [(1000, 0), (70_000, 0), (20_000, 64), (5000, 1)] {
            let pts = random_points(n, n as u64);
            let mut a = if max_table > 0 { HashGrid::with_max_table_len(max_table) } else { HashGrid::new() };
            let mut b = a.clone();
            a.build_impl(&pts, &|p: &Vec3| *p, 0.01, false, None);
            b.build_impl(&pts, &|p: &Vec3| *p, 0.01, true, None);
            let (ea, eb): (Vec<Entry>, Vec<Entry>) = (a.entries().collect(), b.entries().collect());
            assert_eq!(ea, eb, "n {n}");
            assert_eq!(a.cell_start, b.cell_start, "n {n}");
            // Stable by bucket, then by index.
            let key = |e: &Entry| (a.bucket_of(e.position), e.index);
            assert!(ea.windows(2).all(|w| key(&w[0]) < key(&w[1])));
        }
    }

    #[test]
    fn mixed_flags_mark_exactly_the_buckets_with_several_cells() {
        let pts = random_points(3000, 9);
        let mut g = HashGrid::with_max_table_len(256);
        g.build(&pts, 0.02);
        let (occupied, mixed) = g.bucket_stats();
        assert!(mixed > 0 && mixed <= occupied);
        for b in 0..g.table_len() {
            let (s, e) = ((g.cell_start[b] & START_MASK) as usize, (g.cell_start[b + 1] & START_MASK) as usize);
            let cells: Vec<IVec3> = g.entries().skip(s).take(e - s).map(|e| g.cell_of(e.position)).collect();
            let several = cells.iter().any(|&c| c != cells[0]);
            assert_eq!(g.cell_start[b] & MIXED != 0, several, "bucket {b}");
        }
    }
}
