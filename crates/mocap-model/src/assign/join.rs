//! Step 9: the pieces of each label joined into one trajectory.

use ndarray::{Array2, Array3, ArrayView3};

use super::{Assignment, GhostPolicy, Span, Tracks};

/// Joined trajectories, one per label.
#[derive(Debug, Clone)]
pub struct Joined {
    /// Positions, frames x labels x 3 (NaN where no piece of the label has data).
    pub points: Array3<f32>,
    /// The piece each sample comes from (the most confident one when several), frames x
    /// labels, -1 where none.
    pub source: Array2<i64>,
}

/// Joins labelled pieces into one trajectory per label. Where several pieces of a label
/// have data in one frame (ghost pairs kept labelled), [`GhostPolicy::KeepBoth`] takes
/// the most confident piece's sample and [`GhostPolicy::Merge`] their mean. `points` is
/// frames x pieces x 3 (one column per piece, [`Tracks::dense`]).
pub fn join(
    points: ArrayView3<f32>,
    spans: &[Span],
    a: &Assignment,
    n_labels: usize,
    policy: GhostPolicy,
) -> Joined {
    join_tracks(&Tracks::dense(points, spans), a, n_labels, policy)
}

/// [`join`] with the pieces read through `tracks`.
pub fn join_tracks(
    tracks: &Tracks,
    a: &Assignment,
    n_labels: usize,
    policy: GhostPolicy,
) -> Joined {
    let frames = tracks.frames();
    let mut out = Array3::from_elem((frames, n_labels, 3), f32::NAN);
    let mut source = Array2::<i64>::from_elem((frames, n_labels), -1);
    let mut one = JoinedLabel::default();
    for l in 0..n_labels {
        one.join(tracks, a, l, policy);
        for f in 0..frames {
            for c in 0..3 {
                out[[f, l, c]] = one.points[f][c];
            }
            source[[f, l]] = one.source[f];
        }
    }
    Joined {
        points: out,
        source,
    }
}

/// One label's joined trajectory ([`join`] for a single label, with frames-long buffers
/// that the next label reuses): what the labelled trial is written from, one label at a
/// time.
#[derive(Debug, Clone, Default)]
pub struct JoinedLabel {
    /// Position per frame (NaN where no piece of the label has data).
    pub points: Vec<[f32; 3]>,
    /// The piece each sample comes from (the most confident one when several), -1 where
    /// none.
    pub source: Vec<i64>,
    best: Vec<f32>,
    count: Vec<u32>,
}

impl JoinedLabel {
    /// Joins the pieces that `a` labels `l` (the same samples and sources as label `l`
    /// of [`join_tracks`]).
    pub fn join(&mut self, tracks: &Tracks, a: &Assignment, l: usize, policy: GhostPolicy) {
        let frames = tracks.frames();
        self.points.clear();
        self.points.resize(frames, [f32::NAN; 3]);
        self.source.clear();
        self.source.resize(frames, -1);
        self.best.clear();
        self.best.resize(frames, f32::NEG_INFINITY);
        self.count.clear();
        self.count.resize(frames, 0);
        for (p, span) in tracks.spans().iter().enumerate() {
            if a.label.get(p).copied().flatten() != Some(l) || tracks.column(p).is_none() {
                continue;
            }
            let conf = a.confidence[p];
            for f in span.first..=span.last.min(frames.saturating_sub(1)) {
                let Some(v) = tracks.raw(f, p) else {
                    continue;
                };
                if !v.iter().all(|x| x.is_finite()) {
                    continue;
                }
                let wins = conf > self.best[f];
                if wins {
                    self.best[f] = conf;
                    self.source[f] = p as i64;
                }
                let o = &mut self.points[f];
                match policy {
                    GhostPolicy::KeepBoth => {
                        if wins {
                            *o = v;
                        }
                    }
                    GhostPolicy::Merge => {
                        let k = self.count[f] as f32;
                        for c in 0..3 {
                            o[c] = if k == 0.0 {
                                v[c]
                            } else {
                                (o[c] * k + v[c]) / (k + 1.0)
                            };
                        }
                        self.count[f] += 1;
                    }
                }
            }
        }
    }
}
