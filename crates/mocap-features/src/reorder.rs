//! Reordering a labelled trial into a marker set's order (thesis 5.3.1).

use mocap_io::markerset::MarkerSet;
use mocap_io::Trial;

/// A labelled trial in marker-set order, with the trajectories the set does not know
/// appended after the set's markers.
#[derive(Debug, Clone)]
pub struct Reordered {
    /// Points `0..n_set` are the set's markers in class order (labels = the set's labels;
    /// an absent marker is an all-NaN plane); points `n_set..` are the extraneous
    /// trajectories (labels the set does not know, generic labels included), in their
    /// original order and with their original labels.
    pub trial: Trial,
    /// Number of marker-set points (the set's length).
    pub n_set: usize,
    /// For every point of `trial`, the index of the source point it came from
    /// (`None` for an absent set marker). A set marker with several source points lists
    /// the first.
    pub source: Vec<Option<usize>>,
    /// Points of `trial` (all `>= n_set`) whose label is one of the set's substitutes
    /// (e.g. SACR for LPSI/RPSI): real markers that are no class of the set. Export keeps
    /// them as neighbours but cuts no windows for them, not even "unlabelled" ones.
    pub substitutes: Vec<usize>,
}

impl Reordered {
    /// Indices (in the source trial) of the extraneous trajectories.
    pub fn extraneous(&self) -> impl Iterator<Item = usize> + '_ {
        self.source[self.n_set..].iter().flatten().copied()
    }

    /// The class of point `p` of the reordered trial: its set index for set markers,
    /// `None` for extraneous trajectories.
    pub fn class_of(&self, p: usize) -> Option<usize> {
        (p < self.n_set).then_some(p)
    }
}

/// Reorders `trial` into `set`'s order with [`MarkerSet::index_of`] (labels matched
/// ignoring a `Subject:` prefix, case and aliases).
///
/// When several source points carry the same set label, the first one's samples are
/// used and its missing frames are filled from the later ones (a trajectory the
/// labeller split into parts); where both have data, the first wins. Everything else
/// of the trial (rate, units, first frame, analog, events, parameters) is copied.
pub fn reorder(trial: &Trial, set: &MarkerSet) -> Reordered {
    let n_set = set.len();
    let nf = trial.frames();
    let mut class_src: Vec<Vec<usize>> = vec![Vec::new(); n_set];
    let mut extra = Vec::new();
    for p in 0..trial.n_points() {
        match trial.labels.get(p).and_then(|l| set.index_of(l)) {
            Some(c) => class_src[c].push(p),
            None => extra.push(p),
        }
    }
    let total = n_set + extra.len();
    let mut out = Trial::new(nf, total, trial.rate);
    out.units = trial.units.clone();
    out.first_frame = trial.first_frame;
    out.analog = trial.analog.clone();
    out.events = trial.events.clone();
    out.parameters = trial.parameters.clone();
    let mut source = vec![None; total];
    for (c, srcs) in class_src.iter().enumerate() {
        out.labels[c] = set.markers[c].label.clone();
        out.descriptions[c] = set.markers[c].description.clone();
        source[c] = srcs.first().copied();
        for &sp in srcs {
            for f in 0..nf {
                if !out.is_visible(f, c) && trial.is_visible(f, sp) {
                    copy_sample(trial, sp, &mut out, c, f);
                }
            }
        }
    }
    for (i, &sp) in extra.iter().enumerate() {
        let q = n_set + i;
        source[q] = Some(sp);
        out.copy_point(q, trial, sp);
    }
    let substitutes = (n_set..total)
        .filter(|&q| set.substitute_of(&out.labels[q]).is_some())
        .collect();
    Reordered {
        trial: out,
        n_set,
        source,
        substitutes,
    }
}

fn copy_sample(src: &Trial, sp: usize, dst: &mut Trial, dp: usize, f: usize) {
    for c in 0..3 {
        dst.points[[f, dp, c]] = src.points[[f, sp, c]];
    }
    dst.residuals[[f, dp]] = src.residuals[[f, sp]].max(0.0);
    dst.camera_masks[[f, dp]] = src.camera_masks[[f, sp]];
}

