//! Step 8: the trial's own rigid structure checks the labels.
//!
//! Markers on one body segment keep their distances: over a trial, the distance between
//! RASI and LPSI, or between a wrist bar's two ends, varies by a few millimetres. The
//! network labels each piece from a window of its neighbourhood; when many markers are
//! hidden at once it can give a piece a label whose segment partners are nowhere near
//! the distances the rest of the trial shows, or leave a piece unlabelled that fits one
//! free label exactly. This step learns the distances from the trial's own labels and
//! uses them, as labelling skeletons in tracking software do, but with no template:
//!
//! 1. **Distances.** For every pair of labels seen together in at least
//!    [`RigidSettings::min_pair_samples`] of [`RigidSettings::pair_frames`] sampled frames, the median distance and the
//!    spread (median absolute deviation x 1.4826). Pairs at most `max_distance` apart whose
//!    spread is at most `spread`, and whose third quartile of deviation is at most
//!    [`RigidSettings::quartile_spread`] x `spread`, are *rigid*; each label's rigid partners are its
//!    checks.
//! 2. **Fit.** A piece fits a label at a sampled frame and partner when its distance to
//!    the partner's piece there is within `max(rigid_tolerance, 3 x spread)` of the
//!    median. Its fit is the share of such checks that pass (at most [`RigidSettings::samples`] frames of
//!    the piece are sampled, evenly).
//! 3. **Verify.** A labelled piece with at least [`RigidSettings::min_checks`] checks and a fit below
//!    [`RigidSettings::reject_fit`] loses its label (all such pieces at once, before anything is
//!    relabelled).
//! 4. **Relabel.** Unlabelled pieces of at least [`RigidSettings::min_frames`] frames, longest first,
//!    take a label that is free over all their frames, has at least [`RigidSettings::min_checks`] checks
//!    and a fit of at least [`RigidSettings::accept_fit`], and that the network gave a mean probability
//!    of at least [`RigidSettings::min_prob`]. Of several, the one the network found most probable among
//!    those whose fit is within [`RigidSettings::fit_margin`] of the best. A piece that follows an
//!    overlapping labelled (or longer) piece closely is its ghost and is skipped. A
//!    relabelled piece's
//!    confidence is the network's mean probability of its new label.
//!
//! The distances are learned from the labels as the earlier steps left them; one wrong
//! piece of a label is outvoted by the median of the right ones. A label the network got
//! wrong for most of the trial has no rigid partners and is left as it is. The caller
//! ([`crate::assign::assign_with_sides`]) runs the step up to [`RigidSettings::rounds`] times, linking
//! (step 7) after each, so the second round learns from the first's corrections.
//!
//! Measured on the five real Plug-in Gait trials with `mocap-label eval --occlude 5
//! --ghosts 3`, eval seeds 1-6: accuracy 0.926 without the step, 0.958 with it; clean
//! trials are unchanged (1.000), held-out synthetic ones gain (0.998 -> 1.000 clean).

pub use super::RigidThresholds;
use super::{dist, mean_distance, Span, Tracks};
#[cfg(doc)]
use crate::settings::RigidSettings;

const NONE: u32 = u32::MAX;

/// One rigid partner of a label: the partner label, the median distance and the
/// tolerance.
#[derive(Debug, Clone, Copy)]
struct Partner {
    label: usize,
    median: f32,
    tol: f32,
}

/// Which piece holds each label at each frame (the one with the most evidence, when a
/// ghost pair shares it).
struct Occupancy {
    n_labels: usize,
    frames: usize,
    piece: Vec<u32>,
}

impl Occupancy {
    fn new(frames: usize, n_labels: usize) -> Occupancy {
        Occupancy {
            n_labels,
            frames,
            piece: vec![NONE; frames * n_labels],
        }
    }

    fn get(&self, f: usize, l: usize) -> Option<usize> {
        let p = self.piece[f * self.n_labels + l];
        (p != NONE).then_some(p as usize)
    }

    fn set(&mut self, span: Span, l: usize, p: usize) {
        let v = p as u32;
        for f in span.first..=span.last.min(self.frames.saturating_sub(1)) {
            self.piece[f * self.n_labels + l] = v;
        }
    }

    /// Gives each labelled piece of `order` (lightest first) its label's frames, so the
    /// heaviest piece holds a frame that several share.
    fn fill(&mut self, spans: &[Span], label: &[Option<usize>], order: &[usize]) {
        for &p in order {
            if let Some(l) = label[p].filter(|&l| l < self.n_labels) {
                self.set(spans[p], l, p);
            }
        }
    }

