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
    let assigned = match distinct_row_maxima(&weights, rows, cols) {
        Some(best) => best,
        None => {
            let m = match Matrix::from_vec(rows, cols, weights) {
                Ok(m) => m,
                Err(_) => unreachable!("rows * cols weights were pushed"),
            };
            kuhn_munkres(&m).1
        }
    };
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

/// Each row's column of largest weight, when every row has one largest weight and no two
/// rows share their column: that assignment is then the only one of the largest total
/// (every other gives some row less than its largest and none more), so it is what
/// `kuhn_munkres` returns, found in one pass. `None` otherwise.
fn distinct_row_maxima(weights: &[i64], rows: usize, cols: usize) -> Option<Vec<usize>> {
    let mut taken = vec![false; cols];
    let mut best = Vec::with_capacity(rows);
    for row in weights.chunks_exact(cols).take(rows) {
        let (mut arg, mut top, mut tied) = (0, i64::MIN, false);
        for (c, &w) in row.iter().enumerate() {
            if w > top {
                (arg, top, tied) = (c, w, false);
            } else if w == top {
                tied = true;
            }
        }
        if tied || top == FORBIDDEN || std::mem::replace(&mut taken[arg], true) {
            return None;
        }
        best.push(arg);
    }
    Some(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hungarian(weights: &[i64], rows: usize, cols: usize) -> Vec<usize> {
        kuhn_munkres(&Matrix::from_vec(rows, cols, weights.to_vec()).unwrap()).1
    }

    #[test]
    fn distinct_row_maxima_are_the_hungarian_optimum_and_conflicts_fall_back() {
        // Rows' maxima in distinct columns: the shortcut gives the assignment.
        let w = [9, 1, 0, 2, 8, 1, 0, 3, 7];
        assert_eq!(distinct_row_maxima(&w, 3, 3), Some(vec![0, 1, 2]));
        assert_eq!(hungarian(&w, 3, 3), vec![0, 1, 2]);
        // Two rows want column 0: no shortcut (the optimum gives one of them column 1).
        let w = [9, 1, 0, 8, 7, 0, 0, 3, 7];
        assert_eq!(distinct_row_maxima(&w, 3, 3), None);
        assert_eq!(hungarian(&w, 3, 3), vec![0, 1, 2]);
        // A tie within a row: no shortcut.
        let w = [5, 5, 0, 0, 1, 6];
        assert_eq!(distinct_row_maxima(&w, 2, 3), None);
        // Random matrices: wherever the shortcut answers, it is the Hungarian answer.
        let mut x: u64 = 12345;
        let mut answered = 0;
        for _ in 0..500 {
            let (rows, cols) = (4, 7);
            let w: Vec<i64> = (0..rows * cols)
                .map(|_| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((x >> 33) % 100) as i64
                })
                .collect();
            if let Some(best) = distinct_row_maxima(&w, rows, cols) {
                answered += 1;
                assert_eq!(best, hungarian(&w, rows, cols));
            }
        }
        assert!(answered > 50, "{answered}");
    }
}
