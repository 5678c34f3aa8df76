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
use super::{dist, mean_distance, Span, Template, Tracks};
use crate::settings::RigidSettings;

const NONE: u32 = u32::MAX;

/// One rigid partner of a label: the partner label, the median distance and the
/// tolerance.
#[derive(Debug, Clone, Copy)]
struct Partner {
    label: usize,
    median: f32,
    tol: f32,
    /// The distance is the static trial's (a pair on one body), not the trial's own.
    from_static: bool,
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

/// How well a static trial's distances agree with the trial's own, as the rigid check
/// counts them when it has a static (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StaticAgreement {
    /// Pairs rigid in the trial (as its labels stand) that the static measured.
    pub pairs: usize,
    /// Of those, pairs whose distance in the trial is the static's, within
    /// `tolerance + static_tolerance`.
    pub agreeing: usize,
    /// Whether the static's distances were used: at least
    /// [`RigidSettings::static_min_agreement`] of the pairs agree.
    pub used: bool,
}

impl StaticAgreement {
    /// Adds `other` (of another block or subject) to `into`, which starts empty when
    /// `None`: the pairs and agreeing pairs summed, used when either was.
    pub fn add_to(other: Option<StaticAgreement>, into: &mut Option<StaticAgreement>) {
        if let Some(g) = other {
            let a = into.get_or_insert_with(Default::default);
            a.pairs += g.pairs;
            a.agreeing += g.agreeing;
            a.used |= g.used;
        }
    }
}

/// The rigid partners of every label: the pairs rigid in the occupancy, with their
/// median distances. With a `template` that agrees with the trial (its
/// [`StaticAgreement`]), every pair it measured (two markers of one body: rigid by where
/// they are, whether or not the trial's labels show it) takes the static's distance
/// instead, its tolerance widened by [`RigidThresholds::static_tolerance`] and by 3 of the
/// pair's spreads over the trial. A static of another subject or session agrees on
/// few pairs and is not used.
fn partners(
    tracks: &Tracks,
    occ: &Occupancy,
    t: RigidThresholds,
    template: Option<&Template>,
) -> (Vec<Vec<Partner>>, Option<StaticAgreement>) {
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
    let static_of = |a: usize, b: usize| template.and_then(|tp| tp.distance_mm(a, b));
    let mut d: Vec<f32> = Vec::with_capacity(frames.len());
    // (a, b, median, spread, rigid) of every pair with enough samples.
    let mut pairs: Vec<(usize, usize, f32, f64, bool)> = Vec::new();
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
            let measured = static_of(a, b).is_some();
            if m as f64 > t.max_distance && !measured {
                continue;
            }
            for x in d.iter_mut() {
                *x = (*x - m).abs();
            }
            let spread = median(&mut d) as f64 * 1.4826;
            let k = d.len() * 3 / 4;
            let (_, q3, _) = d.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
            let rigid = m as f64 <= t.max_distance
                && spread <= t.spread
                && (*q3 as f64) <= t.settings.quartile_spread * t.spread;
            if rigid || measured {
                pairs.push((a, b, m, spread, rigid));
            }
        }
    }
    let agreement = template.map(|_| {
        let mut g = StaticAgreement::default();
        for &(a, b, m, _, rigid) in &pairs {
            if let Some(sd) = static_of(a, b).filter(|_| rigid) {
                g.pairs += 1;
                g.agreeing += ((m - sd).abs() as f64 <= t.tolerance + t.static_tolerance) as usize;
            }
        }
        g.used =
            g.pairs > 0 && g.agreeing as f64 >= t.settings.static_min_agreement * g.pairs as f64;
        g
    });
    let use_static = agreement.is_some_and(|g| g.used);
    let mut out: Vec<Vec<Partner>> = vec![Vec::new(); nl];
    let mut push = |a: usize, b: usize, median: f32, tol: f32, from_static: bool| {
        for (x, y) in [(a, b), (b, a)] {
            out[x].push(Partner {
                label: y,
                median,
                tol,
                from_static,
            });
        }
    };
    for &(a, b, m, spread, rigid) in &pairs {
        if rigid && !(use_static && static_of(a, b).is_some()) {
            push(a, b, m, t.tolerance.max(3.0 * spread) as f32, false);
        }
    }
    if let (Some(tp), true) = (template, use_static) {
        let base = t.tolerance + t.static_tolerance;
        // Each pair's spread over the trial (0 where the trial has too few samples).
        let mut spread = vec![0.0f64; nl * nl];
        for &(a, b, _, s, _) in &pairs {
            spread[a * nl + b] = s;
        }
        for a in 0..nl {
            for b in a + 1..nl {
                let Some(sd) = tp.distance_mm(a, b).filter(|d| *d as f64 <= t.max_distance) else {
                    continue;
                };
                // A pair whose distance the trial's labels show varying (skin sliding
                // over a thigh in a deep squat) passes within 3 of its spreads more.
                push(a, b, sd, (base + 3.0 * spread[a * nl + b]) as f32, true);
            }
        }
    }
    (out, agreement)
}

