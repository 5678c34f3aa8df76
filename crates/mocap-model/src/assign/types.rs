//! The assignment's vocabulary: piece spans, window references, the classes, the
//! per-frame and per-piece results, and the geometry shared by the steps.

use super::{rigid, Choice, Segments, Tracks};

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

impl From<&mocap_features::Piece> for Span {
    /// The frames of a piece of a trajectory.
    fn from(p: &mocap_features::Piece) -> Span {
        Span {
            first: p.first,
            last: p.last,
        }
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
    /// Pieces labelled by continuity (step 7, [`crate::assign::links`]), in the order they
    /// were linked (both runs of the step).
    pub linked: Vec<usize>,
    /// What the rigid check (step 8, [`rigid`]) changed.
    pub rigid: rigid::RigidChanges,
    /// Per piece, the network's evidence for its final label (the default for an
    /// unlabelled piece), for [`crate::calibration`]. `duration_s` and `crowding` are 0
    /// here (the assignment works in frames); the [`crate::Labeler`] fills them in.
    pub evidence: Vec<crate::calibration::Evidence>,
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
