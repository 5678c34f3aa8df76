//! The labels again among the labelled markers.
//!
//! Labs add markers the set does not name: thigh and shank clusters, medial knee and
//! ankle markers, multi-segment foot markers; and every trial has ghosts. Each piece's
//! features come from its nearest markers, so a crowd of such markers around a knee gives
//! the knee's piece neighbours the network never saw in training, and labels go wrong (a
//! Plug-in Gait trial wearing 40 of them: 0.36 of its marker-frames right). After the
//! assignment, the pieces it left unlabelled that the network takes for no marker of the
//! set are *set aside*: removed from every piece's
//! neighbours (their samples hidden from the features, each window's own marker still read
//! from the trial), and the windows whose neighbours change run again, the set-aside
//! pieces' own too; the assignment is then made again, with every piece. The older
//! variant (`aside = "sure-extras"`) sets aside only such pieces of at least
//! `min_duration_s`, and runs only the other pieces' windows again.

use mocap_features::{Piece, Prepared};

use crate::assign::{Assignment, WindowRef};
use crate::error::Result;
use crate::settings::{ExtrasAside, ExtrasSettings};

use super::{Labeler, Passes, Solver};

/// Runs the pass (at most [`ExtrasSettings::passes`] times, each only when it sets aside
/// pieces the last did not) and returns the assignment it ends with (`assignment` itself
/// when the trial is not crowded) and the windows it ran again. `column[p]` is piece `p`'s
/// column in the prepared trial.
///
/// Each pass sets pieces aside ([`set_aside`]), hides them from the neighbours
/// ([`Passes::among`](super::Passes)), runs windows again and makes the assignment again;
/// with `keep_if_surer` it is undone when the labels are less sure after it. Which windows
/// run again: with [`ExtrasAside::Unlabelled`] those whose chosen neighbours change, the
/// set-aside pieces' own too; with [`ExtrasAside::SureExtras`] every window of the other
/// pieces (and a piece once set aside stays aside).
pub(super) fn passes(
    labeler: &Labeler,
    run: &mut Passes,
    solver: &Solver,
    mut assignment: Assignment,
    pieces: &[Piece],
    column: &[usize],
) -> Result<(Assignment, usize)> {
    let s = &labeler.settings.extras;
    let meta = labeler.model.meta();
    let spans: Vec<(usize, usize)> = pieces.iter().map(|p| (p.first, p.last)).collect();
    let min_frames = match s.aside {
        ExtrasAside::SureExtras => {
            ((s.min_duration_s * solver.resolved.rate).ceil() as usize).max(1)
        }
        ExtrasAside::Unlabelled => 1,
    };
    let mut hidden = vec![false; pieces.len()];
    let mut ran = 0;
    for _ in 0..s.passes {
        let unsure = mean_unlabelled_prob(
            &run.refs,
            &run.done,
            &run.probs,
            meta.architecture.classes,
            meta.n_markers(),
            pieces.len(),
        );
        let Some(mut aside) = set_aside(&assignment, &spans, &unsure, min_frames, s) else {
            break;
        };
        if s.aside == ExtrasAside::SureExtras {
            // Once set aside, a piece stays aside; a pass runs only for new ones.
            aside = aside.iter().zip(&hidden).map(|(a, h)| *a || *h).collect();
        }
        if aside == hidden {
            break;
        }
        let kept = s
            .keep_if_surer
            .then(|| (run.among.clone(), run.probs.clone()));
        let mut among = run.prepared.clone();
        hide(&mut among, &aside, column, &spans);
        let again: Vec<usize> = match s.aside {
            // The windows again, the set-aside pieces' own too (a marker of the set that
            // lost its label to a crowd is seen among the labelled markers alone): those
            // whose neighbours change; the others' features are the same.
            ExtrasAside::Unlabelled => changed_windows(run, &among)?,
            ExtrasAside::SureExtras => run
                .done
                .iter()
                .copied()
                .filter(|&i| !aside.get(run.refs[i].piece).copied().unwrap_or(true))
                .collect(),
        };
        run.among = Some(among);
        run.run(&again)?;
        ran += again.len();
        let next = run.solve(solver);
        if let Some((among, probs)) = kept {
            if labelled_evidence(&next, &spans) < labelled_evidence(&assignment, &spans) {
                // The labels are less sure without those pieces among the neighbours:
                // the pass is undone.
                run.among = among;
                run.probs = probs;
                break;
            }
        }
        hidden = aside;
        assignment = next;
    }
    Ok((assignment, ran))
}

