//! Captures of two subjects, end to end: the subjects are found, each is labelled on its
//! own, and every true marker-frame is scored against its own subject's label.

use std::path::Path;

use mocap_label::eval::{prepare, score, Corruption, PieceTruth, Prediction};
use mocap_label::features::{marker_points, split_subjects, SplitSettings};
use mocap_label::io::Trial;
use mocap_label::model::{LabelSettings, Labeler, Model};
use mocap_label::synth::{generate_crowd, SynthConfig, Task, TaskWeight};

/// The subject prefix of a label (`Subject1` of `Subject1:LASI`), "" for none.
fn prefix(label: &str) -> &str {
    mocap_label::io::label_prefix(label).unwrap_or("")
}

/// Strips `truth`'s labels, splits it into pieces and shuffles them (seed 1), finds the
/// subjects, labels each, and scores in the space subjects x markers. Every predicted
/// subject must stand for one true subject (most of its labelled frames); returns the
/// accuracy per true subject in the order of `names`.
fn label_two(labeler: &Labeler, truth: &Trial, names: &[&str]) -> Vec<f64> {
    let set = &labeler.model().meta().markerset;
    let case = prepare(
        truth,
        set,
        &Corruption {
            seed: 1,
            ..Corruption::default()
        },
    );
    let markers = marker_points(&case.trial);
    let split = split_subjects(&case.trial, &markers, &SplitSettings::default());
    assert_eq!(split.subjects.len(), names.len(), "subjects found");
    let multi = labeler.label_subjects(&case.trial, &split).expect("label");
    let subject_of = |piece: usize| {
        let src = case.truth[piece].source?;
        names.iter().position(|n| *n == prefix(&truth.labels[src]))
    };
    let mut per_subject = Vec::new();
    for (k, _) in names.iter().enumerate() {
        // The predicted subject whose labelled pieces come most from true subject k.
        let g = multi
            .subjects
            .iter()
            .position(|s| {
                let (mine, all) = s
                    .labelled
                    .pieces
                    .iter()
                    .filter(|p| p.label.is_some())
                    .fold((0, 0), |(m, a), p| {
                        (m + usize::from(subject_of(p.source) == Some(k)), a + 1)
                    });
                2 * mine > all
            })
            .expect("a predicted subject stands for each true one");
        let s = &multi.subjects[g];
        let (mut t, mut p) = (Vec::new(), Vec::new());
        for sub in &multi.subjects {
            for piece in &sub.labelled.pieces {
                let tr = &case.truth[piece.source];
                if tr.class.is_some() && subject_of(piece.source) != Some(k) {
                    continue;
                }
                // A label given by another subject is wrong for this one's markers.
                let label = if std::ptr::eq(sub, s) {
                    piece.label
                } else {
                    None
                };
                t.push(PieceTruth {
                    class: tr.class,
                    source: tr.source,
                    first: piece.first,
                    last: piece.last,
                });
                p.push(Prediction {
                    class: label,
                    confidence: piece.confidence,
                });
            }
        }
        per_subject.push(score(&s.labelled.labels, &t, &p).accuracy);
    }
    per_subject
}

fn one_thread(model: Model) -> Labeler {
    Labeler::new(model, LabelSettings::default().with_threads(1)).unwrap()
}

#[test]
fn two_synthetic_subjects_are_found_and_each_is_labelled() {
    let model = Model::builtin("plug-in-gait").expect("built in");
    let cfg = SynthConfig {
        markerset: model.meta().markerset.clone(),
        tasks: vec![TaskWeight {
            task: Task::Gait,
            weight: 1.0,
        }],
        frames: 500,
        frames_max: None,
        rate: 100.0,
        rate_choices: Vec::new(),
        ..SynthConfig::default()
    };
    let labeler = one_thread(model);
    // Seeds outside the training seeds (1000001 and up).
    let crowd = generate_crowd(&cfg, 777_005, None, 2, 1.0).expect("generate");
    let acc = label_two(&labeler, &crowd.trial, &["Subject1", "Subject2"]);
    eprintln!("two synthetic subjects: accuracy {acc:?}");
    for a in acc {
        assert!(a >= 0.97, "accuracy {a}");
    }
}

/// The real sample and the same walk played backwards, 3 m apart: two real subjects
/// (prefixes `Anna:` and `Ben:`), each labelled as well as the sample alone is.
#[test]
fn two_real_subjects_side_by_side_are_each_labelled() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/nexgen-walk.c3d");
    let one = mocap_label::io::read_trial(&sample).unwrap();
    let one = one.select_points(&marker_points(&one));
    let (nf, n) = (one.frames(), one.n_points());
    let mut two = Trial::new(nf, 2 * n, one.rate);
    two.units = one.units.clone();
    // 3 m along a horizontal axis: not the one along which the standing body's markers
    // range most (its height), in the sample's unit.
    let extent = |a: usize| {
        let v: Vec<f32> = (0..n)
            .filter_map(|p| one.point(nf / 2, p).map(|v| v[a]))
            .collect();
        v.iter().copied().fold(f32::NEG_INFINITY, f32::max)
            - v.iter().copied().fold(f32::INFINITY, f32::min)
    };
    let up = (0..3)
        .max_by(|&a, &b| extent(a).total_cmp(&extent(b)))
        .unwrap();
    let side = (up + 1) % 3;
    let shift = (3.0 / mocap_label::features::preprocess::unit_scale(&one.units)) as f32;
    for p in 0..n {
        two.copy_point(p, &one, p);
        two.labels[p] = format!("Anna:{}", mocap_label::io::bare_label(&one.labels[p]));
        two.labels[n + p] = format!("Ben:{}", mocap_label::io::bare_label(&one.labels[p]));
        for f in 0..nf {
            let v = one.point(nf - 1 - f, p).map(|mut v| {
                v[side] += shift;
                v
            });
            two.set_point(f, n + p, v);
        }
    }
    let labeler = one_thread(Model::builtin("plug-in-gait").expect("built in"));
    let acc = label_two(&labeler, &two, &["Anna", "Ben"]);
    eprintln!("two real subjects: accuracy {acc:?}");
    for a in acc {
        assert!(a >= 0.95, "accuracy {a}");
    }
}

/// Over every readable trial of the real corpus, the split finds one subject, except the
/// capture of two persons (c3d.org sample37, ART's human model), whose two subjects it
/// finds with every point of each under its own prefix.
#[test]
fn the_real_corpus_splits_only_its_capture_of_two() {
    let Some(dir) = mocap_testkit::realdata::require_dir() else {
        return;
    };
    let files = mocap_label::io::collect_trial_files(&[dir]);
    let mut read = 0;
    let mut two = 0;
    for path in &files {
        let Ok(trial) = mocap_label::io::read_trial(path) else {
            continue;
        };
        read += 1;
        let markers = marker_points(&trial);
        let split = split_subjects(&trial, &markers, &SplitSettings::default());
        let name = path.display().to_string();
        if name.contains("ART-Human_2persons") {
            two += 1;
            assert_eq!(split.subjects.len(), 2, "{name}");
            for s in &split.subjects {
                let n = s.name.clone().expect("named by the label prefixes");
                assert!(
                    s.points.iter().all(|&p| prefix(&trial.labels[p]) == n),
                    "{name}: {n}"
                );
            }
        } else {
            assert_eq!(split.subjects.len(), 1, "{name}");
        }
    }
    eprintln!("{read} real trials split, {two} of two subjects");
    assert!(read > 50 && two >= 1);
}
