//! Branch-free `exp`, `sigmoid` and `tanh` for f32, and the LSTM cell update built on them:
//! AVX2 + FMA intrinsics chosen at run time, a portable loop otherwise.
//!
//! `exp` is the Cephes `expf` polynomial (about 1 ulp on the clamped range
//! [-87.3, 88.3]); `sigmoid(x) = 1 / (1 + exp(-x))`, `tanh(x) = 1 - 2 / (1 + exp(2x))`, so
//! their absolute error is a few 1e-8, far below the 1e-5 parity budget.

/// The clamped input range of [`exp`] (and of the AVX2 `exp8`).
const EXP_LO: f32 = -87.3;
const EXP_HI: f32 = 88.3;
/// ln 2 split in two for the Cody-Waite reduction `r = x - n ln 2`.
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;
/// The Cephes `expf` polynomial in `r`, highest degree first (then `y r^2 + r + 1`).
const EXP_POLY: [f32; 6] = [
    1.987_569_1e-4,
    1.398_199_9e-3,
    8.333_452e-3,
    4.166_579_6e-2,
    1.666_666_5e-1,
    0.5,
];

/// exp(x) for f32 without branches; saturates outside [-87.3, 88.3].
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    let x = x.clamp(EXP_LO, EXP_HI);
    let fx = (x * std::f32::consts::LOG2_E + 0.5).floor();
    let r = x - fx * LN2_HI - fx * LN2_LO;
    let mut y = EXP_POLY[0];
    for &c in &EXP_POLY[1..] {
        y = y * r + c;
    }
    y = y * r * r + r + 1.0;
    // fx is integral and within [-126, 128): the exponent field stays in range.
    let n = fx as i32;
    y * f32::from_bits(((n + 127) as u32) << 23)
}

/// The logistic function 1 / (1 + e^-x).
#[inline(always)]
pub fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + exp(-x))
}

/// tanh(x) as 1 - 2 / (1 + e^{2x}).
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    1.0 - 2.0 / (1.0 + exp(2.0 * x))
}

/// One LSTM cell update for one sequence: `g` holds the 4H pre-activations in torch's gate
/// order (i, f, g, o); `c` (H) is updated in place and the new `h` (H) written to `h`.
#[inline(always)]
fn cell_row(g: &[f32], c: &mut [f32], h: &mut [f32]) {
    let hd = c.len();
    let (gi, rest) = g.split_at(hd);
    let (gf, rest) = rest.split_at(hd);
    let (gg, go) = rest.split_at(hd);
    let go = &go[..hd];
    let h = &mut h[..hd];
    for j in 0..hd {
        let i = sigmoid(gi[j]);
        let f = sigmoid(gf[j]);
        let gv = tanh(gg[j]);
        let o = sigmoid(go[j]);
        let cn = f * c[j] + i * gv;
        c[j] = cn;
        h[j] = o * tanh(cn);
    }
}

#[inline(always)]
fn cell_rows_body(
    gates: &[f32],
    g_stride: usize,
    c: &mut [f32],
    y: &mut [f32],
    y_stride: usize,
    rows: usize,
) {
    let hd = c.len().checked_div(rows).unwrap_or(0);
    for r in 0..rows {
        let g = &gates[r * g_stride..r * g_stride + 4 * hd];
        let cr = &mut c[r * hd..(r + 1) * hd];
        let yr = &mut y[r * y_stride..r * y_stride + hd];
        cell_row(g, cr, yr);
    }
}

