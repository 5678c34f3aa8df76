//! Butterworth low-pass design (as `scipy.signal.butter(N, Wn)`) and zero-phase filtering
//! (as `scipy.signal.filtfilt(b, a, x)` with `padtype="odd"`), in f64.

/// A minimal complex number for the pole arithmetic of the design.
#[derive(Debug, Clone, Copy, PartialEq)]
struct C {
    re: f64,
    im: f64,
}

impl C {
    fn new(re: f64, im: f64) -> C {
        C { re, im }
    }
    fn add(self, o: C) -> C {
        C::new(self.re + o.re, self.im + o.im)
    }
    fn sub(self, o: C) -> C {
        C::new(self.re - o.re, self.im - o.im)
    }
    fn mul(self, o: C) -> C {
        C::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
    fn div(self, o: C) -> C {
        let d = o.re * o.re + o.im * o.im;
        C::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
    fn scale(self, s: f64) -> C {
        C::new(self.re * s, self.im * s)
    }
}

/// Coefficients of a digital IIR filter, `a[0] == 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Iir {
    /// Numerator coefficients.
    pub b: Vec<f64>,
    /// Denominator coefficients (`a[0] == 1`).
    pub a: Vec<f64>,
}

/// Multiplies out the monic polynomial with the given roots (numpy.poly), highest power
/// first.
fn poly(roots: &[C]) -> Vec<C> {
    let mut c = vec![C::new(1.0, 0.0)];
    for r in roots {
        let mut next = vec![C::new(0.0, 0.0); c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            next[i] = next[i].add(*ci);
            next[i + 1] = next[i + 1].sub(ci.mul(*r));
        }
        c = next;
    }
    c
}

/// Designs a low-pass Butterworth filter of `order` with normalised cut-off `wn`
/// (cut-off / Nyquist, strictly between 0 and 1), exactly as
/// `scipy.signal.butter(order, wn, btype="low", output="ba")`: analog prototype poles,
/// pre-warping `4 tan(pi wn / 2)`, low-pass transform, bilinear transform with fs = 2.
///
/// Returns `None` when `order == 0` or `wn` is not in (0, 1).
pub fn butter_lowpass(order: usize, wn: f64) -> Option<Iir> {
    if order == 0 || !(wn > 0.0 && wn < 1.0) {
        return None;
    }
    let n = order as i64;
    // buttap: p = -exp(1j * pi * m / (2N)), m = -N+1, -N+3, ..., N-1.
    let poles: Vec<C> = (0..n)
        .map(|i| {
            let m = -n + 1 + 2 * i;
            let th = std::f64::consts::PI * m as f64 / (2 * n) as f64;
            C::new(-th.cos(), -th.sin())
        })
        .collect();
    let fs = 2.0;
    let warped = 2.0 * fs * (std::f64::consts::PI * wn / fs).tan();
    // lp2lp_zpk: p * wo, k = wo^N (no zeros).
    let p: Vec<C> = poles.iter().map(|p| p.scale(warped)).collect();
    let k = warped.powi(order as i32);
    // bilinear_zpk with fs = 2: fs2 = 4.
    let fs2 = C::new(2.0 * fs, 0.0);
    let pz: Vec<C> = p.iter().map(|p| fs2.add(*p).div(fs2.sub(*p))).collect();
    let zz = vec![C::new(-1.0, 0.0); order];
    let mut den = C::new(1.0, 0.0);
    for q in &p {
        den = den.mul(fs2.sub(*q));
    }
    let kz = k * C::new(1.0, 0.0).div(den).re;
    let b: Vec<f64> = poly(&zz).iter().map(|c| c.re * kz).collect();
    let a: Vec<f64> = poly(&pz).iter().map(|c| c.re).collect();
    Some(Iir { b, a })
}

impl Iir {
    /// Number of taps, max(len(a), len(b)).
    pub fn ntaps(&self) -> usize {
        self.a.len().max(self.b.len())
    }

    /// scipy's default filtfilt pad length, `3 * ntaps`.
    pub fn default_padlen(&self) -> usize {
        3 * self.ntaps()
    }

    /// Steady-state initial conditions for a unit step (`scipy.signal.lfilter_zi`):
    /// solves `(I - A^T) zi = b[1:] - a[1:] b[0]` with A the companion matrix of `a`.
    pub fn lfilter_zi(&self) -> Vec<f64> {
        let n = self.ntaps();
        let mut a = self.a.clone();
        let mut b = self.b.clone();
        a.resize(n, 0.0);
        b.resize(n, 0.0);
        let m = n - 1;
        if m == 0 {
            return Vec::new();
        }
        // I - companion(a).T: companion has first row -a[1:], ones on the sub-diagonal;
        // its transpose has first column -a[1:] and ones on the super-diagonal.
        let mut mat = vec![0.0f64; m * m];
        for i in 0..m {
            mat[i * m + i] = 1.0;
            mat[i * m] += a[i + 1];
            if i + 1 < m {
                mat[i * m + i + 1] -= 1.0;
            }
        }
        let mut rhs: Vec<f64> = (0..m).map(|i| b[i + 1] - a[i + 1] * b[0]).collect();
        solve(&mut mat, &mut rhs, m);
        rhs
    }

