//! Random numbers keyed on (seed, pass, pixel, sample index), so that an image is identical for
//! any thread count and passes can be merged or resumed. A [`Sampler`] is PCG32 (the
//! `independent` sampler) or draws its dimensions from a stratified or low-discrepancy
//! pattern ([`super::sequence`]) with PCG32 for the jitter inside the strata.

use super::sequence::{SamplePattern, SamplerKind, Sequence};
use glam::Vec2;

#[inline]
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// PCG32 (O'Neill 2014) random number generator, optionally driving a sample pattern.
#[derive(Clone, Debug)]
pub struct Sampler {
    state: u64,
    inc: u64,
    /// The pattern of `next_1d`/`next_2d` (independent: PCG32 alone).
    seq: Sequence,
}

const INDEPENDENT: Sequence = Sequence { pattern: SamplePattern::INDEPENDENT, index: 0, dim: 0, seed: 0 };

const PCG_MULT: u64 = 0x5851_F42D_4C95_7F2D;

impl Sampler {
    /// A generator whose stream is a pure function of the key.
    pub fn new(seed: u64, pass: u32, pixel: u32, sample: u32) -> Sampler {
        let k1 = splitmix64(seed ^ splitmix64(pass as u64 ^ 0xA5A5_0000_0000));
        let k2 = splitmix64(k1 ^ ((pixel as u64) << 32 | sample as u64));
        Sampler::from_seed(k2, k1)
    }

    /// The sampler of sample `sample` of pixel `pixel` under `pattern`: the independent
    /// pattern gives exactly [`Sampler::new`]`(seed, 0, pixel, sample)`; the others shuffle
    /// each block of `pattern.count` samples of the pixel with a seed of (seed, pixel, block).
    pub fn for_pixel(pattern: &SamplePattern, seed: u64, pixel: u32, sample: u32) -> Sampler {
        let mut s = Sampler::new(seed, 0, pixel, sample);
        if pattern.kind != SamplerKind::Independent {
            let block = sample / pattern.count;
            let key = splitmix64(seed ^ 0x5EED_0F5E_0BE5) ^ ((pixel as u64) << 32 | block as u64);
            s.seq = Sequence { pattern: *pattern, index: sample % pattern.count, dim: 0, seed: splitmix64(key) as u32 };
        }
        s
    }

    pub fn from_seed(initstate: u64, initseq: u64) -> Sampler {
        let mut s = Sampler { state: 0, inc: (initseq << 1) | 1, seq: INDEPENDENT };
        s.next_u32();
        s.state = s.state.wrapping_add(initstate);
        s.next_u32();
        s
    }

    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(PCG_MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform float in [0, 1) from PCG32 alone, whatever the pattern.
    #[inline]
    pub fn uniform(&mut self) -> f32 {
        // 24 random mantissa bits: exactly representable, strictly below 1.
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// The next dimension: uniform in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        if self.seq.pattern.kind == SamplerKind::Independent {
            return self.uniform();
        }
        self.pattern_1d()
    }

    /// The next 2D dimension: uniform in [0, 1)².
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        if self.seq.pattern.kind == SamplerKind::Independent {
            let x = self.uniform();
            let y = self.uniform();
            return Vec2::new(x, y);
        }
        self.pattern_2d()
    }

    #[inline(never)]
    fn pattern_1d(&mut self) -> f32 {
        let mut seq = self.seq;
        let v = seq.next_1d(&mut || self.uniform());
        self.seq = seq;
        v
    }

    #[inline(never)]
    fn pattern_2d(&mut self) -> Vec2 {
        let mut seq = self.seq;
        let (x, y) = seq.next_2d(&mut || self.uniform());
        self.seq = seq;
        Vec2::new(x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn keyed_streams_are_reproducible_and_distinct() {
        let mut a = Sampler::new(1, 2, 3, 4);
        let mut b = Sampler::new(1, 2, 3, 4);
        let mut c = Sampler::new(1, 2, 3, 5);
        let va: Vec<u32> = (0..8).map(|_| a.next_u32()).collect();
        let vb: Vec<u32> = (0..8).map(|_| b.next_u32()).collect();
        let vc: Vec<u32> = (0..8).map(|_| c.next_u32()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }
    #[test]
    fn floats_in_unit_interval_with_right_mean() {
        let mut s = Sampler::new(7, 0, 0, 0);
        let n = 100_000;
        let mut sum = 0.0f64;
        for _ in 0..n {
            let x = s.next_1d();
            assert!((0.0..1.0).contains(&x));
            sum += x as f64;
        }
        let mean = sum / n as f64;
        // standard error 1/sqrt(12 n) ~ 0.0009
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
    }
}
