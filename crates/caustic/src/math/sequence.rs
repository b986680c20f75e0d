//! Sample patterns of Mitsuba 3's samplers: which point of `[0, 1)^d` the k-th sample of a
//! pixel gets in each dimension. [`crate::math::Sampler`] draws from one of them; every
//! pattern is a pure function of (sequence seed, sample index, dimension), so images stay
//! identical for any thread count, as with the independent sampler.
//!
//! | `<sampler type>` | parameters (Mitsuba 3's)     | pattern                                      |
//! |------------------|------------------------------|----------------------------------------------|
//! | `independent`    | `sample_count`, `seed`       | PCG32 only                                   |
//! | `stratified`     | + `jitter` (true)            | n = m² strata per dimension, shuffled        |
//! | `multijitter`    | + `jitter` (true)            | correlated multi-jittered (Kensler 2013)     |
//! | `orthogonal`     | + `jitter` (true), `strength` (2) | Bose orthogonal arrays, n = p² (p prime), Jarosz et al. 2019 |
//! | `ldsampler`      | `sample_count`, `seed`       | (0, 2)-sequence, shuffled and XOR-scrambled per dimension (Kollig & Keller 2002) |
//! | `sobol` (caustic's; not in Mitsuba 3) | `sample_count`, `seed` | the same (0, 2)-sequence, shuffled and Owen-scrambled per dimension (pbrt-v4's `PaddedSobolSampler` with its Owen scrambler) |
//!
//! Each dimension (one `next_1d` or `next_2d` call) gets its own shuffle of the pixel's n
//! samples, as in Mitsuba 3 ("padding" the dimensions: Kollig & Keller 2002), so the strata
//! hold in every dimension and its pairs, not only the first. Sample counts are rounded as
//! Mitsuba rounds them ([`SamplePattern::new`]). A pixel rendered past its n samples (more
//! passes, a time budget) starts a new, independently shuffled block of n: every sample stays
//! uniformly distributed, so estimates stay unbiased.

/// The sampler a scene names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerKind {
    Independent,
    Stratified,
    Multijitter,
    Orthogonal,
    LowDiscrepancy,
    /// Padded Sobol with Owen scrambling (caustic's extension, pbrt-v4's `paddedsobol`).
    Sobol,
}

impl SamplerKind {
    /// Mitsuba 3's plugin name.
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Stratified => "stratified",
            SamplerKind::Multijitter => "multijitter",
            SamplerKind::Orthogonal => "orthogonal",
            SamplerKind::LowDiscrepancy => "ldsampler",
            SamplerKind::Sobol => "sobol",
        }
    }
}

/// The sampler of a job before its sample count is known: the kind and whether strata are
/// jittered (false: sample at the stratum centres, as Mitsuba's `jitter = false`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerSpec {
    pub kind: SamplerKind,
    pub jitter: bool,
}

impl SamplerSpec {
    pub const INDEPENDENT: SamplerSpec = SamplerSpec { kind: SamplerKind::Independent, jitter: true };

    /// The pattern for `spp` samples per pixel (rounded as [`SamplePattern::new`]).
    pub fn pattern(self, spp: u32) -> SamplePattern {
        SamplePattern::new(self, spp)
    }
}

impl Default for SamplerSpec {
    fn default() -> SamplerSpec {
        SamplerSpec::INDEPENDENT
    }
}

/// A sampler sized for its sample count: n samples per block and the stratification grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplePattern {
    pub kind: SamplerKind,
    pub jitter: bool,
    /// Samples per block (the rounded sample count).
    pub count: u32,
    /// Grid resolution: m for stratified (m² = n), (x, y) for multijitter, p for orthogonal
    /// (p² = n), √n for ldsampler.
    pub res_x: u32,
    pub res_y: u32,
}

impl SamplePattern {
    pub const INDEPENDENT: SamplePattern =
        SamplePattern { kind: SamplerKind::Independent, jitter: true, count: 1, res_x: 1, res_y: 1 };

