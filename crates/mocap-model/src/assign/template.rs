//! The subject's own distances between labels, from a labelled static trial
//! (`mocap-label label --static STATIC.c3d`).
//!
//! The rigid check ([`super::rigid`]) learns which pairs of labels keep their distance
//! from the trial being labelled, and the distance each keeps from the labels as the
//! network gave them. A label the network got wrong for the whole trial is then its own
//! reference and passes. With a [`Template`], the distance a rigid pair must keep comes
//! from the subject's static trial instead, as a labelling skeleton calibrated on a static
//! does in Vicon Nexus: a piece whose label puts it at the wrong distance from its
//! partners loses the label, and the piece that fits it takes it. Which pairs are rigid
//! is still learned from the trial, since everything is rigid in a static; and only pairs
//! of markers on one body segment keep the static's distance, since a joint that a trial
//! holds bent (the elbows of a runner) keeps pairs across it rigid at another distance
//! than the static's.

use mocap_io::markerset::MarkerSet;
use mocap_io::Trial;

/// Frames of the static sampled for each pair's median distance (evenly spread).
const SAMPLED_FRAMES: usize = 200;

/// The static trial's median distance between each pair of a marker set's labels, in
/// millimetres (unknown where the static lacks one of the two).
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    n_labels: usize,
    /// `n_labels x n_labels`, symmetric; NaN = unknown.
    mm: Vec<f32>,
}

/// Why a trial gives no template.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TemplateError {
    /// Fewer than three of the set's labels are in the static with samples.
    TooFewLabels {
        /// The set's labels found with samples.
        found: usize,
        /// The set's size.
        set: usize,
    },
}

impl std::fmt::Display for TemplateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TemplateError::TooFewLabels { found, set } => write!(
                f,
                "{found} of the marker set's {set} labels have samples in the static trial \
                 (at least 3 are needed; label the static first)"
            ),
        }
    }
}

impl std::error::Error for TemplateError {}

impl Template {
    /// The template of `set` from `trial`, whose labels name the set's markers (aliases
    /// and subject prefixes as [`MarkerSet::match_labels`] reads them): for each pair of
    /// labels on one body (`bodies`, per set marker: the body it moves rigidly with, `None`
    /// when unknown; [`Template::bodies`] gives them), the median distance over up to 200
    /// frames where both have a sample, in millimetres (the trial's `units` converted).
    pub fn from_trial(
        trial: &Trial,
        set: &MarkerSet,
        bodies: &[Option<usize>],
    ) -> Result<Template, TemplateError> {
        let n = set.len();
        let body = |l: usize| bodies.get(l).copied().flatten();
        let found = set.match_labels(&trial.labels).assignment;
        let to_mm = mocap_features::preprocess::unit_scale(&trial.units) * 1000.0;
        let frames = trial.frames();
        let stride = frames.div_ceil(SAMPLED_FRAMES).max(1);
        let sampled: Vec<usize> = (0..frames).step_by(stride).collect();
        let point = |l: usize, f: usize| -> Option<[f64; 3]> {
            let p = found.get(l).copied().flatten()?;
            let x = trial.points.slice(ndarray::s![f, p, ..]);
            let v = [x[0] as f64, x[1] as f64, x[2] as f64];
            v.iter().all(|c| c.is_finite()).then_some(v)
        };
        let present: Vec<usize> = (0..n)
            .filter(|&l| sampled.iter().any(|&f| point(l, f).is_some()))
            .collect();
        if present.len() < 3 {
            return Err(TemplateError::TooFewLabels {
                found: present.len(),
                set: n,
            });
        }
        let mut mm = vec![f32::NAN; n * n];
        let mut d = Vec::with_capacity(sampled.len());
        for (i, &a) in present.iter().enumerate() {
            for &b in &present[i + 1..] {
                if body(a).is_none() || body(a) != body(b) {
                    continue;
                }
                d.clear();
                for &f in &sampled {
                    if let (Some(x), Some(y)) = (point(a, f), point(b, f)) {
                        d.push(super::dist(x, y) * to_mm);
                    }
                }
                if d.is_empty() {
                    continue;
                }
                let k = d.len() / 2;
                let (_, m, _) = d.select_nth_unstable_by(k, |x, y| x.total_cmp(y));
                mm[a * n + b] = *m as f32;
                mm[b * n + a] = *m as f32;
            }
        }
        Ok(Template { n_labels: n, mm })
    }

    /// The body each marker of `set` moves rigidly with, as the synthetic trials place it
    /// ([`mocap_synth::markers::segments`], the forearm's two bones one body): the
    /// `bodies` of [`Template::from_trial`].
    pub fn bodies(set: &MarkerSet) -> Vec<Option<usize>> {
        mocap_synth::markers::segments(set)
            .into_iter()
            .map(|s| s.map(mocap_synth::body::rigid_body))
            .collect()
    }

