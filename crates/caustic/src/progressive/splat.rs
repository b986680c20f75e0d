//! Photon splatting (issue 18, `estimate = splat`): the reverse of gathering. Instead of each
//! visible point looking up the photons within its radius, each photon finds the visible
//! points whose disc covers it and adds its contribution to them — the screen-space pass of
//! pbrt-v3's SPPM (Pharr, Jakob & Humphreys 2016, §16.2.5: visible points in a uniform grid,
//! each one stored in every cell its sphere's bounding box overlaps, one cell looked up per
//! photon).
//!
//! **Equal to gathering.** A pair (photon p, visible point x) contributes iff
//! ‖p − x‖² < r(x)², with the squared distance computed as [`crate::spatial::HashGrid`]
//! computes it (the same f32 operations, photon minus point, in the same order) and r(x)² the
//! same f32 square of the same radius; the kernel (normal test, depth test, f_r Φ_p) is the one
//! function the gather uses ([`super::engine`]). So every visible point gets the same photon
//! set, hence the same count M (and the same radius updates); only the order of the sum
//! Σ f_r Φ_p differs (here: the splat order below; the gather: the photon grid's bucket
//! order), which changes Φ by float rounding.
//!
//! **Grid.** Cell edge c = 2 · (mean r³)^{1/3} over the visible points: a point of radius r
//! then covers at most (2r/c + 2)³ cells and Σ (2r/c + 1)³ ≤ 4 Σ ((2r/c)³ + 1) = 8n, so
//! memory stays ≤ 8 entries a point on average whatever the spread of radii (footprint
//! radii span 500×: a cell edge from the largest radius would make the small points' cells
//! crowded, one from the smallest would give a large point 10⁸ cells). Cells are hashed
//! (Teschner et al. 2003) into a power-of-two table ≥ the number of entries; each entry keeps
//! its cell, so a bucket shared by two cells, or a point listed in two cells of one bucket,
//! is never counted twice. Built by a stable counting sort (entries in point order within a
//! bucket); buffers are reused from pass to pass.
//!
//! **Order and determinism.** Photons are splatted sorted by the bucket they look up (a
//! stable counting sort: by bucket, then index), so that neighbouring photons meet the same
//! visible points while their kernels are in cache. The sorted list is split into fixed
//! chunks of [`SPLAT_CHUNK`] (independent of the thread count); each chunk records
//! (point, contribution) pairs in its order, and the chunks are reduced in chunk order: every
//! point sums its photons in one order, for any thread count.

use crate::math::{capacity_with_headroom, Color};
use crate::photon::Photon;
use glam::{IVec3, Vec3};
use rayon::prelude::*;

/// Photons per chunk of the splat pass (fixed: the reduction order does not depend on it).
pub const SPLAT_CHUNK: usize = 4096;

/// Relative widening of a point's box: a photon with computed d² < r² lies within
/// r(1 + 2⁻²¹) per axis, and the box corners are rounded by at most 2⁻²⁴ (|x| + r); 2⁻¹⁹
/// covers both (as the photon grid's query box).
const BOX_SLACK: f32 = 1.0 / (1 << 19) as f32;

/// Most cells per axis (cells grow when the points' extent needs more).
const MAX_CELLS_PER_AXIS: f32 = (1 << 20) as f32;

/// A visible point in one cell: its position and f32 radius², the cell, the point's index.
#[derive(Clone, Copy, Debug, Default)]
struct Entry {
    position: Vec3,
    radius2: f32,
    cell: IVec3,
    point: u32,
}

/// Visible points with their own radii, bucketed by every cell their sphere's box overlaps.
#[derive(Clone, Debug, Default)]
pub struct VisiblePointGrid {
    /// Entries in bucket order (stable: point order within a bucket).
    entries: Vec<Entry>,
    /// Table length + 1 prefix sums into `entries`.
    cell_start: Vec<u32>,
    table_bits: u32,
    origin: Vec3,
    inv_cell: f32,
    cell_size: f32,
    max_cell: IVec3,
    /// Build scratch: (bucket, entry) in point order.
    scratch: Vec<(u32, Entry)>,
}

/// Teschner et al. 2003 cell hash, finished by a Fibonacci multiply; the top `bits` bits.
#[inline(always)]
fn hash_cell(c: IVec3, bits: u32) -> usize {
    let h = (c.x as u32).wrapping_mul(73_856_093)
        ^ (c.y as u32).wrapping_mul(19_349_663)
        ^ (c.z as u32).wrapping_mul(83_492_791);
    let m = h.wrapping_mul(0x9E37_79B9);
    (((m as u64) << bits) >> 32) as usize
}

