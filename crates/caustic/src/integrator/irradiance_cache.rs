//! Irradiance cache for the photon mapper's final gather (Ward, Rubinstein & Clear 1988,
//! "A Ray Tracing Solution for Diffuse Interreflection"; Ward & Heckbert 1992, "Irradiance
//! Gradients"; Tabellion & Lamorlette 2004; Křivánek et al. 2006, "Making Radiance and
//! Irradiance Caching Practical"; Jensen 2001, ch. 9; Mitsuba 0.6's `irrcache`).
//!
//! A record holds the irradiance E at a diffuse point from a stratified hemisphere gather of
//! M × N = `resolution` × 2·`resolution` rays in (sin²θ, φ) cells (cosine-weighted, so
//! E = π/(MN) Σ L), its radius R, and Ward & Heckbert's rotational and translational
//! gradients. Lookups blend every record whose weight w = 1 / (‖x − x_i‖/R_i + √(1 − n·n_i))
//! exceeds 1/a.
//!
//! The radius R is what keeps the interpolation honest near geometry:
//! * R is the smallest gather-hit distance among rays more than 10° above the tangent plane
//!   (Tabellion & Lamorlette 2004, as Mitsuba 0.6). Ward's harmonic mean distance lets a
//!   record at distance h from a wall reach several h (4 h in the unit test below), across
//!   the strip along the wall's foot where E changes fastest; on the default scene that was the bright band along every edge of the
//!   box (bench/RESULTS.md).
//! * R ≤ E/‖∇_t E‖ (Křivánek et al. 2006), then R is clamped to [r_min, r_max] given by the
//!   caller (the photon mapper: at least one pixel footprint, so the record count stays
//!   bounded by the image, and at most 0.2 of the scene radius).
//! * Neighbour clamping (Křivánek et al. 2006): a new record gets R ≤ R_j + ‖x − x_j‖ for
//!   every record j it overlaps, and they get R_j ≤ R + ‖x − x_j‖, so geometry one record
//!   saw limits its neighbours too.
//! * Clearance: a lookup point's own distance c to the nearest surface along its normal
//!   (the caller traces it; ∞ beyond r_max) bounds every record's radius there, R_i → min(R_i,
//!   c), and a record's own clearance bounds its R (also below r_min). An occluder parallel to
//!   the surface and closer than r_min — a light panel 1 cm under a ceiling — is otherwise
//!   seen by no record beside it (it lies within their 10° band, and r_min exceeds its
//!   distance anyway), and they covered the strip it shades with the open ceiling's
//!   irradiance; now that strip is served by records inside it or by per-sample gathers.
//! * The gradients are bounded so that extrapolating within a record's reach changes E by at
//!   most E: ‖∇_t E‖·R ≤ E and ‖∇_r E‖ ≤ E per channel. A clamp of R to r_min can leave a
//!   steep gradient (a near wall) acting over a larger radius than it allows; unbounded, that
//!   extrapolated to several times E (the blotches that had gradients off by default).
//!
//! Filling is deterministic: the caller hands [`IrradianceCache::fill`] a fixed list of
//! points processed in fixed-size waves; each wave computes candidate records in parallel
//! against the cache as it was when the wave began, then inserts them in point order,
//! skipping candidates already covered by a record inserted earlier in the same wave. The
//! result therefore does not depend on the thread count. Rendering only reads the cache. A
//! stop request ends the fill between waves (the cache keeps the records made so far).
//!
//! Storage: a uniform grid over the scene's bounds; each cell lists the records whose
//! sphere of influence (radius 2·a·R_i, for [`IrradianceCache::irradiance_relaxed`])
//! overlaps it, so a lookup visits one cell and allocates nothing.

use crate::geometry::Aabb;
use crate::math::{Color, Frame};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::f32::consts::PI;
use std::time::{Duration, Instant};

/// Points per fill wave: fixed, so the cache never depends on the thread count.
pub const WAVE_SIZE: usize = 64;

/// Records farther behind or in front of x than this fraction of R_i (Ward's d_i test) are
/// rejected.
const FRONT_TOLERANCE: f32 = 0.05;

/// Gather rays closer to the tangent plane than 10° do not limit R (Tabellion & Lamorlette
/// 2004): cos 80°.
const MIN_DISTANCE_COS: f32 = 0.173_648_2;

