//! `heterogeneous` (Mitsuba 3's `src/media/heterogeneous.cpp`): extinction and albedo from
//! volumes ([`super::volume`]), `σ_t = scale · sigma_t(p)`, `σ_s = σ_t · albedo(p)`.
//!
//! | parameter | default | meaning                                                     |
//! |-----------|---------|-------------------------------------------------------------|
//! | `sigma_t` | 1       | float, rgb or `<volume>`: extinction (inverse scene units)  |
//! | `albedo`  | 0.75    | float, rgb or `<volume>`: single-scattering albedo in [0,1] |
//! | `scale`   | 1       | factor on the extinction                                    |
//!
//! (`phase`, `sample_emitters` belong to every medium and are read by the medium loader.)
//!
//! Domain: as in Mitsuba (`Medium::sample_interaction` clips the ray to
//! `sigma_t->bbox()`), the medium exists only inside the world bounding box of the
//! `sigma_t` volume, `to_world`·[0, 1]³ — also for a `constvolume` or a plain float. Outside
//! it a ray travels freely.
//!
//! Free-flight sampling is delta tracking (Woodcock et al. 1965; Novák et al. 2018, §5.1)
//! against the piecewise-constant majorant of [`super::majorant`], walked with a DDA
//! (pbrt-v4's `SampleT_maj`). Transmittance is ratio tracking (Novák, Selle & Jarosz 2014,
//! eq. 6): `T = Π (1 − σ_t(x_i)/μ̄)` over tentative collisions `x_i` sampled with `μ̄`.
//!
//! Chromatic extinction: the majorant `μ̄` is one scalar per cell, the largest channel
//! (Mitsuba 3's `get_majorant` is `scale·max()` over all channels too). A tentative
//! collision is real with probability `P_r = mean_c(σ_t,c)/μ̄` and null with `1 − P_r`, and
//! the path weight is multiplied by `σ_s/mean(σ_t)` at a real collision and by
//! `σ_n/mean(σ_n)`, `σ_n = μ̄ − σ_t`, at a null one — spectral tracking with the
//! channel-averaged collision probabilities (Kutz et al. 2017, §4, "average" probabilities),
//! exactly what Mitsuba 3's volpath does for heterogeneous media (`null_scatter_prob =
//! mean(σ_n/μ̄)`, real weight `σ_s / mean(σ_t/μ̄)`). It is unbiased for every channel and,
//! unlike sampling one channel's free flight and dividing by its pdf, never divides by the
//! pdf of a thin channel; null weights are bounded by 3 per collision. For a grey medium it
//! is plain delta tracking (weight = albedo at a real collision, 1 at null ones).
//!
//! MIS densities ([`MediumSample::pdf_forward`], `pdf_reverse`): delta tracking's density is
//! not available in closed form, so the sample carries the deterministic stand-in
//! `T̄(0, t) · σ̄_t` with `T̄ = exp(−∫ μ̄)` the majorant transmittance of the segment walked
//! and `σ̄_t` the channel mean of the extinction at the collision; the reverse density is
//! `T̄(0, t)` (the homogeneous medium's convention: no density factor at the segment start),
//! and both are `T̄(0, tmax)` when the segment end is reached. Being a fixed
//! function of the path's geometry it keeps any MIS built from it unbiased.
//!
//! A majorant below the density makes delta tracking biased (its real-collision probability
//! exceeds 1) and ratio tracking's factors negative: every tentative collision checks it and
//! counts violations ([`Heterogeneous::majorant_violations`]); [`Heterogeneous::verify_majorant`]
//! checks a grid against dense lookups.

