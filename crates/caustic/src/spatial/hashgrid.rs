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

/// Exclusive prefix sums of `counts` in place, starting at `base`; returns the total + base.
fn exclusive_scan(counts: &mut [u32], base: u32) -> u32 {
    let mut acc = base;
    for c in counts.iter_mut() {
        let n = *c;
        *c = acc;
        acc += n;
    }
    acc
}

/// Stable counting sort of the points that `for_each_run` hands over (runs of entries with their
/// buckets, in ascending original index) whose buckets all lie in
/// `first_bucket..first_bucket + table.len()`, into `out` (the entries that these points occupy,
/// starting at global offset `base`). Writes the buckets' global starts into `table`, then flags
/// the mixed buckets.
fn sort_super_bucket(
    for_each_run: impl Fn(&mut dyn FnMut(&[Entry], &[u32])),
    first_bucket: usize,
    table: &mut [u32],
    mut out: PointsMut,
    base: u32,
    grid: &CellMap,
) {
    table.fill(0);
    for_each_run(&mut |_, buckets| {
        for &b in buckets {
            table[b as usize - first_bucket] += 1;
        }
    });
    exclusive_scan(table, 0);
    // Scatter with the starts as cursors; afterwards table[b] is the end of b = start of b + 1.
    for_each_run(&mut |entries, buckets| {
        for (e, &b) in entries.iter().zip(buckets) {
            let slot = &mut table[b as usize - first_bucket];
            out.set(*slot as usize, *e);
            *slot += 1;
        }
    });
    shift_right(table, 0);
    // Flag buckets holding points of more than one cell.
    let len = table.len();
    for b in 0..len {
        let start = table[b] as usize;
        let end = if b + 1 < len { table[b + 1] as usize } else { out.len() };
        if end - start >= 2 {
            let cell = grid.cell_of(out.position(start));
            if (start + 1..end).any(|j| grid.cell_of(out.position(j)) != cell) {
                table[b] |= MIXED;
            }
        }
        table[b] += base;
    }
}

/// Bounds of the finite positions: (+∞, −∞) when there are none. Plain min/max first (they skip
/// NaN and are 3–4× faster than testing each point); only when an infinite coordinate spoils them
/// are the points filtered. min/max are exact, so the reduction order does not matter.
fn finite_bounds<T: Sync>(items: &[T], pos: &(impl Fn(&T) -> Vec3 + Sync), parallel: bool) -> (Vec3, Vec3) {
    let (lower, upper) = bounds_where(items, pos, parallel, |_| true);
    if lower.is_finite() && upper.is_finite() {
        (lower, upper)
    } else {
        bounds_where(items, pos, parallel, |p| p.is_finite())
    }
}

fn bounds_where<T: Sync>(
    items: &[T],
    pos: &(impl Fn(&T) -> Vec3 + Sync),
    parallel: bool,
    keep: impl Fn(Vec3) -> bool + Sync,
) -> (Vec3, Vec3) {
    let empty = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    let merge = |a: (Vec3, Vec3), b: (Vec3, Vec3)| (a.0.min(b.0), a.1.max(b.1));
    let grow = |acc: (Vec3, Vec3), it: &T| {
        let p = pos(it);
        if keep(p) {
            merge(acc, (p, p))
        } else {
            acc
        }
    };
    if parallel {
        items.par_iter().with_min_len(4096).fold(|| empty, grow).reduce(|| empty, merge)
    } else {
        items.iter().fold(empty, grow)
    }
}

