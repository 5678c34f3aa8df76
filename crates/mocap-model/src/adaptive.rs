//! Adaptive inference: which of a trial's labelling windows the network has to see.
//!
//! A trajectory piece needs only as many windows as it takes to be sure of its label. The
//! [`crate::Labeler`] first runs the network on a sparse subset, [`sparse_windows`]: each
//! piece's first and last window and windows spread at most
//! [`AdaptiveSettings::spacing_s`] seconds apart between them (a piece shorter than
//! [`AdaptiveSettings::min_duration_s`] gets all its windows). A piece whose sparse windows
//! agree ([`sure_classes`]) waits; every other piece gets all its windows, and the
//! assignment runs on the union. A waiting piece is then **settled**
//! ([`settled_pieces`]) when the label it was given is the class its windows agreed on
//! (or "unlabelled" when it has none and the model has that class) with a probability of at least [`AdaptiveSettings::sure`], the runner-up
//! is at least [`AdaptiveSettings::margin`] below, and no later check touched it (it lost
//! a label to a duplicate, is a ghost, was linked across a gap or changed by the rigid
//! check); the others get the rest of their windows and the assignment runs again.
//! Settled pieces keep the evidence of their sparse windows: the assignment reads
//! a frame no window covers from its piece's mean.

use crate::assign::{Assignment, WindowRef};
pub use crate::settings::AdaptiveSettings;

/// The sparse subset of `wins` (grouped by piece, in frame order within a piece, as the
/// [`crate::Labeler`] makes them from [`mocap_features::labelling_windows`]), ascending: per piece its first and
/// last window, and between them windows whose starts are at most `spacing_frames` apart
/// (at least 1), chosen from the piece's windows evenly; every window of a piece whose
/// windows' starts span fewer than `min_frames`.
pub fn sparse_windows(wins: &[WindowRef], spacing_frames: usize, min_frames: usize) -> Vec<usize> {
    let spacing = spacing_frames.max(1);
    let mut out = Vec::new();
    let mut a = 0;
    while a < wins.len() {
        let piece = wins[a].piece;
        let mut b = a + 1;
        while b < wins.len() && wins[b].piece == piece {
            b += 1;
        }
        // Windows a..b of one piece (possibly several runs of it).
        let n = b - a;
        let span = wins[b - 1].first - wins[a].first;
        let k = (span.div_ceil(spacing) + 1).min(n);
        if k >= n || span < min_frames {
            out.extend(a..b);
        } else if k <= 1 {
            out.push(a);
        } else {
            // k indices spread evenly over 0..n, first and last included.
            let mut last = usize::MAX;
            for j in 0..k {
                let i = a + (j * (n - 1) + (k - 1) / 2) / (k - 1);
                if i != last {
                    out.push(i);
                    last = i;
                }
            }
        }
        a = b;
    }
    out
}

/// Per piece, the class all of its windows `which` (indices into `wins`, whose
/// probabilities are rows of `probs`, `classes` wide) agree on, when they do: the most
/// likely class of each, with a probability of at least [`AdaptiveSettings::sure`] and the
/// runner-up at least [`AdaptiveSettings::margin`] below. `None` for a piece with no such
/// agreement or no window in `which`. `n_pieces` is the number of pieces.
pub fn sure_classes(
    wins: &[WindowRef],
    which: &[usize],
    probs: &[f32],
    classes: usize,
    n_pieces: usize,
    s: &AdaptiveSettings,
) -> Vec<Option<usize>> {
    // usize::MAX: no window yet; usize::MAX - 1: windows disagree or are unsure.
    const NONE: usize = usize::MAX;
    const MIXED: usize = usize::MAX - 1;
    let mut class = vec![NONE; n_pieces];
    for &i in which {
        let p = wins[i].piece;
        if p >= n_pieces || class[p] == MIXED {
            continue;
        }
        let row = &probs[i * classes..(i + 1) * classes];
        let (mut best, mut second) = (f32::MIN, f32::MIN);
        let mut arg = MIXED;
        for (c, &v) in row.iter().enumerate() {
            if v > best {
                second = best;
                best = v;
                arg = c;
            } else if v > second {
                second = v;
            }
        }
        let sure = best >= s.sure && best - second.max(0.0) >= s.margin;
        class[p] = match class[p] {
            _ if !sure => MIXED,
            NONE => arg,
            c if c == arg => c,
            _ => MIXED,
        };
    }
    class
        .into_iter()
        .map(|c| (c < MIXED).then_some(c))
        .collect()
}

/// Per piece, whether it is settled: its windows agreed on a class ([`sure_classes`])
/// and the assignment `a` gave it that label (or none, when the class is the model's
/// `unlabelled_class`), and no later check of the assignment touched it (it lost a label
/// to a duplicate, is one of a ghost pair, was linked across a gap or changed by the rigid
/// check).
pub fn settled_pieces(
    sure: &[Option<usize>],
    a: &Assignment,
    unlabelled_class: Option<usize>,
) -> Vec<bool> {
    let mut settled: Vec<bool> = sure
        .iter()
        .zip(&a.label)
        .map(|(&c, &l)| match (c, l) {
            (Some(c), Some(l)) => c == l,
            (Some(c), None) => Some(c) == unlabelled_class,
            (None, _) => false,
        })
        .collect();
    let touched = a
        .demoted
        .iter()
        .chain(&a.linked)
        .chain(&a.rigid.changed)
        .chain(&a.rigid.rejected)
        .chain(a.ghosts.iter().flat_map(|g| [&g.0, &g.1]));
    for &p in touched {
        if let Some(x) = settled.get_mut(p) {
            *x = false;
        }
    }
    settled
}

