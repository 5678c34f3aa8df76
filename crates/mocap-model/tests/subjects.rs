//! Labelling a capture of several subjects: each labelled on its own, merged with prefixes.

use mocap_features::{SubjectPoints, SubjectSplit};
use mocap_io::Trial;
use mocap_model::{LabelSettings, Labeler};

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
    let split = SubjectSplit {
        subjects: vec![
            SubjectPoints {
                points: (0..n).collect(),
                name: None,
            },
            SubjectPoints {
                points: (n..2 * n).collect(),
                name: Some("Ben".into()),
            },
        ],
    };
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
