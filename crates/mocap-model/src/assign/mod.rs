//! From per-window probabilities to one label (or unlabelled) per trajectory piece
//! (thesis 5.3.11-5.3.12, made robust for real tracker output). Pure functions on
//! probability tables; no network, no I/O.
//!
//! 1. [`Coverage`]: per-frame probabilities of each piece from the windows covering it.
//! 2. [`Segments`]: key frames (a piece appears or disappears) and segment averages.
//! 3. [`solve::solve`]: per segment, a rectangular Hungarian assignment maximising the summed
//!    log-probability, with an "unlabelled" option per piece; no label twice in a segment.
//! 4. A confidence-weighted vote over each piece's frames gives one label per piece.
//! 5. Duplicates (overlapping pieces with one label): ghosts (near-identical paths) are kept
//!    or merged ([`GhostPolicy`]); otherwise the piece with less evidence for the label
//!    (vote weight: confidence x frames) is banned from the label and its segments
//!    re-solved, for up to `max_rounds` rounds.
//! 6. The bilateral check ([`sides`]): pieces on the wrong side of the body for their label
//!    get their left/right probabilities exchanged and steps 3-5 run again for them.
//! 7. [`links`]: unlabelled pieces that continue a labelled trajectory across a short gap
//!    take its label.
//! 8. [`rigid`]: the distances the trial's labels keep check them: a piece far from
//!    where its label's rigid partners say it should be loses the label, and an unlabelled
//!    piece that fits a free label takes it; then step 7 runs again.
//! 9. [`join`]: the pieces of each label become one trajectory.

mod coverage;
mod join;
pub mod links;
pub mod rigid;
mod segments;
mod settings;
pub mod sides;
pub mod solve;
mod tracks;

pub use coverage::Coverage;
pub use join::{join, join_tracks, JoinFrames, Joined, JoinedSample};
pub use segments::Segments;
pub use settings::{AssignSettings, GhostPolicy};
pub use sides::Sides;
pub use solve::Choice;
pub use tracks::Tracks;

use ndarray::ArrayView3;

/// A piece's frames, `first..=last` (the piece is taken as present in all of them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    /// First frame.
    pub first: usize,
    /// Last frame (inclusive).
    pub last: usize,
}

impl Span {
    /// Number of frames.
    pub fn len(&self) -> usize {
        (self.last + 1).saturating_sub(self.first)
    }
    /// Whether the span has no frame.
    pub fn is_empty(&self) -> bool {
        self.last < self.first
    }
    /// Whether the two spans share a frame.
    pub fn overlaps(&self, other: &Span) -> bool {
        self.first <= other.last && other.first <= self.last
    }
}

/// Euclidean distance between two points.
pub(crate) fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The labelled pieces of each of the `n_labels` labels, sorted by first frame (then
/// index).
pub(crate) fn pieces_by_label(
    label: &[Option<usize>],
    spans: &[Span],
    n_labels: usize,
) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n_labels];
    for (p, l) in label.iter().enumerate() {
        if let Some(l) = *l {
            if l < n_labels {
                out[l].push(p);
            }
        }
    }
    for ps in &mut out {
        ps.sort_by_key(|&p| (spans[p].first, p));
    }
    out
}

/// The frames one window of a piece covers, `first..=last`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WindowRef {
    /// Piece index.
    pub piece: usize,
    /// First frame.
    pub first: usize,
    /// Last frame (inclusive).
    pub last: usize,
}

/// The classes of the model's output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Classes {
    /// Number of marker labels (the first classes).
    pub labels: usize,
    /// Whether class `labels` is the model's "unlabelled" class.
    pub unlabelled_class: bool,
}

impl Classes {
    /// Probability values per row.
    pub fn width(&self) -> usize {
        self.labels + usize::from(self.unlabelled_class)
    }
}

/// The per-segment choices (the per-frame assignment) of a trial.
#[derive(Debug, Clone, Default)]
pub struct FrameAssignment {
    /// The segments (frames and visible pieces).
    pub segments: Segments,
    /// One choice per segment entry (same indexing as `segments.piece`).
    pub choices: Vec<Choice>,
}

impl FrameAssignment {
    /// The (piece, choice) pairs at `frame` (empty when no piece is visible).
    pub fn at(&self, frame: usize) -> Vec<(usize, Choice)> {
        let s = &self.segments;
        let i = s.last.partition_point(|&l| l < frame);
        if i >= s.len() || s.first[i] > frame {
            return Vec::new();
        }
        let (a, b) = s.range[i];
        (a..b).map(|e| (s.piece[e], self.choices[e])).collect()
    }
}

