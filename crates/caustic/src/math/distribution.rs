//! Piecewise-constant 1D and 2D distributions (for light selection and environment maps).
//!
//! Inverting the CDF is a binary search; a guide table (Chen & Wu's "cutpoint" method, as in
//! Devroye, *Non-Uniform Random Variate Generation*, §III.2.4) over K = 2^k equal slices of
//! [0, 1) narrows it to the bins a slice can reach, usually one or two, with the same answer
//! as the full search (see [`Distribution1D::find_interval`]).

use glam::Vec2;

#[derive(Clone, Debug)]
pub struct Distribution1D {
    func: Vec<f32>,
    cdf: Vec<f32>,
    integral: f32,
    /// Guide table: `guide[j]` = the number of CDF entries ≤ j/K for the K = `guide.len() − 1`
    /// slices of [0, 1) (K a power of two); empty when the CDF is not monotone (then every
    /// lookup searches the whole CDF).
    guide: Vec<u32>,
}

/// At most this many guide-table slices (4 KiB per distribution; an envmap has one
/// distribution per row).
const MAX_GUIDE_SLICES: usize = 1024;

impl Distribution1D {
    /// Builds from non-negative weights. All-zero (or empty) input gives a uniform distribution
    /// with `integral() == 0`, so callers can detect "nothing to sample".
    pub fn new(weights: &[f32]) -> Distribution1D {
        let n = weights.len().max(1);
        let func: Vec<f32> = if weights.is_empty() {
            vec![0.0]
        } else {
            weights.iter().map(|&w| if w.is_finite() && w > 0.0 { w } else { 0.0 }).collect()
        };
        let mut cdf = vec![0.0f32; n + 1];
        let mut acc = 0.0f64;
        for i in 0..n {
            acc += func[i] as f64 / n as f64;
            cdf[i + 1] = acc as f32;
        }
        let integral = acc as f32;
        if integral > 0.0 {
            for c in cdf.iter_mut().skip(1) {
                *c /= integral;
            }
        } else {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f32 / n as f32;
            }
        }
        cdf[n] = 1.0;
        let guide = guide_table(&cdf);
        Distribution1D { func, cdf, integral, guide }
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.func.len()
    }
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.integral == 0.0
    }
    /// Integral of the function over [0,1] (mean of the weights).
    #[inline]
    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// Largest i with cdf[i] <= u, clamped to [0, n-1]. With the guide table: for u in slice
    /// j = ⌊u·K⌋ (exact: K is a power of two), j/K ≤ u < (j+1)/K, so by monotonicity the count
    /// of entries ≤ u lies in [guide[j], guide[j+1]], and the entries from guide[j] on that
    /// are ≤ u are the ones the full search counts: the same index, bit for bit.
    #[inline]
    fn find_interval(&self, u: f32) -> usize {
        let n = self.func.len();
        let slices = self.guide.len().saturating_sub(1);
        let idx = if slices > 0 && (0.0..1.0).contains(&u) {
            let j = ((u * slices as f32) as usize).min(slices - 1);
            let (lo, hi) = (self.guide[j] as usize, self.guide[j + 1] as usize);
            lo + self.cdf[lo..hi].partition_point(|&c| c <= u)
        } else {
            self.cdf.partition_point(|&c| c <= u)
        };
        idx.saturating_sub(1).min(n - 1)
    }

    /// Discrete sample: returns (index, probability of that index, u remapped to [0,1)).
    #[inline]
    pub fn sample_discrete(&self, u: f32) -> (usize, f32, f32) {
        let i = self.find_interval(u);
        let p = self.discrete_pdf(i);
        let width = self.cdf[i + 1] - self.cdf[i];
        let ur = if width > 0.0 { ((u - self.cdf[i]) / width).clamp(0.0, 0.99999994) } else { 0.0 };
        (i, p, ur)
    }

    #[inline]
    pub fn discrete_pdf(&self, i: usize) -> f32 {
        if i >= self.func.len() {
            return 0.0;
        }
        self.cdf[i + 1] - self.cdf[i]
    }

    /// Continuous sample in [0,1): returns (x, pdf(x), index).
    #[inline]
    pub fn sample_continuous(&self, u: f32) -> (f32, f32, usize) {
        let i = self.find_interval(u);
        let width = self.cdf[i + 1] - self.cdf[i];
        let du = if width > 0.0 { (u - self.cdf[i]) / width } else { 0.0 };
        let x = clamp_to_bin((i as f32 + du) / self.func.len() as f32, i, self.func.len());
        (x, self.pdf_continuous_index(i), i)
    }

    #[inline]
    fn pdf_continuous_index(&self, i: usize) -> f32 {
        if self.integral > 0.0 {
            self.func[i] / self.integral
        } else {
            1.0
        }
    }

    #[inline]
    pub fn pdf_continuous(&self, x: f32) -> f32 {
        self.pdf_continuous_index(bin_of(x, self.func.len()))
    }
}

/// The guide table of a CDF (see [`Distribution1D::find_interval`]); empty for a CDF that is
/// not monotone, whose binary search has no single answer to reproduce.
fn guide_table(cdf: &[f32]) -> Vec<u32> {
    if cdf.windows(2).any(|w| !(w[0] <= w[1])) || cdf.len() > u32::MAX as usize {
        return Vec::new();
    }
    let slices = (cdf.len() - 1).next_power_of_two().min(MAX_GUIDE_SLICES);
    let mut guide = Vec::with_capacity(slices + 1);
    let mut count = 0;
    for j in 0..=slices {
        let edge = j as f32 / slices as f32; // exact: slices is a power of two
        while count < cdf.len() && cdf[count] <= edge {
            count += 1;
        }
        guide.push(count as u32);
    }
    guide
}

