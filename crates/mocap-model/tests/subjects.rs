//! Labelling a capture of several subjects: each labelled on its own, merged with prefixes.

use mocap_features::{SubjectPoints, SubjectSplit};
use mocap_io::Trial;
use mocap_model::{LabelSettings, Labeler};

/// A split into two subjects (points `a`, then points `b`, the second named `b_name`),
/// nothing set apart.
fn two_subjects(
    a: std::ops::Range<usize>,
    b: std::ops::Range<usize>,
    b_name: Option<&str>,
) -> SubjectSplit {
    SubjectSplit {
        subjects: vec![
            SubjectPoints {
                points: a.collect(),
                name: None,
            },
            SubjectPoints {
                points: b.collect(),
                name: b_name.map(String::from),
            },
        ],
        apart: Vec::new(),
    }
}

/// A labelled trial of two subjects merges with each subject's prefix, unlabelled
/// pieces numbered across subjects, the model outputs and analog data kept, and the
/// SUBJECTS group written.
#[test]
fn two_subjects_merge_into_one_prefixed_trial() {
    let cfg = mocap_features::FeatureConfig::default();
    let model = mocap_testkit::random_model_for(&cfg, 16, 1, 9, 7).unwrap();
    let labeler = Labeler::new(model, LabelSettings::default().with_threads(1)).unwrap();
    let one = mocap_testkit::moving_trial(8, 300, 1);
    let n = one.n_points();
    let mut two = Trial::new(one.frames(), 2 * n + 1, one.rate);
    two.units = one.units.clone();
    for p in 0..n {
        two.copy_point(p, &one, p);
        two.copy_point(n + p, &one, p);
        for f in 0..one.frames() {
            if let Some(v) = one.point(f, p) {
                two.set_point(f, n + p, Some([v[0], v[1] + 3000.0, v[2]]));
            }
        }
    }
    for p in 0..2 * n {
        two.labels[p] = format!("*{p}");
    }
    two.labels[2 * n] = "LKneeAngles".into();
    let split = two_subjects(0..n, n..2 * n, Some("Ben"));
    let m = labeler.label_subjects(&two, &split).unwrap();
    assert_eq!(m.subjects[0].name, "Subject1");
    assert!(m.subjects[1]
        .labelled
        .pieces
        .iter()
        .all(|p| (n..2 * n).contains(&p.source)));
    let out = m.to_trial();
    let named = |prefix: &str| out.labels.iter().filter(|l| l.starts_with(prefix)).count();
    assert!(
        named("Subject1:") > 0 && named("Ben:") > 0,
        "{:?}",
        out.labels
    );
    assert_eq!(
        named("Subject1:") + named("Ben:") + named("*") + 1,
        out.n_points()
    );
    assert_eq!(out.labels.last().map(String::as_str), Some("LKneeAngles"));
    let stars: Vec<&String> = out.labels.iter().filter(|l| l.starts_with('*')).collect();
    for (i, l) in stars.iter().enumerate() {
        assert_eq!(**l, format!("*{}", i + 1));
    }
    assert_eq!(
        out.parameters.strings("SUBJECTS", "NAMES"),
        vec!["Subject1".to_string(), "Ben".to_string()]
    );
    let side = m.sidecar(std::path::Path::new("two.c3d"), "random", 100.0, 300);
    assert_eq!(side.points.len(), out.n_points() - 1);
    for p in &side.points {
        assert_eq!(
            p.label.clone().unwrap_or_else(|| "*".into()),
            if out.labels[p.index].starts_with('*') {
                "*".to_string()
            } else {
                out.labels[p.index].clone()
            }
        );
    }
}

/// A real walk beside a bystander's six markers (six of its points played 3 m away): split
/// into two subjects by hand, the bystander is given too few labels, so its labels are
/// dropped and its points written back unlabelled; the walk keeps its labels without a
/// subject prefix, and nothing is lost.
#[test]
fn a_bystander_given_few_labels_is_set_apart() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/samples/nexgen-walk.c3d");
    let walk = mocap_io::read_trial(&path).unwrap();
    let model = mocap_model::Model::builtin("plug-in-gait").unwrap();
    let labeler = Labeler::new(model, LabelSettings::default().with_threads(1)).unwrap();
    let n = walk.n_points();
    let extra = 6;
    let mut t = Trial::new(walk.frames(), n + extra, walk.rate);
    t.units = walk.units.clone();
    for p in 0..n {
        t.copy_point(p, &walk, p);
        t.labels[p] = format!("*{p}");
    }
    for k in 0..extra {
        let src = k * 5;
        for f in 0..walk.frames() {
            if let Some(v) = walk.point(f, src) {
                t.set_point(f, n + k, Some([v[0], v[1] + 3000.0, v[2]]));
            }
        }
        t.labels[n + k] = format!("*{}", n + k);
    }
    let split = two_subjects(0..n, n..n + extra, None);
    let m = labeler.label_subjects(&t, &split).unwrap();
    assert_eq!(m.subjects.len(), 1, "the bystander is not a subject");
    assert_eq!(
        m.apart_points(),
        (n..n + extra).collect::<Vec<_>>().as_slice()
    );
    let out = m.to_trial();
    assert_eq!(
        out.n_points(),
        m.subjects[0].labelled.to_trial().n_points() + extra
    );
    let named: Vec<&String> = out.labels.iter().filter(|l| !l.starts_with('*')).collect();
    assert!(named.len() >= 30, "{named:?}");
    assert!(
        named.iter().all(|l| !l.contains(':')),
        "no prefix: {named:?}"
    );
    // The bystander's samples are written back as they were.
    let last = out.n_points() - 1;
    assert_eq!(out.point(100, last), t.point(100, n + extra - 1));
    assert!(out.parameters.strings("SUBJECTS", "NAMES").is_empty());
}
