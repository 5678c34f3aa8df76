//! Step 7: pieces left unlabelled that continue a labelled trajectory across a short gap
//! take its label.
//!
//! A marker hidden for a few frames comes back as a new piece. The network sees that piece
//! with few frames and, when several markers are hidden at once, with neighbours it does
//! not expect, and may leave it unlabelled although the labelled trajectory it continues
//! is right there. Tracking software bridges such gaps by continuity; this step does the
//! same, conservatively:
//!
//! - the piece is unlabelled, and the label is free over all its frames (no piece has it
//!   there: so a ghost of a labelled marker never takes that marker's label);
//! - a piece with the label ends at most `max_gap` frames before it starts (or starts at
//!   most `max_gap` frames after it ends);
//! - where the marker went during the gap is predicted from its [`LinkSettings::neighbours`] nearest
//!   labelled markers (they move with the same body segment, mostly): the known end plus
//!   their mean displacement over the gap, or the known end's own velocity when no
//!   labelled neighbour spans the gap; the piece's end must be within `distance` of
//!   that prediction;
//! - a piece that matches two labels takes the nearer only when the other is at least
//!   twice as far ([`LinkSettings::ambiguity`]), and of two overlapping pieces that match one label (a
//!   marker and its ghost) the nearer takes it only when the other is at least twice as
//!   far; otherwise they stay unlabelled.
//!
//! Links are made nearest first; a linked piece can be linked to in turn, for up to
//! [`LinkSettings::rounds`] rounds.

use super::{dist, pieces_by_label, LinkThresholds, Span, Tracks};
#[cfg(doc)]
use crate::settings::LinkSettings;

/// The most labelled neighbours a prediction uses, whatever
/// [`LinkSettings::neighbours`] says (they are kept on the stack).
pub const MAX_NEIGHBOURS: usize = 16;

/// The point of label `l` at frame `f` (from any of its pieces).
fn label_at(tracks: &Tracks, pieces: &[usize], f: usize) -> Option<[f64; 3]> {
    let spans = tracks.spans();
    pieces
        .iter()
        .filter(|&&p| spans[p].first <= f && f <= spans[p].last)
        .find_map(|&p| tracks.get(f, p))
}

/// Where the marker of piece `known` (label `l`), seen at frame `fk`, is predicted to be
/// at frame `fu`, or `None` when `known` has no point at `fk`.
fn predict(
    tracks: &Tracks,
    groups: &[Vec<usize>],
    l: usize,
    known: usize,
    fk: usize,
    fu: usize,
    neighbours: usize,
) -> Option<[f64; 3]> {
    let spans = tracks.spans();
    let pk = tracks.get(fk, known)?;
    // The nearest labelled markers with a point at both frames, nearest first (on the
    // stack: this runs for every candidate link).
    let k_max = neighbours.clamp(1, MAX_NEIGHBOURS);
    let mut near = [(f64::INFINITY, [0.0f64; 3]); MAX_NEIGHBOURS];
    let mut count = 0;
    for (k, pieces) in groups.iter().enumerate() {
        if k == l {
            continue;
        }
        let (Some(a), Some(b)) = (label_at(tracks, pieces, fk), label_at(tracks, pieces, fu))
        else {
            continue;
        };
        let d = dist(a, pk);
        let shift = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let at_pos = near[..count].partition_point(|n| n.0 <= d);
        if at_pos < k_max {
            near.copy_within(at_pos..k_max - 1, at_pos + 1);
            near[at_pos] = (d, shift);
            count = (count + 1).min(k_max);
        }
    }
    if count > 0 {
        let n = count as f64;
        let mut m = [0.0; 3];
        for (_, s) in &near[..count] {
            for c in 0..3 {
                m[c] += s[c] / n;
            }
        }
        return Some([pk[0] + m[0], pk[1] + m[1], pk[2] + m[2]]);
    }
    // No labelled neighbour spans the gap: the known end's own velocity (over up to
    // three frames), or no motion for a one-frame piece.
    let span = spans[known];
    let back = if fu > fk { -1i64 } else { 1 };
    let mut v = [0.0; 3];
    for k in (1..=3i64).rev() {
        let g = fk as i64 + back * k;
        if g < span.first as i64 || g > span.last as i64 {
            continue;
        }
        if let Some(q) = tracks.get(g as usize, known) {
            for c in 0..3 {
                v[c] = (pk[c] - q[c]) / k as f64;
            }
            break;
        }
    }
    let dt = fk.abs_diff(fu) as f64;
    Some([pk[0] + v[0] * dt, pk[1] + v[1] * dt, pk[2] + v[2] * dt])
}