/// The AVX2 + FMA cell update: eight hidden units at a time with explicit intrinsics.
///
/// Same formulas as the portable path; the divisions become a reciprocal estimate refined
/// by one Newton step (relative error about 1e-7, like a division to within a few ulp), and
/// `2^n` is built from the exponent bits directly, so nothing falls back to scalar code.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    #[inline(always)]
    unsafe fn splat(v: f32) -> __m256 {
        _mm256_set1_ps(v)
    }

    /// Eight `exp`s: the portable [`super::exp`] lane by lane.
    #[inline(always)]
    unsafe fn exp8(x: __m256) -> __m256 {
        let x = _mm256_min_ps(_mm256_max_ps(x, splat(super::EXP_LO)), splat(super::EXP_HI));
        let fx = _mm256_floor_ps(_mm256_fmadd_ps(
            x,
            splat(std::f32::consts::LOG2_E),
            splat(0.5),
        ));
        let r = _mm256_fnmadd_ps(fx, splat(super::LN2_HI), x);
        let r = _mm256_fnmadd_ps(fx, splat(super::LN2_LO), r);
        let mut y = splat(super::EXP_POLY[0]);
        for &c in &super::EXP_POLY[1..] {
            y = _mm256_fmadd_ps(y, r, splat(c));
        }
        y = _mm256_fmadd_ps(_mm256_mul_ps(y, r), r, _mm256_add_ps(r, splat(1.0)));
        // fx is integral and within [-126, 128): the conversion is exact and the exponent
        // field stays in range.
        let n = _mm256_cvtps_epi32(fx);
        let pow = _mm256_castsi256_ps(_mm256_slli_epi32::<23>(_mm256_add_epi32(
            n,
            _mm256_set1_epi32(127),
        )));
        _mm256_mul_ps(y, pow)
    }

    /// `a / d` for `d >= 1` as `a * rcp(d)` refined by one Newton step.
    #[inline(always)]
    unsafe fn div8(a: __m256, d: __m256) -> __m256 {
        let r = _mm256_rcp_ps(d);
        let r = _mm256_mul_ps(r, _mm256_fnmadd_ps(d, r, splat(2.0)));
        _mm256_mul_ps(a, r)
    }

    #[inline(always)]
    unsafe fn sigmoid8(x: __m256) -> __m256 {
        let one = splat(1.0);
        div8(
            one,
            _mm256_add_ps(one, exp8(_mm256_sub_ps(_mm256_setzero_ps(), x))),
        )
    }

    #[inline(always)]
    unsafe fn tanh8(x: __m256) -> __m256 {
        let one = splat(1.0);
        let e = exp8(_mm256_add_ps(x, x));
        _mm256_sub_ps(one, div8(splat(2.0), _mm256_add_ps(one, e)))
    }

    /// [`super::cell_rows`] for a hidden size that is a multiple of 8.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA, `c` must hold `rows * hd` values with `hd % 8 == 0`, and
    /// the slices must hold every row the strides reach (checked by the caller).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn cell_rows(
        gates: &[f32],
        g_stride: usize,
        c: &mut [f32],
        y: &mut [f32],
        y_stride: usize,
        rows: usize,
        hd: usize,
    ) {
        for r in 0..rows {
            let g = gates.as_ptr().add(r * g_stride);
            let cr = c.as_mut_ptr().add(r * hd);
            let yr = y.as_mut_ptr().add(r * y_stride);
            for j in (0..hd).step_by(8) {
                let i = sigmoid8(_mm256_loadu_ps(g.add(j)));
                let f = sigmoid8(_mm256_loadu_ps(g.add(hd + j)));
                let gv = tanh8(_mm256_loadu_ps(g.add(2 * hd + j)));
                let o = sigmoid8(_mm256_loadu_ps(g.add(3 * hd + j)));
                let cn = _mm256_fmadd_ps(f, _mm256_loadu_ps(cr.add(j)), _mm256_mul_ps(i, gv));
                _mm256_storeu_ps(cr.add(j), cn);
                _mm256_storeu_ps(yr.add(j), _mm256_mul_ps(o, tanh8(cn)));
            }
        }
    }
}

