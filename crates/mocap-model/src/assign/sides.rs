//! Step 6: the bilateral (left/right) check.
//!
//! A network that reads positions relative to a marker sees a left marker and its mirror
//! image on the right almost alike: its commonest real-data error is a swapped pair
//! (LKNE labelled RKNE and RKNE labelled LKNE). Geometry settles it without the network:
//! in any posture, the left member of most pairs lies on the same side of the body.
//!
//! Per frame, each bilateral pair of labels (e.g. LKNE/RKNE, found by [`Sides::from_labels`])
//! with both labels present gives the unit vector from its right to its left member; each
//! pair's vector is averaged over a window of frames (so the forward/backward separation of
//! the feet in gait, which alternates every step, cancels and the lateral part remains), and
//! the sum over pairs is the body's "left" direction. A piece carrying one label of a pair
//! is on the wrong side when, in most of the frames its partner is present, the pair's own
//! vector points against the left direction made by the *other* pairs. Such a piece gets
//! its probabilities mirrored (each left label's probability exchanged with its right
//! partner's) in all its segments, which are then solved again, provided the network gave
//! the mirrored label some probability ([`SideSettings::min_mirror_prob`]). A whole body labelled as its
//! mirror image is consistent and is not changed. Where the partner label is absent, the
//! piece's side of the midline (the mean of the pairs' midpoints) decides, beyond
//! [`Sides::margin`].

use super::Tracks;
use crate::settings::SideSettings;

/// The bilateral pairs of a marker set and the smoothing of the check.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sides {
    /// (left label, right label) class indices.
    pub pairs: Vec<(usize, usize)>,
    /// Half-width, in frames, of the window over which each pair's direction is averaged
    /// (the Labeler uses half a second at the trial's rate).
    pub half_window: usize,
    /// Where a piece's partner label is absent, the piece's lateral distance from the
    /// body's midline (the mean of the pairs' midpoints) must exceed this, in the trial's
    /// length unit, for a frame to count (the Labeler uses 30 mm; 0 = such frames never
    /// count).
    pub margin: f64,
}

impl Sides {
    /// No pairs: the check does nothing.
    pub fn none() -> Sides {
        Sides::default()
    }

    /// Finds the bilateral pairs among `labels` by name
    /// ([`mocap_features::facing::bilateral_pairs`]: a label starting with `L` (or `Left`)
    /// whose counterpart with `R` (or `Right`) exists, or ending in `_L` / `_l` with a
    /// `_R` / `_r` counterpart, case-insensitive; each label in at most one pair).
    pub fn from_labels<S: AsRef<str>>(labels: &[S], half_window: usize) -> Sides {
        Sides {
            pairs: mocap_features::facing::bilateral_pairs(labels),
            half_window,
            margin: 0.0,
        }
    }

    /// The same pairs with [`Sides::margin`] set.
    pub fn with_margin(mut self, margin: f64) -> Sides {
        self.margin = margin;
        self
    }

    /// Per class, the class it is exchanged with when mirrored (itself when unpaired).
    pub fn mirror_map(&self, classes: usize) -> Vec<usize> {
        let mut m: Vec<usize> = (0..classes).collect();
        for &(a, b) in &self.pairs {
            if a < classes && b < classes {
                m[a] = b;
                m[b] = a;
            }
        }
        m
    }
}