    /// Filters `x` in place with direct form II transposed (`scipy.signal.lfilter`),
    /// starting from the state `z` (length ntaps - 1), which is updated.
    pub fn lfilter_in_place(&self, x: &mut [f64], z: &mut [f64]) {
        let n = self.ntaps();
        let m = n - 1;
        let coef = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        for v in x.iter_mut() {
            let xi = *v;
            let y = coef(&self.b, 0) * xi + if m > 0 { z[0] } else { 0.0 };
            for i in 0..m {
                let next = if i + 1 < m { z[i + 1] } else { 0.0 };
                z[i] = coef(&self.b, i + 1) * xi + next - coef(&self.a, i + 1) * y;
            }
            *v = y;
        }
    }

    /// Zero-phase filtering of `x` in place, as `scipy.signal.filtfilt(b, a, x,
    /// padtype="odd", padlen=padlen)` with the initial conditions of `lfilter_zi`.
    ///
    /// `padlen` is clamped to `x.len() - 1` (scipy requires `len > padlen`; a run too
    /// short for the default pad is therefore filtered with the longest pad scipy would
    /// accept, which equals `filtfilt(..., padlen=len-1)`). Runs of length 0 are left
    /// alone. `scratch` is reused between calls (no allocation once it is large enough).
    pub fn filtfilt_in_place(&self, x: &mut [f64], padlen: usize, scratch: &mut FiltScratch) {
        let len = x.len();
        if len == 0 {
            return;
        }
        let pad = padlen.min(len - 1);
        let ext_len = len + 2 * pad;
        let ext = &mut scratch.ext;
        ext.clear();
        let (x0, xl) = (x[0], x[len - 1]);
        // Odd extension: 2 x[0] - x[pad..=1], x, 2 x[-1] - x[-2..=-pad-1].
        for i in (1..=pad).rev() {
            ext.push(2.0 * x0 - x[i]);
        }
        ext.extend_from_slice(x);
        for i in 0..pad {
            ext.push(2.0 * xl - x[len - 2 - i]);
        }
        debug_assert_eq!(ext.len(), ext_len);
        let zi = &scratch.zi;
        let z = &mut scratch.z;
        z.clear();
        let e0 = ext[0];
        z.extend(zi.iter().map(|v| v * e0));
        self.lfilter_in_place(ext, z);
        ext.reverse();
        z.clear();
        let y0 = ext[0];
        z.extend(zi.iter().map(|v| v * y0));
        self.lfilter_in_place(ext, z);
        ext.reverse();
        x.copy_from_slice(&ext[pad..pad + len]);
    }
}

/// Reusable buffers of [`Iir::filtfilt_in_place`].
#[derive(Debug, Clone, Default)]
pub struct FiltScratch {
    ext: Vec<f64>,
    z: Vec<f64>,
    zi: Vec<f64>,
}

impl FiltScratch {
    /// Buffers for filtering with `iir` (precomputes its `lfilter_zi`).
    pub fn new(iir: &Iir) -> FiltScratch {
        FiltScratch {
            ext: Vec::new(),
            z: Vec::new(),
            zi: iir.lfilter_zi(),
        }
    }
}

/// Solves `mat x = rhs` (row-major m x m) in place by Gaussian elimination with partial
/// pivoting; `rhs` receives x. A singular system leaves zeros where undetermined.
fn solve(mat: &mut [f64], rhs: &mut [f64], m: usize) {
    for col in 0..m {
        let mut piv = col;
        for r in col + 1..m {
            if mat[r * m + col].abs() > mat[piv * m + col].abs() {
                piv = r;
            }
        }
        if mat[piv * m + col] == 0.0 {
            continue;
        }
        if piv != col {
            for c in 0..m {
                mat.swap(col * m + c, piv * m + c);
            }
            rhs.swap(col, piv);
        }
        for r in col + 1..m {
            let f = mat[r * m + col] / mat[col * m + col];
            if f != 0.0 {
                for c in col..m {
                    mat[r * m + c] -= f * mat[col * m + c];
                }
                rhs[r] -= f * rhs[col];
            }
        }
    }
    for col in (0..m).rev() {
        let d = mat[col * m + col];
        if d == 0.0 {
            rhs[col] = 0.0;
            continue;
        }
        let mut s = rhs[col];
        for c in col + 1..m {
            s -= mat[col * m + c] * rhs[c];
        }
        rhs[col] = s / d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_order_known() {
        // scipy.signal.butter(2, 0.5): b = [0.29289322, 0.58578644, 0.29289322],
        // a = [1, 0, 0.17157288].
        let f = butter_lowpass(2, 0.5).unwrap();
        let eb = [
            0.292_893_218_813_452_4,
            0.585_786_437_626_904_9,
            0.292_893_218_813_452_4,
        ];
        for (x, e) in f.b.iter().zip(eb) {
            assert!((x - e).abs() < 1e-12, "{x} {e}");
        }
        assert!((f.a[1]).abs() < 1e-12);
        assert!((f.a[2] - 0.171_572_875_253_809_9).abs() < 1e-12);
        assert!(butter_lowpass(2, 1.0).is_none());
        assert!(butter_lowpass(0, 0.5).is_none());
    }

    #[test]
    fn constant_passes_unchanged() {
        let f = butter_lowpass(4, 0.05).unwrap();
        let mut s = FiltScratch::new(&f);
        for len in [1usize, 2, 3, 7, 40] {
            let mut x = vec![3.5; len];
            f.filtfilt_in_place(&mut x, f.default_padlen(), &mut s);
            for v in &x {
                assert!((v - 3.5).abs() < 1e-9, "len {len}: {v}");
            }
        }
    }
}
