//! Branch-free `exp`, `sigmoid` and `tanh` for f32 that the compiler vectorises, and the
//! LSTM cell update built on them, compiled for AVX-512 / AVX2+FMA with run-time dispatch.
//!
//! `exp` is the Cephes `expf` polynomial (about 1 ulp on the clamped range
//! [-87.3, 88.3]); `sigmoid(x) = 1 / (1 + exp(-x))`, `tanh(x) = 1 - 2 / (1 + exp(2x))`, so
//! their absolute error is a few 1e-8, far below the 1e-5 parity budget.

/// exp(x) for f32 without branches; saturates outside [-87.3, 88.3].
#[inline(always)]
pub fn exp(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const C1: f32 = 0.693_359_4;
    const C2: f32 = -2.121_944_4e-4;
    let x = x.clamp(-87.3, 88.3);
    let fx = (x * LOG2E + 0.5).floor();
    let r = x - fx * C1 - fx * C2;
    let mut y = 1.987_569_1e-4_f32;
    y = y * r + 1.398_199_9e-3;
    y = y * r + 8.333_452e-3;
    y = y * r + 4.166_579_6e-2;
    y = y * r + 1.666_666_5e-1;
    y = y * r + 0.5;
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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
unsafe fn cell_rows_avx512(
    gates: &[f32],
    g_stride: usize,
    c: &mut [f32],
    y: &mut [f32],
    y_stride: usize,
    rows: usize,
) {
    cell_rows_body(gates, g_stride, c, y, y_stride, rows)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn cell_rows_avx2(
    gates: &[f32],
    g_stride: usize,
    c: &mut [f32],
    y: &mut [f32],
    y_stride: usize,
    rows: usize,
) {
    cell_rows_body(gates, g_stride, c, y, y_stride, rows)
}

/// LSTM cell updates of `rows` sequences at one time step.
///
/// Row `r`'s gates are `gates[r*g_stride .. r*g_stride + 4H]`, its cell state
/// `c[r*H .. (r+1)*H]` (updated in place, `H = c.len() / rows`), and its new hidden state is
/// written to `y[r*y_stride .. r*y_stride + H]`. Panics if a slice is too short (internal use).
pub fn cell_rows(
    gates: &[f32],
    g_stride: usize,
    c: &mut [f32],
    y: &mut [f32],
    y_stride: usize,
    rows: usize,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl") {
            // SAFETY: the CPU supports the enabled features (checked above).
            return unsafe { cell_rows_avx512(gates, g_stride, c, y, y_stride, rows) };
        }
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: as above.
            return unsafe { cell_rows_avx2(gates, g_stride, c, y, y_stride, rows) };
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
}
