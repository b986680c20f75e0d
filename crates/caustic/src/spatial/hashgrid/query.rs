//! Fixed-radius queries over the hash grid (module documentation of [`super`], "Queries" and
//! "Latency"): the cells of the query's box (rows culled for large radii), small boxes with
//! their buckets prefetched, a linear scan when the box holds too many cells, and the SIMD scan
//! of a bucket's points.

use super::*;

impl HashGrid {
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

    /// The query behind both callbacks: `f(slot, d²)`.
    #[inline(always)]
    pub(super) fn query(&self, query: Vec3, radius: f32, mut bucket: impl FnMut(usize), mut f: impl FnMut(usize, f32)) {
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
    pub(super) fn query_small_box(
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
    pub(super) fn visit_cell(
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
    pub(super) fn bucket_range(&self, map: &CellMap, cell: IVec3) -> (usize, usize, u32) {
        let b = map.bucket_of_cell(cell);
        let raw = self.cell_start[b];
        ((raw & START_MASK) as usize, (self.cell_start[b + 1] & START_MASK) as usize, raw)
    }

    /// Scans the non-empty bucket `start..end` (table entry `raw`) for the points of `cell`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn scan_bucket(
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
    pub(super) fn scan(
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
}

/// Conservative culling of the rows of a large query box, in cell units and f64. A point assigned
/// to cell j lies within `tol` cells of [j, j + 1] (the f32 cell computation errs by at most
/// ~2⁻²³ of the coordinate), and a reported point is within r(1 + 2⁻²¹) of the query; so a cell
/// whose gap to the query exceeds `reach` cells cannot hold a reported point.
pub(super) struct RowCull {
    /// The query in cell units.
    u: [f64; 3],
    reach: f64,
}

impl RowCull {
    /// `None` where the f32 cell computation cannot resolve cells well enough for the bound to
    /// be useful, or overflows (huge extents: cells saturate and the bound would not hold).
    pub(super) fn new(map: &CellMap, query: Vec3, radius: f32) -> Option<RowCull> {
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
    pub(super) fn gap(j: i32, u: f64) -> f64 {
        let j = j as f64;
        (j - u).max(u - (j + 1.0)).max(0.0)
    }

    /// The cells of row (y, z), within [lo, hi], that can hold a reported point.
    #[inline]
    pub(super) fn x_range(&self, y: i32, z: i32, lo: i32, hi: i32) -> Option<(i32, i32)> {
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