#[cfg(test)]
mod tests {
    use super::*;
    use mocap_io::markerset::MarkerDef;

    #[test]
    fn reorders_and_keeps_extraneous() {
        let mut set = MarkerSet::new(
            "t",
            ["A", "B", "C"]
                .iter()
                .map(|l| MarkerDef::new(l, ""))
                .collect(),
        );
        set.substitutes.push(mocap_io::markerset::Substitute {
            label: "Ghost".into(),
            replaces: vec!["B".into()],
        });
        let mut t = Trial::new(4, 5, 100.0);
        t.labels = vec![
            "S:c".into(),
            "*3".into(),
            "A".into(),
            "Ghost".into(),
            "A".into(),
        ];
        for f in 0..4 {
            t.set_point(f, 0, Some([f as f32, 0.0, 0.0]));
            t.set_point(f, 1, Some([9.0, 9.0, 9.0]));
            t.set_point(f, 3, Some([7.0, 7.0, 7.0]));
        }
        t.set_point(0, 2, Some([1.0, 1.0, 1.0]));
        t.set_point(0, 4, Some([5.0, 5.0, 5.0]));
        t.set_point(2, 4, Some([2.0, 2.0, 2.0]));
        let r = reorder(&t, &set);
        assert_eq!(r.n_set, 3);
        assert_eq!(r.trial.n_points(), 5);
        assert_eq!(r.trial.labels[..3], ["A", "B", "C"]);
        assert_eq!(r.trial.labels[3..], ["*3", "Ghost"]);
        assert_eq!(r.source, vec![Some(2), None, Some(0), Some(1), Some(3)]);
        assert_eq!(r.extraneous().collect::<Vec<_>>(), vec![1, 3]);
        // A: frame 0 from the first source, frame 2 filled from the second.
        assert_eq!(r.trial.point(0, 0), Some([1.0, 1.0, 1.0]));
        assert_eq!(r.trial.point(2, 0), Some([2.0, 2.0, 2.0]));
        assert_eq!(r.trial.point(1, 0), None);
        // B absent: NaN plane.
        assert!((0..4).all(|f| r.trial.point(f, 1).is_none()));
        assert_eq!(r.trial.point(3, 2), Some([3.0, 0.0, 0.0]));
        assert_eq!(r.trial.point(1, 4), Some([7.0, 7.0, 7.0]));
        r.trial.validate().unwrap();
        assert_eq!(r.class_of(2), Some(2));
        assert_eq!(r.class_of(3), None);
        assert_eq!(r.substitutes, vec![4]);
        assert_eq!(r.substitutes, vec![4]);
    }
}

/// The points of `trial` that are markers: all but its [`model_output_points`], in order
/// (the points a subject split or a labeller looks at).
pub fn marker_points(trial: &Trial) -> Vec<usize> {
    let outputs = model_output_points(trial);
    (0..trial.n_points())
        .filter(|p| !outputs.contains(p))
        .collect()
}

/// Indices of the points of `trial` that are not markers but model outputs stored as
/// points, which neither training nor labelling should see, ascending:
/// - labels listed in the C3D parameters POINT:ANGLES, FORCES, MOMENTS, POWERS,
///   SCALARS, REACTIONS (and any other group POINT:TYPE_GROUPS names);
/// - Vicon Plug-in Gait virtual points: `CentreOfMass*`, and the segment frames, i.e.
///   four labels `XXXO`, `XXXA`, `XXXL`, `XXXP` sharing a three-letter prefix (HEDO,
///   HEDA, HEDL, HEDP; PELO, ...), all four present;
/// - copies of another point ([`copied_points`]): virtual points that repeat a marker
///   (Motion Analysis's `VRAN` of `RANK`), a trajectory exported twice.
pub fn model_output_points(trial: &Trial) -> Vec<usize> {
    let mut out = named_model_outputs(trial);
    out.extend(copied_points(trial, &out));
    out.sort_unstable();
    out
}