/// Clears `v` and grows its capacity (with headroom) to hold `len`, never shrinking it.
fn reserve_fresh<T>(v: &mut Vec<T>, len: usize) {
    v.clear();
    if v.capacity() < len {
        v.reserve_exact(capacity_with_headroom(len));
    }
}

impl VisiblePointGrid {
    pub fn new() -> VisiblePointGrid {
        VisiblePointGrid::default()
    }

    /// Entries stored (a point counts once per cell it overlaps).
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Cell edge of the last build.
    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    /// Heap bytes held (capacity).
    pub fn memory_bytes(&self) -> usize {
        self.entries.capacity() * std::mem::size_of::<Entry>()
            + self.cell_start.capacity() * 4
            + self.scratch.capacity() * std::mem::size_of::<(u32, Entry)>()
    }

    #[inline(always)]
    fn cell_of(&self, p: Vec3) -> IVec3 {
        let u = (p - self.origin) * self.inv_cell;
        IVec3::new(u.x as i32, u.y as i32, u.z as i32).clamp(IVec3::ZERO, self.max_cell)
    }

    /// Builds the grid over `points` (position, radius); point `i` is reported as `i`. Points
    /// with a non-finite position or a radius that is not finite and > 0 are left out (the
    /// photon grid's query returns nothing for them either).
    pub fn build(&mut self, points: &[(Vec3, f32)]) {
        self.entries.clear();
        self.cell_start.clear();
        let valid = |&(p, r): &(Vec3, f32)| p.is_finite() && r > 0.0 && r.is_finite();
        let reach = |p: Vec3, r: f32| r + (r + p.abs().max_element()) * BOX_SLACK;
        let (mut lower, mut upper) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let (mut cube_sum, mut count) = (0.0f64, 0usize);
        for &(p, r) in points.iter().filter(|q| valid(q)) {
            let e = reach(p, r);
            lower = lower.min(p - e);
            upper = upper.max(p + e);
            cube_sum += (r as f64).powi(3);
            count += 1;
        }
        if count == 0 || points.len() > u32::MAX as usize {
            self.table_bits = 0;
            self.cell_start.extend([0, 0]);
            return;
        }
        let extent = (upper - lower).max_element();
        let cell = (2.0 * (cube_sum / count as f64).cbrt()) as f32;
        let cell = cell.max(extent / MAX_CELLS_PER_AXIS).max(f32::MIN_POSITIVE);
        self.origin = lower;
        self.cell_size = cell;
        self.inv_cell = 1.0 / cell;
        let cells = ((upper - lower) * self.inv_cell).min(Vec3::splat(MAX_CELLS_PER_AXIS));
        self.max_cell = IVec3::new(cells.x as i32, cells.y as i32, cells.z as i32);

        // Cells of every point's box, in point order.
        let mut total = 0usize;
        for &(p, r) in points.iter().filter(|q| valid(q)) {
            let e = reach(p, r);
            let span = self.cell_of(p + e) - self.cell_of(p - e) + 1;
            total += span.x as usize * span.y as usize * span.z as usize;
        }
        self.table_bits = total.max(1).next_power_of_two().trailing_zeros();
        let table = 1usize << self.table_bits;
        reserve_fresh(&mut self.scratch, total);
        for (i, &(p, r)) in points.iter().enumerate() {
            if !valid(&(p, r)) {
                continue;
            }
            let e = reach(p, r);
            let (lo, hi) = (self.cell_of(p - e), self.cell_of(p + e));
            // The f32 square of the radius: the photon grid's query compares d² with
            // radius · radius.
            let radius2 = r * r;
            for z in lo.z..=hi.z {
                for y in lo.y..=hi.y {
                    for x in lo.x..=hi.x {
                        let cell = IVec3::new(x, y, z);
                        let b = hash_cell(cell, self.table_bits) as u32;
                        self.scratch.push((b, Entry { position: p, radius2, cell, point: i as u32 }));
                    }
                }
            }
        }
        // Stable counting sort by bucket.
        self.cell_start.resize(table + 1, 0);
        for &(b, _) in &self.scratch {
            self.cell_start[b as usize + 1] += 1;
        }
        for b in 0..table {
            self.cell_start[b + 1] += self.cell_start[b];
        }
        reserve_fresh(&mut self.entries, total);
        self.entries.resize(total, Entry::default());
        // `cell_start[b]` is the next free slot of bucket b while scattering; restored after.
        for &(b, e) in &self.scratch {
            let slot = &mut self.cell_start[b as usize];
            self.entries[*slot as usize] = e;
            *slot += 1;
        }
        for b in (1..=table).rev() {
            self.cell_start[b] = self.cell_start[b - 1];
        }
        self.cell_start[0] = 0;
    }

