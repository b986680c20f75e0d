//! Pearson chi-square goodness-of-fit tests for sampling routines (after Mitsuba 3's
//! `ChiSquareTest`): draw samples, histogram them, integrate the claimed pdf over each bin,
//! pool low-expectation bins and compute the p-value. Used by the tests of every warp, BSDF,
//! light and phase function; public so users can test their own samplers the same way.

use super::Sampler;
use glam::{Vec2, Vec3};

#[derive(Clone, Debug)]
pub struct ChiSquareResult {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    pub samples: usize,
    /// Integral of the pdf over the whole domain (≈ fraction of successful samples).
    pub pdf_integral: f64,
    /// Fraction of samples that were produced (not `None`).
    pub sample_fraction: f64,
}

impl ChiSquareResult {
    /// Passes at significance `alpha` (already corrected for multiple tests).
    pub fn passes(&self, alpha: f64) -> bool {
        self.p_value >= alpha && (self.pdf_integral - self.sample_fraction).abs() < 0.02 + 0.02 * self.sample_fraction
    }
}

/// Šidák correction: per-test significance for `tests` tests at family-wise level `alpha`.
pub fn sidak_alpha(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests.max(1) as f64)
}

/// Pearson statistic with pooling of bins whose expected count is below `min_expected`.
/// Returns (statistic, degrees of freedom, p-value).
pub fn pearson(observed: &[f64], expected: &[f64], min_expected: f64) -> (f64, usize, f64) {
    let mut idx: Vec<usize> = (0..expected.len()).collect();
    idx.sort_by(|&a, &b| expected[a].partial_cmp(&expected[b]).unwrap_or(std::cmp::Ordering::Equal));
    let mut stat = 0.0;
    let mut dof = 0usize;
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    for &i in &idx {
        let (o, e) = (observed[i], expected[i]);
        if e == 0.0 {
            if o > 0.0 {
                // Samples where the pdf says none can be: an immediate failure.
                return (f64::INFINITY, dof.max(1), 0.0);
            }
            continue;
        }
        if e < min_expected {
            pool_o += o;
            pool_e += e;
            if pool_e >= min_expected {
                stat += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
                dof += 1;
                pool_o = 0.0;
                pool_e = 0.0;
            }
            continue;
        }
        stat += (o - e) * (o - e) / e;
        dof += 1;
    }
    if pool_e > 0.0 {
        stat += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        dof += 1;
    }
    let dof = dof.saturating_sub(1).max(1);
    (stat, dof, chi2_survival(stat, dof as f64))
}

/// P[X ≥ x] for X ~ χ²(k): the regularised upper incomplete gamma Q(k/2, x/2).
pub fn chi2_survival(x: f64, k: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    gamma_q(0.5 * k, 0.5 * x)
}

fn ln_gamma(x: f64) -> f64 {
    // Lanczos approximation (g = 7, n = 9).
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    if x < a + 1.0 {
        // Series for P, then Q = 1 - P.
        let mut sum = 1.0 / a;
        let mut del = sum;
        let mut ap = a;
        for _ in 0..10_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        let p = sum * (-x + a * x.ln() - ln_gamma(a)).exp();
        (1.0 - p).clamp(0.0, 1.0)
    } else {
        // Continued fraction (modified Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (h * (-x + a * x.ln() - ln_gamma(a)).exp()).clamp(0.0, 1.0)
    }
}

/// Chi-square test for directions on the unit sphere. Bins are equal-area: `theta_bins` in
/// cos θ ∈ [−1, 1] and `phi_bins` in φ. `sample` draws one direction (or `None` for a failed
/// sample) and `pdf` is the claimed solid-angle density.
pub fn chi2_sphere(
    theta_bins: usize,
    phi_bins: usize,
    samples: usize,
    seed: u64,
    mut sample: impl FnMut(&mut Sampler) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
) -> ChiSquareResult {
    let mut observed = vec![0.0f64; theta_bins * phi_bins];
    let mut rng = Sampler::new(seed, 0xC41, 0, 0);
    let mut produced = 0usize;
    for _ in 0..samples {
        let Some(w) = sample(&mut rng) else { continue };
        if !w.is_finite() {
            continue;
        }
        let w = w.normalize();
        produced += 1;
        let (ti, pi) = sphere_bin(w, theta_bins, phi_bins);
        observed[ti * phi_bins + pi] += 1.0;
    }
    // Integrate the pdf per bin (dω = dcosθ dφ); rows are cosθ, columns φ.
    let cell = (2.0 / theta_bins as f64) * (2.0 * std::f64::consts::PI / phi_bins as f64);
    let (expected, total) = expected_counts(theta_bins, phi_bins, samples, cell, |u, v| {
        let z = -1.0 + 2.0 * v;
        let phi = 2.0 * std::f64::consts::PI * u;
        let r = (1.0 - z * z).max(0.0).sqrt();
        pdf(Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32))
    });
    finish(&observed, &expected, total, samples, produced)
}

