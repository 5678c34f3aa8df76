//! Hand-made probability tables with known answers.

use ndarray::Array3;

use super::*;

const T: usize = 10;
const STEP: usize = 5;

/// Windows of length T every STEP frames over each span (last partial window kept), with
/// probabilities from `p(piece, window_first)`.
fn tables(
    spans: &[Span],
    width: usize,
    p: impl Fn(usize, usize) -> Vec<f32>,
) -> (Vec<WindowRef>, Vec<f32>) {
    let mut ws = Vec::new();
    let mut probs = Vec::new();
    for (i, s) in spans.iter().enumerate() {
        let mut f = s.first;
        loop {
            let last = (f + T - 1).min(s.last);
            ws.push(WindowRef {
                piece: i,
                first: f,
                last,
            });
            let row = p(i, f);
            assert_eq!(row.len(), width);
            probs.extend(row);
            if last == s.last {
                break;
            }
            f += STEP;
        }
    }
    (ws, probs)
}

/// A row with `p` on the given labels and the rest spread evenly.
fn row(width: usize, peaks: &[(usize, f32)]) -> Vec<f32> {
    let used: f32 = peaks.iter().map(|x| x.1).sum();
    let rest = (1.0 - used) / (width - peaks.len()) as f32;
    let mut r = vec![rest; width];
    for &(l, p) in peaks {
        r[l] = p;
    }
    r
}

/// Points: piece i at (1000 i, 0, frame), present on its span.
fn points(frames: usize, spans: &[Span]) -> Array3<f32> {
    let mut pts = Array3::from_elem((frames, spans.len(), 3), f32::NAN);
    for (i, s) in spans.iter().enumerate() {
        for f in s.first..=s.last {
            pts[[f, i, 0]] = 1000.0 * i as f32;
            pts[[f, i, 1]] = 0.0;
            pts[[f, i, 2]] = f as f32;
        }
    }
    pts
}

fn sp(first: usize, last: usize) -> Span {
    Span { first, last }
}

const C4: Classes = Classes {
    labels: 4,
    unlabelled_class: false,
};

#[test]
fn coverage_averages_covering_windows() {
    let spans = [sp(0, 19)];
    // Windows start at 0, 5, 10 (10..19): probability of label 0 = 0.1, 0.5, 0.9.
    let (ws, pr) = tables(&spans, 4, |_, f| row(4, &[(0, 0.1 + 0.08 * f as f32)]));
    let cov = Coverage::new(1, &ws, &pr, 4);
    let p0 = |f| cov.at(0, f).unwrap()[0];
    assert!((p0(2) - 0.1).abs() < 1e-6);
    assert!((p0(7) - 0.3).abs() < 1e-6); // windows 0 and 5
    assert!((p0(12) - 0.7).abs() < 1e-6); // windows 5 and 10
    assert!((p0(19) - 0.9).abs() < 1e-6);
    assert!(cov.at(0, 20).is_none());
}

#[test]
fn clear_case_and_key_frames() {
    let spans = [sp(0, 99), sp(0, 99), sp(20, 79)];
    let (ws, pr) = tables(&spans, 4, |i, _| row(4, &[(i, 0.85)]));
    let pts = points(100, &spans);
    let a = assign(pts.view(), &spans, &ws, &pr, C4, &AssignSettings::default());
    assert_eq!(a.label, vec![Some(0), Some(1), Some(2)]);
    assert!(
        a.confidence.iter().all(|&c| (c - 0.85).abs() < 1e-5),
        "{:?}",
        a.confidence
    );
    // Key frames 0, 20, 80 -> three segments.
    assert_eq!(a.frames.segments.first, vec![0, 20, 80]);
    assert_eq!(a.frames.segments.last, vec![19, 79, 99]);
    assert_eq!(a.frames.at(50).len(), 3);
    assert_eq!(a.frames.at(10).len(), 2);
    assert!(a.frames.at(100).is_empty());
}