/// [`IrradianceCache::irradiance_relaxed`] accepts records up to this many times farther than
/// the error bound a allows.
pub const RELAXED_FACTOR: f32 = 2.0;

/// Progress of [`IrradianceCache::fill`], reported after every wave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheProgress {
    /// Candidate sites processed so far.
    pub sites_done: usize,
    pub sites_total: usize,
    /// Records in the cache.
    pub records: usize,
    /// Gather rays traced so far.
    pub gather_rays: u64,
    pub elapsed: Duration,
}

/// One cached irradiance sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    pub p: Vec3,
    pub n: Vec3,
    /// Irradiance E (RGB).
    pub e: Color,
    /// Radius of validity R (module documentation).
    pub r: f32,
    /// Rotational gradient per channel: E(n) ≈ E + (n_i × n)·∇_r.
    pub rot: [Vec3; 3],
    /// Translational gradient per channel: E(x) ≈ E + (x − x_i)·∇_t.
    pub trans: [Vec3; 3],
    /// What the record's E weighs its light by: 0 for the plain irradiance of a `diffuse`
    /// surface; otherwise a key of the BSDF whose weight it holds (the photon mapper's rough
    /// plastic: E_T, each gather ray weighted by the coating's transmittance). Lookups use
    /// records of their own key only.
    pub key: u32,
}

/// The hemisphere gather behind one record (Ward & Heckbert 1992, §3).
pub struct HemisphereGather {
    pub rows: usize,
    pub cols: usize,
}

impl HemisphereGather {
    pub fn new(resolution: u32) -> HemisphereGather {
        let rows = resolution.max(1) as usize;
        HemisphereGather { rows, cols: 2 * rows }
    }

    pub fn ray_count(&self) -> usize {
        self.rows * self.cols
    }

    /// Local direction of the sample in cell (j, k) with jitter `u`: sin²θ and φ uniform
    /// in the cell, i.e. cosine-weighted stratified sampling.
    #[inline]
    pub fn direction(&self, j: usize, k: usize, u: Vec2) -> Vec3 {
        let sin2 = (j as f32 + u.x) / self.rows as f32;
        let phi = 2.0 * PI * (k as f32 + u.y) / self.cols as f32;
        let sin_theta = sin2.sqrt();
        let cos_theta = (1.0 - sin2).max(0.0).sqrt();
        Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
    }