/// The checks of one piece as one label ([`fit`]): all of them, and those against the
/// static's distances.
#[derive(Debug, Clone, Copy, Default)]
struct Fit {
    good: usize,
    checks: usize,
    static_good: usize,
    static_checks: usize,
}

impl Fit {
    /// Whether the piece fails the label: the static's checks decide when there are
    /// enough of them (they are the subject's own distances, while the trial's own pairs
    /// of a label the network got wrong were learned from the wrong piece), else all
    /// checks do.
    fn rejects(&self, s: &RigidSettings) -> bool {
        let (good, checks) = if self.static_checks >= s.min_checks {
            (self.static_good, self.static_checks)
        } else {
            (self.good, self.checks)
        };
        checks >= s.min_checks && (good as f64) < s.reject_fit * checks as f64
    }

    /// The share of checks passed when there are enough for a relabel; `None` when there
    /// are too few, or when the static's checks are enough and fewer than
    /// [`RigidSettings::accept_fit`] of them pass.
    fn accepts(&self, s: &RigidSettings) -> Option<f64> {
        if self.checks < s.min_checks {
            return None;
        }
        if self.static_checks >= s.min_checks
            && (self.static_good as f64) < s.accept_fit * self.static_checks as f64
        {
            return None;
        }
        Some(self.good as f64 / self.checks as f64)
    }
}

/// The checks of piece `p` as a label whose rigid partners are `partners`: its
/// distances to their pieces (other than `p`) at sampled frames.
fn fit(
    tracks: &Tracks,
    occ: &Occupancy,
    partners: &[Partner],
    p: usize,
    span: Span,
    samples: usize,
) -> Fit {
    let mut out = Fit::default();
    if span.is_empty() || partners.is_empty() {
        return out;
    }
    let last = span.last.min(occ.frames.saturating_sub(1));
    if last < span.first {
        return out;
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
            let pass = (dist(x, y) - q.median as f64).abs() <= q.tol as f64;
            out.checks += 1;
            out.good += pass as usize;
            if q.from_static {
                out.static_checks += 1;
                out.static_good += pass as usize;
            }
        }
    }
    out
}

/// Of the pieces `failing` (each failing its label's checks against the occupancy of
/// `label`), those that still fail when the worst are taken away one at a time: the
/// piece with the smallest share of passed checks against the static's distances
/// (of all checks when it has too few of those), the least confident of equals, loses
/// its label first, and the rest are checked again without it. `label` is left as it
/// was.
fn reject_one_by_one(
    tracks: &Tracks,
    label: &[Option<usize>],
    conf: &[f32],
    order: &[usize],
    rigid: &[Vec<Partner>],
    mut failing: Vec<usize>,
    t: RigidThresholds,
) -> Vec<usize> {
    let spans = tracks.spans();
    let n_labels = rigid.len();
    let mut kept: Vec<Option<usize>> = label.to_vec();
    let mut rejected = Vec::new();
    while !failing.is_empty() {
        let mut occ = Occupancy::new(tracks.frames(), n_labels);
        occ.fill(spans, &kept, order);
        let mut worst: Option<(f64, f32, usize)> = None;
        failing.retain(|&p| {
            let Some(l) = kept[p] else { return false };
            let f = fit(tracks, &occ, &rigid[l], p, spans[p], t.settings.samples);
            if !f.rejects(&t.settings) {
                return false;
            }
            let share = if f.static_checks >= t.settings.min_checks {
                f.static_good as f64 / f.static_checks as f64
            } else {
                f.good as f64 / f.checks.max(1) as f64
            };
            let key = (share, conf[p], p);
            if worst.is_none_or(|w| {
                (key.0, key.1).partial_cmp(&(w.0, w.1)) == Some(std::cmp::Ordering::Less)
            }) {
                worst = Some(key);
            }
            true
        });
        let Some((_, _, p)) = worst else { break };
        kept[p] = None;
        rejected.push(p);
        failing.retain(|&q| q != p);
    }
    rejected.sort_unstable();
    rejected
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
    /// With a static trial: how well its distances agree with the trial's, and whether
    /// they were used (of the first round, when the caller runs several).
    pub static_agreement: Option<StaticAgreement>,
}