#[test]
fn hungarian_resolves_competition_without_duplicates() {
    // Both pieces prefer label 0; the sum of logs is best with piece 1 on label 1.
    let spans = [sp(0, 49), sp(0, 49)];
    let (ws, pr) = tables(&spans, 4, |i, _| {
        if i == 0 {
            row(4, &[(0, 0.6), (1, 0.1)])
        } else {
            row(4, &[(0, 0.5), (1, 0.4)])
        }
    });
    let pts = points(50, &spans);
    let a = assign(pts.view(), &spans, &ws, &pr, C4, &AssignSettings::default());
    assert_eq!(a.label, vec![Some(0), Some(1)]);
    for f in 0..50 {
        let at = a.frames.at(f);
        let mut ls: Vec<_> = at.iter().filter_map(|x| x.1.label).collect();
        ls.sort();
        ls.dedup();
        assert_eq!(ls.len(), at.len(), "a label used twice at frame {f}");
    }
}

#[test]
fn swap_is_followed() {
    // Two tracker trajectories swapped at frame 50, split into four pieces: 0 and 3 are
    // marker 0, 1 and 2 are marker 1. The network is unsure (0.55 / 0.35).
    let spans = [sp(0, 49), sp(0, 49), sp(50, 99), sp(50, 99)];
    let truth = [0, 1, 1, 0];
    let (ws, pr) = tables(&spans, 4, |i, _| {
        row(4, &[(truth[i], 0.55), (1 - truth[i], 0.35)])
    });
    let pts = points(100, &spans);
    let a = assign(pts.view(), &spans, &ws, &pr, C4, &AssignSettings::default());
    assert_eq!(a.label, vec![Some(0), Some(1), Some(1), Some(0)]);
    let joined = join(pts.view(), &spans, &a, 4, GhostPolicy::KeepBoth).points;
    // Label 0 = piece 0 then piece 3.
    assert_eq!(joined[[10, 0, 0]], 0.0);
    assert_eq!(joined[[60, 0, 0]], 3000.0);
    assert_eq!(joined[[60, 1, 0]], 2000.0);
    assert!(joined[[60, 2, 0]].is_nan());
}

#[test]
fn extraneous_pieces_stay_unlabelled() {
    // Piece 2 is a stray reflection: flat probabilities below min_prob. Piece 3 is
    // confidently "unlabelled" by the model's unlabelled class.
    let c = Classes {
        labels: 12,
        unlabelled_class: true,
    };
    let spans = [sp(0, 59), sp(0, 59), sp(10, 40), sp(30, 59)];
    let (ws, pr) = tables(&spans, 13, |i, _| match i {
        0 => row(13, &[(0, 0.9)]),
        1 => row(13, &[(1, 0.9)]),
        2 => vec![1.0 / 13.0; 13],
        _ => row(13, &[(12, 0.7), (2, 0.2)]),
    });
    let pts = points(60, &spans);
    let a = assign(pts.view(), &spans, &ws, &pr, c, &AssignSettings::default());
    assert_eq!(a.label, vec![Some(0), Some(1), None, None]);
    // More pieces than labels: rows > labels still works (dummy columns).
    let c2 = Classes {
        labels: 2,
        unlabelled_class: false,
    };
    let spans = [sp(0, 29); 5];
    let (ws, pr) = tables(&spans, 2, |i, _| {
        if i < 2 {
            row(2, &[(i, 0.95)])
        } else {
            vec![0.5, 0.5]
        }
    });
    let pts = points(30, &spans);
    let a = assign(pts.view(), &spans, &ws, &pr, c2, &AssignSettings::default());
    assert_eq!(a.label[..2], [Some(0), Some(1)]);
    assert_eq!(a.label[2..], [None, None, None]);
}