/// The result of the assignment.
#[derive(Debug, Clone, Default)]
pub struct Assignment {
    /// Final label per piece (`None` = unlabelled).
    pub label: Vec<Option<usize>>,
    /// Per piece, the vote share of its label: the mean over the piece's frames of the
    /// confidence of that label (0 where another choice won); for a piece labelled by
    /// continuity ([`Assignment::linked`]), that of the piece it continues.
    pub confidence: Vec<f32>,
    /// Per-segment choices (after re-solving).
    pub frames: FrameAssignment,
    /// Ghost pairs (overlapping pieces with one label and near-identical paths), kept labelled.
    pub ghosts: Vec<(usize, usize)>,
    /// Pieces that lost a label to a more confident overlapping piece (at any round).
    pub demoted: Vec<usize>,
    /// Re-solve rounds run.
    pub rounds: usize,
    /// Pieces labelled by continuity (step 7, [`links`]), in the order they were linked
    /// (both runs of the step).
    pub linked: Vec<usize>,
    /// What the rigid check (step 8, [`rigid`]) changed.
    pub rigid: rigid::RigidChanges,
}

/// Mean distance between two pieces over common frames where both have data, or `None`.
pub(crate) fn mean_distance(
    tracks: &Tracks,
    a: usize,
    b: usize,
    first: usize,
    last: usize,
) -> Option<f64> {
    let mut sum = 0f64;
    let mut n = 0usize;
    let frames = tracks.frames();
    for f in first..=last.min(frames.saturating_sub(1)) {
        let (Some(pa), Some(pb)) = (tracks.raw(f, a), tracks.raw(f, b)) else {
            continue;
        };
        let mut d2 = 0f64;
        let mut ok = true;
        for c in 0..3 {
            let (x, y) = (pa[c], pb[c]);
            if !x.is_finite() || !y.is_finite() {
                ok = false;
                break;
            }
            d2 += ((x - y) as f64).powi(2);
        }
        if ok {
            sum += d2.sqrt();
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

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
        for &si in &s.of_piece[p] {
            let (a, b) = s.range[si];
            let Some(e) = (a..b).find(|&e| s.piece[e] == p) else {
                continue;
            };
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
type Pairs = Vec<(usize, usize)>;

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

/// Runs steps 1-5 for the pieces of one trial, without the bilateral check (see
/// [`assign_with_sides`]).
///
/// `points` is frames x pieces x 3 (the split trial, one point per piece, NaN = missing),
/// `spans[p]` piece `p`'s frames, `windows` and `probs` (windows x `classes.width()`) the
/// network's output. Panics only if `probs` is shorter than `windows.len() * width`, which
/// callers of this crate guarantee. [`assign_tracks`] reads the pieces from the columns
/// that hold them instead.
pub fn assign(
    points: ArrayView3<f32>,
    spans: &[Span],
    windows: &[WindowRef],
    probs: &[f32],
    classes: Classes,
    s: &AssignSettings,
) -> Assignment {
    assign_with_sides(points, spans, windows, probs, classes, &Sides::none(), s)
}

/// Runs steps 1-5 and, when `s.side_check` is on and `sides` has at least two pairs, the
/// bilateral check ([`sides`]): pieces found on the wrong side of the body, whose mirrored
/// label has a mean probability of at least [`sides::MIN_MIRROR_PROB`], get their
/// left/right probabilities exchanged and their segments solved again, then the vote and
/// duplicate check run again (at most two such passes; a piece is mirrored at most once).
/// Arguments as for [`assign`].
pub fn assign_with_sides(
    points: ArrayView3<f32>,
    spans: &[Span],
    windows: &[WindowRef],
    probs: &[f32],
    classes: Classes,
    sides: &Sides,
    s: &AssignSettings,
) -> Assignment {
    assign_tracks(
        Tracks::dense(points, spans),
        windows,
        probs,
        classes,
        sides,
        s,
    )
}

/// [`assign_with_sides`] with the pieces' samples read through `tracks` (their spans are
/// `tracks.spans()`): the same assignment as with one column per piece, from an array
/// of one column per trajectory (each holding its pieces).
pub fn assign_tracks(
    tracks: Tracks,
    windows: &[WindowRef],
    probs: &[f32],
    classes: Classes,
    sides: &Sides,
    s: &AssignSettings,
) -> Assignment {
    let spans = tracks.spans();
    let width = classes.width();
    let n = spans.len();
    let cov = Coverage::new(n, windows, probs, width);
    let segments = Segments::new(spans, &cov);
    let mut st = State {
        banned: vec![Vec::new(); n],
        label: vec![None; n],
        conf: vec![0f32; n],
        demoted: Vec::new(),
        rounds: 0,
        buf: Vec::new(),
    };
    let mut fa = FrameAssignment {
        choices: vec![
            Choice {
                label: None,
                confidence: 0.0
            };
            segments.piece.len()
        ],
        segments,
    };
    for si in 0..fa.segments.len() {
        st.solve_segment(&mut fa, si, classes, s);
    }
    let mut ghosts = st.settle(&mut fa, &tracks, classes, s);
    if s.side_check && sides.pairs.len() >= 2 {
        let mirror = sides.mirror_map(classes.labels);
        let mut mirrored = vec![false; n];
        for _ in 0..2 {
            let mut wrong = sides::wrong_side(&tracks, &st.label, sides, &mirrored);
            // Only where the network itself gave the mirrored label some weight.
            wrong.retain(|&p| {
                st.label[p].is_some_and(|l| {
                    fa.segments.mean_prob(p, mirror[l], width) >= sides::MIN_MIRROR_PROB
                })
            });
            if wrong.is_empty() {
                break;
            }
            let mut dirty = Vec::new();
            for &p in &wrong {
                mirrored[p] = true;
                for b in st.banned[p].iter_mut() {
                    *b = mirror[*b];
                }
                fa.segments.mirror_piece(p, &mirror, width);
                dirty.extend_from_slice(&fa.segments.of_piece[p]);
            }
            dirty.sort_unstable();
            dirty.dedup();
            for si in dirty {
                st.solve_segment(&mut fa, si, classes, s);
            }
            ghosts = st.settle(&mut fa, &tracks, classes, s);
        }
    }
    let mut linked = links::link(&tracks, &mut st.label, &mut st.conf, classes.labels, s);
    let mut rigid = rigid::RigidChanges::default();
    if s.rigid_check {
        let segs = &fa.segments;
        let thresholds = rigid::RigidThresholds {
            spread: s.rigid_spread,
            tolerance: s.rigid_tolerance,
            near: 2.0 * s.rigid_tolerance,
            max_distance: s.rigid_max_distance,
        };
        let before = st.label.clone();
        // Each round learns the distances again from the labels the last one left.
        for _ in 0..rigid::ROUNDS {
            let changes = rigid::check(
                &tracks,
                &mut st.label,
                &mut st.conf,
                classes.labels,
                thresholds,
                |p, l| segs.mean_prob(p, l, width),
            );
            if changes.rejected.is_empty() && changes.relabelled.is_empty() {
                break;
            }
            linked.extend(links::link(
                &tracks,
                &mut st.label,
                &mut st.conf,
                classes.labels,
                s,
            ));
            rigid.rejected.extend(changes.rejected);
            rigid.relabelled.extend(changes.relabelled);
        }
        rigid.changed = (0..n).filter(|&p| st.label[p] != before[p]).collect();
        // A piece linked, then rejected and linked again, is listed once.
        let mut seen = vec![false; n];
        linked.retain(|&p| !std::mem::replace(&mut seen[p], true));
    }
    st.demoted.sort_unstable();
    st.demoted.dedup();
    Assignment {
        label: st.label,
        confidence: st.conf,
        frames: fa,
        ghosts,
        demoted: st.demoted,
        rounds: st.rounds,
        linked,
        rigid,
    }
}

/// The mutable state of the assignment loop.
struct State {
    banned: Vec<Vec<usize>>,
    label: Vec<Option<usize>>,
    conf: Vec<f32>,
    demoted: Vec<usize>,
    rounds: usize,
    buf: Vec<Choice>,
}

impl State {
    /// Solves segment `si` again with the current bans.
    fn solve_segment(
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
            &mut self.buf,
        );
        fa.choices[a..b].copy_from_slice(&self.buf);
    }

    /// Steps 4-5: vote, then demote duplicates and re-solve until none is left (or the
    /// rounds run out). Returns the ghost pairs.
    fn settle(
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

#[cfg(test)]
mod tests;
