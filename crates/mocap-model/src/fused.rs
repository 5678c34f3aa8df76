//! The fused CPU network: the whole forward pass over raw f32 buffers with the `gemm` crate.
//!
//! Per block of sequences and per layer: one input-projection product over all time steps
//! (`[B·T, in] @ W_ih^T`, biases pre-added), then per time step one recurrent product over
//! the whole block (`h_{t-1} @ W_hh^T`, accumulated into that step's gate rows) and the
//! vectorised cell update ([`crate::activations::cell_rows`]). The head (fc1 with BatchNorm
//! folded in, ReLU, fc2, softmax) follows on the last true frame of each sequence. Scratch
//! buffers are allocated once per worker, never per step or per window. Blocks run in
//! parallel on the caller's rayon pool (one block per task), each product single-threaded.

use rayon::prelude::*;

use crate::activations::cell_rows;
use crate::error::{ModelError, Result};
use crate::weights::HostWeights;

/// What [`FusedNet::forward`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// Raw scores before softmax.
    Logits,
    /// Softmax probabilities (each row sums to 1).
    Probs,
}

/// The fused network over host weights.
#[derive(Debug, Clone)]
pub struct FusedNet {
    w: HostWeights,
    block: usize,
}

/// Per-worker scratch space.
struct Scratch {
    gates: Vec<f32>,
    ya: Vec<f32>,
    yb: Vec<f32>,
    c: Vec<f32>,
    last: Vec<f32>,
    z: Vec<f32>,
}

/// `dst[m x n] (row stride dst_rs) (+)= lhs[m x k] (row stride lhs_rs) @ rhs[k x n] (contiguous)`.
#[allow(clippy::too_many_arguments)]
fn matmul(
    dst: &mut [f32],
    dst_rs: usize,
    accumulate: bool,
    lhs: &[f32],
    lhs_rs: usize,
    rhs: &[f32],
    m: usize,
    n: usize,
    k: usize,
) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(dst.len() >= (m - 1) * dst_rs + n, "matmul: dst too short");
    assert!(
        k == 0 || lhs.len() >= (m - 1) * lhs_rs + k,
        "matmul: lhs too short"
    );
    assert!(rhs.len() >= k * n, "matmul: rhs too short");
    // SAFETY: the asserts above bound every element gemm reads or writes; the three slices
    // are distinct borrows, so they do not alias.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            dst_rs as isize,
            accumulate,
            lhs.as_ptr(),
            1,
            lhs_rs as isize,
            rhs.as_ptr(),
            1,
            n as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

impl FusedNet {
    /// Default number of sequences per block (chosen by the `lstm` bench: large enough for
    /// efficient products, small enough for the block's gate buffer to stay in cache).
    pub const DEFAULT_BLOCK: usize = 64;

    /// A fused network over `w`.
    pub fn new(w: HostWeights) -> FusedNet {
        FusedNet {
            w,
            block: Self::DEFAULT_BLOCK,
        }
    }

    /// Sets the number of sequences per block (at least 1).
    pub fn with_block(mut self, block: usize) -> FusedNet {
        self.block = block.max(1);
        self
    }

    /// The weights.
    pub fn weights(&self) -> &HostWeights {
        &self.w
    }

    fn scratch(&self, t: usize) -> Scratch {
        let a = &self.w.arch;
        let b = self.block;
        Scratch {
            gates: vec![0.0; b * t * 4 * a.hidden],
            ya: vec![0.0; b * t * a.hidden],
            yb: vec![0.0; b * t * a.hidden],
            c: vec![0.0; b * a.hidden],
            last: vec![0.0; b * a.hidden],
            z: vec![0.0; b * a.fc],
        }
    }

