//! A tiny, fast, seedable generator (wyrand) for the per-sample draws of the hot loops
//! (noise and occlusion hazards), seeded from the trial's ChaCha stream so that output
//! stays deterministic for a seed.

/// wyrand state.
#[derive(Debug, Clone)]
pub struct Fast(u64);

impl Fast {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Fast {
        Fast(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0xa076_1d64_78bd_642f);
        let t = (self.0 as u128).wrapping_mul((self.0 ^ 0xe703_7ed1_a0b4_28db) as u128);
        ((t >> 64) ^ t) as u64
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Approximately standard normal: the Irwin-Hall sum of four 16-bit uniforms,
    /// rescaled to unit variance (tails bounded at +-3.46 sigma).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        let x = self.next_u64();
        let s = (x & 0xffff) + ((x >> 16) & 0xffff) + ((x >> 32) & 0xffff) + (x >> 48);
        (s as f64 * (1.0 / 65536.0) - 2.0) * 1.732_050_807_568_877_2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments() {
        let mut r = Fast::new(1);
        let n = 200_000;
        let (mut s, mut s2, mut u) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let x = r.normal();
            s += x;
            s2 += x * x;
            u += r.unit();
        }
        let m = s / n as f64;
        let v = s2 / n as f64 - m * m;
        assert!(m.abs() < 0.01 && (v - 1.0).abs() < 0.02, "{m} {v}");
        assert!((u / n as f64 - 0.5).abs() < 0.01);
    }
}
