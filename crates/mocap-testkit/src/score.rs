//! How well a label run named a labelled trial's own markers.

use mocap_model::Labelled;

/// The share of the marker-frames of `set`'s markers (the points of the labelled input
/// whose label `truth[point]` is in `set`) whose piece took that label; 0 when there is
/// none.
pub fn label_accuracy(l: &Labelled, truth: &[String], set: &[String]) -> f64 {
    let (mut right, mut all) = (0usize, 0usize);
    for p in &l.pieces {
        let Some(t) = truth.get(p.source).filter(|t| set.contains(t)) else {
            continue;
        };
        let n = p.last + 1 - p.first;
        all += n;
        right += n * usize::from(p.name.as_ref() == Some(t));
    }
    if all == 0 {
        0.0
    } else {
        right as f64 / all as f64
    }
}