/// Runs step 7 on the final labels (one per piece of `tracks`): unlabelled pieces
/// continuing a labelled trajectory across a gap of at most `t.max_gap` frames, whose
/// ends are within `t.distance` (trial units) of where the marker was predicted to
/// be, take the label (see the module docs). A linked piece's `conf` becomes that of the piece it continues (the one the
/// network labelled, through any chain of links). Returns the linked pieces, in the order
/// they were linked. Does nothing when `t.max_gap < 1` or `t.distance` is 0.
pub fn link(
    tracks: &Tracks,
    label: &mut [Option<usize>],
    conf: &mut [f32],
    n_labels: usize,
    t: &LinkThresholds,
) -> Vec<usize> {
    let spans = tracks.spans();
    let mut linked = Vec::new();
    if !(t.max_gap >= 1.0 && t.distance > 0.0) {
        return linked;
    }
    // A linked piece is as trustworthy as the piece it continues.
    let mut trust: Vec<f64> = (0..spans.len())
        .map(|p| {
            if label.get(p).copied().flatten().is_some() {
                conf.get(p).copied().unwrap_or(0.0) as f64
            } else {
                0.0
            }
        })
        .collect();
    let max_gap = t.max_gap.floor() as usize;
    let n = spans.len().min(label.len());
    let mut matches: Vec<(f64, usize, usize)> = Vec::new();
    for _ in 0..t.settings.rounds {
        let groups = pieces_by_label(label, spans, n_labels);
        let mut found: Vec<(f64, usize, usize, usize)> = Vec::new();
        for b in 0..n {
            let sb = spans[b];
            if label[b].is_some() || sb.is_empty() {
                continue;
            }
            matches.clear();
            for (l, pieces) in groups.iter().enumerate() {
                if pieces.is_empty() || pieces.iter().any(|&p| spans[p].overlaps(&sb)) {
                    continue;
                }
                let before = pieces
                    .iter()
                    .filter(|&&p| spans[p].last < sb.first)
                    .max_by_key(|&&p| spans[p].last);
                let after = pieces
                    .iter()
                    .filter(|&&p| spans[p].first > sb.last)
                    .min_by_key(|&&p| spans[p].first);
                let mut best = (f64::INFINITY, usize::MAX);
                if let Some(&a) = before.filter(|&&a| trust[a] >= t.settings.min_confidence) {
                    if sb.first - spans[a].last - 1 <= max_gap {
                        let pred = predict(
                            tracks,
                            &groups,
                            l,
                            a,
                            spans[a].last,
                            sb.first,
                            t.settings.neighbours,
                        );
                        if let (Some(p), Some(q)) = (pred, tracks.get(sb.first, b)) {
                            best = (dist(p, q), a);
                        }
                    }
                }
                if let Some(&c) = after.filter(|&&c| trust[c] >= t.settings.min_confidence) {
                    if spans[c].first - sb.last - 1 <= max_gap {
                        let pred = predict(
                            tracks,
                            &groups,
                            l,
                            c,
                            spans[c].first,
                            sb.last,
                            t.settings.neighbours,
                        );
                        if let (Some(p), Some(q)) = (pred, tracks.get(sb.last, b)) {
                            let d = dist(p, q);
                            if d < best.0 {
                                best = (d, c);
                            }
                        }
                    }
                }
                if best.0 < t.distance * t.settings.ambiguity {
                    matches.push((best.0, l, best.1));
                }
            }
            matches.sort_by(|x, y| x.0.total_cmp(&y.0));
            let Some(&(d, l, src)) = matches.first() else {
                continue;
            };
            let clear = matches
                .get(1)
                .is_none_or(|m| m.0 >= t.settings.ambiguity * d);
            if d < t.distance && clear {
                found.push((d, b, l, src));
            }
        }
        // Two overlapping pieces near where one marker should be (a marker and its ghost,
        // two ghosts): neither is linked unless one is clearly nearer.
        // (Compared within each label's run of `found`, sorted by label.)
        found.sort_by_key(|x| (x.2, x.1));
        let mut contested = vec![false; found.len()];
        let mut start = 0;
        while start < found.len() {
            let end = start + found[start..].partition_point(|x| x.2 == found[start].2);
            for i in start..end {
                let (d, b, _, _) = found[i];
                contested[i] = found[start..end].iter().any(|&(d2, b2, _, _)| {
                    b2 != b && spans[b].overlaps(&spans[b2]) && d2 < t.settings.ambiguity * d
                });
            }
            start = end;
        }
        let mut found: Vec<_> = found
            .into_iter()
            .zip(contested)
            .filter_map(|(f, c)| (!c).then_some(f))
            .collect();
        if found.is_empty() {
            break;
        }
        found.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut taken: Vec<(usize, Span)> = Vec::new();
        let before = linked.len();
        for (_, b, l, src) in found {
            if taken
                .iter()
                .any(|&(tl, ts)| tl == l && ts.overlaps(&spans[b]))
            {
                continue;
            }
            label[b] = Some(l);
            trust[b] = trust[src];
            if let Some(c) = conf.get_mut(b) {
                *c = trust[src] as f32;
            }
            taken.push((l, spans[b]));
            linked.push(b);
        }
        if linked.len() == before {
            break;
        }
    }
    linked
}