    /// The bucket a photon at `q` looks up (0 for an empty grid or a non-finite `q`).
    #[inline]
    pub fn bucket_of(&self, q: Vec3) -> u32 {
        if self.entries.is_empty() || !q.is_finite() {
            return 0;
        }
        hash_cell(self.cell_of(q), self.table_bits) as u32
    }

    /// Number of buckets of the table.
    pub fn table_len(&self) -> usize {
        self.cell_start.len().saturating_sub(1)
    }

    /// Calls `f(point, d²)` once for every point whose sphere holds `q`: d² < r² with
    /// d² = (q − x)² computed as the photon grid computes it.
    #[inline]
    pub fn for_each_covering(&self, q: Vec3, mut f: impl FnMut(u32, f32)) {
        if self.entries.is_empty() || !q.is_finite() {
            return;
        }
        let cell = self.cell_of(q);
        let b = hash_cell(cell, self.table_bits);
        let (start, end) = (self.cell_start[b] as usize, self.cell_start[b + 1] as usize);
        for e in &self.entries[start..end] {
            if e.cell != cell {
                continue;
            }
            // (x² + y²) + z², photon minus point: `HashGrid::scan`'s operations.
            let (dx, dy, dz) = (q.x - e.position.x, q.y - e.position.y, q.z - e.position.z);
            let d2 = dx * dx + dy * dy + dz * dz;
            if d2 < e.radius2 {
                f(e.point, d2);
            }
        }
    }
}

/// The per-pass buffers of the splat: the grid, the chunks' records and the per-point sums.
#[derive(Clone, Debug, Default)]
pub struct SplatBuffers {
    pub grid: VisiblePointGrid,
    /// The grid's input (position, radius), one per visible point.
    pub points: Vec<(Vec3, f32)>,
    /// Photon indices in the order they are splatted (by bucket, stable in the index), and
    /// each photon's bucket.
    order: Vec<u32>,
    bucket: Vec<u32>,
    histogram: Vec<u32>,
    /// One record list per chunk of `order`: (point, contribution), in splat order.
    chunks: Vec<Vec<(u32, Color)>>,
    /// Per point: Σ contribution (in the splat order) and the number of photons counted.
    pub sums: Vec<Color>,
    pub counts: Vec<u32>,
}

