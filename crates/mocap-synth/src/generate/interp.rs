//! Catmull-Rom interpolation of the key postures at the trial's frames.

/// Catmull-Rom interpolation of the key postures (`keys`, key x marker x 3, `kw` values
/// per key) at the trial's frames, or a straight copy when the key rate is the trial rate.
pub(super) struct Interp<'a> {
    /// Key x marker x 3 (mm).
    pub keys: &'a [f32],
    /// Values per key (3 per marker).
    pub kw: usize,
    /// One key per frame: rows are copied.
    pub exact: bool,
    /// Time (s) of the first key.
    pub t_first: f64,
    /// Key rate (Hz).
    pub kr: f64,
    /// Trial rate (Hz).
    pub rate: f64,
}

impl Interp<'_> {
    /// The first of the four keys around frame `f` and their weights.
    #[inline]
    fn weights(&self, f: usize) -> (usize, [f32; 4]) {
        let nkeys = self.keys.len() / self.kw.max(1);
        let kf = (f as f64 / self.rate - self.t_first) * self.kr;
        let i = (kf.floor() as usize).clamp(1, nkeys.saturating_sub(3).max(1));
        let a = (kf - i as f64) as f32;
        let (a2, a3) = (a * a, a * a * a);
        (
            i - 1,
            [
                0.5 * (-a3 + 2.0 * a2 - a),
                0.5 * (3.0 * a3 - 5.0 * a2 + 2.0),
                0.5 * (-3.0 * a3 + 4.0 * a2 + a),
                0.5 * (a3 - a2),
            ],
        )
    }

    /// Every marker at frame `f` into `out` (`kw` values).
    #[inline]
    pub fn row(&self, f: usize, out: &mut [f32]) {
        let kw = self.kw;
        if self.exact {
            out.copy_from_slice(&self.keys[f * kw..(f + 1) * kw]);
            return;
        }
        let (i, w) = self.weights(f);
        let k = &self.keys[i * kw..(i + 4) * kw];
        let (k0, k1, k2, k3) = (&k[..kw], &k[kw..2 * kw], &k[2 * kw..3 * kw], &k[3 * kw..]);
        for ((((o, a), b), c), d) in out.iter_mut().zip(k0).zip(k1).zip(k2).zip(k3) {
            *o = w[0] * a + w[1] * b + w[2] * c + w[3] * d;
        }
    }

    /// Marker `j` at frame `f`.
    #[inline]
    pub fn point(&self, f: usize, j: usize) -> [f32; 3] {
        let kw = self.kw;
        if self.exact {
            let o = f * kw + j * 3;
            return [self.keys[o], self.keys[o + 1], self.keys[o + 2]];
        }
        let (i, w) = self.weights(f);
        let mut p = [0f32; 3];
        for (c, pc) in p.iter_mut().enumerate() {
            let at = |n: usize| self.keys[(i + n) * kw + j * 3 + c];
            *pc = w[0] * at(0) + w[1] * at(1) + w[2] * at(2) + w[3] * at(3);
        }
        p
    }
}
