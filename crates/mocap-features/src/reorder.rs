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
/// points, which neither training nor labelling should see:
/// - labels listed in the C3D parameters POINT:ANGLES, FORCES, MOMENTS, POWERS,
///   SCALARS, REACTIONS (and any other group POINT:TYPE_GROUPS names);
/// - Vicon Plug-in Gait virtual points: `CentreOfMass*`, and the segment frames, i.e.
///   four labels `XXXO`, `XXXA`, `XXXL`, `XXXP` sharing a three-letter prefix (HEDO,
///   HEDA, HEDL, HEDP; PELO, ...), all four present.
pub fn model_output_points(trial: &Trial) -> Vec<usize> {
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
