//! Building the hash grid (module documentation of [`super`], "Build"): bounds, the counting
//! sort by bucket (sequential, or two parallel passes by super-bucket above
//! [`super::PARALLEL_BUILD_THRESHOLD`] points) and the copy of data into slot order.

use super::*;

/// Exclusive prefix sums of `counts` in place, starting at `base`; returns the total + base.
pub(super) fn exclusive_scan(counts: &mut [u32], base: u32) -> u32 {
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
pub(super) fn sort_super_bucket(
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
pub(super) fn finite_bounds<T: Sync>(items: &[T], pos: &(impl Fn(&T) -> Vec3 + Sync), parallel: bool) -> (Vec3, Vec3) {
    let (lower, upper) = bounds_where(items, pos, parallel, |_| true);
    if lower.is_finite() && upper.is_finite() {
        (lower, upper)
    } else {
        bounds_where(items, pos, parallel, |p| p.is_finite())
    }
}

pub(super) fn bounds_where<T: Sync>(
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
pub(super) fn shift_right(starts: &mut [u32], first: u32) {
    let len = starts.len();
    if len > 0 {
        starts.copy_within(0..len - 1, 1);
        starts[0] = first;
    }
}

impl HashGrid {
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

    pub(super) fn build_impl<T: Sync>(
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
}
