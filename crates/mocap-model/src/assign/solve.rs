//! Step 3: the per-segment rectangular assignment between visible pieces and labels.
//!
//! Rows are the segment's pieces, columns the marker labels plus one "unlabelled" column
//! per piece (usable only by that piece), so rows <= columns always holds. Weights are
//! `round(scale * ln p)` (i64, `p` clipped), a banned (piece, label) pair or another piece's
//! "unlabelled" column gets [`FORBIDDEN`]; the assignment maximises the summed weight.
//! [`solve`] reaches that maximum on the independent groups of rows the matrix falls into
//! (its docs say why that is exact), which is much smaller than the whole.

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

/// Reusable buffers of [`solve`]: solving every segment of a trial allocates once.
#[derive(Debug, Default)]
pub struct Scratch {
    /// Per row, the weight of staying unlabelled.
    unlabelled: Vec<i64>,
    /// Per row, its candidates (`start[r]..start[r + 1]` of `cands`).
    start: Vec<usize>,
    /// (label, weight) of the labels a row may take in an optimum, row by row.
    cands: Vec<(usize, i64)>,
    /// Union-find parent of each label: labels some row may take together are one set.
    parent: Vec<usize>,
    /// Per row, its component's root label (`usize::MAX`: no candidate).
    root: Vec<usize>,
    /// Per label, whether its component has been solved.
    solved: Vec<bool>,
    /// Per row, the column it takes: a label, or `n_labels` for unlabelled.
    col: Vec<usize>,
    /// One component's rows, labels and weights.
    rows: Vec<usize>,
    labels: Vec<usize>,
    weights: Vec<i64>,
}

/// Solves one segment. `probs` is rows x `classes` (class `n_labels` is the model's
/// "unlabelled" class when `unl_class`); `banned(row, label)` forbids a pairing.
/// Writes one [`Choice`] per row into `out`.
///
/// The assignment is the maximum of the full matrix (module docs), found on a smaller
/// problem. A row's own "unlabelled" column is always free, so an optimum never gives a
/// row a label of lower weight than staying unlabelled; with probabilities summing to
/// at most 1, a row has at most `1 / min_prob` such labels (10 by default). Rows that
/// share none of those labels are independent, so each group of rows linked through
/// shared labels is solved on its own: one row takes its best, several go to
/// `kuhn_munkres` on their labels only. The optimum's total is the full matrix's; where
/// two assignments tie, either may be returned.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    probs: &[f32],
    rows: usize,
    classes: usize,
    n_labels: usize,
    unl_class: bool,
    banned: impl Fn(usize, usize) -> bool,
    s: &AssignSettings,
    scratch: &mut Scratch,
    out: &mut Vec<Choice>,
) {
    out.clear();
    if rows == 0 {
        return;
    }
    let lo = s.clip;
    let hi = 1.0 - s.clip;
    let w = |p: f64| (s.weight_scale * p.clamp(lo, hi).ln()).round() as i64;
    // A label whose clipped probability is below `p_unl * exp(-1 / scale)` weighs at
    // least 1 less than staying unlabelled after rounding: it is never taken.
    let ratio = (-1.0 / s.weight_scale).exp();
    let p_unlabelled = |row: &[f32]| {
        let p = if unl_class && classes > n_labels {
            row[n_labels] as f64
        } else {
            0.0
        };
        p.max(s.min_prob)
    };
    let sc = scratch;
    sc.unlabelled.clear();
    sc.start.clear();
    sc.cands.clear();
    sc.parent.clear();
    sc.parent.extend(0..n_labels);
    for r in 0..rows {
        let row = &probs[r * classes..(r + 1) * classes];
        let pu = p_unlabelled(row);
        let wu = w(pu);
        let floor = pu.clamp(lo, hi) * ratio;
        sc.unlabelled.push(wu);
        sc.start.push(sc.cands.len());
        for (l, &p) in row.iter().take(n_labels).enumerate() {
            let p = p as f64;
            if p.clamp(lo, hi) < floor || banned(r, l) {
                continue;
            }
            let wl = w(p);
            if wl >= wu {
                sc.cands.push((l, wl));
            }
        }
        // Link this row's labels into one set.
        let first = sc.start[r];
        if let Some(&(l0, _)) = sc.cands.get(first) {
            let a = find(&mut sc.parent, l0);
            for k in first + 1..sc.cands.len() {
                let b = find(&mut sc.parent, sc.cands[k].0);
                if a != b {
                    sc.parent[b] = a;
                }
            }
        }
    }
    sc.start.push(sc.cands.len());
    sc.root.clear();
    for r in 0..rows {
        let (first, end) = (sc.start[r], sc.start[r + 1]);
        let root = if first < end {
            find(&mut sc.parent, sc.cands[first].0)
        } else {
            usize::MAX
        };
        sc.root.push(root);
    }
    sc.col.clear();
    sc.col.resize(rows, n_labels);
    sc.solved.clear();
    sc.solved.resize(n_labels, false);
    for r in 0..rows {
        let root = sc.root[r];
        // No candidate (unlabelled), or the group was solved at its first row.
        if root != usize::MAX && !std::mem::replace(&mut sc.solved[root], true) {
            sc.solve_group(r, n_labels);
        }
    }
    for (r, &c) in sc.col.iter().enumerate() {
        let row = &probs[r * classes..(r + 1) * classes];
        out.push(if c < n_labels {
            Choice {
                label: Some(c),
                confidence: row[c],
            }
        } else {
            Choice {
                label: None,
                confidence: p_unlabelled(row) as f32,
            }
        });
    }
}