/// The windows run so far whose features differ among `among` from those last computed
/// (among the neighbours the last pass used, or every point): those whose chosen
/// neighbours differ ([`mocap_features::FeatureExtractor::neighbours_among`]).
fn changed_windows(run: &mut Passes, among: &Prepared) -> Result<Vec<usize>> {
    let (mut before, mut now) = (Vec::new(), Vec::new());
    let mut changed = Vec::new();
    let last = run.among.as_ref().unwrap_or(&run.prepared);
    for &i in &run.done {
        let w = &run.wins[i];
        run.extractor
            .neighbours_among(&run.prepared, last, w, &mut before)?;
        run.extractor
            .neighbours_among(&run.prepared, among, w, &mut now)?;
        if before != now {
            changed.push(i);
        }
    }
    Ok(changed)
}

/// Per piece (of `n_pieces`), the mean probability of the class `unlabelled` over its
/// windows run so far (`done`, rows of `probs` of `classes` values); `None` for a piece
/// without windows run, or for a model without the class.
pub(super) fn mean_unlabelled_prob(
    refs: &[WindowRef],
    done: &[usize],
    probs: &[f32],
    classes: usize,
    unlabelled: usize,
    n_pieces: usize,
) -> Vec<Option<f64>> {
    let mut sum = vec![0f64; n_pieces];
    let mut count = vec![0usize; n_pieces];
    for &i in done {
        let p = refs[i].piece;
        if p < n_pieces && unlabelled < classes {
            sum[p] += f64::from(probs[i * classes + unlabelled]);
            count[p] += 1;
        }
    }
    (0..n_pieces)
        .map(|p| (count[p] > 0).then(|| sum[p] / count[p] as f64))
        .collect()
}

/// Which pieces to set aside, or `None` when the trial is not crowded enough for the
/// pass ([`ExtrasSettings`]): the pieces `assignment` left unlabelled, of at least
/// `min_frames` frames, whose windows give the unlabelled class a mean probability
/// (`unsure[p]`, [`mean_unlabelled_prob`]) of at least `s.min_prob`, when they hold at
/// least `s.min_share` of the labelled pieces' frames (a trial with a few ghosts is left
/// as it is).
pub(super) fn set_aside(
    assignment: &Assignment,
    spans: &[(usize, usize)],
    unsure: &[Option<f64>],
    min_frames: usize,
    s: &ExtrasSettings,
) -> Option<Vec<bool>> {
    let frames = |p: usize| (spans[p].1 + 1).saturating_sub(spans[p].0);
    let mut aside = vec![false; spans.len()];
    let (mut aside_frames, mut labelled_frames) = (0usize, 0usize);
    for p in 0..spans.len() {
        if assignment.label[p].is_some() {
            labelled_frames += frames(p);
        } else if frames(p) >= min_frames && unsure[p].is_some_and(|u| u >= s.min_prob) {
            aside[p] = true;
            aside_frames += frames(p);
        }
    }
    (labelled_frames > 0 && aside_frames as f64 >= s.min_share * labelled_frames as f64)
        .then_some(aside)
}

/// The labelled pieces' evidence: their vote shares weighted by their frames, summed.
fn labelled_evidence(a: &Assignment, spans: &[(usize, usize)]) -> f64 {
    a.label
        .iter()
        .zip(&a.confidence)
        .zip(spans)
        .filter(|((l, _), _)| l.is_some())
        .map(|((_, c), (f, l))| f64::from(*c) * (l + 1 - f) as f64)
        .sum()
}