#[cfg(test)]
mod tests {
    use ndarray::Array3;

    use super::*;
    use crate::assign::AssignSettings;

    const FRAMES: usize = 100;

    fn sp(first: usize, last: usize) -> Span {
        Span { first, last }
    }

    /// Markers moving 10 mm per frame along x: marker `m` at (10 f, 100 m, 1000) mm.
    fn marker(m: usize, f: usize) -> [f32; 3] {
        [10.0 * f as f32, 100.0 * m as f32, 1000.0]
    }

    /// Pieces as (marker, span, offset in mm along y), points filled from [`marker`].
    fn trial(pieces: &[(usize, Span, f32)]) -> (Array3<f32>, Vec<Span>) {
        let mut pts = Array3::from_elem((FRAMES, pieces.len(), 3), f32::NAN);
        for (i, &(m, s, off)) in pieces.iter().enumerate() {
            for f in s.first..=s.last {
                let p = marker(m, f);
                pts[[f, i, 0]] = p[0];
                pts[[f, i, 1]] = p[1] + off;
                pts[[f, i, 2]] = p[2];
            }
        }
        (pts, pieces.iter().map(|p| p.1).collect())
    }

    /// Links with [`settings`]`(gap)`.
    fn run(
        pts: &Array3<f32>,
        spans: &[Span],
        label: &mut [Option<usize>],
        conf: &mut [f32],
        n_labels: usize,
        gap: f64,
    ) -> Vec<usize> {
        link(
            &Tracks::dense(pts.view(), spans),
            label,
            conf,
            n_labels,
            &settings(gap),
        )
    }

    fn settings(gap: f64) -> LinkThresholds {
        LinkThresholds {
            max_gap: gap,
            distance: 25.0,
            ..AssignSettings::default().links
        }
    }

    #[test]
    fn a_piece_after_a_gap_continues_its_trajectory() {
        // Marker 0 hidden for frames 40-49; markers 1 and 2 visible throughout; a stray
        // point 60 mm off marker 0's path during the gap.
        let (pts, spans) = trial(&[
            (0, sp(0, 39), 0.0),
            (0, sp(50, 99), 0.0),
            (1, sp(0, 99), 0.0),
            (2, sp(0, 99), 0.0),
            (0, sp(42, 47), 60.0),
        ]);
        let mut label = vec![Some(0), None, Some(1), Some(2), None];
        let mut conf = [0.9, 0.0, 0.9, 0.9, 0.0];
        let linked = run(&pts, &spans, &mut label, &mut conf, 3, 20.0);
        assert_eq!(linked, vec![1]);
        assert_eq!(label, vec![Some(0), Some(0), Some(1), Some(2), None]);
        assert_eq!(
            conf[1], 0.9,
            "a linked piece has the confidence of the one it continues"
        );
    }

