//! Step 2: key frames (every frame where a piece appears or disappears) and the segments
//! between them, each with its constant set of visible pieces and their probabilities
//! averaged over the segment.

use super::coverage::Coverage;
use super::Span;

/// The key-frame segments of a trial.
#[derive(Debug, Clone, Default)]
pub struct Segments {
    /// Segment first frame (inclusive).
    pub first: Vec<usize>,
    /// Segment last frame (inclusive).
    pub last: Vec<usize>,
    /// Per segment, its range in `piece` / `probs` (entries).
    pub range: Vec<(usize, usize)>,
    /// Entry: visible piece, ascending within a segment.
    pub piece: Vec<usize>,
    /// Entry: the piece's probabilities averaged over the segment, entries x classes.
    pub probs: Vec<f32>,
    /// Per piece, the segments it is visible in (ascending).
    pub of_piece: Vec<Vec<usize>>,
}

impl Segments {
    /// Cuts `pieces` (frame spans) at key frames and averages `cov` over each segment.
    /// Segments where no piece is visible are left out.
    pub fn new(pieces: &[Span], cov: &Coverage) -> Segments {
        let c = cov.classes();
        let mut events: Vec<(usize, bool, usize)> = Vec::with_capacity(2 * pieces.len());
        for (p, s) in pieces.iter().enumerate() {
            if s.first <= s.last {
                events.push((s.first, true, p));
                events.push((s.last + 1, false, p));
            }
        }
        events.sort_unstable_by_key(|e| (e.0, e.1, e.2));
        let mut seg = Segments {
            of_piece: vec![Vec::new(); pieces.len()],
            ..Default::default()
        };
        let mut visible = vec![false; pieces.len()];
        let mut n_visible = 0usize;
        let mut cursor: Vec<usize> = (0..pieces.len()).map(|p| cov.range(p).0).collect();
        let mut acc = vec![0f64; c];
        let mut k = 0;
        while k < events.len() {
            let frame = events[k].0;
            while k < events.len() && events[k].0 == frame {
                let (_, add, p) = events[k];
                visible[p] = add;
                if add {
                    n_visible += 1;
                } else {
                    n_visible -= 1;
                }
                k += 1;
            }
            if n_visible == 0 || k >= events.len() {
                continue;
            }
            let end = events[k].0;
            let si = seg.first.len();
            seg.first.push(frame);
            seg.last.push(end - 1);
            let a = seg.piece.len();
            for (p, _) in visible.iter().enumerate().filter(|(_, v)| **v) {
                seg.piece.push(p);
                cov.mean_over(p, frame, end, &mut cursor[p], &mut acc);
                seg.probs.extend(acc.iter().map(|&v| v as f32));
                seg.of_piece[p].push(si);
            }
            seg.range.push((a, seg.piece.len()));
        }
        seg
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.first.len()
    }

    /// Whether there is no segment.
    pub fn is_empty(&self) -> bool {
        self.first.is_empty()
    }

    /// Frames in segment `s`.
    pub fn frames(&self, s: usize) -> usize {
        self.last[s] + 1 - self.first[s]
    }
}