use super::majorant::{Dda, MajorantGrid, Segment};
use super::volume::Volume;
use super::MediumSample;
use crate::math::{Color, Sampler};
use glam::{Affine3A, Vec3};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Relative slack allowed above the majorant before a lookup counts as a violation (the
/// trilinear weights are rounded to f32).
const MAJORANT_SLACK: f32 = 1e-4;

#[derive(Clone, Debug)]
pub struct Heterogeneous {
    sigma_t: Arc<Volume>,
    albedo: Arc<Volume>,
    scale: f32,
    majorant: MajorantGrid,
    /// World bounding box of the `sigma_t` domain.
    bbox: (Vec3, Vec3),
    /// True when `to_world` of `sigma_t` has no rotation or shear: the world box is exactly
    /// the volume's unit cube and the DDA walks its cells. Otherwise (Mitsuba still clips
    /// to the world box) one majorant, the global maximum, covers the box.
    aligned: bool,
    global_majorant: f32,
    violations: Arc<AtomicU64>,
}

impl Heterogeneous {
    /// A medium of `scale · sigma_t` and `albedo`; the caller has checked the values
    /// (σ_t ≥ 0, albedo in [0, 1], scale finite and ≥ 0).
    pub fn new(sigma_t: Arc<Volume>, albedo: Arc<Volume>, scale: f32) -> Heterogeneous {
        let majorant = MajorantGrid::new(&sigma_t, scale);
        let m = sigma_t.to_local().matrix3;
        let aligned = m.x_axis.y == 0.0
            && m.x_axis.z == 0.0
            && m.y_axis.x == 0.0
            && m.y_axis.z == 0.0
            && m.z_axis.x == 0.0
            && m.z_axis.y == 0.0;
        let global_majorant = scale * sigma_t.max().max(0.0);
        let bbox = sigma_t.bbox();
        Heterogeneous {
            sigma_t,
            albedo,
            scale,
            majorant,
            bbox,
            aligned,
            global_majorant,
            violations: Arc::new(AtomicU64::new(0)),
        }
    }

    /// Replaces the majorant grid (tests: a majorant deliberately below the density).
    pub fn with_majorant(mut self, majorant: MajorantGrid) -> Heterogeneous {
        self.global_majorant = majorant.max();
        self.majorant = majorant;
        self
    }

    pub fn majorant_grid(&self) -> &MajorantGrid {
        &self.majorant
    }

    /// World bounding box of the medium's domain.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bbox
    }

    fn inside(&self, p: Vec3) -> bool {
        p.cmpge(self.bbox.0).all() && p.cmple(self.bbox.1).all()
    }

    /// Extinction `scale · sigma_t(p)` (zero outside the domain).
    #[inline]
    pub fn sigma_t(&self, p: Vec3) -> Color {
        if !self.inside(p) {
            return Color::BLACK;
        }
        self.sigma_t.eval(p) * self.scale
    }

    /// Single-scattering albedo at `p` (what a scattering vertex weighs the phase function by
    /// is already in the sample's weight; this is for estimators that need it separately).
    #[inline]
    pub fn albedo(&self, p: Vec3) -> Color {
        self.albedo.eval(p)
    }

    /// Scattering coefficient `σ_t · albedo` at `p`.
    #[inline]
    pub fn sigma_s(&self, p: Vec3) -> Color {
        self.sigma_t(p) * self.albedo(p)
    }

    /// Tentative collisions where the extinction exceeded the majorant, since construction.
    pub fn majorant_violations(&self) -> u64 {
        self.violations.load(Ordering::Relaxed)
    }

    /// Bytes of voxel data (both volumes) and of the majorant grid.
    pub fn memory_bytes(&self) -> (usize, usize) {
        (self.sigma_t.memory_bytes() + self.albedo.memory_bytes(), self.majorant.memory_bytes())
    }

    /// The part `[t0, t1]` of `o + t·d`, `t ∈ [0, tmax]`, inside the world box.
    #[inline]
    fn clip(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<(f32, f32)> {
        let inv = d.recip();
        let a = (self.bbox.0 - o) * inv;
        let b = (self.bbox.1 - o) * inv;
        // NaN (0·∞ on a slab plane) is dropped by f32::max/min.
        let lo = a.min(b);
        let hi = a.max(b);
        let t0 = lo.x.max(lo.y).max(lo.z).max(0.0);
        let t1 = hi.x.min(hi.y).min(hi.z).min(tmax);
        (t0 < t1).then_some((t0, t1))
    }

    #[inline]
    fn segments(&self, ol: Vec3, dl: Vec3, t0: f32, t1: f32) -> Segments<'_> {
        if self.aligned {
            Segments::Grid(self.majorant.segments(ol, dl, t0, t1))
        } else {
            Segments::One(Some(Segment { t0, t1, majorant: self.global_majorant }))
        }
    }

    #[inline]
    fn local(&self) -> &Affine3A {
        self.sigma_t.to_local()
    }

    /// Extinction at the local point `pl` of the sigma_t volume, checked against `mu`.
    #[inline]
    fn sigma_t_checked(&self, pl: Vec3, mu: f32) -> Color {
        let st = self.sigma_t.eval_local(pl) * self.scale;
        if st.max_component() > mu * (1.0 + MAJORANT_SLACK) {
            self.violations.fetch_add(1, Ordering::Relaxed);
        }
        st
    }

    /// Free-flight sampling along `o + t·d` (`d` unit), `t ∈ [0, tmax)`, by delta tracking
    /// (module docs for the weights and densities).
    pub fn sample_interaction(&self, o: Vec3, d: Vec3, tmax: f32, sampler: &mut Sampler) -> MediumSample {
        let Some((ta, tb)) = self.clip(o, d, tmax) else {
            return MediumSample::passed(tmax);
        };
        let (ol, dl) = (self.local().transform_point3(o), self.local().transform_vector3(d));
        let mut weight = Color::WHITE;
        // ∫ μ̄ dt over the part walked (the MIS stand-in's exponent).
        let mut tau = 0.0f32;
        for seg in self.segments(ol, dl, ta, tb) {
            let mu = seg.majorant;
            if !(mu > 0.0) {
                continue;
            }
            let mut t = seg.t0;
            loop {
                let step = -(1.0 - sampler.next_1d()).ln() / mu;
                if t + step >= seg.t1 {
                    tau += mu * (seg.t1 - t);
                    break;
                }
                t += step;
                tau += mu * step;
                let st = self.sigma_t_checked(ol + dl * t, mu);
                let mean = st.average();
                // Kutz et al. 2017: real collision with the channel-averaged probability.
                if sampler.next_1d() * mu < mean {
                    let p = o + d * t;
                    weight *= self.albedo.eval(p) * st * (1.0 / mean);
                    let tr = (-tau).exp();
                    return MediumSample { t, scattered: true, weight, pdf_forward: tr * mean, pdf_reverse: tr };
                }
                let sn = (Color::splat(mu) - st).max(Color::BLACK);
                weight *= sn * (1.0 / (mu - mean));
            }
        }
        let tr = (-tau).exp();
        MediumSample { t: tmax, scattered: false, weight, pdf_forward: tr, pdf_reverse: tr }
    }

    /// Transmittance of `o + t·d`, `t ∈ [0, tmax)`, by ratio tracking: unbiased, one
    /// exponential step per tentative collision.
    pub fn transmittance(&self, o: Vec3, d: Vec3, tmax: f32, sampler: &mut Sampler) -> Color {
        let Some((ta, tb)) = self.clip(o, d, tmax) else { return Color::WHITE };
        let (ol, dl) = (self.local().transform_point3(o), self.local().transform_vector3(d));
        let mut tr = Color::WHITE;
        for seg in self.segments(ol, dl, ta, tb) {
            let mu = seg.majorant;
            if !(mu > 0.0) {
                continue;
            }
            let inv_mu = 1.0 / mu;
            let mut t = seg.t0;
            loop {
                t -= (1.0 - sampler.next_1d()).ln() * inv_mu;
                if t >= seg.t1 {
                    break;
                }
                let st = self.sigma_t_checked(ol + dl * t, mu);
                tr *= (Color::WHITE - st * inv_mu).max(Color::BLACK);
                if tr.is_black() {
                    return tr;
                }
            }
        }
        tr
    }

    /// Checks the majorant grid against `n³` lookups per cell (cell corners and a regular
    /// lattice inside): the first lookup above its cell's majorant is an error.
    pub fn verify_majorant(&self, n: u32) -> Result<(), String> {
        let [rx, ry, rz] = self.majorant.resolution();
        let n = n.max(2);
        for z in 0..rz {
            for y in 0..ry {
                for x in 0..rx {
                    let lo = Vec3::new(x as f32 / rx as f32, y as f32 / ry as f32, z as f32 / rz as f32);
                    let size = Vec3::new(1.0 / rx as f32, 1.0 / ry as f32, 1.0 / rz as f32);
                    let centre = lo + size * 0.5;
                    let mu = self.majorant.at(centre);
                    for k in 0..n * n * n {
                        let f = Vec3::new((k % n) as f32, ((k / n) % n) as f32, (k / (n * n)) as f32) / (n - 1) as f32;
                        // Stay inside the cell: corners a hair inwards.
                        let p = lo + size * (f * 0.9999 + Vec3::splat(0.00005));
                        let st = self.sigma_t.eval_local(p).max_component() * self.scale;
                        if st > mu * (1.0 + MAJORANT_SLACK) {
                            return Err(format!(
                                "majorant {mu} of cell ({x}, {y}, {z}) is below the density {st} at local point {p}"
                            ));
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// Constant-majorant segments: the DDA over the grid, or one segment over the world box.
enum Segments<'g> {
    Grid(Dda<'g>),
    One(Option<Segment>),
}

impl Iterator for Segments<'_> {
    type Item = Segment;
    #[inline]
    fn next(&mut self) -> Option<Segment> {
        match self {
            Segments::Grid(d) => d.next(),
            Segments::One(s) => s.take(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::volume::{FilterType, VolumeGrid, WrapMode};
    use super::*;
    use crate::math::chi2;
    use crate::math::Transform;

    fn grid_volume(res: [u32; 3], channels: u32, f: impl Fn(Vec3) -> Color) -> Volume {
        let mut data = Vec::new();
        for z in 0..res[2] {
            for y in 0..res[1] {
                for x in 0..res[0] {
                    let p = (Vec3::new(x as f32, y as f32, z as f32) + 0.5)
                        / Vec3::new(res[0] as f32, res[1] as f32, res[2] as f32);
                    let c = f(p);
                    if channels == 1 {
                        data.push(c.r);
                    } else {
                        data.extend_from_slice(&[c.r, c.g, c.b]);
                    }
                }
            }
        }
        let g = VolumeGrid { res, channels, bbox_min: Vec3::ZERO, bbox_max: Vec3::ONE, data };
        Volume::grid(g, FilterType::Trilinear, WrapMode::Clamp, &Transform::IDENTITY, false, None).unwrap()
    }

    /// σ_t(x) = a + b·x along x (trilinear reproduces a linear ramp exactly between the
    /// first and last voxel centres), on [0, 1]³ scaled by `scale`.
    fn ramp(a: f32, b: f32, scale: f32) -> Heterogeneous {
        let n = 32;
        let st = grid_volume([n, 4, 4], 1, |p| Color::splat(a + b * p.x));
        Heterogeneous::new(Arc::new(st), Arc::new(Volume::constant(Color::splat(0.8), &Transform::IDENTITY)), scale)
    }

    /// ∫₀^x σ_t along +x from x = x0 on the ramp; the ramp is exact for
    /// x ∈ [1/(2n), 1 − 1/(2n)] and clamped outside.
    fn ramp_depth(a: f32, b: f32, scale: f32, x0: f32, x1: f32) -> f64 {
        let n = 32.0f64;
        let (lo, hi) = (0.5 / n, 1.0 - 0.5 / n);
        let s = |x: f64| (a as f64 + b as f64 * x.clamp(lo, hi)) * scale as f64;
        // Piecewise: constant below lo, linear inside, constant above hi.
        let mut tau = 0.0;
        let steps = 4096;
        let h = (x1 - x0) as f64 / steps as f64;
        for i in 0..steps {
            // Midpoint rule is exact on the linear part, and the kinks fall on few cells.
            let x = x0 as f64 + (i as f64 + 0.5) * h;
            tau += s(x) * h;
        }
        tau
    }

    fn mean_and_err(v: &[f64]) -> (f64, f64) {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
        (m, (var / n).sqrt())
    }

    #[test]
    fn constant_grid_equals_the_homogeneous_closed_form() {
        // σ_t = 2.5 everywhere in the unit cube, albedo 0.6: T(t) = exp(−σ_t t), free-flight
        // density σ_t exp(−σ_t t), weight = albedo at a collision, 1 at the end. With the
        // tight majorant every tentative collision is real; with a loose one (×1.7) null
        // collisions happen too.
        let st = grid_volume([8, 8, 8], 1, |_| Color::splat(1.25));
        let albedo = Volume::constant(Color::splat(0.6), &Transform::IDENTITY);
        let tight = Heterogeneous::new(Arc::new(st), Arc::new(albedo), 2.0);
        for loose in [1.0, 1.7] {
            let m = tight.clone().with_majorant(tight.majorant_grid().clone().scaled(loose));
            let sigma = 2.5f64;
            let o = Vec3::new(0.0, 0.3, 0.6);
            let d = Vec3::new(1.0, 0.2, 0.1).normalize();
            let tmax = 0.9f32;
            let mut s = Sampler::new(3, 0, 0, 0);
            let runs = 20_000;
            let tr: Vec<f64> = (0..runs).map(|_| m.transmittance(o, d, tmax, &mut s).r as f64).collect();
            let (mt, et) = mean_and_err(&tr);
            let exact = (-sigma * tmax as f64).exp();
            assert!((mt - exact).abs() < 4.0 * et + 1e-6, "×{loose}: ratio tracking {mt} ± {et}, exact {exact}");
            // Free-flight distances: histogram against the truncated exponential.
            let bins = 20;
            let mut hist = vec![0.0f64; bins + 1];
            for _ in 0..runs {
                let ms = m.sample_interaction(o, d, tmax, &mut s);
                if ms.scattered {
                    assert!((ms.weight.r - 0.6).abs() < 1e-5);
                    hist[((ms.t / tmax) * bins as f32).min(bins as f32 - 1.0) as usize] += 1.0;
                } else {
                    assert_eq!(ms.t, tmax);
                    assert!((ms.weight.r - 1.0).abs() < 1e-6);
                    hist[bins] += 1.0;
                }
            }
            let mut expected = vec![0.0f64; bins + 1];
            for (i, e) in expected.iter_mut().enumerate().take(bins) {
                let t0 = i as f64 / bins as f64 * tmax as f64;
                let t1 = (i + 1) as f64 / bins as f64 * tmax as f64;
                *e = runs as f64 * ((-sigma * t0).exp() - (-sigma * t1).exp());
            }
            expected[bins] = runs as f64 * exact;
            let (_, _, p) = chi2::pearson(&hist, &expected, 5.0);
            assert!(p > 0.001, "×{loose}: free-flight distances against exp(−σt): p = {p}");
        }
    }

    #[test]
    fn ramp_transmittance_by_delta_and_ratio_tracking() {
        let (a, b, scale) = (0.5, 3.0, 1.5);
        let m = ramp(a, b, scale);
        let o = Vec3::new(0.1, 0.5, 0.5);
        let d = Vec3::X;
        let tmax = 0.8;
        let exact = (-ramp_depth(a, b, scale, 0.1, 0.9)).exp();
        let mut s = Sampler::new(11, 0, 0, 0);
        let runs = 40_000;
        let ratio: Vec<f64> = (0..runs).map(|_| m.transmittance(o, d, tmax, &mut s).r as f64).collect();
        let (mr, er) = mean_and_err(&ratio);
        assert!((mr - exact).abs() < 4.0 * er, "ratio tracking {mr} ± {er}, exact {exact}");
        // Delta tracking: the fraction of walks that reach tmax, weight 1 each (grey medium).
        let delta: Vec<f64> = (0..runs)
            .map(|_| {
                let ms = m.sample_interaction(o, d, tmax, &mut s);
                if ms.scattered {
                    0.0
                } else {
                    ms.weight.r as f64
                }
            })
            .collect();
        let (md, ed) = mean_and_err(&delta);
        assert!((md - exact).abs() < 4.0 * ed, "delta tracking {md} ± {ed}, exact {exact}");
        // The ratio estimator has lower variance than the binary one.
        assert!(er < ed);
        assert_eq!(m.majorant_violations(), 0);
    }

    #[test]
    fn chromatic_ramp_is_unbiased_per_channel() {
        // σ_t = (1, 4, 0.2)·(0.5 + 3x): the scalar max-channel majorant, spectral tracking
        // weights; the per-channel mean of the end weight is each channel's transmittance.
        let f = |p: Vec3| Color::new(1.0, 4.0, 0.2) * (0.5 + 3.0 * p.x);
        let st = grid_volume([32, 2, 2], 3, f);
        let m = Heterogeneous::new(
            Arc::new(st),
            Arc::new(Volume::constant(Color::new(0.9, 0.5, 0.7), &Transform::IDENTITY)),
            1.0,
        );
        let o = Vec3::new(0.2, 0.5, 0.5);
        let mut s = Sampler::new(5, 0, 0, 0);
        let runs = 60_000;
        let mut delta = [vec![], vec![], vec![]];
        let mut ratio = [vec![], vec![], vec![]];
        for _ in 0..runs {
            let ms = m.sample_interaction(o, Vec3::X, 0.6, &mut s);
            let w = if ms.scattered { Color::BLACK } else { ms.weight };
            let r = m.transmittance(o, Vec3::X, 0.6, &mut s);
            for c in 0..3 {
                delta[c].push([w.r, w.g, w.b][c] as f64);
                ratio[c].push([r.r, r.g, r.b][c] as f64);
            }
        }
        for (c, k) in [1.0f32, 4.0, 0.2].into_iter().enumerate() {
            let exact = (-ramp_depth(0.5 * k, 3.0 * k, 1.0, 0.2, 0.8)).exp();
            let (md, ed) = mean_and_err(&delta[c]);
            let (mr, er) = mean_and_err(&ratio[c]);
            assert!((md - exact).abs() < 4.0 * ed + 1e-5, "channel {c}: delta {md} ± {ed}, exact {exact}");
            assert!((mr - exact).abs() < 4.0 * er + 1e-5, "channel {c}: ratio {mr} ± {er}, exact {exact}");
        }
    }

    #[test]
    fn delta_tracking_distances_follow_the_ramp_density_chi2() {
        // Collision density p(t) = σ_t(t) exp(−∫₀ᵗ σ_t) on the ramp; the rest of the mass
        // at tmax.
        let (a, b, scale) = (0.5, 3.0, 2.0);
        let m = ramp(a, b, scale);
        let (x0, tmax) = (0.05f32, 0.9f32);
        let o = Vec3::new(x0, 0.5, 0.5);
        let mut s = Sampler::new(17, 0, 0, 0);
        let runs = 50_000;
        let bins = 30;
        let mut hist = vec![0.0f64; bins + 1];
        for _ in 0..runs {
            let ms = m.sample_interaction(o, Vec3::X, tmax, &mut s);
            if ms.scattered {
                hist[((ms.t / tmax) * bins as f32).min(bins as f32 - 1.0) as usize] += 1.0;
            } else {
                hist[bins] += 1.0;
            }
        }
        let tr = |t: f32| (-ramp_depth(a, b, scale, x0, x0 + t)).exp();
        let mut expected = vec![0.0f64; bins + 1];
        for (i, e) in expected.iter_mut().enumerate().take(bins) {
            let t0 = i as f32 / bins as f32 * tmax;
            let t1 = (i + 1) as f32 / bins as f32 * tmax;
            *e = runs as f64 * (tr(t0) - tr(t1));
        }
        expected[bins] = runs as f64 * tr(tmax);
        let (stat, dof, p) = chi2::pearson(&hist, &expected, 5.0);
        assert!(p > 0.001, "chi² {stat} on {dof} dof, p = {p}");
    }

    #[test]
    fn a_majorant_below_the_density_is_detected() {
        let m = ramp(0.5, 3.0, 1.0);
        assert_eq!(m.verify_majorant(5), Ok(()));
        let res = m.majorant_grid().resolution();
        let low = m.majorant_grid().clone().scaled(0.5);
        assert_eq!(low.resolution(), res);
        let m = m.with_majorant(low);
        assert!(m.verify_majorant(5).unwrap_err().contains("below the density"));
        let mut s = Sampler::new(1, 0, 0, 0);
        for _ in 0..100 {
            m.transmittance(Vec3::new(0.0, 0.5, 0.5), Vec3::X, 1.0, &mut s);
        }
        assert!(m.majorant_violations() > 0);
    }

    #[test]
    fn outside_the_domain_the_ray_is_free() {
        let st = Volume::constant(Color::splat(5.0), &Transform::IDENTITY);
        let m =
            Heterogeneous::new(Arc::new(st), Arc::new(Volume::constant(Color::splat(0.5), &Transform::IDENTITY)), 1.0);
        let mut s = Sampler::new(1, 0, 0, 0);
        // Passes beside the unit cube.
        let ms = m.sample_interaction(Vec3::new(-1.0, 2.0, 0.5), Vec3::X, 10.0, &mut s);
        assert!(!ms.scattered && ms.weight == Color::WHITE && ms.t == 10.0);
        // Through the cube along x for length 1 (from x = −1 to 3): T = e⁻⁵.
        let tr: f64 =
            (0..20_000).map(|_| m.transmittance(Vec3::new(-1.0, 0.5, 0.5), Vec3::X, 4.0, &mut s).r as f64).sum::<f64>()
                / 20_000.0;
        assert!((tr - (-5.0f64).exp()).abs() < 0.002, "{tr}");
        assert_eq!(m.sigma_t(Vec3::new(2.0, 0.5, 0.5)), Color::BLACK);
    }

    #[test]
    fn rotated_volume_uses_the_world_box_with_one_majorant() {
        let to_world = Transform::rotate(Vec3::Z, 30.0).unwrap();
        let st = Volume::constant(Color::splat(2.0), &to_world);
        let m =
            Heterogeneous::new(Arc::new(st), Arc::new(Volume::constant(Color::splat(0.5), &Transform::IDENTITY)), 1.0);
        let (lo, hi) = m.bounds();
        let mut s = Sampler::new(2, 0, 0, 0);
        let o = Vec3::new(lo.x - 1.0, 0.5 * (lo.y + hi.y), 0.5);
        let len = (hi.x - lo.x) as f64;
        let tr: f64 = (0..20_000).map(|_| m.transmittance(o, Vec3::X, 100.0, &mut s).r as f64).sum::<f64>() / 20_000.0;
        // Mitsuba's domain is the world box: the whole chord through it is medium.
        assert!((tr - (-2.0 * len).exp()).abs() < 0.003, "{tr} vs {}", (-2.0 * len).exp());
    }
}