/// Largest difference of any coordinate, metres, between two points' samples for them to
/// be one trajectory stored twice (two markers, balls of 10 mm or more, never come
/// within this of each other).
pub const COPY_TOLERANCE_M: f64 = 1e-5;

/// The points of `trial` (other than those in `skip`) that copy another point: on every
/// frame where both have a sample (samples stored at (0, 0, 0), a coded gap, do not
/// count) they are within [`COPY_TOLERANCE_M`], and both have samples on at least ten
/// frames and on nine in ten of the copy's. Of the two, the copy is the one with a
/// generic label (`*12`, empty) when the other has a name, else the later one. Cost: one
/// frame compared per pair of points, the whole trajectory only for a pair that matches
/// there.
pub fn copied_points(trial: &Trial, skip: &[usize]) -> Vec<usize> {
    let (nf, np) = (trial.frames(), trial.n_points());
    let tol = COPY_TOLERANCE_M / crate::preprocess::unit_scale(&trial.units);
    let sample = |f: usize, p: usize| -> Option<[f32; 3]> {
        trial.point(f, p).filter(|v| v.iter().any(|&c| c != 0.0))
    };
    let close =
        |a: [f32; 3], b: [f32; 3]| (0..3).all(|k| ((a[k] as f64) - (b[k] as f64)).abs() <= tol);
    let candidates: Vec<usize> = (0..np).filter(|p| !skip.contains(p)).collect();
    // Each point's first frame with a sample and its count of samples.
    let first: Vec<Option<usize>> = (0..np)
        .map(|p| (0..nf).find(|&f| sample(f, p).is_some()))
        .collect();
    let count: Vec<usize> = (0..np)
        .map(|p| match first[p] {
            Some(f0) => (f0..nf).filter(|&f| sample(f, p).is_some()).count(),
            None => 0,
        })
        .collect();
    let generic = |p: usize| mocap_io::is_generic_label(&trial.labels[p]);
    let mut copy = vec![false; np];
    for (i, &a) in candidates.iter().enumerate() {
        for &b in &candidates[i + 1..] {
            if copy[a] || copy[b] || count[a] < 10 || count[b] < 10 {
                continue;
            }
            // The copy: the generic one of a named pair, else the later.
            let (orig, dup) = if generic(b) || !generic(a) {
                (a, b)
            } else {
                (b, a)
            };
            let Some(f0) = first[dup] else { continue };
            match (sample(f0, orig), sample(f0, dup)) {
                (Some(x), Some(y)) if close(x, y) => {}
                _ => continue,
            }
            let mut both = 0usize;
            let same = (0..nf).all(|f| match (sample(f, orig), sample(f, dup)) {
                (Some(x), Some(y)) => {
                    both += 1;
                    close(x, y)
                }
                _ => true,
            });
            if same && both >= 10 && both * 10 >= count[dup] * 9 {
                copy[dup] = true;
            }
        }
    }
    (0..np).filter(|&p| copy[p]).collect()
}