/// Pieces labelled on the wrong side (see the module docs), ascending. `label` is the
/// current label per piece; pieces in `skip` are never returned.
pub(crate) fn wrong_side(
    tracks: &Tracks,
    label: &[Option<usize>],
    sides: &Sides,
    t: &SideSettings,
    skip: &[bool],
) -> Vec<usize> {
    let spans = tracks.spans();
    let frames = tracks.frames();
    let np = spans.len();
    let n_pairs = sides.pairs.len();
    if n_pairs < 2 || frames == 0 {
        return Vec::new();
    }
    // Which pair (and member) each label belongs to.
    let classes = sides
        .pairs
        .iter()
        .map(|&(a, b)| a.max(b) + 1)
        .max()
        .unwrap_or(0);
    let mut member: Vec<Option<(usize, bool)>> = vec![None; classes];
    for (k, &(a, b)) in sides.pairs.iter().enumerate() {
        member[a] = Some((k, true));
        member[b] = Some((k, false));
    }
    // Occupant piece of each pair member per frame (the first one when several).
    const NONE: u32 = u32::MAX;
    let mut occ = vec![NONE; n_pairs * 2 * frames];
    for p in 0..np {
        let Some((k, left)) = label[p].and_then(|l| member.get(l).copied().flatten()) else {
            continue;
        };
        if tracks.column(p).is_none() {
            continue;
        }
        let row = (2 * k + usize::from(!left)) * frames;
        let s = spans[p];
        for f in s.first..=s.last.min(frames - 1) {
            if occ[row + f] == NONE && tracks.raw(f, p).is_some_and(|v| v[0].is_finite()) {
                occ[row + f] = p as u32;
            }
        }
    }
    let pos = |f: usize, p: u32| tracks.get(f, p as usize);
    // Per pair and frame: the unit right-to-left vector (zero when a member is absent).
    let unit = |k: usize, f: usize| -> [f64; 3] {
        let (a, b) = (occ[2 * k * frames + f], occ[(2 * k + 1) * frames + f]);
        if a == NONE || b == NONE {
            return [0.0; 3];
        }
        let (Some(pa), Some(pb)) = (pos(f, a), pos(f, b)) else {
            return [0.0; 3];
        };
        let d = [pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if n > 0.0 {
            [d[0] / n, d[1] / n, d[2] / n]
        } else {
            [0.0; 3]
        }
    };
    // Prefix sums of the unit vectors and of their presence, for the window averages.
    let mut sum = vec![[0f64; 3]; n_pairs * (frames + 1)];
    let mut cnt = vec![0u32; n_pairs * (frames + 1)];
    for k in 0..n_pairs {
        for f in 0..frames {
            let u = unit(k, f);
            let (i, j) = (k * (frames + 1) + f, k * (frames + 1) + f + 1);
            sum[j] = [sum[i][0] + u[0], sum[i][1] + u[1], sum[i][2] + u[2]];
            cnt[j] = cnt[i] + u32::from(u != [0.0; 3]);
        }
    }
    let w = sides.half_window.max(1);
    let averaged = |k: usize, f: usize| -> [f64; 3] {
        let a = f.saturating_sub(w);
        let b = (f + w + 1).min(frames);
        let base = k * (frames + 1);
        let n = cnt[base + b] - cnt[base + a];
        if n == 0 {
            return [0.0; 3];
        }
        let (s1, s0) = (sum[base + b], sum[base + a]);
        let n = n as f64;
        [
            (s1[0] - s0[0]) / n,
            (s1[1] - s0[1]) / n,
            (s1[2] - s0[2]) / n,
        ]
    };
    // Per frame, the mean midpoint of the pairs present (the body's midline).
    let mut mid = vec![[0f64; 4]; frames];
    for k in 0..n_pairs {
        for (f, m) in mid.iter_mut().enumerate() {
            let (a, b) = (occ[2 * k * frames + f], occ[(2 * k + 1) * frames + f]);
            if a == NONE || b == NONE {
                continue;
            }
            if let (Some(pa), Some(pb)) = (pos(f, a), pos(f, b)) {
                for c in 0..3 {
                    m[c] += 0.5 * (pa[c] + pb[c]);
                }
                m[3] += 1.0;
            }
        }
    }
    // The summed averaged directions of all pairs, per frame.
    let mut left = vec![[0f64; 3]; frames];
    for k in 0..n_pairs {
        for (f, l) in left.iter_mut().enumerate() {
            let v = averaged(k, f);
            for c in 0..3 {
                l[c] += v[c];
            }
        }
    }
    // Evidence per piece: frames where its pair's vector agrees / disagrees with the others.
    let mut out = Vec::new();
    for p in 0..np {
        if skip.get(p).copied().unwrap_or(false) || tracks.column(p).is_none() {
            continue;
        }
        let Some((k, is_left)) = label[p].and_then(|l| member.get(l).copied().flatten()) else {
            continue;
        };
        let (mut agree, mut disagree) = (0usize, 0usize);
        let s = spans[p];
        for f in s.first..=s.last.min(frames - 1) {
            let u = unit(k, f);
            if u == [0.0; 3] {
                // Partner absent: the piece's side of the midline made by the other pairs.
                if sides.margin <= 0.0 || mid[f][3] < 2.0 {
                    continue;
                }
                let Some(x) = pos(f, p as u32) else {
                    continue;
                };
                let o = left[f];
                let on = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt();
                if on < t.min_support {
                    continue;
                }
                let m = mid[f];
                let lateral = ((x[0] - m[0] / m[3]) * o[0]
                    + (x[1] - m[1] / m[3]) * o[1]
                    + (x[2] - m[2] / m[3]) * o[2])
                    / on;
                let lateral = if is_left { lateral } else { -lateral };
                if lateral > sides.margin {
                    agree += 1;
                } else if lateral < -sides.margin {
                    disagree += 1;
                }
                continue;
            }
            let mine = averaged(k, f);
            let o = [
                left[f][0] - mine[0],
                left[f][1] - mine[1],
                left[f][2] - mine[2],
            ];
            let on = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt();
            if on < t.min_support {
                continue;
            }
            let cos = (u[0] * o[0] + u[1] * o[1] + u[2] * o[2]) / on;
            if cos > t.min_cos {
                agree += 1;
            } else if cos < -t.min_cos {
                disagree += 1;
            }
        }
        let decisive = agree + disagree;
        if disagree >= t.min_frames && disagree as f64 >= t.min_share * decisive as f64 {
            out.push(p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::assign::Span;
    use ndarray::Array3;

    #[test]
    fn pairs_by_name() {
        let labels = [
            "LASI",
            "RASI",
            "C7",
            "LeftKnee",
            "RightKnee",
            "hip_l",
            "hip_r",
            "L5",
            "RBAK",
        ];
        let s = Sides::from_labels(&labels, 5);
        assert_eq!(s.pairs, vec![(0, 1), (3, 4), (5, 6)]);
        let m = s.mirror_map(9);
        assert_eq!(m, vec![1, 0, 2, 4, 3, 6, 5, 7, 8]);
    }

    /// Three pairs 0.2-0.3 m apart along +Y (left), one piece per label; pieces 4 and 5
    /// (pair 2) carry each other's labels.
    #[test]
    fn swapped_pair_is_found_and_a_mirrored_body_is_not() {
        let frames = 50;
        let mut pts = Array3::from_elem((frames, 6, 3), f32::NAN);
        for f in 0..frames {
            let x = f as f32 * 0.01;
            for k in 0..3 {
                let half = 0.1 + 0.05 * k as f32;
                pts[[f, 2 * k, 0]] = x;
                pts[[f, 2 * k, 1]] = half;
                pts[[f, 2 * k, 2]] = 0.5 * k as f32;
                pts[[f, 2 * k + 1, 0]] = x;
                pts[[f, 2 * k + 1, 1]] = -half;
                pts[[f, 2 * k + 1, 2]] = 0.5 * k as f32;
            }
        }
        let spans = vec![
            Span {
                first: 0,
                last: frames - 1
            };
            6
        ];
        let sides = Sides {
            pairs: vec![(0, 1), (2, 3), (4, 5)],
            half_window: 5,
            margin: 0.03,
        };
        let right = [Some(0), Some(1), Some(2), Some(3), Some(4), Some(5)];
        let skip = [false; 6];
        let tracks = Tracks::dense(pts.view(), &spans);
        let wrong = |label: &[Option<usize>], sides: &Sides, skip: &[bool]| {
            wrong_side(&tracks, label, sides, &SideSettings::default(), skip)
        };
        assert!(wrong(&right, &sides, &skip).is_empty());
        let swapped = [Some(0), Some(1), Some(2), Some(3), Some(5), Some(4)];
        assert_eq!(wrong(&swapped, &sides, &skip), vec![4, 5]);
        let mirrored = [Some(1), Some(0), Some(3), Some(2), Some(5), Some(4)];
        assert!(wrong(&mirrored, &sides, &skip).is_empty());
        // Skipped pieces are not reported.
        let skip = [false, false, false, false, true, false];
        assert_eq!(wrong(&swapped, &sides, &skip), vec![5]);
        // A right piece labelled left while the left label is nowhere: the midline says so.
        let skip = [false; 6];
        let lonely = [Some(0), Some(1), Some(2), Some(3), None, Some(4)];
        assert_eq!(wrong(&lonely, &sides, &skip), vec![5]);
        let no_margin = Sides {
            margin: 0.0,
            ..sides.clone()
        };
        assert!(wrong(&lonely, &no_margin, &skip).is_empty());
    }
}