/// Runs the step on `label` / `conf` (one entry per piece of `tracks`). `mean_prob(p, l)`
/// is the network's mean probability of label `l` for piece `p`. `template`: a static
/// trial's distances in the trial's unit ([`Template::scaled`]), which the pairs it
/// measured keep instead of the distances the trial's labels give. See the module docs
/// for what it does; it changes nothing when no pair of labels is rigid.
pub fn check(
    tracks: &Tracks,
    label: &mut [Option<usize>],
    conf: &mut [f32],
    n_labels: usize,
    t: RigidThresholds,
    template: Option<&Template>,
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
    let (mut rigid, agreement) = partners(tracks, &occ, t, template);
    changes.static_agreement = agreement;
    // The static's distances, when they agree with the trial.
    let template = template.filter(|_| agreement.is_some_and(|g| g.used));
    if rigid.iter().all(|r| r.is_empty()) {
        return changes;
    }

    // Step 3: verify every labelled piece against the same occupancy.
    for p in 0..n {
        let Some(l) = label[p].filter(|&l| l < n_labels) else {
            continue;
        };
        if fit(tracks, &occ, &rigid[l], p, spans[p], t.settings.samples).rejects(&t.settings) {
            changes.rejected.push(p);
        }
    }
    if template.is_some() && changes.rejected.len() > 1 {
        // A wrong piece fails its right partners' checks too, and on a body of two
        // markers the right one then fails as well: reject the worst piece first and
        // check the others again without it.
        changes.rejected = reject_one_by_one(
            tracks,
            label,
            conf,
            &order,
            &rigid,
            std::mem::take(&mut changes.rejected),
            t,
        );
    }
    for &p in &changes.rejected {
        label[p] = None;
        conf[p] = 0.0;
    }
    if !changes.rejected.is_empty() {
        // The rejected pieces' frames go to the labels' other pieces (ghost partners).
        occ = Occupancy::new(frames, n_labels);
        occ.fill(spans, label, &order);
        // With a static, the trial's own distances are learned again without the
        // rejected pieces, which may have been the only ones of their labels.
        if template.is_some() {
            rigid = partners(tracks, &occ, t, template).0;
        }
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
            let fit = fit(tracks, &occ, partners, p, spans[p], t.settings.samples);
            if let Some(f) = fit
                .accepts(&t.settings)
                .filter(|f| *f >= t.settings.accept_fit)
            {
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
        on_body(local[l], f)
    }

    /// The point at `local` (mm) of the turning, walking body, at frame `f`.
    fn on_body([x, y, z]: [f64; 3], f: usize) -> [f64; 3] {
        let (c, s) = ((f as f64 * 0.02).cos(), (f as f64 * 0.02).sin());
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
            None,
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

    /// A static of the four-marker body (labels 0-3 on body 0; label 4 unknown), its
    /// distances times `scale`, as the rigid check reads it.
    fn static_of_body(scale: f64) -> Template {
        use mocap_io::markerset::{MarkerDef, MarkerSet};
        let set = MarkerSet::new(
            "five",
            ["A", "B", "C", "D", "E"]
                .iter()
                .map(|l| MarkerDef::new(l, ""))
                .collect(),
        );
        let mut st = mocap_io::Trial::new(10, 4, 100.0);
        for f in 0..10 {
            for l in 0..4 {
                for (c, x) in body(l, 0).into_iter().enumerate() {
                    st.points[[f, l, c]] = (x * scale) as f32;
                }
            }
        }
        st.labels = ["A", "B", "C", "D"].map(String::from).to_vec();
        Template::from_trial(&st, &set, &[Some(0), Some(0), Some(0), Some(0), None]).unwrap()
    }

    /// The body with label 2 given, for the whole trial, to a marker rigid with the body
    /// at another place (an extraneous marker the network took for it), and the true
    /// label-2 marker unlabelled: the trial's own distances learn the wrong place.
    fn wrong_for_the_whole_trial(
        template: Option<&Template>,
        th: RigidThresholds,
    ) -> (Vec<Option<usize>>, RigidChanges) {
        let b = |l: usize| move |f: usize| body(l, f);
        let (b0, b1, b2, b3) = (b(0), b(1), b(2), b(3));
        let extraneous = |f: usize| on_body([-90.0, 200.0, 40.0], f);
        let pieces: Vec<Track> = vec![
            (span(0, 199), &b0),
            (span(0, 199), &b1),
            (span(0, 199), &extraneous),
            (span(0, 199), &b2),
            (span(0, 199), &b3),
        ];
        let pts = points(200, &pieces);
        let spans: Vec<Span> = pieces.iter().map(|p| p.0).collect();
        let mut label = vec![Some(0), Some(1), Some(2), None, Some(3)];
        let mut conf = vec![0.9f32; 5];
        conf[3] = 0.0;
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label,
            &mut conf,
            5,
            th,
            template,
            |_, _| 0.2,
        );
        (label, ch)
    }

    #[test]
    fn a_static_finds_a_label_wrong_for_the_whole_trial() {
        let (label, ch) = wrong_for_the_whole_trial(None, t());
        assert_eq!(
            label,
            vec![Some(0), Some(1), Some(2), None, Some(3)],
            "{ch:?}"
        );
        assert_eq!(ch.static_agreement, None);

        // Of the six pairs, the three of the right labels agree with the static and the
        // wrong piece's three do not: a half, which the default (0.8) finds too few on a
        // body this small, so the test lowers it.
        let tp = static_of_body(1.0);
        let (label, ch) = wrong_for_the_whole_trial(Some(&tp), t());
        assert_eq!(
            label,
            vec![Some(0), Some(1), Some(2), None, Some(3)],
            "{ch:?}"
        );
        let g = ch.static_agreement.unwrap();
        assert_eq!((g.agreeing, g.pairs, g.used), (3, 6, false));

        let mut th = t();
        th.settings.static_min_agreement = 0.5;
        let (label, ch) = wrong_for_the_whole_trial(Some(&tp), th);
        assert_eq!(ch.rejected, vec![2], "{ch:?}");
        assert_eq!(ch.relabelled, vec![3]);
        assert_eq!(label, vec![Some(0), Some(1), None, Some(2), Some(3)]);
        assert!(ch.static_agreement.unwrap().used);
    }

    #[test]
    fn a_static_of_another_subject_is_not_used() {
        // Distances 30 % larger: no pair agrees, nothing changes.
        let tp = static_of_body(1.3);
        let mut th = t();
        th.settings.static_min_agreement = 0.5;
        let (label, ch) = wrong_for_the_whole_trial(Some(&tp), th);
        assert_eq!(
            label,
            vec![Some(0), Some(1), Some(2), None, Some(3)],
            "{ch:?}"
        );
        let g = ch.static_agreement.unwrap();
        assert!(!g.used && g.agreeing == 0 && g.pairs == 6, "{g:?}");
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
            None,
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
            None,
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
            None,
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
            None,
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
            None,
            |_, _| 0.5,
        );
        assert_eq!(ch, RigidChanges::default());
        let ch = check(
            &Tracks::dense(pts.view(), &spans),
            &mut label,
            &mut conf,
            0,
            t(),
            None,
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
            None,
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
            None,
            |_, _| 0.5,
        );
        assert_eq!(ch, RigidChanges::default());
    }
}