    /// Builds a record at `p` with shading frame `frame`. `u` gives jitter per cell and
    /// `trace(world_dir)` the radiance arriving along the gather ray and the distance to its
    /// first hit (infinite if it escapes). `buf` (reused by the caller) holds (L, d) per cell.
    /// R is the restricted minimum hit distance, limited by the gradient and clamped to
    /// [r_min, r_max] (module documentation). Returns None when the estimate is not finite.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        p: Vec3,
        frame: &Frame,
        r_min: f32,
        r_max: f32,
        buf: &mut Vec<(Color, f32)>,
        mut u: impl FnMut() -> Vec2,
        mut trace: impl FnMut(Vec3) -> (Color, f32),
    ) -> Option<Record> {
        let (m, n) = (self.rows, self.cols);
        buf.clear();
        let mut e = Color::BLACK;
        let mut min_dist = f32::INFINITY;
        let mut rot = [Vec3::ZERO; 3];
        for j in 0..m {
            for k in 0..n {
                let d = self.direction(j, k, u());
                let (l, dist) = trace(frame.to_world(d));
                let l = if l.is_valid() { l } else { Color::BLACK };
                let dist = if dist > 0.0 { dist } else { f32::INFINITY };
                buf.push((l, dist));
                e += l;
                if d.z > MIN_DISTANCE_COS {
                    min_dist = min_dist.min(dist);
                }
                // Rotational gradient: dE/dα = ∫ L tanθ (a·v) cosθ dω for a rotation α
                // about the tangent axis a (Ward & Heckbert 1992, eq. 4, with v = n × d /
                // sinθ = (−sin φ, cos φ, 0)).
                let tan_theta = (d.x * d.x + d.y * d.y).sqrt() / d.z.max(1e-4);
                let sin_theta = (d.x * d.x + d.y * d.y).sqrt();
                if sin_theta > 0.0 {
                    let v = Vec3::new(-d.y, d.x, 0.0) / sin_theta;
                    for (c, g) in rot.iter_mut().enumerate() {
                        *g += v * (tan_theta * l[c]);
                    }
                }
            }
        }
        let scale = PI / (m * n) as f32;
        let e = e * scale;
        if !e.is_valid() {
            return None;
        }
        for g in &mut rot {
            *g *= scale;
        }
        // Translational gradient (Ward & Heckbert 1992, eq. 5, cosine-weighted version):
        // each cell wall moves by (displacement / distance) and sweeps solid angle weighted
        // by cosθ. Walls between rows (at θ_j⁻) move along u_k; walls between columns
        // (at φ_k⁻) along v_k⁻.
        let mut trans = [Vec3::ZERO; 3];
        let dphi = 2.0 * PI / n as f32;
        for k in 0..n {
            let phi_c = (k as f32 + 0.5) * dphi;
            let uk = Vec3::new(phi_c.cos(), phi_c.sin(), 0.0);
            let phi_m = k as f32 * dphi;
            let vk = Vec3::new(-phi_m.sin(), phi_m.cos(), 0.0);
            let kp = (k + n - 1) % n;
            for j in 0..m {
                let (l, dist) = buf[j * n + k];
                if j > 0 {
                    let (lp, dp) = buf[(j - 1) * n + k];
                    let sin2 = j as f32 / m as f32;
                    let (sin_m, cos2_m) = (sin2.sqrt(), 1.0 - sin2);
                    let w = dphi * sin_m * cos2_m / dist.min(dp);
                    for (c, g) in trans.iter_mut().enumerate() {
                        *g += uk * (w * (l[c] - lp[c]));
                    }
                }
                let (lp, dp) = buf[j * n + kp];
                let sin_m = (j as f32 / m as f32).sqrt();
                let sin_p = ((j + 1) as f32 / m as f32).sqrt();
                // ∫ cosθ sinθ dθ / (d sinθ) over the wall = (sin θ⁺ − sin θ⁻) / d.
                let w = (sin_p - sin_m) / dist.min(dp);
                for (c, g) in trans.iter_mut().enumerate() {
                    *g += vk * (w * (l[c] - lp[c]));
                }
            }
        }
        let to_world = |g: Vec3| frame.to_world(g);
        let mut rot = rot.map(to_world);
        let mut trans = trans.map(to_world);
        if !rot.iter().chain(&trans).all(|g| g.is_finite()) {
            return None;
        }
        // Gradient-limited radius (Křivánek et al. 2006): R ≤ E/‖∇_t E‖, so a steep
        // irradiance change is not extrapolated far. Everything escaped: R is infinite and
        // clamps to r_max.
        let grad = (trans[0] + trans[1] + trans[2]).length() / 3.0;
        let mut r = min_dist;
        if grad > 0.0 && grad.is_finite() {
            r = r.min(e.average() / grad);
        }
        let r = r.clamp(r_min, r_max.max(r_min));
        // Bound the extrapolation within the reach of the record: |ΔE| ≤ E per channel.
        for c in 0..3 {
            let t = trans[c].length() * r;
            if t > e[c] {
                trans[c] *= e[c] / t;
            }
            let q = rot[c].length();
            if q > e[c] {
                rot[c] *= e[c] / q;
            }
        }
        Some(Record { p, n: frame.n, e, r, rot, trans, key: 0 })
    }
}

/// Ward et al. 1988, eq. 5: w_i(x, n) = 1 / (‖x − x_i‖/R_i + √(1 − n·n_i)), with R_i no
/// larger than the lookup point's `clearance` (module documentation; `f32::INFINITY` for
/// none). Returns 0 for records facing away or lying in front of x (Ward's d_i test).
#[inline]
pub fn weight(rec: &Record, p: Vec3, n: Vec3, clearance: f32, key: u32) -> f32 {
    let cos = n.dot(rec.n);
    if !(cos > 0.0) || rec.key != key {
        return 0.0;
    }
    let d = p - rec.p;
    // d_i = (x − x_i)·(n + n_i)/2 < 0: x_i lies in front of x.
    if d.dot(n + rec.n) * 0.5 < -FRONT_TOLERANCE * rec.r {
        return 0.0;
    }
    let denom = d.length() / rec.r.min(clearance) + (1.0 - cos).max(0.0).sqrt();
    1.0 / denom.max(1e-6)
}

