//! Where a subject faces while the marker cloud is still, from labels: the second source
//! of [`crate::config::FeatureConfig::facing`] (the first is the cloud's motion,
//! [`crate::body::BodyFrame::motion`]).
//!
//! A standing subject gives no direction of motion, and the local frame alone cannot
//! tell a front head marker of one side from a back one of the other (the four head
//! markers look the same turned by half a turn). Labelled markers can: each bilateral
//! pair (LASI and RASI, LKNE and RKNE, ...) seen in a frame points from right to left,
//! and forward is `left x up`. The labels come from the truth when training windows are
//! exported (for half the trials, so that the network also learns still frames without
//! a direction) and from a first labelling pass when a trial is labelled
//! (`mocap_model::Labeler`).

use crate::preprocess::Prepared;

/// Finds the bilateral pairs among `labels` by name: a label starting with `L` (or
/// `Left`) whose counterpart with `R` (or `Right`) exists, or ending in `_L` / `_l`
/// with a `_R` / `_r` counterpart (case-insensitive). Returns (left, right) index
/// pairs; each label is in at most one pair.
pub fn bilateral_pairs<S: AsRef<str>>(labels: &[S]) -> Vec<(usize, usize)> {
    let lower: Vec<String> = labels
        .iter()
        .map(|l| l.as_ref().to_ascii_lowercase())
        .collect();
    let find = |name: &str| lower.iter().position(|l| l == name);
    let mut used = vec![false; labels.len()];
    let mut pairs = Vec::new();
    for (i, l) in lower.iter().enumerate() {
        if used[i] {
            continue;
        }
        let mut candidates = Vec::new();
        if let Some(rest) = l.strip_prefix("left") {
            candidates.push(format!("right{rest}"));
        }
        if let Some(rest) = l.strip_prefix('l') {
            candidates.push(format!("r{rest}"));
        }
        if let Some(rest) = l.strip_suffix("_l") {
            candidates.push(format!("{rest}_r"));
        }
        for c in candidates {
            if let Some(j) = find(&c) {
                if j != i && !used[j] && c.len() > 1 {
                    used[i] = true;
                    used[j] = true;
                    pairs.push((i, j));
                    break;
                }
            }
        }
    }
    pairs
}

/// Smallest agreement between the bilateral pairs' directions (length of the mean of
/// their unit vectors) for [`facing_from_labels`] to give a direction.
pub const FACING_MIN_AGREEMENT: f64 = 0.5;

/// The horizontal direction the subject faces over the still frames of `prepared`
/// ([`crate::body::BodyFrame::is_still`]), from the points' classes: `class[p]` is point
/// p's label index (None = unlabelled) and `pairs` are (left, right) label-index pairs
/// ([`bilateral_pairs`]). Every still frame where a point of a pair's left label and one
/// of its right label are both visible adds the unit horizontal vector from the right to
/// the left one; forward is their mean, turned a quarter turn (`left x up`).
///
/// None without a body frame, without still frames or pairs seen in them, or when the
/// pairs disagree (the mean is shorter than [`FACING_MIN_AGREEMENT`]). One direction for
/// the whole trial: a subject who turns while standing still gets the mean.
pub fn facing_from_labels(
    prepared: &Prepared,
    class: &[Option<usize>],
    pairs: &[(usize, usize)],
) -> Option<[f64; 3]> {
    facing_from_labels_at(prepared, |_, p| class.get(p).copied().flatten(), pairs)
}

