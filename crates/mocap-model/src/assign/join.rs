//! Step 7: the pieces of each label joined into one trajectory.

use ndarray::{Array2, Array3, ArrayView3};

use super::{Assignment, GhostPolicy, Span};

/// Joined trajectories, one per label.
#[derive(Debug, Clone)]
pub struct Joined {
    /// Positions, frames x labels x 3 (NaN where no piece of the label has data).
    pub points: Array3<f32>,
    /// The piece each sample comes from (the most confident one when several), frames x
    /// labels, -1 where none.
    pub source: Array2<i64>,
}

/// Joins labelled pieces into one trajectory per label. Where several pieces of a label have data in one frame (ghost pairs kept
/// labelled), [`GhostPolicy::KeepBoth`] takes the most confident piece's sample and
/// [`GhostPolicy::Merge`] their mean.
pub fn join(
    points: ArrayView3<f32>,
    spans: &[Span],
    a: &Assignment,
    n_labels: usize,
    policy: GhostPolicy,
) -> Joined {
    let frames = points.shape()[0];
    let mut out = Array3::from_elem((frames, n_labels, 3), f32::NAN);
    let mut best = Array2::from_elem((frames, n_labels), f32::NEG_INFINITY);
    let mut count = Array2::<u32>::zeros((frames, n_labels));
    let mut source = Array2::<i64>::from_elem((frames, n_labels), -1);
    for (p, span) in spans.iter().enumerate() {
        let Some(l) = a.label.get(p).copied().flatten() else {
            continue;
        };
        if l >= n_labels || p >= points.shape()[1] {
            continue;
        }
        let conf = a.confidence[p];
        for f in span.first..=span.last.min(frames.saturating_sub(1)) {
            let v = [points[[f, p, 0]], points[[f, p, 1]], points[[f, p, 2]]];
            if !v.iter().all(|x| x.is_finite()) {
                continue;
            }
            let wins = conf > best[[f, l]];
            if wins {
                best[[f, l]] = conf;
                source[[f, l]] = p as i64;
            }
            match policy {
                GhostPolicy::KeepBoth => {
                    if wins {
                        for c in 0..3 {
                            out[[f, l, c]] = v[c];
                        }
                    }
                }
                GhostPolicy::Merge => {
                    let k = count[[f, l]] as f32;
                    for c in 0..3 {
                        let o = out[[f, l, c]];
                        out[[f, l, c]] = if k == 0.0 {
                            v[c]
                        } else {
                            (o * k + v[c]) / (k + 1.0)
                        };
                    }
                    count[[f, l]] += 1;
                }
            }
        }
    }
    Joined {
        points: out,
        source,
    }
}