/// Extrapolation of a record to (p, n), with or without its gradients.
#[inline]
fn extrapolate(rec: &Record, p: Vec3, n: Vec3, gradients: bool) -> Color {
    if !gradients {
        return rec.e;
    }
    let axis = rec.n.cross(n);
    let dp = p - rec.p;
    let mut e = rec.e;
    for c in 0..3 {
        let v = rec.e[c] + axis.dot(rec.rot[c]) + dp.dot(rec.trans[c]);
        match c {
            0 => e.r = v,
            1 => e.g = v,
            _ => e.b = v,
        }
    }
    // Extrapolation may overshoot; irradiance is never negative.
    e.max(Color::BLACK)
}

/// A lookup: position, unit normal (the record side), the point's clearance along its normal
/// (`f32::INFINITY` for none) and the record key it wants ([`Record::key`]).
#[derive(Clone, Copy, Debug)]
pub struct Query {
    pub p: Vec3,
    pub n: Vec3,
    pub clearance: f32,
    pub key: u32,
}

impl Query {
    /// A plain-irradiance lookup without clearance.
    pub fn at(p: Vec3, n: Vec3) -> Query {
        Query { p, n, clearance: f32::INFINITY, key: 0 }
    }
}

#[derive(Debug)]
pub struct IrradianceCache {
    records: Vec<Record>,
    /// Error bound a: records with w > 1/a are used.
    quality: f32,
    gradients: bool,
    origin: Vec3,
    cell: f32,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
    /// Gather rays traced while filling.
    pub gather_rays: u64,
}

impl IrradianceCache {
    /// An empty cache over `bounds`; `r_max` is the largest record radius.
    pub fn new(bounds: Aabb, r_max: f32, quality: f32, gradients: bool) -> IrradianceCache {
        let quality = if quality > 0.0 && quality.is_finite() { quality } else { 1.0 };
        let ext = bounds.extent().max(Vec3::splat(1e-6));
        let target = (quality * r_max).max(ext.max_element() / 64.0).max(1e-6);
        let dims = [0, 1, 2].map(|a| ((ext[a] / target).ceil() as usize).clamp(1, 64));
        let cell = [0, 1, 2].map(|a| ext[a] / dims[a] as f32).into_iter().fold(0.0f32, f32::max);
        let origin = if bounds.is_empty() { Vec3::ZERO } else { bounds.min };
        IrradianceCache {
            records: Vec::new(),
            quality,
            gradients,
            origin,
            cell,
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
            gather_rays: 0,
        }
    }

    pub fn records(&self) -> &[Record] {
        &self.records
    }