/// LSTM cell updates of `rows` sequences at one time step.
///
/// Row `r`'s gates are `gates[r*g_stride .. r*g_stride + 4H]`, its cell state
/// `c[r*H .. (r+1)*H]` (updated in place, `H = c.len() / rows`), and its new hidden state is
/// written to `y[r*y_stride .. r*y_stride + H]`. Uses AVX2 + FMA intrinsics when the CPU has
/// them and `H` is a multiple of 8, the portable loop otherwise. Panics if a slice is too
/// short (internal use).
pub fn cell_rows(
    gates: &[f32],
    g_stride: usize,
    c: &mut [f32],
    y: &mut [f32],
    y_stride: usize,
    rows: usize,
) {
    let hd = c.len().checked_div(rows).unwrap_or(0);
    if rows == 0 || hd == 0 {
        return;
    }
    assert!(
        gates.len() >= (rows - 1) * g_stride + 4 * hd && y.len() >= (rows - 1) * y_stride + hd,
        "cell_rows: slices too short"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if hd.is_multiple_of(8)
            && std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU supports AVX2 and FMA (checked above); the assert bounds every
            // row the strides reach, and hd is a multiple of 8.
            return unsafe { avx2::cell_rows(gates, g_stride, c, y, y_stride, rows, hd) };
        }
    }
    cell_rows_body(gates, g_stride, c, y, y_stride, rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_sigmoid_tanh_match_std() {
        let mut worst = (0f32, 0f32, 0f32);
        let mut x = -30.0f32;
        while x < 30.0 {
            let e = exp(x.min(80.0));
            let re =
                ((e as f64 - (x.min(80.0) as f64).exp()) / (x.min(80.0) as f64).exp()).abs() as f32;
            worst.0 = worst.0.max(re);
            worst.1 = worst
                .1
                .max((sigmoid(x) as f64 - 1.0 / (1.0 + (-x as f64).exp())).abs() as f32);
            worst.2 = worst
                .2
                .max((tanh(x) as f64 - (x as f64).tanh()).abs() as f32);
            x += 0.001;
        }
        assert!(worst.0 < 3e-7, "exp rel err {}", worst.0);
        assert!(worst.1 < 2e-7, "sigmoid abs err {}", worst.1);
        assert!(worst.2 < 3e-7, "tanh abs err {}", worst.2);
        assert!(exp(-1000.0).is_finite());
        assert!(exp(1000.0).is_finite());
        assert!((sigmoid(-1000.0)).abs() < 1e-30);
        assert!((tanh(1000.0) - 1.0).abs() < 1e-7);
    }

    #[test]
    fn cell_rows_match_the_portable_loop() {
        // 3 rows of hidden size 16, strided like the fused network's buffers, with gate
        // values from -100 to 100 (saturation included).
        let (rows, hd, gs, ys) = (3usize, 16usize, 70usize, 20usize);
        let mut seed = 12345u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        let gates: Vec<f32> = (0..(rows - 1) * gs + 4 * hd)
            .map(|k| {
                let u = next() * 2.0 - 1.0;
                if k % 7 == 0 {
                    100.0 * u
                } else {
                    6.0 * u
                }
            })
            .collect();
        let c0: Vec<f32> = (0..rows * hd).map(|_| next() * 4.0 - 2.0).collect();
        let (mut c_fast, mut c_ref) = (c0.clone(), c0.clone());
        let mut y_fast = vec![0f32; (rows - 1) * ys + hd];
        let mut y_ref = y_fast.clone();
        cell_rows(&gates, gs, &mut c_fast, &mut y_fast, ys, rows);
        cell_rows_body(&gates, gs, &mut c_ref, &mut y_ref, ys, rows);
        for (a, b) in c_fast.iter().zip(&c_ref).chain(y_fast.iter().zip(&y_ref)) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        // Against f64 arithmetic as well.
        let sig = |v: f64| 1.0 / (1.0 + (-v).exp());
        for r in 0..rows {
            for j in 0..hd {
                let g = |q: usize| gates[r * gs + q * hd + j] as f64;
                let cn = sig(g(1)) * c0[r * hd + j] as f64 + sig(g(0)) * g(2).tanh();
                let h = sig(g(3)) * cn.tanh();
                assert!((c_fast[r * hd + j] as f64 - cn).abs() < 1e-6);
                assert!((y_fast[r * ys + j] as f64 - h).abs() < 1e-6);
            }
        }
    }
}