    /// Whether no piece holds `l` in any frame of `span`.
    fn free(&self, span: Span, l: usize) -> bool {
        (span.first..=span.last.min(self.frames.saturating_sub(1)))
            .all(|f| self.piece[f * self.n_labels + l] == NONE)
    }
}

fn median(v: &mut [f32]) -> f32 {
    let k = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *m
}

/// Frames `first..=last` sampled evenly, at most `n` of them.
fn sampled(first: usize, last: usize, n: usize) -> impl Iterator<Item = usize> {
    let len = last + 1 - first;
    let stride = len.div_ceil(n.max(1)).max(1);
    (first..=last).step_by(stride)
}

/// The rigid partners of every label, from the occupancy.
fn partners(tracks: &Tracks, occ: &Occupancy, t: RigidThresholds) -> Vec<Vec<Partner>> {
    let nl = occ.n_labels;
    // Every label's point at the sampled frames (NaN where none), then each pair's
    // distances in one flat buffer: no allocation per frame or pair.
    let frames: Vec<usize> = if occ.frames > 0 {
        sampled(0, occ.frames - 1, t.settings.pair_frames).collect()
    } else {
        Vec::new()
    };
    let nan = [f32::NAN; 3];
    let mut pos = vec![nan; frames.len() * nl];
    for (i, &f) in frames.iter().enumerate() {
        for l in 0..nl {
            if let Some(x) = occ.get(f, l).and_then(|p| tracks.get(f, p)) {
                pos[i * nl + l] = [x[0] as f32, x[1] as f32, x[2] as f32];
            }
        }
    }
    let mut d: Vec<f32> = Vec::with_capacity(frames.len());
    let mut pairs: Vec<(usize, usize, f32, f64)> = Vec::new();
    for a in 0..nl {
        for b in a + 1..nl {
            d.clear();
            for row in pos.chunks_exact(nl) {
                let (x, y) = (row[a], row[b]);
                let dd =
                    ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt();
                if dd.is_finite() {
                    d.push(dd);
                }
            }
            if d.len() < t.settings.min_pair_samples {
                continue;
            }
            let m = median(&mut d);
            if m as f64 > t.max_distance {
                continue;
            }
            for x in d.iter_mut() {
                *x = (*x - m).abs();
            }
            let spread = median(&mut d) as f64 * 1.4826;
            let k = d.len() * 3 / 4;
            let (_, q3, _) = d.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
            if spread <= t.spread && (*q3 as f64) <= t.settings.quartile_spread * t.spread {
                pairs.push((a, b, m, spread));
            }
        }
    }
    let mut out: Vec<Vec<Partner>> = vec![Vec::new(); nl];
    for (a, b, median, spread) in pairs {
        let tol = t.tolerance.max(3.0 * spread) as f32;
        out[a].push(Partner {
            label: b,
            median,
            tol,
        });
        out[b].push(Partner {
            label: a,
            median,
            tol,
        });
    }
    out
}

/// (passed, checks) of piece `p` as label `l`: its distances to `l`'s rigid partners'
/// pieces (other than `p`) at sampled frames.
fn fit(
    tracks: &Tracks,
    occ: &Occupancy,
    partners: &[Partner],
    p: usize,
    span: Span,
    samples: usize,
) -> (usize, usize) {
    let (mut good, mut checks) = (0, 0);
    if span.is_empty() || partners.is_empty() {
        return (0, 0);
    }
    let last = span.last.min(occ.frames.saturating_sub(1));
    if last < span.first {
        return (0, 0);
    }
    for f in sampled(span.first, last, samples) {
        let Some(x) = tracks.get(f, p) else {
            continue;
        };
        for q in partners {
            let Some(o) = occ.get(f, q.label) else {
                continue;
            };
            if o == p {
                continue;
            }
            let Some(y) = tracks.get(f, o) else {
                continue;
            };
            checks += 1;
            if (dist(x, y) - q.median as f64).abs() <= q.tol as f64 {
                good += 1;
            }
        }
    }
    (good, checks)
}

