//! Adaptive inference: which of a trial's labelling windows the network has to see.
//!
//! A trajectory piece needs only as many windows as it takes to be sure of its label. The
//! [`crate::Labeler`] first runs the network on a sparse subset, [`sparse_windows`]: each
//! piece's first and last window and windows spread at most
//! [`AdaptiveSettings::spacing_s`] seconds apart between them (a piece shorter than
//! [`AdaptiveSettings::min_duration_s`] gets all its windows). A piece's windows agree
//! ([`sure_classes`]) when their mean is sure of one class and at most
//! [`AdaptiveSettings::dissent`] of them dissent from it ([`dissenting`]); a dissenting
//! sparse window first gets its neighbours ([`dissent_neighbourhoods`]) and the piece is
//! judged again. A piece whose windows agree waits; every other piece gets all its
//! windows, and the assignment runs on the union. A waiting piece is then **settled**
//! ([`settled_pieces`]) when the label it was given is the class its windows agreed on
//! (or "unlabelled" when it has none and the model has that class) and no later check
//! touched it (it lost a label to a duplicate, is a ghost, was linked across a gap or
//! changed by the rigid check); the others get the rest of their windows and the
//! assignment runs again.
//! Settled pieces keep the evidence of their sparse windows: the assignment reads
//! a frame no window covers from its piece's mean.

use crate::assign::{Assignment, WindowRef};
pub use crate::settings::AdaptiveSettings;
use std::ops::Range;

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

/// Per piece, the class its windows `which` (indices into `wins`, whose probabilities are
/// rows of `probs`, `classes` wide) agree on, when they do: the class of the largest mean
/// probability over them, that mean at least [`AdaptiveSettings::sure`] and at least
/// [`AdaptiveSettings::margin`] above every other class's, and at most
/// [`AdaptiveSettings::dissent`] of the windows dissenting ([`dissenting`]). `None` for a
/// piece with no such agreement or no window in `which`. `n_pieces` is the number of
/// pieces. With `dissent` 0, every window has to be sure of the class on its own.
pub fn sure_classes(
    wins: &[WindowRef],
    which: &[usize],
    probs: &[f32],
    classes: usize,
    n_pieces: usize,
    s: &AdaptiveSettings,
) -> Vec<Option<usize>> {
    let mut sums = vec![0f32; n_pieces * classes];
    let mut count = vec![0usize; n_pieces];
    for &i in which {
        let p = wins[i].piece;
        if p >= n_pieces {
            continue;
        }
        count[p] += 1;
        let row = &probs[i * classes..(i + 1) * classes];
        for (acc, &v) in sums[p * classes..(p + 1) * classes].iter_mut().zip(row) {
            *acc += v;
        }
    }
    let mut class: Vec<Option<usize>> = (0..n_pieces)
        .map(|p| {
            let n = count[p];
            if n == 0 {
                return None;
            }
            let (c, best, second) = top_two(&sums[p * classes..(p + 1) * classes]);
            let (best, second) = (best / n as f32, second.max(0.0) / n as f32);
            (best >= s.sure && best - second >= s.margin).then_some(c)
        })
        .collect();
    // The dissenting windows of each piece that has a class.
    let mut against = vec![0usize; n_pieces];
    for &i in which {
        let p = wins[i].piece;
        if let Some(Some(c)) = class.get(p) {
            if dissenting(&probs[i * classes..(i + 1) * classes], *c, s) {
                against[p] += 1;
            }
        }
    }
    for p in 0..n_pieces {
        if against[p] as f64 > s.dissent * count[p] as f64 {
            class[p] = None;
        }
    }
    class
}

/// Whether a window's probabilities `row` dissent from class `c`: `c` is not its most
/// likely class with a probability of at least [`AdaptiveSettings::sure`] and the runner-up
/// at least [`AdaptiveSettings::margin`] below.
pub fn dissenting(row: &[f32], c: usize, s: &AdaptiveSettings) -> bool {
    let (arg, best, second) = top_two(row);
    !(arg == c && best >= s.sure && best - second.max(0.0) >= s.margin)
}

/// The index of the largest value of `row`, that value and the second largest.
fn top_two(row: &[f32]) -> (usize, f32, f32) {
    let (mut best, mut second) = (f32::MIN, f32::MIN);
    let mut arg = usize::MAX;
    for (c, &v) in row.iter().enumerate() {
        if v > best {
            second = best;
            best = v;
            arg = c;
        } else if v > second {
            second = v;
        }
    }
    (arg, best, second)
}