/// Bin of `x` among `n` equal bins of [0,1), decided exactly (an f32 times n is exact in f64).
#[inline]
fn bin_of(x: f32, n: usize) -> usize {
    ((x as f64 * n as f64) as usize).min(n - 1)
}

/// Moves `x` into bin `i` of `n`: `(i + du) / n` can round into a neighbour (whose pdf may be
/// zero) when du is near 0 or 1.
#[inline]
fn clamp_to_bin(x: f32, i: usize, n: usize) -> f32 {
    let nf = n as f64;
    let mut lo = i as f32 / n as f32;
    if (lo as f64) * nf < i as f64 {
        lo = f32::from_bits(lo.to_bits() + 1);
    }
    let mut hi = (i + 1) as f32 / n as f32;
    if (hi as f64) * nf >= (i + 1) as f64 {
        hi = f32::from_bits(hi.to_bits() - 1); // hi > 0: one ulp down
    }
    x.max(lo).min(hi) // not clamp: bins narrower than an ulp (n > 2^24) give lo > hi
}

/// 2D piecewise-constant distribution over [0,1)^2; `weights` is row-major (`height` rows of
/// `width` values), row index = v.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    conditional: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    pub fn new(weights: &[f32], width: usize, height: usize) -> Distribution2D {
        let conditional: Vec<Distribution1D> =
            (0..height).map(|v| Distribution1D::new(&weights[v * width..(v + 1) * width])).collect();
        let marg: Vec<f32> = conditional.iter().map(|d| d.integral()).collect();
        Distribution2D { conditional, marginal: Distribution1D::new(&marg) }
    }

    pub fn integral(&self) -> f32 {
        self.marginal.integral()
    }

    /// Returns ((u, v) in [0,1)^2, pdf with respect to area in [0,1)^2).
    #[inline]
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (y, pdf_y, vi) = self.marginal.sample_continuous(u.y);
        let (x, pdf_x, _) = self.conditional[vi].sample_continuous(u.x);
        (Vec2::new(x, y), pdf_x * pdf_y)
    }

    #[inline]
    pub fn pdf(&self, p: Vec2) -> f32 {
        let h = self.conditional.len();
        let vi = bin_of(p.y, h);
        let m = self.marginal.integral();
        if m == 0.0 {
            return 1.0;
        }
        let c = &self.conditional[vi];
        let w = c.len();
        let ui = bin_of(p.x, w);
        c.func[ui] / m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn discrete_probabilities_match_weights() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0]);
        assert!((d.discrete_pdf(0) - 0.25).abs() < 1e-6);
        assert_eq!(d.discrete_pdf(1), 0.0);
        assert!((d.discrete_pdf(2) - 0.75).abs() < 1e-6);
        assert_eq!(d.sample_discrete(0.1).0, 0);
        assert_eq!(d.sample_discrete(0.3).0, 2);
        assert_eq!(d.sample_discrete(0.9999).0, 2);
    }
    /// The guide table gives the full binary search's bin for every u: random u, the slice
    /// edges and their f32 neighbours, the CDF entries and theirs, on distributions with
    /// zero runs, one dominant bin, n = 1 and n above the slice cap.
    #[test]
    fn guided_search_matches_the_full_search() {
        let mut rng = crate::math::Sampler::new(11, 0, 0, 0);
        let mut cases: Vec<Vec<f32>> = vec![
            vec![1.0],
            vec![0.0, 0.0, 5.0, 0.0, 1e-30, 0.0, 2.0],
            (0..3000).map(|i| if i % 7 == 0 { 0.0 } else { (i % 13) as f32 }).collect(),
            (0..64).map(|i| if i == 40 { 1e6 } else { 1e-3 }).collect(),
        ];
        cases.push((0..100).map(|_| rng.next_1d().powi(8)).collect());
        let step = |x: f32, up: bool| {
            if up {
                f32::from_bits(x.to_bits() + 1)
            } else {
                f32::from_bits(x.to_bits().saturating_sub(1))
            }
        };
        for w in &cases {
            let d = Distribution1D::new(w);
            assert!(!d.guide.is_empty(), "a monotone CDF gets a guide table");
            let full = |u: f32| d.cdf.partition_point(|&c| c <= u).saturating_sub(1).min(d.func.len() - 1);
            let mut us: Vec<f32> = (0..20_000).map(|_| rng.next_1d()).collect();
            let slices = d.guide.len() - 1;
            for j in 0..=slices {
                let e = j as f32 / slices as f32;
                us.extend([e, step(e, true), step(e, false)]);
            }
            for &c in &d.cdf {
                us.extend([c, step(c, true), step(c, false)]);
            }
            us.extend([0.0, 0.99999994, 1.0, 1.5, -0.25, f32::NAN]);
            for u in us {
                assert_eq!(d.find_interval(u), full(u), "u = {u:e}, n = {}", w.len());
            }
        }
    }
    #[test]
    fn two_d_pdf_integrates_to_one() {
        let w: Vec<f32> = (0..12).map(|i| (i % 5) as f32 + 0.5).collect();
        let d = Distribution2D::new(&w, 4, 3);
        let mut sum = 0.0;
        for v in 0..3 {
            for u in 0..4 {
                sum += d.pdf(Vec2::new((u as f32 + 0.5) / 4.0, (v as f32 + 0.5) / 3.0)) / 12.0;
            }
        }
        assert!((sum - 1.0).abs() < 1e-5, "{sum}");
        let (p, pdf) = d.sample(Vec2::new(0.3, 0.7));
        assert!((pdf - d.pdf(p)).abs() < 1e-4);
    }
}
