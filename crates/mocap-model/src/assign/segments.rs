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
    /// Empty in a finished [`crate::assign::Assignment`]: the steps of the assignment
    /// use them, its result keeps only the choices.
    pub probs: Vec<f32>,
    /// Per piece, the segments it is visible in (ascending).
    pub of_piece: Vec<Vec<usize>>,
    /// Per piece, its entry in each segment of `of_piece` (the same order).
    pub entries_of_piece: Vec<Vec<usize>>,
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
            entries_of_piece: vec![Vec::new(); pieces.len()],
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
                seg.entries_of_piece[p].push(seg.piece.len());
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

    /// `piece`'s segments and its entry in each.
    pub fn entries(&self, piece: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.of_piece[piece]
            .iter()
            .copied()
            .zip(self.entries_of_piece[piece].iter().copied())
    }

    /// Mean probability of class `class` for `piece` over its segments, weighted by their
    /// frames (0 when the piece has no segment). `width` is the classes per entry.
    pub fn mean_prob(&self, piece: usize, class: usize, width: usize) -> f64 {
        let (mut sum, mut frames) = (0f64, 0usize);
        for (s, e) in self.entries(piece) {
            let n = self.frames(s);
            sum += self.probs[e * width + class] as f64 * n as f64;
            frames += n;
        }
        if frames > 0 {
            sum / frames as f64
        } else {
            0.0
        }
    }

    /// [`Segments::mean_prob`] of every class at once, into `out` (`width` long).
    pub fn mean_probs(&self, piece: usize, width: usize, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        let mut frames = 0usize;
        for (s, e) in self.entries(piece) {
            let n = self.frames(s);
            for (acc, &v) in out.iter_mut().zip(&self.probs[e * width..(e + 1) * width]) {
                *acc += v as f64 * n as f64;
            }
            frames += n;
        }
        if frames > 0 {
            out.iter_mut().for_each(|v| *v /= frames as f64);
        }
    }

    /// How much other pieces want class `class` where `piece` is: the mean over `piece`'s
    /// segments, weighted by their frames, of the highest probability of `class` among the
    /// other pieces visible in the segment (0 where it is alone, and for no segment).
    pub fn contest(&self, piece: usize, class: usize, width: usize) -> f64 {
        let (mut sum, mut frames) = (0f64, 0usize);
        for &s in &self.of_piece[piece] {
            let (a, b) = self.range[s];
            let best = (a..b)
                .filter(|&e| self.piece[e] != piece)
                .map(|e| self.probs[e * width + class])
                .fold(0f32, f32::max);
            let n = self.frames(s);
            sum += best as f64 * n as f64;
            frames += n;
        }
        if frames > 0 {
            sum / frames as f64
        } else {
            0.0
        }
    }

    /// Exchanges `piece`'s probabilities by `map` (class `c` takes the probability of class
    /// `map[c]`) in every segment it is visible in.
    pub fn mirror_piece(&mut self, piece: usize, map: &[usize], width: usize) {
        let mut row = vec![0f32; width];
        for i in 0..self.entries_of_piece[piece].len() {
            let e = self.entries_of_piece[piece][i];
            let probs = &mut self.probs[e * width..(e + 1) * width];
            row.copy_from_slice(probs);
            for (c, &m) in map.iter().enumerate().take(width) {
                probs[c] = row[m];
            }
        }
    }
}
