//! Steps 3-5 of the assignment: solve each segment, vote per piece, and settle
//! duplicates (ghost pairs kept, other conflicts re-solved without the weaker piece's label).

use super::{
    mean_distance, pieces_by_label, solve, AssignSettings, Choice, Classes, FrameAssignment, Span,
    Tracks,
};

/// Vote: per piece, the label with the largest confidence x frames over its segments.
fn vote(
    fa: &FrameAssignment,
    n_pieces: usize,
    spans: &[Span],
    label: &mut [Option<usize>],
    conf: &mut [f32],
) {
    let s = &fa.segments;
    let mut tally: Vec<(Option<usize>, f64)> = Vec::new();
    for p in 0..n_pieces {
        tally.clear();
        for (si, e) in s.entries(p) {
            let ch = fa.choices[e];
            let w = ch.confidence as f64 * s.frames(si) as f64;
            match tally.iter_mut().find(|t| t.0 == ch.label) {
                Some(t) => t.1 += w,
                None => tally.push((ch.label, w)),
            }
        }
        // Largest weight; ties go to a label over unlabelled, then the smaller label.
        let best = tally.iter().copied().max_by(|x, y| {
            x.1.total_cmp(&y.1)
                .then_with(|| x.0.is_some().cmp(&y.0.is_some()))
                .then_with(|| y.0.cmp(&x.0))
        });
        let len = spans[p].len().max(1) as f64;
        match best {
            Some((l, w)) => {
                label[p] = l;
                conf[p] = (w / len) as f32;
            }
            None => {
                label[p] = None;
                conf[p] = 0.0;
            }
        }
    }
}

/// Pairs of piece indices.
pub(super) type Pairs = Vec<(usize, usize)>;

/// Overlapping same-label pairs: (ghost pairs, non-ghost conflicts as (winner, loser)).
fn duplicates(
    tracks: &Tracks,
    spans: &[Span],
    label: &[Option<usize>],
    conf: &[f32],
    n_labels: usize,
    s: &AssignSettings,
) -> (Pairs, Pairs) {
    let by_label = pieces_by_label(label, spans, n_labels);
    let mut ghosts = Vec::new();
    let mut conflicts = Vec::new();
    for ps in &by_label {
        for i in 0..ps.len() {
            for j in i + 1..ps.len() {
                let (a, b) = (ps[i], ps[j]);
                if spans[b].first > spans[a].last {
                    break;
                }
                let lo = spans[a].first.max(spans[b].first);
                let hi = spans[a].last.min(spans[b].last);
                let ghost =
                    mean_distance(tracks, a, b, lo, hi).is_some_and(|d| d < s.ghost_distance);
                // The evidence for the label is its vote weight, confidence x frames: a
                // short ghost that the network is sure of does not take the label from the
                // long trajectory it shadows (with mean confidence it did, and the real
                // marker became unlabelled: 8 % of the marker frames with `--ghosts 3`).
                let (wa, wb) = (
                    conf[a] as f64 * spans[a].len() as f64,
                    conf[b] as f64 * spans[b].len() as f64,
                );
                if ghost {
                    ghosts.push((a.min(b), a.max(b)));
                } else if wa > wb || (wa == wb && a < b) {
                    conflicts.push((a, b));
                } else {
                    conflicts.push((b, a));
                }
            }
        }
    }
    (ghosts, conflicts)
}

/// The mutable state of the assignment loop.
pub(super) struct State {
    /// Per piece, the labels it lost to a duplicate (or had mirrored).
    pub(super) banned: Vec<Vec<usize>>,
    /// Per piece, its label after the last vote.
    pub(super) label: Vec<Option<usize>>,
    /// Per piece, the confidence of that label.
    pub(super) conf: Vec<f32>,
    /// Pieces that lost a label to a duplicate.
    pub(super) demoted: Vec<usize>,
    /// Rounds of re-solving run.
    pub(super) rounds: usize,
    buf: Vec<Choice>,
    scratch: solve::Scratch,
}

impl State {
    /// No piece labelled or banned yet, for `n` pieces.
    pub(super) fn new(n: usize) -> State {
        State {
            banned: vec![Vec::new(); n],
            label: vec![None; n],
            conf: vec![0f32; n],
            demoted: Vec::new(),
            rounds: 0,
            buf: Vec::new(),
            scratch: solve::Scratch::default(),
        }
    }

    /// Solves segment `si` again with the current bans.
    pub(super) fn solve_segment(
        &mut self,
        fa: &mut FrameAssignment,
        si: usize,
        classes: Classes,
        s: &AssignSettings,
    ) {
        let width = classes.width();
        let (a, b) = fa.segments.range[si];
        let pieces = &fa.segments.piece[a..b];
        let banned = &self.banned;
        solve::solve(
            &fa.segments.probs[a * width..b * width],
            b - a,
            width,
            classes.labels,
            classes.unlabelled_class,
            |r, l| banned[pieces[r]].contains(&l),
            s,
            &mut self.scratch,
            &mut self.buf,
        );
        fa.choices[a..b].copy_from_slice(&self.buf);
    }

    /// Steps 4-5: vote, then demote duplicates and re-solve until none is left (or the
    /// rounds run out). Returns the ghost pairs.
    pub(super) fn settle(
        &mut self,
        fa: &mut FrameAssignment,
        tracks: &Tracks,
        classes: Classes,
        s: &AssignSettings,
    ) -> Pairs {
        let spans = tracks.spans();
        let n = spans.len();
        let mut rounds = 0;
        loop {
            vote(fa, n, spans, &mut self.label, &mut self.conf);
            let (ghosts, conflicts) =
                duplicates(tracks, spans, &self.label, &self.conf, classes.labels, s);
            if conflicts.is_empty() {
                return ghosts;
            }
            if rounds >= s.max_rounds {
                // Out of rounds: the weaker of each remaining pair becomes unlabelled.
                let mut losers: Vec<usize> = conflicts.iter().map(|c| c.1).collect();
                losers.sort_unstable();
                losers.dedup();
                for p in losers {
                    self.label[p] = None;
                    self.conf[p] = 0.0;
                    self.demoted.push(p);
                }
                return duplicates(tracks, spans, &self.label, &self.conf, classes.labels, s).0;
            }
            rounds += 1;
            self.rounds += 1;
            let mut dirty = Vec::new();
            for &(_, loser) in &conflicts {
                if let Some(l) = self.label[loser] {
                    if !self.banned[loser].contains(&l) {
                        self.banned[loser].push(l);
                        self.demoted.push(loser);
                        dirty.extend_from_slice(&fa.segments.of_piece[loser]);
                    }
                }
            }
            dirty.sort_unstable();
            dirty.dedup();
            for si in dirty {
                self.solve_segment(fa, si, classes, s);
            }
        }
    }
}