impl SplatBuffers {
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.grid.memory_bytes()
            + self.points.capacity() * size_of::<(Vec3, f32)>()
            + self.chunks.iter().map(|c| c.capacity() * size_of::<(u32, Color)>()).sum::<usize>()
            + self.sums.capacity() * size_of::<Color>()
            + (self.counts.capacity() + self.order.capacity() + self.bucket.capacity() + self.histogram.capacity()) * 4
    }

    /// Splats `photons` into the points of the last [`VisiblePointGrid::build`] (of
    /// `self.points`): `kernel(point, photon)` is `None` for a photon the point rejects
    /// (not counted in M), else its contribution. Afterwards `sums[i]`, `counts[i]` hold point
    /// i's Σ and M, summed in the splat order for any thread count.
    ///
    /// Photons are splatted in the order of the bucket they look up (a stable counting sort,
    /// so by bucket, then by index): consecutive photons then meet the same visible points,
    /// whose kernels stay in cache, instead of one random point per pair (trace order is
    /// spatially random).
    pub fn splat(&mut self, photons: &[Photon], kernel: impl Fn(u32, &Photon) -> Option<Color> + Sync) {
        let grid = &self.grid;
        let n = photons.len().min(u32::MAX as usize);
        let photons = &photons[..n];
        reserve_fresh(&mut self.bucket, n);
        photons.par_iter().map(|p| grid.bucket_of(p.position)).collect_into_vec(&mut self.bucket);
        let table = grid.table_len().max(1);
        self.histogram.clear();
        self.histogram.resize(table + 1, 0);
        for &b in &self.bucket {
            self.histogram[b as usize + 1] += 1;
        }
        for b in 0..table {
            self.histogram[b + 1] += self.histogram[b];
        }
        reserve_fresh(&mut self.order, n);
        self.order.resize(n, 0);
        for (i, &b) in self.bucket.iter().enumerate() {
            let slot = &mut self.histogram[b as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
        let n_chunks = n.div_ceil(SPLAT_CHUNK);
        if self.chunks.len() < n_chunks {
            self.chunks.resize_with(n_chunks, Vec::new);
        }
        self.order.par_chunks(SPLAT_CHUNK).zip(self.chunks[..n_chunks].par_iter_mut()).for_each(|(chunk, out)| {
            out.clear();
            for &i in chunk {
                let p = &photons[i as usize];
                grid.for_each_covering(p.position, |point, _| {
                    if let Some(c) = kernel(point, p) {
                        out.push((point, c));
                    }
                });
            }
        });
        let n = self.points.len();
        self.sums.clear();
        self.sums.resize(n, Color::BLACK);
        self.counts.clear();
        self.counts.resize(n, 0);
        // Chunk order, then splat order within a chunk: the same per point for any threads.
        for out in &self.chunks[..n_chunks] {
            for &(point, c) in out {
                self.sums[point as usize] += c;
                self.counts[point as usize] += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;
    use crate::spatial::HashGrid;

    /// Every (photon, point) pair the splat grid reports is one the photon grid's query with
    /// the point's radius reports, and no other: the same sets, including points on cell
    /// boundaries, radii spanning 500×, duplicates and invalid points.
    #[test]
    fn covering_sets_equal_the_photon_grid_queries() {
        let mut s = Sampler::new(3, 0, 0, 0);
        let photons: Vec<Vec3> =
            (0..20_000).map(|_| Vec3::new(s.next_1d(), s.next_1d(), 0.02 * s.next_1d()) * 2.0 - 0.5).collect();
        let mut points: Vec<(Vec3, f32)> = (0..3000)
            .map(|i| {
                let p = Vec3::new(s.next_1d(), s.next_1d(), 0.02 * s.next_1d()) * 2.0 - 0.5;
                // Mostly small radii, a few up to 500× larger.
                let r = if i % 100 == 0 { 0.25 } else { 5e-4 + 0.05 * s.next_1d() };
                (p, r)
            })
            .collect();
        // A point exactly on a photon, duplicates, a zero and a NaN radius, a NaN position.
        points.push((photons[7], 0.01));
        points.push(points[5]);
        points.push((Vec3::ZERO, 0.0));
        points.push((Vec3::ZERO, f32::NAN));
        points.push((Vec3::splat(f32::NAN), 0.1));
        let mut splat = VisiblePointGrid::new();
        splat.build(&points);
        let mut pairs_splat: Vec<(u32, u32)> = Vec::new();
        for (j, &q) in photons.iter().enumerate() {
            splat.for_each_covering(q, |i, _| pairs_splat.push((i, j as u32)));
        }
        let mut grid = HashGrid::new();
        grid.build(&photons, 0.02);
        let mut pairs_gather: Vec<(u32, u32)> = Vec::new();
        for (i, &(p, r)) in points.iter().enumerate() {
            grid.for_each_within(p, r, |j, _| pairs_gather.push((i as u32, j)));
        }
        pairs_splat.sort_unstable();
        pairs_gather.sort_unstable();
        assert!(pairs_gather.len() > 20_000, "{} pairs", pairs_gather.len());
        assert!(pairs_splat == pairs_gather, "splat {} pairs, gather {}", pairs_splat.len(), pairs_gather.len());
        // Bounded memory: entries ≤ 8 a point on average (module documentation).
        assert!(splat.len() <= 8 * points.len(), "{} entries", splat.len());
    }

    #[test]
    fn empty_and_degenerate_inputs() {
        let mut g = VisiblePointGrid::new();
        g.build(&[]);
        g.for_each_covering(Vec3::ZERO, |_, _| panic!("empty grid reported a point"));
        g.build(&[(Vec3::ONE, 0.5)]);
        let mut hits = 0;
        g.for_each_covering(Vec3::ONE, |i, d2| {
            assert_eq!((i, d2), (0, 0.0));
            hits += 1;
        });
        g.for_each_covering(Vec3::splat(f32::NAN), |_, _| panic!("NaN query"));
        g.for_each_covering(Vec3::splat(2.0), |_, _| panic!("outside"));
        assert_eq!(hits, 1);
    }
}