/// [`facing_from_labels`] for points whose class changes over the trial: `class_at(f, p)`
/// is point p's label index at frame f (None = unlabelled), as for a trial whose points
/// each hold several pieces, labelled one by one. With a `class_at` that ignores the
/// frame it equals [`facing_from_labels`] exactly (the pairs' vectors are summed in the
/// same order: frame, pair, left point, right point).
pub fn facing_from_labels_at(
    prepared: &Prepared,
    class_at: impl Fn(usize, usize) -> Option<usize>,
    pairs: &[(usize, usize)],
) -> Option<[f64; 3]> {
    let body = prepared.body.as_ref()?;
    let (nf, np) = (prepared.frames(), prepared.n_points());
    let up = body.up();
    if pairs.is_empty() {
        return None;
    }
    let (mut sum, mut n) = ([0.0f64; 3], 0usize);
    // The visible points of the current frame and their classes.
    let mut row: Vec<(usize, Option<usize>)> = Vec::with_capacity(np);
    for f in (0..nf).filter(|&f| body.is_still(f)) {
        row.clear();
        row.extend(
            (0..np)
                .filter(|&p| prepared.pos(f, p).is_some())
                .map(|p| (p, class_at(f, p))),
        );
        for &(lc, rc) in pairs {
            for &(l, _) in row.iter().filter(|x| x.1 == Some(lc)) {
                let Some(pl) = prepared.pos(f, l) else {
                    continue;
                };
                for &(r, _) in row.iter().filter(|x| x.1 == Some(rc)) {
                    let Some(pr) = prepared.pos(f, r) else {
                        continue;
                    };
                    let d = [pl[0] - pr[0], pl[1] - pr[1], pl[2] - pr[2]];
                    let u = dot(d, up);
                    let h = [d[0] - u * up[0], d[1] - u * up[1], d[2] - u * up[2]];
                    let len = dot(h, h).sqrt();
                    if len > 1e-6 {
                        for c in 0..3 {
                            sum[c] += h[c] / len;
                        }
                        n += 1;
                    }
                }
            }
        }
    }
    if n == 0 {
        return None;
    }
    let left = [sum[0] / n as f64, sum[1] / n as f64, sum[2] / n as f64];
    let agreement = dot(left, left).sqrt();
    if agreement < FACING_MIN_AGREEMENT {
        return None;
    }
    let fwd = crate::body::cross(left, up);
    let len = dot(fwd, fwd).sqrt();
    Some([fwd[0] / len, fwd[1] / len, fwd[2] / len])
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{FeatureConfig, Variant};
    use crate::preprocess::prepare;
    use mocap_io::Trial;

    /// Labels of the test body: three bilateral pairs and a midline marker.
    const LABELS: [&str; 7] = ["LASI", "RASI", "LKNE", "RKNE", "LSHO", "RSHO", "C7"];

    /// A Z-up body facing `dir` (unit, horizontal), standing still or walking 1.2 m/s
    /// along it: each pair 0.25 m wide across `dir`, at its own height (mm).
    fn body(dir: [f64; 2], speed: f64) -> Trial {
        let nf = 100;
        let mut t = Trial::new(nf, LABELS.len(), 100.0);
        let left = [-dir[1], dir[0]];
        for f in 0..nf {
            let s = speed * f as f64 * 10.0;
            for (p, &(w, h)) in [
                (1.0, 950.0),
                (-1.0, 950.0),
                (1.0, 500.0),
                (-1.0, 500.0),
                (1.0, 1450.0),
                (-1.0, 1450.0),
                (0.0, 1500.0),
            ]
            .iter()
            .enumerate()
            {
                let back = if p == 6 { -80.0 } else { 0.0 };
                let x = s * dir[0] + 125.0 * w * left[0] + back * dir[0];
                let y = s * dir[1] + 125.0 * w * left[1] + back * dir[1];
                t.set_point(f, p, Some([x as f32, y as f32, h as f32]));
            }
        }
        t
    }

    fn cfg() -> FeatureConfig {
        FeatureConfig {
            variant: Variant::Local,
            facing: true,
            ..FeatureConfig::default()
        }
    }

    /// Standing still: the pairs' right-to-left vectors give the direction faced, and
    /// filling the still frames sets every frame's motion to it.
    #[test]
    fn a_still_subject_faces_where_its_pairs_say() {
        let pairs = bilateral_pairs(&LABELS);
        assert_eq!(pairs.len(), 3);
        let class: Vec<Option<usize>> = (0..LABELS.len()).map(Some).collect();
        for dir in [[1.0, 0.0], [0.6, -0.8], [-0.28, 0.96]] {
            let mut p = prepare(&body(dir, 0.0), &cfg());
            let f = facing_from_labels(&p, &class, &pairs).unwrap();
            assert!(
                (f[0] - dir[0]).abs() < 1e-6 && (f[1] - dir[1]).abs() < 1e-6 && f[2].abs() < 1e-9,
                "{dir:?}: {f:?}"
            );
            let b = p.body.as_mut().unwrap();
            assert_eq!(b.mean_motion(0, 99), [0.0; 3]);
            let filled = b.fill_still(f);
            assert_eq!(filled, 100, "every frame is still and filled");
            let m = b.mean_motion(10, 19);
            assert!((m[0] - dir[0]).abs() < 1e-6 && (m[1] - dir[1]).abs() < 1e-6);
        }
    }

    /// No direction from labels when the subject walks (no still frames), when no pair
    /// is labelled, or when the pairs disagree (two of three swapped).
    #[test]
    fn no_direction_without_still_frames_pairs_or_agreement() {
        let pairs = bilateral_pairs(&LABELS);
        let class: Vec<Option<usize>> = (0..LABELS.len()).map(Some).collect();
        let walk = prepare(&body([1.0, 0.0], 1.2), &cfg());
        assert_eq!(facing_from_labels(&walk, &class, &pairs), None);
        let still = prepare(&body([1.0, 0.0], 0.0), &cfg());
        let none = vec![None; LABELS.len()];
        assert_eq!(facing_from_labels(&still, &none, &pairs), None);
        // LASI/RASI exchanged: the mean of -1, +1, +1 is 1/3 long (below 1/2: three
        // quarters of the pair-frames must agree).
        let one = vec![
            Some(1),
            Some(0),
            Some(2),
            Some(3),
            Some(4),
            Some(5),
            Some(6),
        ];
        assert_eq!(facing_from_labels(&still, &one, &pairs), None);
        // All three exchanged: a consistent mirror image faces backwards.
        let all = vec![
            Some(1),
            Some(0),
            Some(3),
            Some(2),
            Some(5),
            Some(4),
            Some(6),
        ];
        let f = facing_from_labels(&still, &all, &pairs).unwrap();
        assert!((f[0] + 1.0).abs() < 1e-6, "{f:?}");
        // Without the body variant there is no vertical, hence no direction.
        let rel = prepare(&body([1.0, 0.0], 0.0), &FeatureConfig::default());
        assert_eq!(facing_from_labels(&rel, &class, &pairs), None);
    }

    #[test]
    fn pairs_by_name() {
        let p = bilateral_pairs(&["LASI", "RASI", "C7", "RKNE", "LKNE", "Knee_L", "Knee_R"]);
        assert_eq!(p, vec![(0, 1), (4, 3), (5, 6)]);
        assert!(bilateral_pairs(&["L", "R"]).is_empty());
    }
}