    /// Sizes `spec` for `spp` samples, rounding the count up as Mitsuba 3 does: stratified to
    /// a square, multijitter to x·y with y = ⌊√spp⌋, orthogonal to the square of a prime,
    /// ldsampler to a square power of two (4, 16, 64, …).
    pub fn new(spec: SamplerSpec, spp: u32) -> SamplePattern {
        let spp = spp.clamp(1, 1 << 24);
        let (count, res_x, res_y) = match spec.kind {
            SamplerKind::Independent => (1, 1, 1),
            SamplerKind::Stratified => {
                let mut m = 1u32;
                while m * m < spp {
                    m += 1;
                }
                (m * m, m, m)
            }
            SamplerKind::Multijitter => {
                let y = ((spp as f64).sqrt() as u32).max(1);
                let x = spp.div_ceil(y);
                (x * y, x, y)
            }
            SamplerKind::Orthogonal => {
                let is_prime = |x: u32| (2..=x / 2).all(|i| !x.is_multiple_of(i));
                let mut p = 2u32;
                while p * p < spp || !is_prime(p) {
                    p += 1;
                }
                (p * p, p, p)
            }
            SamplerKind::LowDiscrepancy => {
                let mut r = 2u32;
                while r * r < spp {
                    r = (r + 1).next_power_of_two();
                }
                (r * r, r, r)
            }
            // Any power of two: every prefix of 2^k points of a (0, 2)-sequence is a net.
            SamplerKind::Sobol => (spp.next_power_of_two(), 1, 1),
        };
        SamplePattern { kind: spec.kind, jitter: spec.jitter, count, res_x, res_y }
    }

    /// The sample count this pattern renders per block (what Mitsuba 3 renders for `spp`).
    pub fn rounded_count(&self) -> u32 {
        self.count
    }
}

/// TEA with four rounds (Zafar et al. 2010): a cheap 32-bit hash of two words.
#[inline]
pub fn tea(mut v0: u32, mut v1: u32) -> (u32, u32) {
    let mut sum = 0u32;
    for _ in 0..4 {
        sum = sum.wrapping_add(0x9e37_79b9);
        v0 = v0.wrapping_add(
            (v1 << 4).wrapping_add(0xa341_316c) ^ v1.wrapping_add(sum) ^ (v1 >> 5).wrapping_add(0xc801_3ea4),
        );
        v1 = v1.wrapping_add(
            (v0 << 4).wrapping_add(0xad90_777d) ^ v0.wrapping_add(sum) ^ (v0 >> 5).wrapping_add(0x7e95_761e),
        );
    }
    (v0, v1)
}

/// The image of `i` under a pseudo-random permutation of `0..n` chosen by `seed`: Kensler's
/// hash-based permutation with cycle walking (Kensler 2013, "Correlated Multi-Jittered
/// Sampling", listing 3). A bijection of `0..n` for every seed.
#[inline]
pub fn permute_kensler(mut i: u32, n: u32, seed: u32) -> u32 {
    if n <= 1 {
        return 0;
    }
    let mut w = n - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= seed;
        i = i.wrapping_mul(0xe170_893d);
        i ^= seed >> 16;
        i ^= (i & w) >> 4;
        i ^= seed >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= seed >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | seed >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < n {
            break;
        }
    }
    ((i as u64 + seed as u64) % n as u64) as u32
}

/// A pseudo-random permutation of `0..n` for a power of two `n`: each level of the binary
/// index is flipped or kept by a hash of the bits above it (a shuffle network, as Mitsuba's
/// `permute`). It keeps the elementary intervals of a (0, 2)-sequence together.
#[inline]
pub fn permute_pow2(mut i: u32, n: u32, seed: u32) -> u32 {
    debug_assert!(n.is_power_of_two());
    let levels = n.trailing_zeros();
    for level in 0..levels {
        let bit = 1u32 << level;
        let r = tea(i | bit, seed).0;
        if r & bit != 0 {
            i ^= bit;
        }
    }
    i
}