#[test]
fn label_missing_for_a_while_is_joined_with_a_gap() {
    // Marker 2 is occluded in frames 40..=59: two pieces, joined with NaN in between.
    let spans = [sp(0, 99), sp(0, 99), sp(0, 39), sp(60, 99)];
    let truth = [0, 1, 2, 2];
    let (ws, pr) = tables(&spans, 4, |i, _| row(4, &[(truth[i], 0.8)]));
    let pts = points(100, &spans);
    let a = assign(pts.view(), &spans, &ws, &pr, C4, &AssignSettings::default());
    assert_eq!(a.label, vec![Some(0), Some(1), Some(2), Some(2)]);
    assert!(a.ghosts.is_empty() && a.demoted.is_empty());
    let j = join(pts.view(), &spans, &a, 4, GhostPolicy::KeepBoth).points;
    assert_eq!(j[[10, 2, 0]], 2000.0);
    assert!(j[[50, 2, 0]].is_nan());
    assert_eq!(j[[70, 2, 0]], 3000.0);
}

#[test]
fn ghosts_are_kept_or_merged() {
    // Piece 1 is a ghost of piece 0 (2 mm away) in frames 20..=49; within those frames
    // the Hungarian gives it another label, but its vote over its own frames is label 0
    // only if its frames outside the overlap dominate: here it lives 20..=79 and piece 0
    // ends at 49, so the vote gives both label 0.
    let spans = [sp(0, 49), sp(20, 79)];
    let (ws, pr) = tables(&spans, 4, |_, _| row(4, &[(0, 0.8), (1, 0.12)]));
    let mut pts = points(80, &spans);
    for f in 20..=79 {
        pts[[f, 1, 0]] = 2.0;
    }
    let a = assign(pts.view(), &spans, &ws, &pr, C4, &AssignSettings::default());
    assert_eq!(a.label, vec![Some(0), Some(0)]);
    assert_eq!(a.ghosts, vec![(0, 1)]);
    let kj = join(pts.view(), &spans, &a, 4, GhostPolicy::KeepBoth);
    assert_eq!(kj.source[[30, 0]], 0);
    assert_eq!(kj.source[[60, 0]], 1);
    let keep = kj.points;
    let merge = join(pts.view(), &spans, &a, 4, GhostPolicy::Merge).points;
    assert_eq!(merge[[30, 0, 0]], 1.0);
    assert!(keep[[30, 0, 0]] == 0.0 || keep[[30, 0, 0]] == 2.0);
    assert_eq!(keep[[60, 0, 0]], 2.0);
    // The same pieces far apart are a real duplicate: the weaker one loses label 0.
    let far = points(80, &spans);
    let b = assign(far.view(), &spans, &ws, &pr, C4, &AssignSettings::default());
    assert!(b.ghosts.is_empty());
    assert_eq!(b.label[0], Some(0));
    assert_ne!(b.label[1], Some(0));
    assert_eq!(b.demoted, vec![1]);
}

#[test]
fn a_short_sure_duplicate_does_not_take_a_long_trajectory_label() {
    // A (0..=199) is label 0 at 0.7; B (50..=69), 20 mm away (not a ghost by distance),
    // is label 0 at 0.95. A has the evidence (0.7 x 200 frames against 0.95 x 20): B
    // loses the label, A keeps it over all its frames.
    let spans = [sp(0, 199), sp(50, 69)];
    let (ws, pr) = tables(&spans, 4, |i, _| {
        if i == 0 {
            row(4, &[(0, 0.7), (1, 0.1)])
        } else {
            row(4, &[(0, 0.95), (2, 0.02)])
        }
    });
    let mut pts = points(200, &spans);
    for f in 50..=69 {
        pts[[f, 1, 0]] = pts[[f, 0, 0]] + 20.0;
        pts[[f, 1, 1]] = pts[[f, 0, 1]];
        pts[[f, 1, 2]] = pts[[f, 0, 2]];
    }
    let a = assign(pts.view(), &spans, &ws, &pr, C4, &AssignSettings::default());
    assert!(a.ghosts.is_empty());
    assert_eq!(a.label[0], Some(0));
    assert_ne!(a.label[1], Some(0));
    assert_eq!(a.demoted, vec![1]);
}