    pub fn len(&self) -> usize {
        self.records.len()
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    #[inline]
    fn cell_coord(&self, p: Vec3) -> [usize; 3] {
        let q = (p - self.origin) / self.cell;
        [0, 1, 2].map(|a| {
            let v = q[a].floor();
            if v.is_finite() && v > 0.0 {
                (v as usize).min(self.dims[a] - 1)
            } else {
                0
            }
        })
    }

    #[inline]
    fn cell_index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Adds a record to every cell its sphere of influence overlaps (radius 2·a·R, the reach
    /// of [`IrradianceCache::irradiance_relaxed`]).
    pub fn insert(&mut self, rec: Record) {
        let idx = self.records.len() as u32;
        let reach = Vec3::splat(RELAXED_FACTOR * self.quality * rec.r);
        let lo = self.cell_coord(rec.p - reach);
        let hi = self.cell_coord(rec.p + reach);
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    let i = self.cell_index([x, y, z]);
                    self.cells[i].push(idx);
                }
            }
        }
        self.records.push(rec);
    }

    /// Neighbour clamping (Křivánek et al. 2006): R ≤ R_j + ‖x − x_j‖ and then
    /// R_j ≤ R + ‖x − x_j‖ for the records j listed in the cells within R of the new record
    /// (every record whose reach comes that close; for the others both bounds hold already or
    /// do not matter where they are used).
    fn clamp_neighbors(&mut self, rec: &mut Record) {
        if self.records.is_empty() {
            return;
        }
        let reach = Vec3::splat(rec.r);
        let lo = self.cell_coord(rec.p - reach);
        let hi = self.cell_coord(rec.p + reach);
        for pass in 0..2 {
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        let cell = &self.cells[self.cell_index([x, y, z])];
                        for &j in cell {
                            let other = &mut self.records[j as usize];
                            let d = (other.p - rec.p).length();
                            // A record listed in several cells is clamped again: harmless.
                            if pass == 0 {
                                rec.r = rec.r.min(other.r + d);
                            } else {
                                other.r = other.r.min(rec.r + d);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Visits every record with w_i(p, n) > 1/(a·`relax`), with its weight.
    #[inline]
    fn for_each_near(&self, q: Query, relax: f32, mut f: impl FnMut(&Record, f32)) {
        let Query { p, n, clearance, key } = q;
        if self.records.is_empty() {
            return;
        }
        let cell = &self.cells[self.cell_index(self.cell_coord(p))];
        let min_w = 1.0 / (self.quality * relax);
        for &i in cell {
            let rec = &self.records[i as usize];
            let w = weight(rec, p, n, clearance, key);
            if w > min_w {
                f(rec, w);
            }
        }
    }

    /// True when some record has w > 1/a at (p, n) with the point's `clearance`.
    pub fn covers(&self, q: Query) -> bool {
        let mut any = false;
        self.for_each_near(q, 1.0, |_, _| any = true);
        any
    }

    /// Ward & Heckbert 1992, eq. 6: E(x) = Σ w_i (E_i + (n_i × n)·∇_r E_i +
    /// (x − x_i)·∇_t E_i) / Σ w_i over records with w_i > 1/a; None where no record covers x.
    /// `clearance`: the point's own distance to geometry along its normal (module
    /// documentation), `f32::INFINITY` for none.
    pub fn irradiance(&self, q: Query) -> Option<Color> {
        self.blend(q, 1.0)
    }

    /// [`IrradianceCache::irradiance`] with the error bound relaxed to a·[`RELAXED_FACTOR`],
    /// for points the fill did not reach (as Mitsuba 0.6 relaxes its quality for the final
    /// render after the overture pass): between two candidate sites, or seen through another
    /// branch of a specular chain than the fill followed.
    pub fn irradiance_relaxed(&self, q: Query) -> Option<Color> {
        self.blend(q, RELAXED_FACTOR)
    }

    #[inline]
    fn blend(&self, q: Query, relax: f32) -> Option<Color> {
        let mut sum = Color::BLACK;
        let mut wsum = 0.0f32;
        self.for_each_near(q, relax, |rec, w| {
            sum += extrapolate(rec, q.p, q.n, self.gradients) * w;
            wsum += w;
        });
        (wsum > 0.0).then(|| sum / wsum)
    }

    /// Fills the cache from `points` candidate sites in fixed-order waves (see the module
    /// comment). `site(i)` returns candidate i's position, shading normal, clearance and whatever
    /// `compute` needs (or None); `compute(i, &site)` its record. `rays_per_record` only
    /// feeds the [`IrradianceCache::gather_rays`] count. Results do not depend on the
    /// thread count. Before each wave `stop()` may end the fill (it then returns false);
    /// after each wave `progress` hears how far it got.
    pub fn fill<T, S, C>(
        &mut self,
        points: usize,
        rays_per_record: usize,
        site: S,
        compute: C,
        stop: impl Fn() -> bool,
        mut progress: impl FnMut(CacheProgress),
    ) -> bool
    where
        T: Send,
        S: Fn(usize) -> Option<(Query, T)> + Sync,
        C: Fn(usize, &T) -> Option<Record> + Sync,
    {
        let started = Instant::now();
        let mut start = 0;
        while start < points {
            if stop() {
                return false;
            }
            let end = (start + WAVE_SIZE).min(points);
            let this = &*self;
            let candidates: Vec<Option<(Record, Query)>> = (start..end)
                .into_par_iter()
                .map(|i| {
                    let (q, data) = site(i)?;
                    if this.covers(q) {
                        return None;
                    }
                    compute(i, &data).map(|rec| (rec, q))
                })
                .collect();
            let computed = candidates.iter().flatten().count();
            self.gather_rays += (computed * rays_per_record) as u64;
            for (mut rec, q) in candidates.into_iter().flatten() {
                if !self.covers(q) {
                    self.clamp_neighbors(&mut rec);
                    self.insert(rec);
                }
            }
            start = end;
            progress(CacheProgress {
                sites_done: end,
                sites_total: points,
                records: self.records.len(),
                gather_rays: self.gather_rays,
                elapsed: started.elapsed(),
            });
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Sampler;

    fn record_at(p: Vec3, n: Vec3, r: f32) -> Record {
        Record { p, n, e: Color::WHITE, r, rot: [Vec3::ZERO; 3], trans: [Vec3::ZERO; 3], key: 0 }
    }

    #[test]
    fn weight_follows_ward() {
        let rec = record_at(Vec3::ZERO, Vec3::Z, 0.5);
        // Distance term: 0.25 / 0.5 = 0.5 → w = 2.
        assert!((weight(&rec, Vec3::new(0.25, 0.0, 0.0), Vec3::Z, f32::INFINITY, 0) - 2.0).abs() < 1e-5);
        // Normal term: n·n_i = 0.75 → √0.25 = 0.5 → w = 2.
        let n = Vec3::new((1.0f32 - 0.75 * 0.75).sqrt(), 0.0, 0.75);
        assert!((weight(&rec, Vec3::ZERO, n, f32::INFINITY, 0) - 2.0).abs() < 1e-4);
        // Facing away, or the record in front of x: rejected.
        assert_eq!(weight(&rec, Vec3::ZERO, -Vec3::Z, f32::INFINITY, 0), 0.0);
        assert_eq!(weight(&rec, Vec3::new(0.0, 0.0, -0.2), Vec3::Z, f32::INFINITY, 0), 0.0);
        // Behind x (x above the record) is fine.
        assert!(weight(&rec, Vec3::new(0.0, 0.0, 0.2), Vec3::Z, f32::INFINITY, 0) > 0.0);
    }

    #[test]
    fn lookup_uses_records_above_threshold_only() {
        let b = Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        let mut cache = IrradianceCache::new(b, 0.5, 1.0, false);
        let mut a = record_at(Vec3::ZERO, Vec3::Z, 0.5);
        a.e = Color::splat(1.0);
        let mut c = record_at(Vec3::new(0.6, 0.0, 0.0), Vec3::Z, 0.5);
        c.e = Color::splat(3.0);
        cache.insert(a);
        cache.insert(c);
        // At x = 0.1 only a (w = 5) qualifies; c has 0.5/0.5 = 1 → w = 1, not > 1.
        let e = cache.irradiance(Query::at(Vec3::new(0.1, 0.0, 0.0), Vec3::Z)).unwrap();
        assert!((e.r - 1.0).abs() < 1e-6, "{e:?}");
        // At x = 0.3 both have w = 0.5/0.3: the mean.
        let e = cache.irradiance(Query::at(Vec3::new(0.3, 0.0, 0.0), Vec3::Z)).unwrap();
        assert!((e.r - 2.0).abs() < 1e-4, "{e:?}");
        assert!(cache.irradiance(Query::at(Vec3::new(-0.9, 0.9, 0.0), Vec3::Z)).is_none());
    }

    /// A plane z = 0 under an infinite ceiling at height h whose radiance is a + b·x:
    /// E(x) = π (a + b x) exactly, so ∇_t E = (π b, 0, 0). A sky L(d) = a + c·d_x gives
    /// E(n) = π a + (2π/3) c n_x, so ∇_r E = (0, 2π c/3, 0).
    #[test]
    fn gradients_recover_analytic_slopes() {
        let g = HemisphereGather::new(14);
        let mut buf = Vec::new();
        let frame = Frame::from_normal(Vec3::Z);
        let (a, b, h) = (1.0f32, 0.5f32, 0.7f32);
        let mut s = Sampler::new(1, 2, 3, 4);
        let p = Vec3::new(0.2, -0.1, 0.0);
        let rec = g
            .record(
                p,
                &frame,
                0.0,
                100.0,
                &mut buf,
                || s.next_2d(),
                |d| {
                    let t = h / d.z;
                    let hit = p + d * t;
                    (Color::splat(a + b * hit.x), t)
                },
            )
            .unwrap();
        let e_exact = PI * (a + b * p.x);
        assert!((rec.e.r - e_exact).abs() < 0.03 * e_exact, "E {} vs {e_exact}", rec.e.r);
        let gt = rec.trans[0];
        eprintln!("translational gradient {gt:?} vs ({}, 0, 0)", PI * b);
        assert!((gt.x - PI * b).abs() < 0.1 * PI * b, "{gt:?}");
        assert!(gt.y.abs() < 0.05 * PI * b && gt.z.abs() < 1e-4, "{gt:?}");

        let c = 0.6f32;
        let mut s = Sampler::new(5, 6, 7, 8);
        let rec = g
            .record(p, &frame, 0.0, 100.0, &mut buf, || s.next_2d(), |d| (Color::splat(a + c * d.x), f32::INFINITY))
            .unwrap();
        let gr = rec.rot[0];
        let expect = 2.0 * PI * c / 3.0;
        eprintln!("rotational gradient {gr:?} vs (0, {expect}, 0)");
        assert!((gr.y - expect).abs() < 0.05 * expect, "{gr:?}");
        assert!(gr.x.abs() < 0.2 * expect && gr.z.abs() < 1e-4, "{gr:?}");
        // Distant sky: no translational change.
        assert!(rec.trans[0].length() < 1e-6);

        // Extrapolating the ramp record by its gradient predicts the change of E nearby.
        let mut s = Sampler::new(9, 9, 9, 9);
        let rec = g
            .record(
                p,
                &frame,
                0.0,
                100.0,
                &mut buf,
                || s.next_2d(),
                |d| {
                    let t = h / d.z;
                    (Color::splat(a + b * (p + d * t).x), t)
                },
            )
            .unwrap();
        let q = p + Vec3::new(0.1, 0.0, 0.0);
        let with = extrapolate(&rec, q, Vec3::Z, true).r;
        let without = extrapolate(&rec, q, Vec3::Z, false).r;
        // The record's own E carries gather noise; its change along x must match π b Δx.
        let change = PI * b * 0.1;
        assert!(((with - without) - change).abs() < 0.1 * change, "{with} {without} {change}");
    }

    /// A floor point 0.1 from a wall (x = 0.1) under a ceiling at height 1: R is the distance
    /// to the wall (the nearest hit more than 10° above the floor), not the harmonic mean of
    /// all hits (about 4× larger here), so the record does not reach across the wall's foot.
    #[test]
    fn radius_is_the_nearest_hit_distance() {
        let g = HemisphereGather::new(14);
        let mut buf = Vec::new();
        let mut s = Sampler::new(1, 1, 1, 1);
        let (h, ceiling) = (0.1f32, 1.0f32);
        let mut inv = 0.0f64;
        let rec = g
            .record(
                Vec3::ZERO,
                &Frame::from_normal(Vec3::Z),
                0.0,
                10.0,
                &mut buf,
                || s.next_2d(),
                |d| {
                    let to_ceiling = ceiling / d.z;
                    let t = if d.x > 0.0 { to_ceiling.min(h / d.x) } else { to_ceiling };
                    inv += 1.0 / t as f64;
                    (Color::splat(1.0), t)
                },
            )
            .unwrap();
        let harmonic = (g.ray_count() as f64 / inv) as f32;
        eprintln!("R {} (harmonic mean {harmonic})", rec.r);
        assert!(rec.r >= h && rec.r < 1.05 * h, "R {}", rec.r);
        assert!(harmonic > 2.0 * rec.r, "harmonic mean {harmonic}");
    }

    /// A record whose R was clamped up to r_min keeps its gradient's extrapolation within E.
    #[test]
    fn gradients_are_bounded_by_the_record_radius() {
        let g = HemisphereGather::new(8);
        let mut buf = Vec::new();
        let mut s = Sampler::new(2, 2, 2, 2);
        // A steep ramp on a ceiling at height 0.1: ∇_t E = π·20, E ≈ π, so E/‖∇_t E‖ = 0.05.
        let rec = g
            .record(
                Vec3::ZERO,
                &Frame::from_normal(Vec3::Z),
                0.5,
                1.0,
                &mut buf,
                || s.next_2d(),
                |d| {
                    let t = 0.1 / d.z;
                    (Color::splat((1.0 + 20.0 * d.x * t).max(0.0)), t)
                },
            )
            .unwrap();
        assert_eq!(rec.r, 0.5);
        for c in 0..3 {
            assert!(rec.trans[c].length() * rec.r <= rec.e[c] * 1.0001, "{:?} {:?}", rec.trans[c], rec.e);
            assert!(rec.rot[c].length() <= rec.e[c] * 1.0001);
        }
        let far = extrapolate(&rec, Vec3::new(0.5, 0.0, 0.0), Vec3::Z, true);
        assert!(far.r <= 2.0001 * rec.e.r, "{far:?} vs {:?}", rec.e);
    }

    /// Neighbour clamping: a small record limits the radius of the larger records around it,
    /// R_j ≤ R + ‖x − x_j‖, before and after it was inserted.
    #[test]
    fn neighbour_clamping_limits_radii() {
        let b = Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        let mut cache = IrradianceCache::new(b, 1.0, 0.5, false);
        // Site 0 at x = 0 with R = 1; site 1 at x = 0.6, beyond site 0's reach a·R = 0.5, with
        // R = 0.05; site 2 at x = −0.7 with R = 1.
        let at = [(0.0f32, 1.0f32), (0.6, 0.05), (-0.7, 1.0)];
        let site = |i: usize| Some((Query::at(Vec3::new(at[i].0, 0.0, 0.0), Vec3::Z), i));
        let compute = |_: usize, &i: &usize| Some(record_at(Vec3::new(at[i].0, 0.0, 0.0), Vec3::Z, at[i].1));
        assert!(cache.fill(3, 1, site, compute, || false, |_| {}));
        let r: Vec<f32> = cache.records().iter().map(|r| r.r).collect();
        assert_eq!(r.len(), 3, "{r:?}");
        assert!((r[0] - 0.65).abs() < 1e-5, "{r:?}"); // 0.05 + 0.6
        assert!((r[1] - 0.05).abs() < 1e-6, "{r:?}");
        assert!((r[2] - 1.0).abs() < 1e-6, "{r:?}"); // 0.7 from x = 0: R_0 + 0.7 > 1
    }

    #[test]
    fn fill_stops_between_waves_and_reports_progress() {
        let b = Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        let mut cache = IrradianceCache::new(b, 0.01, 1.0, false);
        let site = |i: usize| Some((Query::at(Vec3::new(i as f32 * 0.001 - 0.5, 0.0, 0.0), Vec3::Z), i));
        let compute =
            |_: usize, &i: &usize| Some(record_at(Vec3::new(i as f32 * 0.001 - 0.5, 0.0, 0.0), Vec3::Z, 1e-4));
        let waves = std::cell::Cell::new(0);
        let mut seen = Vec::new();
        let done = cache.fill(
            1000,
            7,
            site,
            compute,
            || waves.get() == 2,
            |p| {
                waves.set(waves.get() + 1);
                seen.push(p);
            },
        );
        assert!(!done);
        assert_eq!(seen.len(), 2);
        assert_eq!((seen[1].sites_done, seen[1].sites_total, seen[1].records), (2 * WAVE_SIZE, 1000, 2 * WAVE_SIZE));
        assert_eq!(seen[1].gather_rays, 7 * 2 * WAVE_SIZE as u64);
        assert_eq!(cache.len(), 2 * WAVE_SIZE);
    }

    #[test]
    fn fill_is_independent_of_wave_parallelism() {
        let b = Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        let fill = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut cache = IrradianceCache::new(b, 0.3, 1.0, true);
                let site = |i: usize| {
                    let x = (i % 20) as f32 / 10.0 - 1.0;
                    let y = (i / 20) as f32 / 10.0 - 1.0;
                    Some((Query::at(Vec3::new(x, y, 0.0), Vec3::Z), Vec3::new(x, y, 0.0)))
                };
                let compute = |i: usize, p: &Vec3| {
                    let mut rec = record_at(*p, Vec3::Z, 0.1 + 0.01 * (i % 7) as f32);
                    rec.e = Color::splat(i as f32);
                    Some(rec)
                };
                cache.fill(400, 1, site, compute, || false, |_| {});
                cache.records().to_vec()
            })
        };
        let one = fill(1);
        assert!(one.len() > 10);
        assert_eq!(one, fill(2));
    }
}
