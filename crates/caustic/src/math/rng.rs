//! Random numbers keyed on (seed, pass, pixel, sample index), so that an image is identical for
//! any thread count and passes can be merged or resumed.

use glam::Vec2;

#[inline]
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// PCG32 (O'Neill 2014) random number generator.
#[derive(Clone, Debug)]
pub struct Sampler {
    state: u64,
    inc: u64,
}

const PCG_MULT: u64 = 0x5851_F42D_4C95_7F2D;

impl Sampler {
    /// A generator whose stream is a pure function of the key.
    pub fn new(seed: u64, pass: u32, pixel: u32, sample: u32) -> Sampler {
        let k1 = splitmix64(seed ^ splitmix64(pass as u64 ^ 0xA5A5_0000_0000));
        let k2 = splitmix64(k1 ^ ((pixel as u64) << 32 | sample as u64));
        Sampler::from_seed(k2, k1)
    }

    pub fn from_seed(initstate: u64, initseq: u64) -> Sampler {
        let mut s = Sampler { state: 0, inc: (initseq << 1) | 1 };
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

    /// Uniform float in [0, 1).
    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        // 24 random mantissa bits: exactly representable, strictly below 1.
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_1d();
        let y = self.next_1d();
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
