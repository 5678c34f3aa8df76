//! Step 3: the per-segment rectangular assignment between visible pieces and labels.
//!
//! Rows are the segment's pieces, columns the marker labels plus one "unlabelled" column
//! per piece (usable only by that piece), so rows <= columns always holds. Weights are
//! `round(scale * ln p)` (i64, `p` clipped), a banned (piece, label) pair or another piece's
//! "unlabelled" column gets [`FORBIDDEN`]; `kuhn_munkres` maximises the summed weight.

use pathfinding::prelude::{kuhn_munkres, Matrix};

use super::AssignSettings;

/// Weight of an impossible pairing: far below any feasible total (a feasible assignment,
/// all pieces unlabelled, always exists, and |ln clip| * scale * rows stays < 2^40 for the
/// allowed settings and up to ~5,000 pieces per segment).
pub const FORBIDDEN: i64 = -(1 << 50);

/// The choice for one piece in one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// The label (marker class index), or `None` for unlabelled.
    pub label: Option<usize>,
    /// The averaged probability of that choice (for unlabelled: `max(min_prob, p_unl)`).
    pub confidence: f32,
}

/// Solves one segment. `probs` is rows x `classes` (class `n_labels` is the model's
/// "unlabelled" class when `unl_class`); `banned(row, label)` forbids a pairing.
/// Writes one [`Choice`] per row into `out`.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    probs: &[f32],
    rows: usize,
    classes: usize,
    n_labels: usize,
    unl_class: bool,
    banned: impl Fn(usize, usize) -> bool,
    s: &AssignSettings,
    out: &mut Vec<Choice>,
) {
    out.clear();
    if rows == 0 {
        return;
    }
    let cols = n_labels + rows;
    let lo = s.clip;
    let hi = 1.0 - s.clip;
    let w = |p: f64| (s.weight_scale * p.clamp(lo, hi).ln()).round() as i64;
    let mut weights = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        let row = &probs[r * classes..(r + 1) * classes];
        for (l, &p) in row.iter().take(n_labels).enumerate() {
            weights.push(if banned(r, l) { FORBIDDEN } else { w(p as f64) });
        }
        let p_unl = if unl_class && classes > n_labels {
            row[n_labels] as f64
        } else {
            0.0
        };
        let wu = w(p_unl.max(s.min_prob));
        for k in 0..rows {
            weights.push(if k == r { wu } else { FORBIDDEN });
        }
    }
    let m = match Matrix::from_vec(rows, cols, weights) {
        Ok(m) => m,
        Err(_) => unreachable!("rows * cols weights were pushed"),
    };
    let (_, assigned) = kuhn_munkres(&m);
    for (r, &col) in assigned.iter().enumerate() {
        let row = &probs[r * classes..(r + 1) * classes];
        out.push(if col < n_labels {
            Choice {
                label: Some(col),
                confidence: row[col],
            }
        } else {
            let p_unl = if unl_class && classes > n_labels {
                row[n_labels] as f64
            } else {
                0.0
            };
            Choice {
                label: None,
                confidence: p_unl.max(s.min_prob) as f32,
            }
        });
    }
}