/// Expected bin counts: the density integrated over each of `rows × cols` equal cells of
/// measure `cell` (midpoint rule on a 6×6 sub-grid), times `samples`. `density(u, v)` takes the
/// cell-grid coordinates in [0,1)² (u along columns, v along rows). Returns the counts
/// (row-major) and the total integral.
fn expected_counts(
    rows: usize,
    cols: usize,
    samples: usize,
    cell: f64,
    density: impl Fn(f64, f64) -> f64,
) -> (Vec<f64>, f64) {
    const SUB: usize = 6;
    let mut expected = vec![0.0f64; rows * cols];
    let mut total = 0.0;
    for r in 0..rows {
        for c in 0..cols {
            let mut acc = 0.0;
            for a in 0..SUB {
                for b in 0..SUB {
                    let v = (r as f64 + (a as f64 + 0.5) / SUB as f64) / rows as f64;
                    let u = (c as f64 + (b as f64 + 0.5) / SUB as f64) / cols as f64;
                    let p = density(u, v);
                    acc += if p.is_finite() { p } else { 0.0 };
                }
            }
            let integral = acc / (SUB * SUB) as f64 * cell;
            total += integral;
            expected[r * cols + c] = integral * samples as f64;
        }
    }
    (expected, total)
}

fn finish(observed: &[f64], expected: &[f64], total: f64, samples: usize, produced: usize) -> ChiSquareResult {
    let (statistic, dof, p_value) = pearson(observed, expected, 5.0);
    ChiSquareResult {
        statistic,
        dof,
        p_value,
        samples,
        pdf_integral: total,
        sample_fraction: produced as f64 / samples as f64,
    }
}

fn sphere_bin(w: Vec3, theta_bins: usize, phi_bins: usize) -> (usize, usize) {
    let z = w.z.clamp(-1.0, 1.0) as f64;
    let ti = (((z + 1.0) * 0.5 * theta_bins as f64) as usize).min(theta_bins - 1);
    let mut phi = (w.y as f64).atan2(w.x as f64);
    if phi < 0.0 {
        phi += 2.0 * std::f64::consts::PI;
    }
    let pi = ((phi / (2.0 * std::f64::consts::PI) * phi_bins as f64) as usize).min(phi_bins - 1);
    (ti, pi)
}

/// Chi-square test over a 2D rectangle `[lo, hi]` (e.g. the disk's bounding square), with the
/// pdf with respect to area.
pub fn chi2_plane(
    lo: Vec2,
    hi: Vec2,
    bins: usize,
    samples: usize,
    seed: u64,
    mut sample: impl FnMut(&mut Sampler) -> Option<Vec2>,
    pdf: impl Fn(Vec2) -> f64,
) -> ChiSquareResult {
    let mut observed = vec![0.0f64; bins * bins];
    let mut rng = Sampler::new(seed, 0xC42, 0, 0);
    let ext = hi - lo;
    let mut produced = 0usize;
    for _ in 0..samples {
        let Some(p) = sample(&mut rng) else { continue };
        produced += 1;
        let q = (p - lo) / ext;
        let (ix, iy) = ((q.x as f64 * bins as f64) as isize, (q.y as f64 * bins as f64) as isize);
        if ix < 0 || iy < 0 || ix >= bins as isize || iy >= bins as isize {
            // Outside the declared domain: force a failure.
            return ChiSquareResult {
                statistic: f64::INFINITY,
                dof: 1,
                p_value: 0.0,
                samples,
                pdf_integral: 0.0,
                sample_fraction: 0.0,
            };
        }
        observed[iy as usize * bins + ix as usize] += 1.0;
    }
    let cell = (ext.x as f64 / bins as f64) * (ext.y as f64 / bins as f64);
    let (expected, total) = expected_counts(bins, bins, samples, cell, |u, v| {
        pdf(Vec2::new((lo.x as f64 + u * ext.x as f64) as f32, (lo.y as f64 + v * ext.y as f64) as f32))
    });
    finish(&observed, &expected, total, samples, produced)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::warp;
    #[test]
    fn survival_function_known_values() {
        // χ²(1): P[X ≥ 3.841] = 0.05; χ²(10): P[X ≥ 18.307] = 0.05
        assert!((chi2_survival(3.841_458_8, 1.0) - 0.05).abs() < 1e-4);
        assert!((chi2_survival(18.307_038, 10.0) - 0.05).abs() < 1e-4);
        assert!((chi2_survival(100.0, 100.0) - 0.481_2).abs() < 1e-3);
    }
    #[test]
    fn cosine_warp_passes_and_wrong_pdf_fails() {
        let alpha = sidak_alpha(0.01, 2);
        let ok = chi2_sphere(
            10,
            20,
            200_000,
            1,
            |s| Some(warp::square_to_cosine_hemisphere(s.next_2d())),
            |w| warp::cosine_hemisphere_pdf(w) as f64,
        );
        assert!(ok.passes(alpha), "{ok:?}");
        // A pdf that is off by a non-constant factor must be caught: uniform instead of cosine.
        let bad = chi2_sphere(
            10,
            20,
            200_000,
            1,
            |s| Some(warp::square_to_cosine_hemisphere(s.next_2d())),
            |w| warp::uniform_hemisphere_pdf(w) as f64,
        );
        assert!(!bad.passes(alpha), "{bad:?}");
        // A pdf off by a constant factor is caught by the integral check.
        let scaled = chi2_sphere(
            10,
            20,
            200_000,
            1,
            |s| Some(warp::square_to_cosine_hemisphere(s.next_2d())),
            |w| 1.1 * warp::cosine_hemisphere_pdf(w) as f64,
        );
        assert!(!scaled.passes(alpha), "{scaled:?}");
    }
}