/// Hides the set-aside pieces' samples (`column[p]`, frames `spans[p]`) from the features.
pub(super) fn hide(
    prepared: &mut Prepared,
    aside: &[bool],
    column: &[usize],
    spans: &[(usize, usize)],
) {
    let frames = prepared.frames();
    for (p, _) in aside.iter().enumerate().filter(|(_, a)| **a) {
        let c = column[p];
        for f in spans[p].0..=spans[p].1.min(frames.saturating_sub(1)) {
            for k in 0..3 {
                prepared.points[[f, c, k]] = f64::NAN;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array3;

    fn refs(of: &[usize]) -> Vec<WindowRef> {
        of.iter()
            .map(|&piece| WindowRef {
                piece,
                first: 0,
                last: 9,
            })
            .collect()
    }

    #[test]
    fn sure_long_unlabelled_pieces_are_set_aside_when_they_crowd_the_trial() {
        // Pieces 0-1 labelled (100 frames each); 2 unlabelled and sure it is no marker;
        // 3 unlabelled but unsure; 4 sure but short. Classes: 2 labels + unlabelled.
        let a = Assignment {
            label: vec![Some(0), Some(1), None, None, None],
            ..Assignment::default()
        };
        let spans = [(0, 99), (0, 99), (0, 59), (0, 99), (0, 4)];
        let r = refs(&[0, 1, 2, 2, 3, 4]);
        #[rustfmt::skip]
        let probs = [
            0.9, 0.05, 0.05,
            0.1, 0.8, 0.1,
            0.1, 0.1, 0.8,
            0.2, 0.2, 0.6, // piece 2: mean 0.7
            0.5, 0.2, 0.3, // piece 3: 0.3
            0.0, 0.0, 1.0, // piece 4: sure, 5 frames
        ];
        let done: Vec<usize> = (0..6).collect();
        let unsure = mean_unlabelled_prob(&r, &done, &probs, 3, 2, 5);
        assert!((unsure[2].unwrap() - 0.7).abs() < 1e-6, "{unsure:?}");
        let s = ExtrasSettings::default();
        let aside = set_aside(&a, &spans, &unsure, 10, &s).unwrap();
        assert_eq!(aside, vec![false, false, true, false, false]);
        // 60 frames set aside against 200 labelled: under a share of 0.5, no pass.
        let strict = ExtrasSettings {
            min_share: 0.5,
            ..s
        };
        assert!(set_aside(&a, &spans, &unsure, 10, &strict).is_none());
        // A piece without windows run has no mean, and is not set aside.
        assert_eq!(
            mean_unlabelled_prob(&r, &done[..2], &probs, 3, 2, 5)[2],
            None
        );
    }

    #[test]
    fn the_unlabelled_pieces_are_set_aside_when_they_hold_the_share() {
        // Pieces 0 and 2 labelled (100 + 50 frames); 1, 3 and 4 unlabelled (10, 5 and 20
        // frames), 4 with windows that want a label of the set.
        let a = Assignment {
            label: vec![Some(0), None, Some(1), None, None],
            ..Assignment::default()
        };
        let spans = [(0, 99), (0, 9), (50, 99), (3, 7), (0, 19)];
        let unsure = [Some(0.0), Some(0.9), Some(0.1), Some(0.6), Some(0.3)];
        let s = |min_prob, min_share| ExtrasSettings {
            min_prob,
            min_share,
            ..ExtrasSettings::default()
        };
        // 15 frames against 150 labelled: a share of 0.1.
        assert_eq!(
            set_aside(&a, &spans, &unsure, 1, &s(0.5, 0.1)),
            Some(vec![false, true, false, true, false])
        );
        assert_eq!(set_aside(&a, &spans, &unsure, 1, &s(0.5, 0.11)), None);
        // Every unlabelled piece at a least probability of 0.
        assert_eq!(
            set_aside(&a, &spans, &unsure, 1, &s(0.0, 0.1)),
            Some(vec![false, true, false, true, true])
        );
        // Nothing labelled: nothing to see the others among.
        let none = Assignment {
            label: vec![None; 5],
            ..Assignment::default()
        };
        assert_eq!(set_aside(&none, &spans, &unsure, 1, &s(0.0, 0.0)), None);
    }

    #[test]
    fn evidence_is_the_labelled_pieces_vote_shares_times_frames() {
        let a = Assignment {
            label: vec![Some(0), None, Some(1)],
            confidence: vec![0.5, 0.9, 1.0],
            ..Assignment::default()
        };
        // 0.5 x 100 frames + 1.0 x 10 frames; the unlabelled piece does not count.
        let e = labelled_evidence(&a, &[(0, 99), (0, 99), (5, 14)]);
        assert!((e - 60.0).abs() < 1e-9, "{e}");
    }

    #[test]
    fn hidden_pieces_are_missing_to_the_features_and_the_rest_is_kept() {
        let mut prepared = Prepared {
            points: Array3::from_elem((20, 3, 3), 1.0),
            rate: 100.0,
            labels: vec!["a".into(), "b".into(), "c".into()],
            unit_scale: 0.001,
            body: None,
        };
        // Piece 1 lives in column 2, frames 5-9.
        hide(&mut prepared, &[false, true], &[0, 2], &[(0, 19), (5, 9)]);
        for f in 0..20 {
            assert!(prepared.pos(f, 0).is_some());
            assert!(prepared.pos(f, 1).is_some());
            assert_eq!(
                prepared.pos(f, 2).is_none(),
                (5..=9).contains(&f),
                "frame {f}"
            );
        }
    }
}