impl Scratch {
    /// Solves the group of rows linked to row `first` (its first row) through shared
    /// candidate labels, writing each row's column into `col`.
    fn solve_group(&mut self, first: usize, n_labels: usize) {
        let root = self.root[first];
        self.rows.clear();
        self.rows
            .extend((first..self.root.len()).filter(|&q| self.root[q] == root));
        let cands = |q: usize| &self.cands[self.start[q]..self.start[q + 1]];
        if let [r] = self.rows[..] {
            // One row: its best label if that beats staying unlabelled.
            let (mut best, mut top) = (n_labels, self.unlabelled[r]);
            for &(l, wl) in cands(r) {
                if wl > top || (wl == top && best == n_labels) {
                    (best, top) = (l, wl);
                }
            }
            self.col[r] = best;
            return;
        }
        self.labels.clear();
        for &q in &self.rows {
            self.labels.extend(cands(q).iter().map(|c| c.0));
        }
        self.labels.sort_unstable();
        self.labels.dedup();
        let (n, k) = (self.rows.len(), self.labels.len());
        let cols = k + n;
        self.weights.clear();
        self.weights.resize(n * cols, FORBIDDEN);
        for (i, &q) in self.rows.iter().enumerate() {
            for &(l, wl) in cands(q) {
                if let Ok(j) = self.labels.binary_search(&l) {
                    self.weights[i * cols + j] = wl;
                }
            }
            self.weights[i * cols + k + i] = self.unlabelled[q];
        }
        let assigned = match distinct_row_maxima(&self.weights, n, cols) {
            Some(best) => best,
            None => {
                let m = match Matrix::from_vec(n, cols, self.weights.clone()) {
                    Ok(m) => m,
                    Err(_) => unreachable!("rows * cols weights were written"),
                };
                kuhn_munkres(&m).1
            }
        };
        for (i, &q) in self.rows.iter().enumerate() {
            self.col[q] = if assigned[i] < k {
                self.labels[assigned[i]]
            } else {
                n_labels
            };
        }
    }
}

/// The root of `x`'s set, halving the path on the way.
fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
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

    /// The full matrix of the module docs: every label column, one "unlabelled" column
    /// per row.
    fn full_matrix(
        probs: &[f32],
        rows: usize,
        classes: usize,
        n_labels: usize,
        banned: &dyn Fn(usize, usize) -> bool,
        s: &AssignSettings,
    ) -> Vec<i64> {
        let w = |p: f64| (s.weight_scale * p.clamp(s.clip, 1.0 - s.clip).ln()).round() as i64;
        let cols = n_labels + rows;
        let mut out = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            let row = &probs[r * classes..(r + 1) * classes];
            for (l, &p) in row.iter().take(n_labels).enumerate() {
                out.push(if banned(r, l) { FORBIDDEN } else { w(p as f64) });
            }
            let wu = w((row[n_labels] as f64).max(s.min_prob));
            out.extend((0..rows).map(|k| if k == r { wu } else { FORBIDDEN }));
        }
        out
    }

    #[test]
    fn solving_by_groups_of_rows_reaches_the_full_matrix_optimum() {
        let s = AssignSettings::default();
        let mut x: u64 = 777;
        let mut next = move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) as u32
        };
        let (mut scratch, mut out) = (Scratch::default(), Vec::new());
        let mut contested = 0;
        for _ in 0..400 {
            let rows = 1 + (next() % 12) as usize;
            let n_labels = 2 + (next() % 14) as usize;
            let classes = n_labels + 1;
            // Rows of a few likely labels (as the network's means are), normalised.
            let mut probs = vec![0f32; rows * classes];
            for row in probs.chunks_exact_mut(classes) {
                for p in row.iter_mut() {
                    *p = (next() % 1000) as f32 / 1e5;
                }
                for _ in 0..1 + next() % 3 {
                    row[(next() as usize) % classes] += (next() % 1000) as f32 / 1000.0;
                }
                let sum: f32 = row.iter().sum();
                row.iter_mut().for_each(|p| *p /= sum);
            }
            let salt = next();
            let banned =
                move |r: usize, l: usize| (r * 31 + l * 7 + salt as usize).is_multiple_of(9);
            solve(
                &probs,
                rows,
                classes,
                n_labels,
                true,
                banned,
                &s,
                &mut scratch,
                &mut out,
            );
            let full = full_matrix(&probs, rows, classes, n_labels, &banned, &s);
            let cols = n_labels + rows;
            let optimum = kuhn_munkres(&Matrix::from_vec(rows, cols, full.clone()).unwrap()).0;
            let mut used = vec![false; n_labels];
            let mut total = 0;
            for (r, c) in out.iter().enumerate() {
                total += match c.label {
                    Some(l) => {
                        assert!(!banned(r, l), "a banned pairing was chosen");
                        assert!(!std::mem::replace(&mut used[l], true), "label {l} twice");
                        full[r * cols + l]
                    }
                    None => full[r * cols + n_labels + r],
                };
            }
            assert_eq!(total, optimum, "rows {rows}, labels {n_labels}: {probs:?}");
            if distinct_row_maxima(&full, rows, cols).is_none() {
                contested += 1;
            }
        }
        // The check covers segments the one-pass shortcut cannot answer.
        assert!(contested > 100, "{contested}");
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