/// Whether piece `p` follows, within `near` on average over their common frames,
/// an overlapping piece that is labelled or longer (so `p` is likely its ghost).
fn shadows(tracks: &Tracks, label: &[Option<usize>], p: usize, near: f64) -> bool {
    let spans = tracks.spans();
    let sp = spans[p];
    spans.iter().enumerate().any(|(q, sq)| {
        if q == p || !sq.overlaps(&sp) || (label[q].is_none() && sq.len() <= sp.len()) {
            return false;
        }
        let (lo, hi) = (sp.first.max(sq.first), sp.last.min(sq.last));
        mean_distance(tracks, p, q, lo, hi).is_some_and(|d| d < near)
    })
}

/// What the step changed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RigidChanges {
    /// Pieces that lost their label (step 3), whether or not they took another.
    pub rejected: Vec<usize>,
    /// Pieces that took a label (step 4), in the order they took it.
    pub relabelled: Vec<usize>,
    /// Pieces whose label, or lack of one, differs after all rounds of the step and the
    /// links that follow them from what it was before (set by the caller,
    /// [`crate::assign::assign_with_sides`]; [`check`] leaves it empty).
    pub changed: Vec<usize>,
}

/// Runs the step on `label` / `conf` (one entry per piece of `tracks`). `mean_prob(p, l)`
/// is the network's mean probability of label `l` for piece `p`. See the module docs for
/// what it does; it changes nothing when no pair of labels is rigid.
pub fn check(
    tracks: &Tracks,
    label: &mut [Option<usize>],
    conf: &mut [f32],
    n_labels: usize,
    t: RigidThresholds,
    mean_prob: impl Fn(usize, usize) -> f64,
) -> RigidChanges {
    let mut changes = RigidChanges::default();
    let spans = tracks.spans();
    let frames = tracks.frames();
    let n = spans.len().min(label.len()).min(conf.len());
    if n_labels == 0 || frames == 0 || n == 0 {
        return changes;
    }
    // Occupancy: the piece with the most evidence (confidence x frames) holds each frame.
    let mut order: Vec<usize> = (0..n).filter(|&p| label[p].is_some()).collect();
    order.sort_by(|&a, &b| {
        let wa = conf[a] as f64 * spans[a].len() as f64;
        let wb = conf[b] as f64 * spans[b].len() as f64;
        wa.total_cmp(&wb).then(b.cmp(&a))
    });
    let mut occ = Occupancy::new(frames, n_labels);
    occ.fill(spans, label, &order);
    let rigid = partners(tracks, &occ, t);
    if rigid.iter().all(|r| r.is_empty()) {
        return changes;
    }

    // Step 3: verify every labelled piece against the same occupancy.
    for p in 0..n {
        let Some(l) = label[p].filter(|&l| l < n_labels) else {
            continue;
        };
        let (good, checks) = fit(tracks, &occ, &rigid[l], p, spans[p], t.settings.samples);
        if checks >= t.settings.min_checks && (good as f64) < t.settings.reject_fit * checks as f64
        {
            changes.rejected.push(p);
        }
    }
    for &p in &changes.rejected {
        label[p] = None;
        conf[p] = 0.0;
    }
    if !changes.rejected.is_empty() {
        // The rejected pieces' frames go to the labels' other pieces (ghost partners).
        occ = Occupancy::new(frames, n_labels);
        occ.fill(spans, label, &order);
    }

    // Step 4: relabel, longest first.
    let mut pool: Vec<usize> = (0..n)
        .filter(|&p| label[p].is_none() && spans[p].len() >= t.settings.min_frames)
        .collect();
    pool.sort_by(|&a, &b| spans[b].len().cmp(&spans[a].len()).then(a.cmp(&b)));
    let mut cands: Vec<(f64, f64, usize)> = Vec::with_capacity(n_labels);
    for p in pool {
        if shadows(tracks, label, p, t.near) {
            continue;
        }
        cands.clear();
        for (l, partners) in rigid.iter().enumerate() {
            if partners.is_empty() {
                continue;
            }
            // Cheapest test first: the network's probability, then the frames, then the fit.
            let prob = mean_prob(p, l);
            if prob < t.settings.min_prob || !occ.free(spans[p], l) {
                continue;
            }
            let (good, checks) = fit(tracks, &occ, partners, p, spans[p], t.settings.samples);
            if checks < t.settings.min_checks {
                continue;
            }
            let f = good as f64 / checks as f64;
            if f >= t.settings.accept_fit {
                cands.push((f, prob, l));
            }
        }
        let Some(best) = cands.iter().map(|c| c.0).reduce(f64::max) else {
            continue;
        };
        let Some(&(_, prob, l)) = cands
            .iter()
            .filter(|c| c.0 >= best - t.settings.fit_margin)
            .max_by(|x, y| x.1.total_cmp(&y.1).then(y.2.cmp(&x.2)))
        else {
            continue;
        };
        label[p] = Some(l);
        conf[p] = prob as f32;
        occ.set(spans[p], l, p);
        changes.relabelled.push(p);
    }
    changes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assign::AssignSettings;

    /// The defaults, for a millimetre trial.
    fn t() -> RigidThresholds {
        AssignSettings::default().rigid
    }
    use ndarray::Array3;

    /// A piece: its frames and where it is at each.
    type Track<'a> = (Span, &'a dyn Fn(usize) -> [f64; 3]);

    /// Frames x pieces x 3, NaN outside each piece's span.
    fn points(frames: usize, pieces: &[Track]) -> Array3<f32> {
        let mut a = Array3::from_elem((frames, pieces.len(), 3), f32::NAN);
        for (p, (s, at)) in pieces.iter().enumerate() {
            for f in s.first..=s.last {
                let x = at(f);
                for c in 0..3 {
                    a[[f, p, c]] = x[c] as f32;
                }
            }
        }
        a
    }

    /// A body of four markers (labels 0-3) turning and walking over 200 frames, in mm.
    fn body(l: usize, f: usize) -> [f64; 3] {
        let local = [
            [0.0, 0.0, 0.0],
            [100.0, 0.0, 0.0],
            [0.0, 120.0, 0.0],
            [60.0, 60.0, 80.0],
        ];
        let (c, s) = ((f as f64 * 0.02).cos(), (f as f64 * 0.02).sin());
        let [x, y, z] = local[l];
        [5.0 * f as f64 + c * x - s * y, s * x + c * y, 900.0 + z]
    }

    /// A hand (label 4) circling the body, its distances to it changing all the time.
    fn hand(f: usize) -> [f64; 3] {
        let b = body(0, f);
        let a = f as f64 * 0.05;
        [
            b[0] + 300.0 * a.cos(),
            b[1] + 300.0 * a.sin() + 200.0,
            1200.0,
        ]
    }

    fn span(first: usize, last: usize) -> Span {
        Span { first, last }
    }

    #[test]
    fn a_label_its_partners_contradict_goes_to_the_piece_that_fits_it() {
        // Label 2's marker is seen as two pieces; the hand's middle piece was labelled 2
        // over the second (frames 140-179), which was left unlabelled.
        let b = |l: usize| move |f: usize| body(l, f);
        let (b0, b1, b2, b3) = (b(0), b(1), b(2), b(3));
        let pieces: Vec<Track> = vec![
            (span(0, 199), &b0),
            (span(0, 199), &b1),
            (span(0, 139), &b2),
            (span(140, 199), &b2),
            (span(0, 199), &b3),
            (span(0, 139), &hand),
            (span(140, 179), &hand),
            (span(180, 199), &hand),
        ];
        let pts = points(200, &pieces);
        let spans: Vec<Span> = pieces.iter().map(|p| p.0).collect();
        let mut label = vec![
            Some(0),
            Some(1),
            Some(2),
            None,
            Some(3),
            Some(4),
            Some(2),
            Some(4),
        ];
        let mut conf = vec![0.9f32; 8];
        conf[3] = 0.0;
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label,
            &mut conf,
            5,
            t(),
            |_, l| {
                if l == 2 {
                    0.3
                } else {
                    0.1
                }
            },
        );
        assert_eq!(ch.rejected, vec![6]);
        assert_eq!(ch.relabelled, vec![3]);
        assert_eq!(label[3], Some(2));
        assert_eq!(label[6], None, "the hand has no rigid partner to fit");
        assert!((conf[3] - 0.3).abs() < 1e-6, "the network's probability");
        // The right labels are untouched.
        for p in [0, 1, 2, 4, 5, 7] {
            assert!(label[p].is_some());
        }
    }

    #[test]
    fn a_ghost_of_the_piece_that_takes_a_label_stays_unlabelled() {
        let b = |l: usize| move |f: usize| body(l, f);
        let (b0, b1, b2, b3) = (b(0), b(1), b(2), b(3));
        let ghost = |f: usize| {
            let x = body(2, f);
            [x[0] + 8.0, x[1], x[2] + 5.0]
        };
        let pieces: Vec<Track> = vec![
            (span(0, 199), &b0),
            (span(0, 199), &b1),
            (span(0, 99), &b2),
            (span(100, 199), &b2),
            (span(120, 150), &ghost),
            (span(0, 199), &b3),
        ];
        let pts = points(200, &pieces);
        let spans: Vec<Span> = pieces.iter().map(|p| p.0).collect();
        let mut label = vec![Some(0), Some(1), Some(2), None, None, Some(3)];
        let mut conf = vec![0.9f32, 0.9, 0.9, 0.0, 0.0, 0.9];
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label,
            &mut conf,
            4,
            t(),
            |_, _| 0.2,
        );
        assert!(ch.rejected.is_empty());
        assert_eq!(
            ch.relabelled,
            vec![3],
            "the longer piece first; its ghost is skipped"
        );
        assert_eq!(label[4], None);
    }

    #[test]
    fn a_pose_held_in_most_frames_does_not_make_a_moving_pair_rigid() {
        // Labels 0 and 1 keep 200 mm for 130 of 200 frames, then 1 swings 60 mm away:
        // the median absolute deviation is 0, the third quartile is not, so the pair is
        // not rigid and the swinging piece keeps its label.
        let still = |_: usize| [0.0, 0.0, 1000.0];
        let swing = |f: usize| {
            let d = if f < 130 { 200.0 } else { 260.0 };
            [d, 0.0, 1000.0]
        };
        let pieces: Vec<Track> = vec![
            (span(0, 199), &still),
            (span(0, 129), &swing),
            (span(130, 199), &swing),
        ];
        let pts = points(200, &pieces);
        let spans: Vec<Span> = pieces.iter().map(|p| p.0).collect();
        let mut label = vec![Some(0), Some(1), Some(1)];
        let mut conf = vec![0.9f32; 3];
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label,
            &mut conf,
            2,
            t(),
            |_, _| 0.5,
        );
        assert_eq!(ch, RigidChanges::default());
        assert_eq!(label, vec![Some(0), Some(1), Some(1)]);
        // Held in all frames but one quarter, the pair is rigid and the piece is rejected.
        let swing_late = |f: usize| {
            let d = if f < 160 { 200.0 } else { 260.0 };
            [d, 0.0, 1000.0]
        };
        let pieces: Vec<Track> = vec![
            (span(0, 199), &still),
            (span(0, 159), &swing_late),
            (span(160, 199), &swing_late),
        ];
        let pts = points(200, &pieces);
        let spans: Vec<Span> = pieces.iter().map(|p| p.0).collect();
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label,
            &mut conf,
            2,
            t(),
            |_, _| 0.5,
        );
        assert_eq!(ch.rejected, vec![2]);
    }

    #[test]
    fn odd_input_changes_nothing_and_does_not_panic() {
        // Spans past the points' frames, an empty span, all-NaN pieces, a label out of
        // range, no labels at all, and no frames.
        let b0 = |f: usize| body(0, f);
        let b1 = |f: usize| body(1, f);
        let pieces: Vec<Track> = vec![(span(0, 49), &b0), (span(0, 49), &b1)];
        let pts = points(50, &pieces);
        let spans = vec![span(0, 49), span(0, 49), span(40, 120), span(30, 29)];
        let mut label = vec![Some(0), Some(7), Some(1), None];
        let mut conf = vec![0.9f32, 0.9, 0.9, 0.0];
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label,
            &mut conf,
            2,
            t(),
            |_, _| 0.5,
        );
        assert!(ch
            .rejected
            .iter()
            .chain(&ch.relabelled)
            .all(|&p| p < spans.len()));
        let nan = Array3::<f32>::from_elem((50, 4, 3), f32::NAN);
        let ch = check(
            &Tracks::dense(nan.view(), &spans),
            &mut label,
            &mut conf,
            2,
            t(),
            |_, _| 0.5,
        );
        assert_eq!(ch, RigidChanges::default());
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label,
            &mut conf,
            0,
            t(),
            |_, _| 0.5,
        );
        assert_eq!(ch, RigidChanges::default());
        let empty = Array3::<f32>::zeros((0, 4, 3));
        let ch = check(
            &Tracks::dense(empty.view(), &spans),
            &mut label,
            &mut conf,
            2,
            t(),
            |_, _| 0.5,
        );
        assert_eq!(ch, RigidChanges::default());
        // Fewer labels and confidences than spans.
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label[..1],
            &mut conf[..1],
            2,
            t(),
            |_, _| 0.5,
        );
        assert_eq!(ch, RigidChanges::default());
    }
}
