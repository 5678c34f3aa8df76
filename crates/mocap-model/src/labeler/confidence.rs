//! What the labeller reports of each piece's label once the assignment is done: the
//! confidence (calibrated or the vote share), and, with the drop ghost policy, which
//! piece of a ghost pair keeps the label.

use mocap_features::Piece;

use crate::assign::Assignment;
use crate::calibration::Calibration;

/// Frames of a piece.
fn frames(p: &Piece) -> f64 {
    (p.last + 1).saturating_sub(p.first) as f64
}

/// [`crate::assign::GhostPolicy::Drop`]: of every ghost pair, the piece with less
/// evidence (confidence x frames) loses its label.
pub(super) fn drop_weaker_ghosts(assignment: &mut Assignment, pieces: &[Piece]) {
    let weight = |p: usize| assignment.confidence[p] as f64 * frames(&pieces[p]);
    let weaker: Vec<usize> = assignment
        .ghosts
        .iter()
        .map(|&(a, b)| if weight(b) > weight(a) { a } else { b })
        .collect();
    for p in weaker {
        assignment.label[p] = None;
    }
}

/// Fills in the evidence's durations (at `rate` Hz) and the trial's crowding, and returns
/// per piece the confidence reported: `calibration`'s probability for a labelled piece
/// when there is one, else the assignment's vote share.
pub(super) fn reported(
    calibration: Option<&Calibration>,
    assignment: &mut Assignment,
    pieces: &[Piece],
    rate: f64,
) -> Vec<f32> {
    let all: f64 = pieces.iter().map(frames).sum();
    let labelled: f64 = pieces
        .iter()
        .zip(&assignment.label)
        .filter(|(_, l)| l.is_some())
        .map(|(p, _)| frames(p))
        .sum();
    let crowding = if labelled > 0.0 { all / labelled } else { 1.0 };
    for (e, p) in assignment.evidence.iter_mut().zip(pieces) {
        e.duration_s = (frames(p) / rate) as f32;
        e.crowding = crowding as f32;
    }
    match calibration {
        Some(cal) => assignment
            .label
            .iter()
            .zip(&assignment.evidence)
            .zip(&assignment.confidence)
            .map(|((l, e), &c)| if l.is_some() { cal.probability(e) } else { c })
            .collect(),
        None => assignment.confidence.clone(),
    }
}