    /// The number of labels (the marker set's size).
    pub fn n_labels(&self) -> usize {
        self.n_labels
    }

    /// The median distance between labels `a` and `b` in the static, millimetres.
    pub fn distance_mm(&self, a: usize, b: usize) -> Option<f32> {
        let n = self.n_labels;
        (a < n && b < n)
            .then(|| self.mm[a * n + b])
            .filter(|d| d.is_finite())
    }

    /// Pairs of labels whose distance is known.
    pub fn known_pairs(&self) -> usize {
        self.mm.iter().filter(|d| d.is_finite()).count() / 2
    }

    /// The template in another length unit: distances times `per_mm` (trial units per
    /// millimetre), as the rigid check reads them.
    pub fn scaled(&self, per_mm: f64) -> Template {
        Template {
            n_labels: self.n_labels,
            mm: self
                .mm
                .iter()
                .map(|d| (*d as f64 * per_mm) as f32)
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array3;

    fn set3() -> MarkerSet {
        MarkerSet::new(
            "three",
            ["A", "B", "C", "D"]
                .iter()
                .map(|l| mocap_io::markerset::MarkerDef::new(l, ""))
                .collect(),
        )
    }

    fn trial(labels: &[&str], units: &str, scale: f32) -> Trial {
        // Three points 100 mm apart along x, over 5 frames; the third is missing in frame 0.
        let mut pts = Array3::<f32>::zeros((5, labels.len(), 3));
        for f in 0..5 {
            for p in 0..labels.len() {
                pts[[f, p, 0]] = p as f32 * 100.0 * scale;
                pts[[f, p, 1]] = f as f32 * 10.0 * scale;
            }
        }
        pts[[0, 2, 0]] = f32::NAN;
        let mut t = Trial::new(5, labels.len(), 100.0);
        t.points = pts;
        t.labels = labels.iter().map(|s| s.to_string()).collect();
        t.units = units.into();
        t
    }

    #[test]
    fn medians_in_millimetres_whatever_the_unit() {
        for (units, scale) in [("mm", 1.0), ("m", 0.001)] {
            let bodies = [Some(1), Some(1), Some(1), Some(1)];
            let t =
                Template::from_trial(&trial(&["Sub:C", "A", "B"], units, scale), &set3(), &bodies)
                    .unwrap();
            assert_eq!(t.n_labels(), 4);
            // C is point 0, A point 1, B point 2.
            assert!(
                (t.distance_mm(0, 1).unwrap() - 100.0).abs() < 1e-3,
                "{units}"
            );
            assert!((t.distance_mm(2, 0).unwrap() - 100.0).abs() < 1e-3);
            assert!((t.distance_mm(1, 2).unwrap() - 200.0).abs() < 1e-3);
            assert_eq!(t.distance_mm(0, 3), None); // D is not in the static
            assert_eq!(t.distance_mm(0, 9), None);
            assert_eq!(t.known_pairs(), 3);
            let m = t.scaled(0.001);
            assert!((m.distance_mm(1, 2).unwrap() - 0.2).abs() < 1e-6);
        }
    }

    #[test]
    fn only_pairs_on_one_body() {
        // A and C on body 1, B on body 2, D unknown.
        let bodies = [Some(1), Some(2), Some(1), None];
        let t = Template::from_trial(&trial(&["C", "A", "B", "D"], "mm", 1.0), &set3(), &bodies)
            .unwrap();
        assert!(t.distance_mm(0, 2).is_some());
        assert_eq!(t.distance_mm(0, 1), None);
        assert_eq!(t.distance_mm(0, 3), None);
        assert_eq!(t.known_pairs(), 1);
        // Plug-in Gait: the pelvis markers share a body, the wrist bar's two ends too
        // (radius and ulna), the knee and the ankle do not.
        let pig = MarkerSet::builtin("plug-in-gait").unwrap();
        let b = Template::bodies(&pig);
        let of = |l: &str| b[pig.index_of(l).unwrap()];
        assert!(of("LASI").is_some() && of("LASI") == of("RPSI"));
        assert!(of("RWRA").is_some() && of("RWRA") == of("RWRB"));
        assert_ne!(of("LKNE"), of("LANK"));
        assert_ne!(of("LWRA"), of("RWRA"));
    }

    #[test]
    fn an_unlabelled_static_gives_no_template() {
        let e =
            Template::from_trial(&trial(&["*1", "*2", "A"], "mm", 1.0), &set3(), &[]).unwrap_err();
        assert_eq!(e, TemplateError::TooFewLabels { found: 1, set: 4 });
        assert!(e.to_string().contains("label the static first"), "{e}");
    }
}
