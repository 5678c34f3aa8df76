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

    /// Eight xorshift32 lanes seeded from this generator, for [`Lanes::add_noise`].
    pub fn lanes(&mut self) -> Lanes {
        let mut l = [0u32; 8];
        for pair in l.chunks_exact_mut(2) {
            let x = self.next_u64();
            // xorshift32 needs a non-zero state.
            pair[0] = (x as u32) | 1;
            pair[1] = ((x >> 32) as u32) | 1;
        }
        Lanes(l)
    }
}

/// Eight xorshift32 generators run side by side so that the noise loop vectorises.
#[derive(Debug, Clone)]
pub struct Lanes([u32; 8]);

impl Lanes {
    /// Adds `sd` times approximately standard normal noise to every value: each draw is
    /// the Irwin-Hall sum of the four bytes of a lane's word, rescaled to unit variance
    /// (tails bounded at +-3.45 sigma, resolution 0.007 sigma).
    #[inline]
    pub fn add_noise(&mut self, values: &mut [f32], sd: f32) {
        // Byte sum: mean 4 x 127.5 = 510, variance 4 x (256^2 - 1) / 12.
        let k = sd * 1.732_050_8 / 256.0;
        let step = |v: &mut f32, st: &mut u32| {
            let mut x = *st;
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            *st = x;
            let h = (x & 0x00ff_00ff) + ((x >> 8) & 0x00ff_00ff);
            let sum = (h & 0xffff) + (h >> 16);
            *v += k * (sum as f32 - 510.0);
        };
        let mut chunks = values.chunks_exact_mut(8);
        for c in &mut chunks {
            for (v, st) in c.iter_mut().zip(self.0.iter_mut()) {
                step(v, st);
            }
        }
        for (v, st) in chunks.into_remainder().iter_mut().zip(self.0.iter_mut()) {
            step(v, st);
        }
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

    #[test]
    fn add_noise_moments() {
        let mut r = Fast::new(3).lanes();
        let mut v = vec![0f32; 200_001];
        for c in v.chunks_mut(123) {
            r.add_noise(c, 2.0);
        }
        let n = v.len() as f64;
        let m = v.iter().map(|&x| x as f64).sum::<f64>() / n;
        let var = v.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>() / n;
        assert!(
            m.abs() < 0.02 && (var / 4.0 - 1.0).abs() < 0.02,
            "{m} {var}"
        );
        assert!(v.iter().all(|x| x.abs() <= 2.0 * 3.47));
    }
}