/// A 32-bit fraction as a float strictly below 1 (24 significant bits).
#[inline]
fn unit(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Van der Corput's radical inverse in base 2 of `i`, XOR-scrambled.
#[inline]
pub fn radical_inverse_2(i: u32, scramble: u32) -> f32 {
    unit(i.reverse_bits() ^ scramble)
}

/// The second dimension of Sobol's sequence (generator matrix: Pascal's triangle mod 2),
/// XOR-scrambled. With [`radical_inverse_2`] it makes a (0, 2)-sequence in base 2.
#[inline]
pub fn sobol_2(mut i: u32, mut scramble: u32) -> f32 {
    let mut v = 1u32 << 31;
    while i != 0 {
        if i & 1 != 0 {
            scramble ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    unit(scramble)
}

/// Nested uniform (Owen) scrambling of the bits of a base-2 fraction `v` (most significant
/// bit first), by the hash-based scrambler of Burley 2020 ("Practical hash-based Owen
/// scrambling", after Laine & Karras 2011) in pbrt-v4's constants: each bit is flipped by a
/// hash of the bits above it, so every elementary interval keeps its point count (the net
/// property survives) while the points inside move at random, unlike XOR's rigid shift.
#[inline]
pub fn owen_scramble(v: u32, seed: u32) -> u32 {
    let mut v = v.reverse_bits();
    v ^= v.wrapping_mul(0x3d20_adea);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 16) | 1);
    v ^= v.wrapping_mul(0x0552_6c56);
    v ^= v.wrapping_mul(0x53a2_2864);
    v.reverse_bits()
}

/// The bits of the second Sobol dimension of `i` (unscrambled).
#[inline]
fn sobol_2_bits(mut i: u32) -> u32 {
    let mut v = 1u32 << 31;
    let mut x = 0u32;
    while i != 0 {
        if i & 1 != 0 {
            x ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    x
}

/// The state of one pixel's sequence: its pattern, sample index within the block, the next
/// dimension and the sequence seed (pixel, block and the scene's seed hashed together).
#[derive(Clone, Copy, Debug)]
pub struct Sequence {
    pub pattern: SamplePattern,
    pub index: u32,
    pub dim: u32,
    pub seed: u32,
}

impl Sequence {
    /// 1D value of the current dimension; `jitter` draws the in-stratum offset.
    #[inline]
    pub fn next_1d(&mut self, jitter: &mut impl FnMut() -> f32) -> f32 {
        let p = self.pattern;
        let d = self.dim;
        self.dim += 1;
        let n = p.count;
        let j = |jitter: &mut dyn FnMut() -> f32| if p.jitter { jitter() } else { 0.5 };
        match p.kind {
            SamplerKind::Independent => jitter(),
            SamplerKind::Stratified => {
                let s = permute_kensler(self.index, n, self.dim_seed(d));
                clamp_unit((s as f32 + j(jitter)) / n as f32)
            }
            SamplerKind::Multijitter => {
                let s = permute_kensler(self.index, n, self.dim_seed(d).wrapping_mul(0x45fb_e943));
                clamp_unit((s as f32 + j(jitter)) / n as f32)
            }
            SamplerKind::Orthogonal => self.bose(d, jitter),
            SamplerKind::LowDiscrepancy => {
                let h = self.dim_seed(d);
                let i = permute_pow2(self.index, n, h);
                radical_inverse_2(i, tea(h, 0x48bc_48eb).0)
            }
            SamplerKind::Sobol => {
                let h = self.dim_seed(d);
                let i = permute_pow2(self.index, n, h);
                unit(owen_scramble(i.reverse_bits(), tea(h, 0x48bc_48eb).0))
            }
        }
    }

    /// 2D value of the current dimension (one dimension index for the pair, as Mitsuba 3).
    #[inline]
    pub fn next_2d(&mut self, jitter: &mut impl FnMut() -> f32) -> (f32, f32) {
        let p = self.pattern;
        if p.kind == SamplerKind::Orthogonal || p.kind == SamplerKind::Independent {
            let x = self.next_1d(jitter);
            let y = self.next_1d(jitter);
            return (x, y);
        }
        let d = self.dim;
        self.dim += 1;
        let n = p.count;
        let mut j = || if p.jitter { jitter() } else { 0.5 };
        match p.kind {
            SamplerKind::Stratified => {
                let s = permute_kensler(self.index, n, self.dim_seed(d));
                let (x, y) = (s % p.res_x, s / p.res_x);
                let (jx, jy) = (j(), j());
                (clamp_unit((x as f32 + jx) / p.res_x as f32), clamp_unit((y as f32 + jy) / p.res_y as f32))
            }
            SamplerKind::Multijitter => {
                // Kensler 2013, listing 4 (correlated multi-jittering): cell (x, y) of the
                // rx × ry grid, and inside it the sub-stratum that makes both 1D projections
                // stratified into n.
                let ps = self.dim_seed(d);
                let (rx, ry) = (p.res_x, p.res_y);
                let s = permute_kensler(self.index, n, ps.wrapping_mul(0x5163_3e2d));
                let (x, y) = (s % rx, s / rx);
                let sx = permute_kensler(x, rx, ps.wrapping_mul(0x68bc_21eb));
                let sy = permute_kensler(y, ry, ps.wrapping_mul(0x02e5_be93));
                let (jx, jy) = (j(), j());
                (
                    clamp_unit((x as f32 + (sy as f32 + jx) / ry as f32) / rx as f32),
                    clamp_unit((y as f32 + (sx as f32 + jy) / rx as f32) / ry as f32),
                )
            }
            SamplerKind::Sobol => {
                let h = self.dim_seed(d);
                let i = permute_pow2(self.index, n, h);
                let (sx, sy) = tea(h, 0x98bc_51ab);
                (unit(owen_scramble(i.reverse_bits(), sx)), unit(owen_scramble(sobol_2_bits(i), sy)))
            }
            _ => {
                // The XOR scramble is drawn per dimension. Mitsuba 3's ldsampler draws it once
                // per pixel sequence: every dimension's n values then share the same offsets
                // inside their strata (a point's low bits), only shuffled, which correlates all
                // dimensions of a sample — a product of per-bounce factors then has a variance
                // ~10⁶ times the independent sampler's (tests/samplers.rs).
                let h = self.dim_seed(d);
                let i = permute_pow2(self.index, n, h);
                let (sx, sy) = tea(h, 0x98bc_51ab);
                (radical_inverse_2(i, sx), sobol_2(i, sy))
            }
        }
    }

    /// The shuffle seed of dimension `d`: hashed, not `seed + d` as Mitsuba 3 does — with
    /// Kensler's permutation, seeds one apart give nearly the same shuffle (the seed's low
    /// bits enter by XOR and a final rotation), which correlates consecutive dimensions
    /// (tests/samplers.rs, joint histogram of dimensions 1 and 2: p = 1e-98 with `seed + d`).
    #[inline]
    fn dim_seed(&self, d: u32) -> u32 {
        tea(self.seed, d).0
    }

    /// Bose's construction of a strength-2 orthogonal array OA(p², p + 1, p, 2): in any two
    /// dimensions the n = p² samples fill the p × p grid once each, with the multi-jittered
    /// sub-strata of Jarosz et al. 2019 ("Orthogonal Array Sampling", section 4).
    fn bose(&self, j: u32, jitter: &mut impl FnMut() -> f32) -> f32 {
        let p = self.pattern;
        let m = p.res_x;
        let ps = self.seed;
        let i = permute_kensler(self.index % p.count, p.count, ps);
        let (a0, a1) = (i / m, i % m);
        let (a_ij, a_ik) = match j {
            0 => (a0, a1),
            1 => (a1, a0),
            _ => {
                let k = if j % 2 == 1 { j - 1 } else { j + 1 };
                let row = |c: u32| ((a0 as u64 + (c as u64 - 1) * a1 as u64) % m as u64) as u32;
                (row(j), row(k))
            }
        };
        let salt = ps.wrapping_mul(j.wrapping_add(1));
        let stratum = permute_kensler(a_ij, m, salt.wrapping_mul(0x5163_3e2d));
        let sub = permute_kensler(a_ik, m, salt.wrapping_mul(0x68bc_21eb));
        let jit = if p.jitter { jitter() } else { 0.5 };
        clamp_unit((stratum as f32 + (sub as f32 + jit) / m as f32) / m as f32)
    }
}

/// Keeps a value computed in f32 below 1 (a sum rounding up to exactly 1 would leave the
/// unit interval that every warp assumes).
#[inline]
fn clamp_unit(x: f32) -> f32 {
    x.min(1.0 - f32::EPSILON / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kensler_permutations_are_bijections() {
        for n in [1u32, 2, 3, 7, 16, 25, 49, 100, 1000] {
            for seed in [0u32, 1, 0xdead_beef, 12345] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let p = permute_kensler(i, n, seed);
                    assert!(p < n && !seen[p as usize], "n {n} seed {seed}");
                    seen[p as usize] = true;
                }
            }
        }
    }

    #[test]
    fn power_of_two_permutations_are_bijections() {
        for n in [1u32, 2, 16, 64, 1024] {
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let p = permute_pow2(i, n, 77);
                assert!(p < n && !seen[p as usize]);
                seen[p as usize] = true;
            }
        }
    }

    #[test]
    fn counts_round_as_mitsuba_rounds_them() {
        let c = |k, spp| SamplePattern::new(SamplerSpec { kind: k, jitter: true }, spp).count;
        assert_eq!((c(SamplerKind::Stratified, 10), c(SamplerKind::Stratified, 16)), (16, 16));
        assert_eq!((c(SamplerKind::Multijitter, 10), c(SamplerKind::Multijitter, 12)), (12, 12));
        assert_eq!((c(SamplerKind::Orthogonal, 10), c(SamplerKind::Orthogonal, 26)), (25, 49));
        assert_eq!((c(SamplerKind::LowDiscrepancy, 10), c(SamplerKind::LowDiscrepancy, 64)), (16, 64));
        assert_eq!(c(SamplerKind::LowDiscrepancy, 65), 256);
    }

    #[test]
    fn sobol_pair_is_a_zero_two_net() {
        // Every elementary interval of volume 1/16 holds exactly one of the 16 points.
        for (sx, sy) in [(0u32, 0u32), (0x1234_5678, 0x9abc_def0)] {
            for (bx, by) in [(0u32, 4u32), (1, 3), (2, 2), (3, 1), (4, 0)] {
                let mut cells = vec![0; 16];
                for i in 0..16 {
                    let (x, y) = (radical_inverse_2(i, sx), sobol_2(i, sy));
                    let cx = (x * (1 << bx) as f32) as usize;
                    let cy = (y * (1 << by) as f32) as usize;
                    cells[cx * (1 << by) + cy] += 1;
                }
                assert!(cells.iter().all(|&c| c == 1), "{bx}x{by}: {cells:?}");
            }
        }
    }

    #[test]
    fn owen_scrambled_pair_stays_a_net_and_scrambling_moves_points_within_cells() {
        for seed in [1u32, 0xdead_beef, 0x1234_5678] {
            // The scramble is a bijection on the top bits: distinct inputs stay distinct.
            let mut seen: Vec<u32> = (0..256u32).map(|i| owen_scramble(i << 24, seed) >> 24).collect();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), 256);
            for (bx, by) in [(0u32, 6u32), (1, 5), (2, 4), (3, 3), (4, 2), (5, 1), (6, 0)] {
                let mut cells = vec![0; 64];
                for i in 0..64u32 {
                    let x = unit(owen_scramble(i.reverse_bits(), seed));
                    let y = unit(owen_scramble(sobol_2_bits(i), seed ^ 0x9e37_79b9));
                    let cx = (x * (1 << bx) as f32) as usize;
                    let cy = (y * (1 << by) as f32) as usize;
                    cells[cx * (1 << by) + cy] += 1;
                }
                assert!(cells.iter().all(|&c| c == 1), "seed {seed:#x}, {bx}x{by}: {cells:?}");
            }
        }
        // Unlike an XOR scramble, Owen scrambling changes the points' offsets inside their
        // strata from one seed to another non-uniformly: the 1D gaps of 16 points vary.
        let mut xs: Vec<f32> = (0..16u32).map(|i| unit(owen_scramble(i.reverse_bits(), 77))).collect();
        xs.sort_by(f32::total_cmp);
        let gaps: Vec<f32> = xs.windows(2).map(|w| w[1] - w[0]).collect();
        let spread = gaps.iter().cloned().fold(0.0f32, f32::max) - gaps.iter().cloned().fold(1.0f32, f32::min);
        assert!(spread > 1e-3, "Owen scrambling left a rigid lattice: {gaps:?}");
    }
}
