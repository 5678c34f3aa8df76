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
mod settle;
pub mod sides;
pub mod solve;
mod template;
mod tracks;
mod types;

pub use coverage::Coverage;
pub use join::{join, join_tracks, JoinFrames, Joined, JoinedSample};
pub use segments::Segments;
pub use settings::{AssignSettings, GhostPolicy, LinkThresholds, RigidThresholds};
pub use sides::Sides;
pub use solve::Choice;
pub use template::{Template, TemplateError};
pub use tracks::Tracks;
pub(crate) use types::{dist, mean_distance, pieces_by_label};
pub use types::{Assignment, Classes, FrameAssignment, Span, WindowRef};

use ndarray::ArrayView3;

use settle::State;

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

/// Runs steps 1-5 and, when `s.sides.enabled` is on and `sides` has at least two pairs, the
/// bilateral check ([`sides`]): pieces found on the wrong side of the body, whose mirrored
/// label has a mean probability of at least `s.sides.min_mirror_prob`, get their
/// left/right probabilities exchanged and their segments solved again, then the vote and
/// duplicate check run again (at most `s.sides.passes` such passes; a piece is mirrored at most once).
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
        None,
        s,
    )
}

/// [`assign_with_sides`] with the pieces' samples read through `tracks` (their spans are
/// `tracks.spans()`): the same assignment as with one column per piece, from an array
/// of one column per trajectory (each holding its pieces). `template`: a static trial's
/// distances in the trial's unit, for the rigid check ([`rigid::check`]).
pub fn assign_tracks(
    tracks: Tracks,
    windows: &[WindowRef],
    probs: &[f32],
    classes: Classes,
    sides: &Sides,
    template: Option<&Template>,
    s: &AssignSettings,
) -> Assignment {
    let spans = tracks.spans();
    let width = classes.width();
    let n = spans.len();
    // The per-frame coverage is only needed to average over the segments.
    let segments = Segments::new(spans, &Coverage::new(n, windows, probs, width));
    let mut st = State::new(n);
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
    if s.sides.enabled && sides.pairs.len() >= 2 {
        let mirror = sides.mirror_map(classes.labels);
        let mut mirrored = vec![false; n];
        for _ in 0..s.sides.passes {
            let mut wrong = sides::wrong_side(&tracks, &st.label, sides, &s.sides, &mirrored);
            // Only where the network itself gave the mirrored label some weight.
            wrong.retain(|&p| {
                st.label[p].is_some_and(|l| {
                    fa.segments.mean_prob(p, mirror[l], width) >= s.sides.min_mirror_prob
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
    let mut linked = links::link(
        &tracks,
        &mut st.label,
        &mut st.conf,
        classes.labels,
        &s.links,
    );
    let mut rigid = rigid::RigidChanges::default();
    if s.rigid.settings.enabled {
        let segs = &fa.segments;
        let thresholds = s.rigid;
        let before = st.label.clone();
        // Each round learns the distances again from the labels the last one left.
        for _ in 0..thresholds.settings.rounds {
            let changes = rigid::check(
                &tracks,
                &mut st.label,
                &mut st.conf,
                classes.labels,
                thresholds,
                template,
                |p, l| segs.mean_prob(p, l, width),
            );
            rigid.static_agreement = rigid.static_agreement.or(changes.static_agreement);
            if changes.rejected.is_empty() && changes.relabelled.is_empty() {
                break;
            }
            linked.extend(links::link(
                &tracks,
                &mut st.label,
                &mut st.conf,
                classes.labels,
                &s.links,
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
    let mut means = vec![0f64; width];
    let evidence = (0..n)
        .map(|p| match st.label[p] {
            Some(l) => {
                fa.segments.mean_probs(p, width, &mut means);
                let rival = (0..width)
                    .filter(|&c| c != l)
                    .map(|c| means[c])
                    .fold(0f64, f64::max);
                crate::calibration::Evidence {
                    vote: st.conf[p],
                    mean_prob: means[l] as f32,
                    rival_prob: rival as f32,
                    contest: fa.segments.contest(p, l, width) as f32,
                    duration_s: 0.0,
                    crowding: 0.0,
                }
            }
            None => crate::calibration::Evidence::default(),
        })
        .collect();
    // The segments' probabilities served the steps above; the result keeps the choices.
    fa.segments.probs = Vec::new();
    Assignment {
        label: st.label,
        confidence: st.conf,
        frames: fa,
        ghosts,
        demoted: st.demoted,
        rounds: st.rounds,
        linked,
        rigid,
        evidence,
    }
}

#[cfg(test)]
mod tests;
