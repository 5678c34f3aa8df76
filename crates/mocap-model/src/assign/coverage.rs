//! Step 1: per-frame class probabilities of each piece from the windows that cover it.
//!
//! A piece's per-frame probability is the mean over the windows covering the frame. It is
//! piecewise constant, so it is stored as intervals (one per change of the covering set),
//! not per frame: memory grows with windows, not frames x classes.

use super::WindowRef;

/// Per-piece piecewise-constant probabilities.
#[derive(Debug, Clone, Default)]
pub struct Coverage {
    classes: usize,
    /// Per piece, the range of its intervals in `start`/`end`/`probs`.
    piece_range: Vec<(usize, usize)>,
    /// Interval start frame (inclusive).
    pub(crate) start: Vec<usize>,
    /// Interval end frame (exclusive).
    pub(crate) end: Vec<usize>,
    /// Interval mean probabilities, intervals x classes.
    pub(crate) probs: Vec<f32>,
    /// Per piece, the mean over all its covered frames (uniform when it has no window).
    pub(crate) piece_mean: Vec<f32>,
}

impl Coverage {
    /// Builds the coverage of `n_pieces` pieces from windows (`window.piece < n_pieces`)
    /// and their probabilities (`probs`: windows x `classes`). Windows naming a piece out of
    /// range are ignored.
    pub fn new(n_pieces: usize, windows: &[WindowRef], probs: &[f32], classes: usize) -> Coverage {
        // Group windows by piece (counting sort).
        let mut count = vec![0usize; n_pieces + 1];
        for w in windows {
            if w.piece < n_pieces && w.first <= w.last {
                count[w.piece + 1] += 1;
            }
        }
        for i in 0..n_pieces {
            count[i + 1] += count[i];
        }
        let mut order = vec![0usize; count[n_pieces]];
        let mut fill = count.clone();
        for (i, w) in windows.iter().enumerate() {
            if w.piece < n_pieces && w.first <= w.last {
                order[fill[w.piece]] = i;
                fill[w.piece] += 1;
            }
        }
        let mut cov = Coverage {
            classes,
            piece_range: Vec::with_capacity(n_pieces),
            start: Vec::new(),
            end: Vec::new(),
            probs: Vec::new(),
            piece_mean: vec![0.0; n_pieces * classes],
        };
        let mut events: Vec<(usize, bool, usize)> = Vec::new();
        let mut sum = vec![0f64; classes];
        let mut total = vec![0f64; classes];
        for p in 0..n_pieces {
            let ws = &order[count[p]..count[p + 1]];
            events.clear();
            for &wi in ws {
                let w = &windows[wi];
                events.push((w.first, true, wi));
                events.push((w.last + 1, false, wi));
            }
            // Removals before additions at the same frame; frame order first.
            events.sort_unstable_by_key(|e| (e.0, e.1));
            sum.iter_mut().for_each(|s| *s = 0.0);
            total.iter_mut().for_each(|s| *s = 0.0);
            let mut active = 0usize;
            let mut covered = 0usize;
            let first_interval = cov.start.len();
            let mut k = 0;
            while k < events.len() {
                let frame = events[k].0;
                while k < events.len() && events[k].0 == frame {
                    let (_, add, wi) = events[k];
                    let row = &probs[wi * classes..(wi + 1) * classes];
                    if add {
                        active += 1;
                        sum.iter_mut().zip(row).for_each(|(s, &v)| *s += v as f64);
                    } else {
                        active -= 1;
                        sum.iter_mut().zip(row).for_each(|(s, &v)| *s -= v as f64);
                    }
                    k += 1;
                }
                if active > 0 && k < events.len() {
                    let next = events[k].0;
                    cov.start.push(frame);
                    cov.end.push(next);
                    let len = (next - frame) as f64;
                    for (c, s) in sum.iter().enumerate() {
                        let m = s / active as f64;
                        cov.probs.push(m as f32);
                        total[c] += m * len;
                    }
                    covered += next - frame;
                }
            }
            cov.piece_range.push((first_interval, cov.start.len()));
            let mean = &mut cov.piece_mean[p * classes..(p + 1) * classes];
            if covered > 0 {
                mean.iter_mut()
                    .zip(&total)
                    .for_each(|(m, t)| *m = (t / covered as f64) as f32);
            } else if classes > 0 {
                mean.iter_mut().for_each(|m| *m = 1.0 / classes as f32);
            }
        }
        cov
    }

    /// Number of classes per probability row.
    pub fn classes(&self) -> usize {
        self.classes
    }

    /// The probabilities of `piece` at `frame`, or `None` when no window covers it.
    pub fn at(&self, piece: usize, frame: usize) -> Option<&[f32]> {
        let &(a, b) = self.piece_range.get(piece)?;
        let ends = &self.end[a..b];
        let i = a + ends.partition_point(|&e| e <= frame);
        if i < b && self.start[i] <= frame {
            Some(&self.probs[i * self.classes..(i + 1) * self.classes])
        } else {
            None
        }
    }

    /// The intervals of `piece`: index range into the interval arrays.
    pub(crate) fn range(&self, piece: usize) -> (usize, usize) {
        self.piece_range.get(piece).copied().unwrap_or((0, 0))
    }

    /// Mean probabilities of `piece` over frames `first..end` (exclusive end) into `out`,
    /// averaging over covered frames; the piece's overall mean when none is covered.
    /// `cursor` is the piece's first interval that may still overlap (advance-only: calls
    /// for one piece must come in time order).
    pub(crate) fn mean_over(
        &self,
        piece: usize,
        first: usize,
        end: usize,
        cursor: &mut usize,
        out: &mut [f64],
    ) {
        let c = self.classes;
        out.iter_mut().for_each(|v| *v = 0.0);
        let (_, b) = self.range(piece);
        while *cursor < b && self.end[*cursor] <= first {
            *cursor += 1;
        }
        let mut covered = 0usize;
        let mut i = *cursor;
        while i < b && self.start[i] < end {
            let lo = self.start[i].max(first);
            let hi = self.end[i].min(end);
            if hi > lo {
                let w = (hi - lo) as f64;
                covered += hi - lo;
                out.iter_mut()
                    .zip(&self.probs[i * c..(i + 1) * c])
                    .for_each(|(o, &p)| *o += w * p as f64);
            }
            i += 1;
        }
        if covered > 0 {
            out.iter_mut().for_each(|o| *o /= covered as f64);
        } else {
            out.iter_mut()
                .zip(&self.piece_mean[piece * c..(piece + 1) * c])
                .for_each(|(o, &p)| *o = p as f64);
        }
    }
}