/// After a scatter that used `starts` as cursors (each now holds its end, the next one's start),
/// restores the starts: shifts right by one and puts `first` in front.
fn shift_right(starts: &mut [u32], first: u32) {
    let len = starts.len();
    if len > 0 {
        starts.copy_within(0..len - 1, 1);
        starts[0] = first;
    }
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

    /// Rebuilds the grid over `positions` with cells of edge `cell_size` (> 0), reusing this
    /// grid's buffers. Parallel for large inputs; the result does not depend on the thread count.
    pub fn build(&mut self, positions: &[Vec3], cell_size: f32) {
        self.build_from(positions, |p| *p, cell_size);
    }

    /// [`build`](HashGrid::build) over the positions `pos(item)` of `items` (for instance
    /// photons, `|p| p.position`), without copying them into a slice first; indices reported by
    /// the queries index `items`. A non-positive or non-finite `cell_size` puts every point in
    /// one cell (queries stay correct, but scan everything). Points with a non-finite coordinate
    /// are kept (they count in [`len`](HashGrid::len)) but are never reported.
    pub fn build_from<T: Sync>(&mut self, items: &[T], pos: impl Fn(&T) -> Vec3 + Sync, cell_size: f32) {
        let parallel = items.len() > PARALLEL_BUILD_THRESHOLD;
        self.build_impl(items, &pos, cell_size, parallel, None);
    }

    /// [`build_from`](HashGrid::build_from) for a caller that already knows the bounds
    /// `(lower, upper)` of the finite positions (VCM gathers them while it stores its light
    /// vertices), which saves the build a pass over the items. Every finite position must lie
    /// inside them (checked in debug builds): a point outside could be missed by a query.
    pub fn build_from_in_bounds<T: Sync>(
        &mut self,
        items: &[T],
        pos: impl Fn(&T) -> Vec3 + Sync,
        cell_size: f32,
        bounds: (Vec3, Vec3),
    ) {
        debug_assert!(
            items
                .iter()
                .map(&pos)
                .filter(|p| p.is_finite())
                .all(|p| p.cmpge(bounds.0).all() && p.cmple(bounds.1).all()),
            "a point lies outside the bounds given to the hash grid"
        );
        let parallel = items.len() > PARALLEL_BUILD_THRESHOLD;
        self.build_impl(items, &pos, cell_size, parallel, Some(bounds));
    }

    fn build_impl<T: Sync>(
        &mut self,
        items: &[T],
        pos: &(impl Fn(&T) -> Vec3 + Sync),
        cell_size: f32,
        parallel: bool,
        bounds: Option<(Vec3, Vec3)>,
    ) {
        let items = &items[..items.len().min(MAX_POINTS)];
        let n = items.len();

        let (lower, upper) = bounds.unwrap_or_else(|| finite_bounds(items, pos, parallel));
        let any_finite = lower.x <= upper.x;
        self.lower = lower;
        self.upper = upper;
        self.origin = if any_finite { lower } else { Vec3::ZERO };
        let inv = 1.0 / cell_size;
        self.inv_cell = if cell_size > 0.0 && inv.is_finite() && inv > 0.0 { inv } else { 0.0 };
        self.cell_size = cell_size;
        self.max_cell = IVec3::ZERO;
        let mut bits = table_bits_for(n);
        if self.max_table_len > 0 {
            bits = bits.min(usize::BITS - 1 - self.max_table_len.leading_zeros());
        }
        self.table_bits = bits;
        if any_finite {
            let u = (upper - self.origin) * self.inv_cell;
            self.max_cell = IVec3::new(u.x as i32, u.y as i32, u.z as i32).max(IVec3::ZERO);
        }
        let map = self.cell_map();
        let table_len = 1usize << bits;

        // Pass 1, per chunk of the input (read in order): a stable counting sort of the chunk's
        // points, with their bucket, into the chunk's part of `scratch` and `bucket`, by
        // super-bucket (the top `super_bits` bits of the bucket). Row c of `histogram` keeps the
        // chunk's super-bucket starts. A sequential build is one chunk and one super-bucket.
        let super_bits = if parallel { bits.saturating_sub(MIN_BUCKETS_PER_SUPER).min(MAX_SUPER_BITS) } else { 0 };
        let supers = 1usize << super_bits;
        let shift = bits - super_bits;
        let chunk_len = if parallel { n.div_ceil(n.div_ceil(MIN_CHUNK).clamp(1, MAX_CHUNKS)) } else { n }.max(1);
        let chunks = n.div_ceil(chunk_len);
        let row = supers + 1;
        self.points.reset(n);
        self.len = n;
        reset(&mut self.cell_start, table_len + 1, 0);
        // Pass 1 writes every entry and bucket of the scratch.
        resize_uncleared(&mut self.scratch, n, Entry::default());
        resize_uncleared(&mut self.bucket, n, 0);
        reset(&mut self.histogram, chunks * row, 0);
        reset(&mut self.super_start, supers + 1, 0);
        self.cell_start[table_len] = n as u32;
        if n == 0 {
            return;
        }
        let partition = |c: usize, out: &mut [Entry], out_bucket: &mut [u32], items: &[T], hist: &mut [u32]| {
            let first = (c * chunk_len) as u32;
            if supers == 1 {
                for (j, ((e, b), it)) in out.iter_mut().zip(out_bucket.iter_mut()).zip(items).enumerate() {
                    let p = pos(it);
                    *e = Entry { position: p, index: first + j as u32 };
                    *b = map.bucket_of_cell(map.cell_of(p)) as u32;
                }
                hist[1] = items.len() as u32;
                return;
            }
            // The buckets go first into `out_bucket` in input order, the points are scattered by
            // super-bucket, then `out_bucket` is recomputed in the new order (a second hash is
            // cheaper than a second scratch array).
            for (b, it) in out_bucket.iter_mut().zip(items) {
                *b = map.bucket_of_cell(map.cell_of(pos(it))) as u32;
                hist[(*b >> shift) as usize] += 1;
            }
            exclusive_scan(&mut hist[..supers], 0);
            hist[supers] = items.len() as u32;
            for (j, (it, &b)) in items.iter().zip(out_bucket.iter()).enumerate() {
                let p = pos(it);
                let slot = &mut hist[(b >> shift) as usize];
                out[*slot as usize] = Entry { position: p, index: first + j as u32 };
                *slot += 1;
            }
            shift_right(&mut hist[..supers], 0);
            for (b, e) in out_bucket.iter_mut().zip(out.iter()) {
                *b = map.bucket_of_cell(map.cell_of(e.position)) as u32;
            }
        };
        if parallel {
            self.scratch
                .par_chunks_mut(chunk_len)
                .zip(self.bucket.par_chunks_mut(chunk_len))
                .zip(items.par_chunks(chunk_len))
                .zip(self.histogram.par_chunks_mut(row))
                .enumerate()
                .for_each(|(c, (((out, out_bucket), items), hist))| partition(c, out, out_bucket, items, hist));
        } else {
            partition(0, &mut self.scratch, &mut self.bucket, items, &mut self.histogram);
        }
        let mut acc = 0u32;
        for s in 0..supers {
            self.super_start[s] = acc;
            acc += (0..chunks).map(|c| self.histogram[c * row + s + 1] - self.histogram[c * row + s]).sum::<u32>();
        }
        self.super_start[supers] = acc;

        // Pass 2: each super-bucket owns a contiguous table slice and a contiguous run of entries;
        // its points are one run per chunk of `scratch`, read in chunk order (so still stable).
        let (scratch, bucket, histogram) = (&self.scratch[..], &self.bucket[..], &self.histogram[..]);
        let super_start = &self.super_start[..];
        let buckets_per_super = 1usize << shift;
        let map = &map;
        let sort = |s: usize, slice: &mut [u32], out: PointsMut| {
            let for_each_run = |f: &mut dyn FnMut(&[Entry], &[u32])| {
                for c in 0..chunks {
                    let h = &histogram[c * row..];
                    let run = c * chunk_len + h[s] as usize..c * chunk_len + h[s + 1] as usize;
                    f(&scratch[run.clone()], &bucket[run]);
                }
            };
            sort_super_bucket(for_each_run, s * buckets_per_super, slice, out, super_start[s], map);
        };
        if !parallel {
            sort(0, &mut self.cell_start[..table_len], self.points.view(n));
            return;
        }
        rayon::scope(|scope| {
            let mut entries = self.points.view(n);
            let mut table = &mut self.cell_start[..table_len];
            for s in 0..supers {
                let len = (super_start[s + 1] - super_start[s]) as usize;
                let (out, rest) = std::mem::replace(&mut entries, PointsMut::empty()).split_at(len);
                entries = rest;
                let (slice, rest) = std::mem::take(&mut table).split_at_mut(buckets_per_super);
                table = rest;
                let sort = &sort;
                scope.spawn(move |_| sort(s, slice, out));
            }
        });
    }

    fn cell_map(&self) -> CellMap {
        CellMap { origin: self.origin, inv_cell: self.inv_cell, max_cell: self.max_cell, table_bits: self.table_bits }
    }

    /// Calls `f(index, d²)` once for every point with ‖p − query‖² < radius², whatever the
    /// radius relative to the cell size (every overlapped cell is visited exactly once, hash
    /// collisions included). `index` is the point's position in the slice given to `build`.
    #[inline]
    pub fn for_each_within(&self, query: Vec3, radius: f32, mut f: impl FnMut(u32, f32)) {
        self.query(query, radius, |_| {}, |slot, d2| f(self.points.index_of(slot), d2));
    }

    /// [`for_each_within`](HashGrid::for_each_within), reporting each point's *slot* (its place
    /// in [`entries`](HashGrid::entries), bucket order) instead of its original index. With the
    /// points' data copied into slot order by [`gather`](HashGrid::gather), the callback reads
    /// memory next to what the query just read instead of one random place per point.
    #[inline]
    pub fn for_each_slot_within(&self, query: Vec3, radius: f32, f: impl FnMut(u32, f32)) {
        self.for_each_slot_within_hinted(query, radius, |_| {}, f);
    }

    /// [`for_each_slot_within`](HashGrid::for_each_slot_within) that first calls
    /// `bucket(first_slot)` for every non-empty bucket it is about to scan, so that the caller
    /// can prefetch the data it keeps in slot order: the load then overlaps the distance tests
    /// instead of stalling the callback.
    #[inline]
    pub fn for_each_slot_within_hinted(
        &self,
        query: Vec3,
        radius: f32,
        bucket: impl FnMut(usize),
        mut f: impl FnMut(u32, f32),
    ) {
        self.query(query, radius, bucket, |slot, d2| f(slot as u32, d2));
    }

    /// Writes `items` in slot order into `out` (`out[slot] = items[entries[slot].index]`),
    /// reusing its allocation; `items` must be the slice the grid was built from (`out` is left
    /// empty if it is shorter). Parallel for large grids.
    pub fn gather<T: Clone + Send + Sync>(&self, items: &[T], out: &mut Vec<T>) {
        out.clear();
        if items.len() < self.len {
            return;
        }
        out.reserve_exact(self.len);
        let indices = &self.points.index[..self.len];
        let pick = |&i: &u32| items[i as usize].clone();
        if self.len > PARALLEL_BUILD_THRESHOLD {
            // An indexed iterator: rayon writes straight into `out`'s spare capacity.
            out.par_extend(indices.par_iter().map(pick));
        } else {
            out.extend(indices.iter().map(pick));
        }
    }

    /// The query behind both callbacks: `f(slot, d²)`.
    #[inline(always)]
    fn query(&self, query: Vec3, radius: f32, mut bucket: impl FnMut(usize), mut f: impl FnMut(usize, f32)) {
        if self.len == 0 || !(radius > 0.0) || !query.is_finite() {
            return;
        }
        let r2 = radius * radius;
        let reach = radius + (radius + query.abs().max_element()) * BOX_SLACK;
        let (box_min, box_max) = (query - reach, query + reach);
        if box_max.cmplt(self.lower).any() || box_min.cmpgt(self.upper).any() {
            return;
        }
        let map = self.cell_map();
        let (lo, hi) = (map.cell_of(box_min), map.cell_of(box_max));
        let span = (hi.as_i64vec3() - lo.as_i64vec3() + 1).as_u64vec3();
        let cells = span.x.saturating_mul(span.y).saturating_mul(span.z);
        if cells.saturating_mul(LINEAR_SCAN_DIVISOR) > self.len as u64 {
            self.scan(0, self.len, query, r2, |_| true, &mut f);
            return;
        }
        if cells <= SMALL_BOX_CELLS as u64 {
            self.query_small_box(&map, lo, hi, query, r2, &mut bucket, &mut f);
            return;
        }
        // Rows (y, z) that cannot reach the sphere are skipped once the box is wide enough for
        // that to pay (`RowCull`); narrower boxes visit every cell.
        let cull = if span.y >= 4 || span.z >= 4 { RowCull::new(&map, query, radius) } else { None };
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                let (x0, x1) = match &cull {
                    Some(c) => match c.x_range(y, z, lo.x, hi.x) {
                        Some(r) => r,
                        None => continue,
                    },
                    None => (lo.x, hi.x),
                };
                for x in x0..=x1 {
                    self.visit_cell(&map, IVec3::new(x, y, z), query, r2, &mut bucket, &mut f);
                }
            }
        }
    }

    /// The query of a box of at most [`SMALL_BOX_CELLS`] cells (the usual one, 2×2×2 with
    /// cells of two radii) in two passes: first every cell's bucket range, asking the cache for
    /// the first point (and, through `bucket`, the caller's data) of each non-empty bucket, then
    /// the scans. The loads of all cells are then in flight together instead of one cell's
    /// miss after the other's. Same cells, same order, same answers as [`HashGrid::visit_cell`].
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn query_small_box(
        &self,
        map: &CellMap,
        lo: IVec3,
        hi: IVec3,
        query: Vec3,
        r2: f32,
        bucket: &mut impl FnMut(usize),
        f: &mut impl FnMut(usize, f32),
    ) {
        let mut pending = [(IVec3::ZERO, 0usize, 0usize, 0u32); SMALL_BOX_CELLS];
        let mut n = 0;
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    let cell = IVec3::new(x, y, z);
                    let (start, end, raw) = self.bucket_range(map, cell);
                    if start != end {
                        prefetch(self.points.aos.as_ptr().wrapping_add(start));
                        bucket(start);
                        pending[n] = (cell, start, end, raw);
                        n += 1;
                    }
                }
            }
        }
        for &(cell, start, end, raw) in &pending[..n] {
            self.scan_bucket(map, cell, start, end, raw, query, r2, f);
        }
    }

    #[inline(always)]
    fn visit_cell(
        &self,
        map: &CellMap,
        cell: IVec3,
        query: Vec3,
        r2: f32,
        bucket: &mut impl FnMut(usize),
        f: &mut impl FnMut(usize, f32),
    ) {
        let (start, end, raw) = self.bucket_range(map, cell);
        if start == end {
            return;
        }
        bucket(start);
        self.scan_bucket(map, cell, start, end, raw, query, r2, f);
    }

    /// The slots `start..end` of the bucket that `cell` hashes to, and its raw table entry
    /// (with the mixed flag).
    #[inline(always)]
    fn bucket_range(&self, map: &CellMap, cell: IVec3) -> (usize, usize, u32) {
        let b = map.bucket_of_cell(cell);
        let raw = self.cell_start[b];
        ((raw & START_MASK) as usize, (self.cell_start[b + 1] & START_MASK) as usize, raw)
    }

    /// Scans the non-empty bucket `start..end` (table entry `raw`) for the points of `cell`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn scan_bucket(
        &self,
        map: &CellMap,
        cell: IVec3,
        start: usize,
        end: usize,
        raw: u32,
        query: Vec3,
        r2: f32,
        f: &mut impl FnMut(usize, f32),
    ) {
        if raw & MIXED == 0 {
            // A pure bucket: all of its points are in the cell of its first one.
            if map.cell_of(self.points.position(start)) != cell {
                return;
            }
            self.scan(start, end, query, r2, |_| true, f);
        } else {
            self.scan(start, end, query, r2, |slot| map.cell_of(self.points.position(slot)) == cell, f);
        }
    }

    /// Calls `f(slot, d²)` for the slots in `start..end` with d² < r² that `keep` accepts.
    /// `LANES` slots are tested at once with SIMD (glam's `Vec4`; the lanes past `end` are masked
    /// off) and the hits reported from a bit mask. Each lane computes (x² + y²) + z², the
    /// operations of `Vec3::length_squared` in the same order, so the values are the same.
    #[inline(always)]
    fn scan(
        &self,
        start: usize,
        end: usize,
        query: Vec3,
        r2: f32,
        keep: impl Fn(usize) -> bool,
        f: &mut impl FnMut(usize, f32),
    ) {
        if end - start < LANES {
            // A few points: one 16-byte record each (the same (x² + y²) + z² as the lanes).
            for (k, a) in self.points.aos[start..end].iter().enumerate() {
                let (dx, dy, dz) = (a[0] - query.x, a[1] - query.y, a[2] - query.z);
                let d2 = dx * dx + dy * dy + dz * dz;
                if d2 < r2 && keep(start + k) {
                    f(start + k, d2);
                }
            }
            return;
        }
        let (qx, qy, qz, r2v) = (Vec4::splat(query.x), Vec4::splat(query.y), Vec4::splat(query.z), Vec4::splat(r2));
        // Whole blocks of LANES slots from `start`: in bounds, as the arrays hold LANES − 1 more.
        let blocks = (end - start).div_ceil(LANES) * LANES;
        let p = &self.points;
        let (xs, ys, zs) = (&p.x[start..start + blocks], &p.y[start..start + blocks], &p.z[start..start + blocks]);
        let lanes = xs.chunks_exact(LANES).zip(ys.chunks_exact(LANES)).zip(zs.chunks_exact(LANES));
        for (b, ((x, y), z)) in lanes.enumerate() {
            let i = start + b * LANES;
            let (dx, dy, dz) = (Vec4::from_slice(x) - qx, Vec4::from_slice(y) - qy, Vec4::from_slice(z) - qz);
            let d2 = dx * dx + dy * dy + dz * dz;
            let mut hits = d2.cmplt(r2v).bitmask();
            if end - i < LANES {
                hits &= (1 << (end - i)) - 1;
            }
            while hits != 0 {
                let k = hits.trailing_zeros() as usize;
                hits &= hits - 1;
                if keep(i + k) {
                    f(i + k, d2[k]);
                }
            }
        }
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

/// Conservative culling of the rows of a large query box, in cell units and f64. A point assigned
/// to cell j lies within `tol` cells of [j, j + 1] (the f32 cell computation errs by at most
/// ~2⁻²³ of the coordinate), and a reported point is within r(1 + 2⁻²¹) of the query; so a cell
/// whose gap to the query exceeds `reach` cells cannot hold a reported point.
struct RowCull {
    /// The query in cell units.
    u: [f64; 3],
    reach: f64,
}

impl RowCull {
    /// `None` where the f32 cell computation cannot resolve cells well enough for the bound to
    /// be useful, or overflows (huge extents: cells saturate and the bound would not hold).
    fn new(map: &CellMap, query: Vec3, radius: f32) -> Option<RowCull> {
        let extent = map.max_cell.max_element();
        // The query exactly as `cell_of` computes it, before truncation.
        let u = (query - map.origin) * map.inv_cell;
        let reach = radius * map.inv_cell;
        if extent >= 1 << 24 || !u.is_finite() || !reach.is_finite() {
            return None;
        }
        let extent = (extent as f64).max(u.abs().max_element() as f64);
        let tol = 1e-3 + extent * 1e-6;
        Some(RowCull { u: u.to_array().map(f64::from), reach: reach as f64 * (1.0 + 1e-5) + 2.0 * tol })
    }

    /// Distance in cell units from `u` to the interval [j, j + 1].
    #[inline]
    fn gap(j: i32, u: f64) -> f64 {
        let j = j as f64;
        (j - u).max(u - (j + 1.0)).max(0.0)
    }

    /// The cells of row (y, z), within [lo, hi], that can hold a reported point.
    #[inline]
    fn x_range(&self, y: i32, z: i32, lo: i32, hi: i32) -> Option<(i32, i32)> {
        let (gy, gz) = (Self::gap(y, self.u[1]), Self::gap(z, self.u[2]));
        let rest = self.reach * self.reach - gy * gy - gz * gz;
        if rest < 0.0 {
            return None;
        }
        // gap_x(j) ≤ s ⇔ u − s − 1 ≤ j ≤ u + s.
        let s = rest.sqrt();
        let x0 = ((self.u[0] - s - 1.0).floor() as i32).max(lo);
        let x1 = ((self.u[0] + s).floor() as i32).min(hi);
        (x0 <= x1).then_some((x0, x1))
    }
}

#[cfg(test)]
mod tests {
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