/// The windows of `wins` not in `done` (ascending) whose piece is not settled, ascending.
pub fn unsettled_windows(wins: &[WindowRef], done: &[usize], settled: &[bool]) -> Vec<usize> {
    let mut k = 0;
    (0..wins.len())
        .filter(|&i| {
            while k < done.len() && done[k] < i {
                k += 1;
            }
            let computed = k < done.len() && done[k] == i;
            !computed && !settled.get(wins[i].piece).copied().unwrap_or(false)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assign::{Assignment, FrameAssignment};

    fn wins(pieces: &[(usize, usize)]) -> Vec<WindowRef> {
        // (piece, number of windows), windows every 10 frames.
        pieces
            .iter()
            .flat_map(|&(p, n)| {
                (0..n).map(move |k| WindowRef {
                    piece: p,
                    first: 10 * k,
                    last: 10 * k + 9,
                })
            })
            .collect()
    }

    #[test]
    fn sparse_windows_keep_each_pieces_ends_and_spacing() {
        // Piece 0: 21 windows over starts 0..=200; spacing 50 -> 5 windows at 0, 50, ...,
        // 200. Piece 1: 3 windows (starts 0..=20) fit in one spacing: first and last.
        // Piece 2: one window.
        let w = wins(&[(0, 21), (1, 3), (2, 1)]);
        let s = sparse_windows(&w, 50, 0);
        let starts: Vec<(usize, usize)> = s.iter().map(|&i| (w[i].piece, w[i].first)).collect();
        assert_eq!(
            starts,
            vec![
                (0, 0),
                (0, 50),
                (0, 100),
                (0, 150),
                (0, 200),
                (1, 0),
                (1, 20),
                (2, 0)
            ]
        );
        // Spacing at or below the step keeps every window.
        assert_eq!(sparse_windows(&w, 10, 0).len(), w.len());
        assert_eq!(sparse_windows(&w, 0, 0).len(), w.len());
        // A piece shorter than min_frames keeps all its windows: piece 0 spans 200
        // frames, piece 1 20.
        assert_eq!(sparse_windows(&w, 50, 201).len(), w.len());
        assert_eq!(sparse_windows(&w, 50, 200).len(), 5 + 3 + 1);
        // Ascending, no repeats.
        assert!(s.windows(2).all(|x| x[0] < x[1]));
    }

    fn assignment(label: Vec<Option<usize>>) -> Assignment {
        let n = label.len();
        Assignment {
            label,
            confidence: vec![1.0; n],
            frames: FrameAssignment::default(),
            ..Assignment::default()
        }
    }

    #[test]
    fn a_piece_is_settled_only_when_every_sparse_window_is_sure_of_its_label() {
        // Three classes (2 labels + unlabelled); pieces 0-3 with two windows each.
        let w = wins(&[(0, 2), (1, 2), (2, 2), (3, 2)]);
        let which: Vec<usize> = (0..8).collect();
        #[rustfmt::skip]
        let probs = vec![
            0.95, 0.03, 0.02,  0.97, 0.02, 0.01, // piece 0: sure of label 0
            0.05, 0.90, 0.05,  0.60, 0.35, 0.05, // piece 1: its windows disagree
            0.01, 0.01, 0.98,  0.02, 0.02, 0.96, // piece 2: sure it is unlabelled
            0.02, 0.96, 0.02,  0.02, 0.55, 0.43, // piece 3: one window unsure (margin)
        ];
        let s = AdaptiveSettings::default();
        let sure = sure_classes(&w, &which, &probs, 3, 5, &s);
        // Piece 4 has no window.
        assert_eq!(sure, vec![Some(0), None, Some(2), None, None]);
        // Only the first window of each: piece 1 and 3 are sure too.
        let sure1 = sure_classes(&w, &[0, 2, 4, 6], &probs, 3, 4, &s);
        assert_eq!(sure1, vec![Some(0), Some(1), Some(2), Some(1)]);
        // Settled: the label given is the agreed class, and nothing touched the piece.
        let mut a = assignment(vec![Some(0), Some(1), None, Some(1)]);
        assert_eq!(
            settled_pieces(&sure1, &a, Some(2)),
            vec![true, true, true, true]
        );
        // Without an unlabelled class, an unlabelled piece is never settled; a piece
        // given another label is not.
        assert!(!settled_pieces(&sure1, &a, None)[2]);
        a.label[1] = Some(0);
        assert!(!settled_pieces(&sure1, &a, Some(2))[1]);
        // A piece that lost a label to a duplicate (or was linked, changed by the rigid
        // check, or is a ghost) is not settled.
        a.demoted = vec![3];
        a.ghosts = vec![(0, 2)];
        assert_eq!(
            settled_pieces(&sure1, &a, Some(2)),
            vec![false, false, false, false]
        );
        // The windows still to run: those of unsettled pieces not yet computed.
        let done = vec![0, 2, 4, 6];
        let rest = unsettled_windows(&w, &done, &[true, false, true, false]);
        assert_eq!(rest, vec![3, 7]);
    }
}