/// The model outputs `trial` names as such (the first two kinds of
/// [`model_output_points`]).
pub fn named_model_outputs(trial: &Trial) -> Vec<usize> {
    let mut groups: Vec<String> = [
        "ANGLES",
        "FORCES",
        "MOMENTS",
        "POWERS",
        "SCALARS",
        "REACTIONS",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for g in trial.parameters.strings("POINT", "TYPE_GROUPS") {
        let g = g.trim().to_ascii_uppercase();
        if !g.is_empty() && !groups.contains(&g) {
            groups.push(g);
        }
    }
    let mut listed: Vec<String> = Vec::new();
    for g in &groups {
        for l in trial.parameters.strings("POINT", g) {
            let l = mocap_io::bare_label(&l).to_ascii_uppercase();
            if !l.is_empty() {
                listed.push(l);
            }
        }
    }
    let bare: Vec<String> = trial
        .labels
        .iter()
        .map(|l| mocap_io::bare_label(l).to_ascii_uppercase())
        .collect();
    let has = |s: &str| bare.iter().any(|b| b == s);
    (0..trial.n_points())
        .filter(|&p| {
            let l = &bare[p];
            if listed.contains(l) || l.starts_with("CENTREOFMASS") || l.starts_with("CENTEROFMASS")
            {
                return true;
            }
            if l.len() == 4 && l.is_ascii() && "OALP".contains(&l[3..]) {
                let pre = &l[..3];
                return ["O", "A", "L", "P"]
                    .iter()
                    .all(|s| has(&format!("{pre}{s}")));
            }
            false
        })
        .collect()
}

/// A copy of `trial` without the points `drop` lists (indices into `trial`), and for
/// every kept point its index in `trial`.
pub fn without_points(trial: &Trial, drop: &[usize]) -> (Trial, Vec<usize>) {
    let keep: Vec<usize> = (0..trial.n_points())
        .filter(|p| !drop.contains(p))
        .collect();
    let mut out = trial.select_points(&keep);
    out.first_frame = trial.first_frame;
    out.analog = trial.analog.clone();
    out.events = trial.events.clone();
    out.parameters = trial.parameters.clone();
    (out, keep)
}

#[cfg(test)]
mod model_output_tests {
    use super::*;
    use mocap_io::params::Parameter;

    /// A trial of 40 frames whose points follow `path(p, f)` (None: no sample).
    fn trial_of(labels: &[&str], path: impl Fn(usize, usize) -> Option<[f32; 3]>) -> Trial {
        let mut t = Trial::new(40, labels.len(), 100.0);
        t.labels = labels.iter().map(|s| s.to_string()).collect();
        for f in 0..40 {
            for p in 0..labels.len() {
                if let Some(v) = path(p, f) {
                    for (k, c) in v.into_iter().enumerate() {
                        t.points[[f, p, k]] = c;
                    }
                }
            }
        }
        t
    }

    #[test]
    fn finds_copies_of_points() {
        let walk = |x: f32, f: usize| [x + 10.0 * f as f32, 200.0, 900.0];
        let t = trial_of(
            &["RANK", "*7", "LANK", "VLAN", "RHEE", "RTOE", "A", "B"],
            |p, f| match p {
                0 => Some(walk(0.0, f)),
                // An unlabelled copy of RANK, seen on its frames 5.. only.
                1 => (f >= 5).then(|| walk(0.0, f)),
                2 => Some(walk(300.0, f)),
                // A named virtual copy of LANK (the later point is the copy).
                3 => Some(walk(300.0, f)),
                // 1 mm away from RANK all along: another marker, not a copy.
                4 => Some({
                    let mut v = walk(0.0, f);
                    v[2] += 1.0;
                    v
                }),
                // Equal to RANK on its first 20 frames, then apart: not a copy.
                5 => Some(if f < 20 { walk(0.0, f) } else { walk(50.0, f) }),
                // Two points whose samples are all coded gaps (0, 0, 0): not copies.
                _ => Some([0.0; 3]),
            },
        );
        assert_eq!(copied_points(&t, &[]), vec![1, 3]);
        assert_eq!(model_output_points(&t), vec![1, 3]);
        // A point set aside already is not compared.
        assert_eq!(copied_points(&t, &[1]), vec![3]);
        // In metres the tolerance is the same length.
        let mut m = t.clone();
        m.units = "m".into();
        m.points.mapv_inplace(|v| v / 1000.0);
        assert_eq!(copied_points(&m, &[]), vec![1, 3]);
    }

    #[test]
    fn finds_model_outputs() {
        let mut t = Trial::new(2, 8, 100.0);
        t.labels = [
            "LASI",
            "S:LKneeAngles",
            "HEDO",
            "HEDA",
            "HEDL",
            "HEDP",
            "CentreOfMass",
            "LTOP",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        t.parameters.set(
            "POINT",
            Parameter::strings("ANGLES", &["LKneeAngles".to_string()]),
        );
        assert_eq!(model_output_points(&t), vec![1, 2, 3, 4, 5, 6]);
        let (u, keep) = without_points(&t, &[1, 2, 3, 4, 5, 6]);
        assert_eq!(keep, vec![0, 7]);
        assert_eq!(u.labels, vec!["LASI", "LTOP"]);
        u.validate().unwrap();
    }
}
