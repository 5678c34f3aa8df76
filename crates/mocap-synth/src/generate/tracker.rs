//! Stage 6, the tracker view: the labelled trial's points cut into unlabelled tracks
//! (`*n`) as a tracker would give them, fragmented at gaps and at random breaks, with
//! close markers swapping tracks.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};

use mocap_io::Trial;

use crate::config::SynthConfig;
use crate::truth::{PointTruth, Span, TrackTruth};

use super::assemble::cut;
use super::kinematics::KeyPostures;

/// A track of the tracker view: its fragments as (source point, span), in time order.
pub(super) type Track = Vec<(usize, Span)>;

/// The tracker view's tracks, sorted by first frame (then source point). Fragments break
/// at gaps, at random extra breaks of the markers (`breaks_per_min`), and at swaps of
/// markers closer than `swap_distance_mm` in the clean key postures (`swap_prob` per
/// encounter); all draws come from `rng`, breaks first.
pub(super) fn fragment(
    cfg: &SynthConfig,
    keys: &KeyPostures,
    points: &[PointTruth],
    rng: &mut ChaCha8Rng,
) -> Vec<Track> {
    let fr = &cfg.fragmentation;
    let m = keys.m;
    let mut pieces = Pieces::new(break_spans(cfg, points, m, keys.rate, rng), m);
    if fr.enabled && fr.swap_prob > 0.0 && m > 1 {
        swap_close_markers(cfg, keys, &mut pieces, rng);
    }
    into_tracks(pieces.all)
}