/// The neighbourhoods of the dissenting windows among `sparse` (ascending, as
/// [`sparse_windows`] gives them) of each piece that has a class in `sure`: for each sparse
/// window that dissents from its piece's class ([`dissenting`]), the range of the piece's
/// windows from just after the sparse window before it to just before the one after it
/// (or from its piece's first window, to its last), itself included. Ascending by start.
pub fn dissent_neighbourhoods(
    wins: &[WindowRef],
    sparse: &[usize],
    sure: &[Option<usize>],
    probs: &[f32],
    classes: usize,
    s: &AdaptiveSettings,
) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    for (k, &i) in sparse.iter().enumerate() {
        let p = wins[i].piece;
        let Some(Some(c)) = sure.get(p) else {
            continue;
        };
        if !dissenting(&probs[i * classes..(i + 1) * classes], *c, s) {
            continue;
        }
        let lo = match k.checked_sub(1).map(|j| sparse[j]) {
            Some(prev) if wins[prev].piece == p => prev + 1,
            _ => (0..i)
                .rev()
                .take_while(|&j| wins[j].piece == p)
                .last()
                .unwrap_or(i),
        };
        let hi = match sparse.get(k + 1) {
            Some(&next) if wins[next].piece == p => next,
            _ => {
                (i..wins.len())
                    .take_while(|&j| wins[j].piece == p)
                    .last()
                    .unwrap_or(i)
                    + 1
            }
        };
        out.push(lo..hi);
    }
    out
}

/// The windows of the `neighbourhoods` ([`dissent_neighbourhoods`]) not in `done`
/// (ascending), ascending.
pub fn windows_in(neighbourhoods: &[Range<usize>], done: &[usize]) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for r in neighbourhoods {
        let from = out.last().map_or(r.start, |&last| r.start.max(last + 1));
        out.extend((from..r.end).filter(|j| done.binary_search(j).is_err()));
    }
    out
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

    #[test]
    fn a_few_dissenting_windows_do_not_unsettle_a_piece_and_their_neighbours_run() {
        // Two classes; piece 0 with 8 windows, one of which names the other class, piece
        // 1 with 8 windows, three of which do.
        let w = wins(&[(0, 8), (1, 8)]);
        let sure_row = [0.95, 0.05];
        let other_row = [0.02, 0.98];
        let mut probs = Vec::new();
        for k in 0..16 {
            let dissent = k == 3 || (8..11).contains(&k);
            probs.extend_from_slice(if dissent { &other_row } else { &sure_row });
        }
        let which: Vec<usize> = (0..16).collect();
        let mut s = AdaptiveSettings::default();
        // One in eight is within the default 0.15; three in eight is not.
        assert_eq!(s.dissent, 0.15);
        assert_eq!(
            sure_classes(&w, &which, &probs, 2, 2, &s),
            vec![Some(0), None]
        );
        // With no dissent allowed, every window has to be sure on its own.
        s.dissent = 0.0;
        assert_eq!(sure_classes(&w, &which, &probs, 2, 2, &s), vec![None, None]);
        s.dissent = 0.5;
        assert_eq!(
            sure_classes(&w, &which, &probs, 2, 2, &s),
            vec![Some(0), Some(0)]
        );
        // A class needs its mean to be sure, too: 0.55 against 0.45 is too close.
        let even: Vec<f32> = (0..16).flat_map(|_| [0.55, 0.45]).collect();
        assert_eq!(sure_classes(&w, &which, &even, 2, 2, &s), vec![None, None]);

        // Sparse windows 0, 3, 5, 7 of piece 0 and 8, 15 of piece 1: window 3 dissents,
        // so windows 1, 2 and 4 (between its sparse neighbours 0 and 5) run; piece 1 has
        // no class, window 8 dissents from nothing.
        let s = AdaptiveSettings::default();
        let sparse = [0, 3, 5, 7, 8, 15];
        let sure = vec![Some(0), None];
        let near = dissent_neighbourhoods(&w, &sparse, &sure, &probs, 2, &s);
        assert_eq!(near, vec![1..5]);
        assert_eq!(windows_in(&near, &sparse), vec![1, 2, 4]);
        // A dissenting first or last sparse window reaches to its piece's end.
        let sure = [Some(1), Some(0)];
        let near = dissent_neighbourhoods(&w, &[0, 5, 7, 8, 15], &sure, &probs, 2, &s);
        assert_eq!(near, vec![0..5, 1..7, 6..8, 8..15]);
        assert_eq!(
            windows_in(&near, &[0, 5, 7, 8, 15]),
            vec![1, 2, 3, 4, 6, 9, 10, 11, 12, 13, 14]
        );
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