#[test]
fn duplicate_is_resolved_by_resolving_segments() {
    // A (0..=99) is surely label 0. B (40..=160) looks like 0 too but second-best is 1.
    // Alone in 100..=160 B takes 0; the vote makes it a duplicate of A; B is banned from 0
    // and re-solved to label 1.
    let spans = [sp(0, 99), sp(40, 160)];
    let (ws, pr) = tables(&spans, 4, |i, _| {
        if i == 0 {
            row(4, &[(0, 0.9), (1, 0.02)])
        } else {
            row(4, &[(0, 0.6), (1, 0.3)])
        }
    });
    let pts = points(161, &spans);
    let a = assign(pts.view(), &spans, &ws, &pr, C4, &AssignSettings::default());
    assert_eq!(a.label, vec![Some(0), Some(1)]);
    assert_eq!(a.demoted, vec![1]);
    assert!(a.rounds >= 1);
    // With no rounds allowed the loser is simply unlabelled.
    let s = AssignSettings {
        max_rounds: 0,
        ..Default::default()
    };
    let b = assign(pts.view(), &spans, &ws, &pr, C4, &s);
    assert_eq!(b.label, vec![Some(0), None]);
}

/// Three left/right pairs (labels 2k left, 2k+1 right) standing 0.2-0.3 m apart along +Y;
/// the network swaps pair 2 (0.6 on the mirrored label, 0.3 on the right one).
fn three_pairs(frames: usize) -> (Array3<f32>, Vec<Span>) {
    let mut pts = Array3::from_elem((frames, 6, 3), f32::NAN);
    for f in 0..frames {
        for k in 0..3 {
            let half = 0.1 + 0.05 * k as f32;
            for (p, y) in [(2 * k, half), (2 * k + 1, -half)] {
                pts[[f, p, 0]] = 0.01 * f as f32;
                pts[[f, p, 1]] = y;
                pts[[f, p, 2]] = 0.4 * k as f32;
            }
        }
    }
    (pts, vec![sp(0, frames - 1); 6])
}

#[test]
fn bilateral_check_unswaps_a_mirrored_pair() {
    let c6 = Classes {
        labels: 6,
        unlabelled_class: false,
    };
    let (pts, spans) = three_pairs(60);
    let swapped = |i: usize| if i >= 4 { i ^ 1 } else { i };
    let (ws, pr) = tables(&spans, 6, |i, _| {
        if i >= 4 {
            row(6, &[(swapped(i), 0.6), (i, 0.3)])
        } else {
            row(6, &[(i, 0.9)])
        }
    });
    let sides = Sides {
        pairs: vec![(0, 1), (2, 3), (4, 5)],
        half_window: 5,
        margin: 0.03,
    };
    let s = AssignSettings::default();
    let fixed = assign_with_sides(pts.view(), &spans, &ws, &pr, c6, &sides, &s);
    assert_eq!(fixed.label, (0..6).map(Some).collect::<Vec<_>>());
    // Without the check (or the pairs) the network's swap stands.
    let mut off = s;
    off.sides.enabled = false;
    let kept = assign_with_sides(pts.view(), &spans, &ws, &pr, c6, &sides, &off);
    assert_eq!(
        kept.label,
        (0..6).map(|i| Some(swapped(i))).collect::<Vec<_>>()
    );
    let plain = assign(pts.view(), &spans, &ws, &pr, c6, &s);
    assert_eq!(plain.label, kept.label);
    // A network sure of its (wrong) labels is not overruled: mirrored label below
    // MIN_MIRROR_PROB.
    let (ws, pr) = tables(&spans, 6, |i, _| {
        if i >= 4 {
            row(6, &[(swapped(i), 0.97), (i, 0.01)])
        } else {
            row(6, &[(i, 0.9)])
        }
    });
    let sure = assign_with_sides(pts.view(), &spans, &ws, &pr, c6, &sides, &s);
    assert_eq!(sure.label, kept.label);
}