    #[test]
    fn nothing_links_beyond_the_gap_or_from_an_unsure_piece() {
        let pieces = [
            (0, sp(0, 39), 0.0),
            (0, sp(50, 99), 0.0),
            (1, sp(0, 99), 0.0),
        ];
        let (pts, spans) = trial(&pieces);
        let mut label = vec![Some(0), None, Some(1)];
        let linked = run(&pts, &spans, &mut label, &mut [0.9, 0.0, 0.9], 2, 5.0);
        assert!(
            linked.is_empty(),
            "gap of 10 frames bridged with link_gap 5"
        );
        let linked = run(&pts, &spans, &mut label, &mut [0.3, 0.0, 0.9], 2, 20.0);
        assert!(linked.is_empty(), "continued a piece of confidence 0.3");
        let linked = run(&pts, &spans, &mut label, &mut [0.9, 0.0, 0.9], 2, 0.0);
        assert!(linked.is_empty(), "link_gap 0 must turn linking off");
        assert_eq!(label, vec![Some(0), None, Some(1)]);
    }

    #[test]
    fn a_ghost_of_a_labelled_marker_never_takes_its_label() {
        // A ghost 5 mm off marker 0 while marker 0 is labelled: the label is not free.
        let (pts, spans) = trial(&[
            (0, sp(0, 99), 0.0),
            (0, sp(30, 45), 5.0),
            (1, sp(0, 99), 0.0),
        ]);
        let mut label = vec![Some(0), None, Some(1)];
        let linked = run(&pts, &spans, &mut label, &mut [0.9, 0.0, 0.9], 2, 20.0);
        assert!(linked.is_empty());
    }

    #[test]
    fn of_a_marker_and_its_ghost_only_a_clearly_nearer_one_is_linked() {
        // After the gap, the marker (offset `real` mm) and a ghost 8 mm off its path.
        let run = |real: f32| {
            let (pts, spans) = trial(&[
                (0, sp(0, 39), 0.0),
                (0, sp(50, 99), real),
                (0, sp(50, 70), 8.0),
                (1, sp(0, 99), 0.0),
            ]);
            let mut label = vec![Some(0), None, None, Some(1)];
            let mut conf = [0.9, 0.0, 0.0, 0.9];
            run(&pts, &spans, &mut label, &mut conf, 2, 20.0);
            label
        };
        assert_eq!(run(0.0), vec![Some(0), Some(0), None, Some(1)]);
        assert_eq!(run(-6.0), vec![Some(0), None, None, Some(1)]);
    }

    #[test]
    fn without_neighbours_the_marker_keeps_its_velocity_and_chains_link() {
        // One marker alone, hidden twice: 0-29, 35-59, 66-99.
        let (pts, spans) = trial(&[
            (0, sp(0, 29), 0.0),
            (0, sp(35, 59), 0.0),
            (0, sp(66, 99), 0.0),
        ]);
        let mut label = vec![Some(0), None, None];
        let linked = run(&pts, &spans, &mut label, &mut [0.9, 0.0, 0.0], 1, 20.0);
        assert_eq!(linked, vec![1, 2]);
        assert_eq!(label, vec![Some(0), Some(0), Some(0)]);
        // Standing still instead of moving 10 mm per frame: 60 mm off after the gap.
        let mut still = pts.clone();
        for f in 35..=59 {
            still[[f, 1, 0]] = 290.0;
        }
        let mut label = vec![Some(0), None, None];
        let linked = run(&still, &spans, &mut label, &mut [0.9, 0.0, 0.0], 1, 20.0);
        assert!(
            linked.is_empty(),
            "linked a piece 60 mm from the prediction"
        );
    }

    #[test]
    fn a_piece_between_two_near_labels_stays_unlabelled() {
        // Markers 0 and 1 (100 mm apart) both end at frame 39; the piece starts midway.
        let (pts, spans) = trial(&[
            (0, sp(0, 39), 0.0),
            (1, sp(0, 39), 0.0),
            (0, sp(45, 99), 50.0),
        ]);
        let mut label = vec![Some(0), Some(1), None];
        let mut s = settings(20.0);
        s.distance = 60.0;
        let tracks = Tracks::dense(pts.view(), &spans);
        let linked = link(&tracks, &mut label, &mut [0.9, 0.9, 0.0], 2, &s);
        assert!(linked.is_empty(), "an ambiguous piece was linked");
    }
}