    /// Runs the network on `lengths.len()` sequences.
    ///
    /// `x` is `[B, t, F]` row-major (batch first), zero-padded after each sequence's
    /// length; `lengths[i]` in `1..=t` is sequence `i`'s true length, and the output is
    /// taken at its last true frame (values after it never influence the result, like
    /// torch's packed sequences). `out` (`[B, C]`) receives logits or probabilities.
    /// Runs on the current rayon pool (use `pool.install` to choose the threads).
    pub fn forward(
        &self,
        x: &[f32],
        lengths: &[usize],
        t: usize,
        out: &mut [f32],
        what: Output,
    ) -> Result<()> {
        let a = self.w.arch;
        let b = lengths.len();
        if x.len() != b * t * a.input_size {
            return Err(ModelError::Input(format!(
                "x has {} values, expected {} x {} x {}",
                x.len(),
                b,
                t,
                a.input_size
            )));
        }
        if out.len() != b * a.classes {
            return Err(ModelError::Input(format!(
                "out has {} values, expected {} x {}",
                out.len(),
                b,
                a.classes
            )));
        }
        if let Some(bad) = lengths.iter().find(|&&l| l == 0 || l > t) {
            return Err(ModelError::Input(format!(
                "sequence length {bad} not in 1..={t}"
            )));
        }
        let bs = self.block;
        x.par_chunks(bs * t * a.input_size)
            .zip(out.par_chunks_mut(bs * a.classes))
            .zip(lengths.par_chunks(bs))
            .for_each_init(
                || self.scratch(t),
                |s, ((xc, oc), lc)| self.block_forward(s, xc, lc, t, oc, what),
            );
        Ok(())
    }

    fn block_forward(
        &self,
        s: &mut Scratch,
        x: &[f32],
        lengths: &[usize],
        t: usize,
        out: &mut [f32],
        what: Output,
    ) {
        let a = &self.w.arch;
        let (h, g4) = (a.hidden, 4 * a.hidden);
        let rows = lengths.len();
        let tmax = lengths.iter().copied().max().unwrap_or(0);
        let Scratch {
            gates,
            ya,
            yb,
            c,
            last,
            z,
        } = s;
        for l in 0..a.layers {
            let inp_w = if l == 0 { a.input_size } else { h };
            let (inp, y): (&[f32], &mut [f32]) = if l == 0 {
                (x, &mut ya[..])
            } else if l % 2 == 1 {
                (&ya[..], &mut yb[..])
            } else {
                (&yb[..], &mut ya[..])
            };
            // Input projection over all time steps, biases first.
            let bias = &self.w.bias[l];
            for row in gates[..rows * t * g4].chunks_exact_mut(g4) {
                row.copy_from_slice(bias);
            }
            matmul(
                gates,
                g4,
                true,
                inp,
                inp_w,
                &self.w.w_ih_t[l],
                rows * t,
                g4,
                inp_w,
            );
            c[..rows * h].fill(0.0);
            for step in 0..tmax {
                if step > 0 {
                    matmul(
                        &mut gates[step * g4..],
                        t * g4,
                        true,
                        &y[(step - 1) * h..],
                        t * h,
                        &self.w.w_hh_t[l],
                        rows,
                        g4,
                        h,
                    );
                }
                cell_rows(
                    &gates[step * g4..],
                    t * g4,
                    &mut c[..rows * h],
                    &mut y[step * h..],
                    t * h,
                    rows,
                );
            }
            if l + 1 == a.layers {
                for (r, &len) in lengths.iter().enumerate() {
                    let src = (r * t + len - 1) * h;
                    last[r * h..(r + 1) * h].copy_from_slice(&y[src..src + h]);
                }
            }
        }
        // Head.
        let (fc, cl) = (a.fc, a.classes);
        for row in z[..rows * fc].chunks_exact_mut(fc) {
            row.copy_from_slice(&self.w.fc1_b);
        }
        matmul(z, fc, true, last, h, &self.w.fc1_t, rows, fc, h);
        for v in z[..rows * fc].iter_mut() {
            *v = v.max(0.0);
        }
        for row in out[..rows * cl].chunks_exact_mut(cl) {
            row.copy_from_slice(&self.w.fc2_b);
        }
        matmul(out, cl, true, z, fc, &self.w.fc2_t, rows, cl, fc);
        if what == Output::Probs {
            for row in out[..rows * cl].chunks_exact_mut(cl) {
                softmax_in_place(row);
            }
        }
    }
}

/// Numerically stable softmax of one row, in place.
pub fn softmax_in_place(row: &mut [f32]) {
    let m = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0f64;
    for v in row.iter_mut() {
        let e = ((*v - m) as f64).exp();
        *v = e as f32;
        sum += e;
    }
    let inv = (1.0 / sum) as f32;
    for v in row.iter_mut() {
        *v *= inv;
    }
}