/// Every visible span of `points`, the markers' (the first `m` points) cut at random
/// breaks when fragmentation is on: pieces (point, span, track), each its own track.
fn break_spans(
    cfg: &SynthConfig,
    points: &[PointTruth],
    m: usize,
    rate: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<(usize, Span, usize)> {
    let fr = &cfg.fragmentation;
    let mut pieces: Vec<(usize, Span, usize)> = Vec::new();
    for (j, pt) in points.iter().enumerate() {
        for s in &pt.spans {
            let mut a = s.first;
            if fr.enabled && j < m {
                let len_min = (s.last - s.first + 1) as f64 / rate / 60.0;
                let n = Poisson::new(fr.breaks_per_min * len_min + 1e-12)
                    .map(|p| p.sample(rng) as usize)
                    .unwrap_or(0)
                    .min(1000);
                let mut cuts: Vec<usize> =
                    (0..n).map(|_| rng.random_range(s.first..=s.last)).collect();
                cuts.sort_unstable();
                cuts.dedup();
                for c in cuts {
                    if c > a {
                        let t = pieces.len();
                        pieces.push((
                            j,
                            Span {
                                first: a,
                                last: c - 1,
                                ..s.clone()
                            },
                            t,
                        ));
                        a = c;
                    }
                }
            }
            let t = pieces.len();
            pieces.push((
                j,
                Span {
                    first: a,
                    ..s.clone()
                },
                t,
            ));
        }
    }
    pieces
}

/// Swaps of close markers. Encounters are looked for in the clean key postures (the
/// motion model's own resolution, 25 Hz and up; 4 times less data than the frames): a
/// coarse scan every ~200 ms finds the pairs closer than 150 mm, then every key of the
/// intervals next to such a sample is checked for distance < `swap_distance_mm`; at the
/// onset of such an encounter the two swap with probability `swap_prob`. A swap at a
/// frame where either marker is occluded does not happen.
fn swap_close_markers(
    cfg: &SynthConfig,
    keys: &KeyPostures,
    pieces: &mut Pieces,
    rng: &mut ChaCha8Rng,
) {
    let fr = &cfg.fragmentation;
    let m = keys.m;
    let kw = m * 3;
    let nk = keys.keys.len() / kw.max(1);
    let coarse = ((keys.kr / 5.0).round() as usize).max(1);
    let close = close_pairs(&keys.keys, m, coarse);
    let lim = (fr.swap_distance_mm * fr.swap_distance_mm) as f32;
    let p = fr.swap_prob.clamp(0.0, 1.0);
    // Onset = close at this key and not at the previous one.
    let mut last_close = vec![usize::MAX; m * m];
    let mut active: Vec<u32> = Vec::new();
    let mut k = 1;
    while k < nk {
        let ci = k / coarse;
        let (lo, hi) = (&close[ci], close.get(ci + 1).map_or(&[][..], |v| &v[..]));
        active.clear();
        active.extend_from_slice(lo);
        active.extend_from_slice(hi);
        active.sort_unstable();
        active.dedup();
        let interval_end = ((ci + 1) * coarse).min(nk);
        while k < interval_end {
            let r = &keys.keys[k * kw..(k + 1) * kw];
            for &ab in &active {
                let (a, b) = ((ab >> 16) as usize, (ab & 0xffff) as usize);
                let pair = a * m + b;
                let (pa, pb) = (&r[a * 3..a * 3 + 3], &r[b * 3..b * 3 + 3]);
                let d = (pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2);
                if d < lim {
                    let onset = last_close[pair] != k - 1;
                    last_close[pair] = k;
                    if onset && rng.random_bool(p) {
                        let f = keys.frame_of(k);
                        if f > 0 {
                            pieces.swap(a, b, f);
                        }
                    }
                }
            }
            k += 1;
        }
    }
}

/// Per coarse sample (every `coarse`-th key of `keys`, key x marker x 3), the marker
/// pairs closer than 150 mm as `a << 16 | b` (a < b), ascending: a sweep over the markers
/// sorted along the first lab axis.
fn close_pairs(keys: &[f32], m: usize, coarse: usize) -> Vec<Vec<u32>> {
    const NEAR: f32 = 150.0;
    let kw = m * 3;
    let nk = keys.len() / kw.max(1);
    let mut close: Vec<Vec<u32>> = vec![Vec::new(); nk.div_ceil(coarse)];
    let mut order: Vec<usize> = (0..m).collect();
    for (ci, list) in close.iter_mut().enumerate() {
        let r = &keys[ci * coarse * kw..(ci * coarse + 1) * kw];
        // Nearly sorted from the previous sample: insertion sort is linear.
        for i in 1..m {
            let mut j = i;
            while j > 0 && r[order[j - 1] * 3] > r[order[j] * 3] {
                order.swap(j - 1, j);
                j -= 1;
            }
        }
        for (i, &a) in order.iter().enumerate() {
            let pa = &r[a * 3..a * 3 + 3];
            for &b in &order[i + 1..] {
                let pb = &r[b * 3..b * 3 + 3];
                if pb[0] - pa[0] >= NEAR {
                    break;
                }
                let d = (pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2);
                if d < NEAR * NEAR {
                    let (x, y) = (a.min(b), a.max(b));
                    list.push(((x as u32) << 16) | y as u32);
                }
            }
        }
        list.sort_unstable();
    }
    close
}

/// The pieces (point, span, track) gathered by track, each track's in time order, the
/// tracks sorted by their first frame then first source point; empty tracks dropped.
fn into_tracks(pieces: Vec<(usize, Span, usize)>) -> Vec<Track> {
    let ntr = pieces.iter().map(|p| p.2).max().map_or(0, |x| x + 1);
    let mut tracks: Vec<Track> = vec![Vec::new(); ntr];
    for (j, s, t) in pieces {
        tracks[t].push((j, s));
    }
    tracks.retain(|t| !t.is_empty());
    for t in tracks.iter_mut() {
        t.sort_by_key(|(_, s)| s.first);
    }
    tracks.sort_by_key(|t| (t[0].1.first, t[0].0));
    tracks
}

/// The pieces of the tracker view being built: (source point, span, track), with each
/// marker's pieces in time order so that a swap finds its pieces in O(1) amortised.
struct Pieces {
    all: Vec<(usize, Span, usize)>,
    /// Per marker, indices into `all` in time order, and a cursor into that list.
    by_marker: Vec<Vec<usize>>,
    cursor: Vec<usize>,
}

impl Pieces {
    fn new(all: Vec<(usize, Span, usize)>, m: usize) -> Pieces {
        let mut by_marker = vec![Vec::new(); m];
        for (i, (j, _, _)) in all.iter().enumerate() {
            if *j < m {
                by_marker[*j].push(i);
            }
        }
        for l in by_marker.iter_mut() {
            l.sort_by_key(|&i| all[i].1.first);
        }
        Pieces {
            all,
            by_marker,
            cursor: vec![0; m],
        }
    }

    /// The position in `by_marker[j]` of the piece of marker `j` that contains `f` and
    /// starts before it. Calls must come in non-decreasing `f`.
    fn find(&mut self, j: usize, f: usize) -> Option<usize> {
        let l = &self.by_marker[j];
        let mut c = self.cursor[j];
        while c + 1 < l.len() && self.all[l[c + 1]].1.first <= f {
            c += 1;
        }
        self.cursor[j] = c;
        let s = &self.all[*l.get(c)?].1;
        (s.first < f && s.last >= f).then_some(c)
    }

    /// Markers `a` and `b` swap tracks at frame `f` (both visible there): each one's
    /// piece is cut at `f` and its tail continues the other's track. Swaps must come in
    /// non-decreasing `f` (then no later piece of either track exists yet).
    fn swap(&mut self, a: usize, b: usize, f: usize) {
        let (Some(ca), Some(cb)) = (self.find(a, f), self.find(b, f)) else {
            return;
        };
        let (ia, ib) = (self.by_marker[a][ca], self.by_marker[b][cb]);
        let (ta, tb) = (self.all[ia].2, self.all[ib].2);
        let mut tail_a = self.all[ia].1.clone();
        tail_a.first = f;
        self.all[ia].1.last = f - 1;
        let mut tail_b = self.all[ib].1.clone();
        tail_b.first = f;
        self.all[ib].1.last = f - 1;
        self.all.push((a, tail_a, tb));
        self.by_marker[a].insert(ca + 1, self.all.len() - 1);
        self.all.push((b, tail_b, ta));
        self.by_marker[b].insert(cb + 1, self.all.len() - 1);
    }
}

/// The tracker layout of `trial`: one point `*i` per track, its fragments copied from
/// their source points, the fragments' truth in its description.
pub(super) fn tracker_trial(trial: &Trial, tracks: &[Track]) -> Trial {
    let frames = trial.frames();
    let mut t = Trial::new(frames, tracks.len(), trial.rate);
    for (i, tr) in tracks.iter().enumerate() {
        for (j, s) in tr {
            for f in s.first..=s.last {
                for c in 0..3 {
                    t.points[[f, i, c]] = trial.points[[f, *j, c]];
                }
                t.residuals[[f, i]] = trial.residuals[[f, *j]];
            }
        }
        t.labels[i] = format!("*{i}");
        let d: Vec<String> = tr.iter().map(|(_, s)| s.short()).collect();
        t.descriptions[i] = cut(&d.join("; "), 120);
    }
    t
}

/// The truth of every track: `*i` and its fragments' spans.
pub(super) fn track_truth(tracks: &[Track]) -> Vec<TrackTruth> {
    tracks
        .iter()
        .enumerate()
        .map(|(i, spans)| TrackTruth {
            index: i,
            label: format!("*{i}"),
            spans: spans.iter().map(|(_, s)| s.clone()).collect(),
        })
        .collect()
}
