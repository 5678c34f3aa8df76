//! End-to-end tests through the facade crate: generated and real trials in, labels out,
//! scored by the evaluation protocol against known answers.

use std::path::Path;

use mocap_label::eval::{prepare, score, Corruption, PieceTruth, Prediction};
use mocap_label::io::markerset::MarkerSet;
use mocap_label::model::settings::StillSettings;
use mocap_label::model::{LabelSettings, Labeler, Model};
use mocap_label::synth::{generate, SynthConfig, Task, TaskWeight};

/// Labels a prepared evaluation case and scores it.
fn label_and_score(
    labeler: &Labeler,
    truth: &mocap_label::io::Trial,
    c: &Corruption,
) -> mocap_label::eval::Scores {
    let set = &labeler.model().meta().markerset;
    let case = prepare(truth, set, c);
    let out = labeler.label(&case.trial).expect("label");
    let mut t = Vec::new();
    let mut p = Vec::new();
    for piece in &out.pieces {
        let tr = case
            .truth_at(piece.source, piece.first)
            .expect("each labelled piece is a piece of the case");
        t.push(PieceTruth {
            class: tr.class,
            source: tr.source,
            first: piece.first,
            last: piece.last,
        });
        p.push(Prediction {
            class: piece.label,
            confidence: piece.confidence,
        });
    }
    score(&out.labels, &t, &p)
}

fn synthetic(set: &MarkerSet, task: Task, seed: u64) -> mocap_label::io::Trial {
    let cfg = SynthConfig {
        markerset: set.clone(),
        tasks: vec![TaskWeight { task, weight: 1.0 }],
        frames: 400,
        frames_max: None,
        rate: 100.0,
        ..SynthConfig::default()
    };
    generate(&cfg, seed).expect("generate").trial
}

fn one_thread(model: Model) -> Labeler {
    Labeler::new(model, LabelSettings::default().with_threads(1)).unwrap()
}

#[test]
fn builtin_plug_in_gait_labels_a_held_out_synthetic_walk() {
    let model = Model::builtin("plug-in-gait").expect("the plug-in-gait model is built in");
    let set = model.meta().markerset.clone();
    let labeler = one_thread(model);
    // A seed outside the training seeds (1000001 and up).
    let walk = synthetic(&set, Task::Gait, 777_001);
    let s = label_and_score(
        &labeler,
        &walk,
        &Corruption {
            seed: 5,
            ..Corruption::default()
        },
    );
    eprintln!(
        "synthetic walk: accuracy {:.4}, ghost rejection {:.4}",
        s.accuracy, s.ghost_rejection
    );
    assert!(s.counts.true_marker_frames > 10_000);
    assert!(
        s.accuracy >= ACCURACY_FLOOR,
        "accuracy {} below {}",
        s.accuracy,
        ACCURACY_FLOOR
    );
}

#[test]
fn builtin_plug_in_gait_labels_the_real_sample() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/nexgen-walk.c3d");
    let trial = mocap_label::io::read_trial(&sample).unwrap();
    let labeler = one_thread(Model::builtin("plug-in-gait").expect("built in"));
    let s = label_and_score(
        &labeler,
        &trial,
        &Corruption {
            seed: 1,
            ..Corruption::default()
        },
    );
    eprintln!("real sample: accuracy {:.4}", s.accuracy);
    // 38 of the 39 set markers are in the sample (no RBAK).
    assert!(s.per_label.len() >= 36);
    assert!(
        s.accuracy >= REAL_FLOOR,
        "accuracy {} below {}",
        s.accuracy,
        REAL_FLOOR
    );
}

/// The rigid check (assignment step 8) on the real sample with added occlusions and
/// ghosts: the distances its own labels keep between markers of one segment take wrong
/// labels off and give free labels to pieces that fit them (the shipped model, seed 1:
/// 0.965 against 0.956 without the check). Ghost rejection stays within 0.005 of that
/// without it (0.974 against 0.977; with the plug-in-gait model shipped before 8d0b6c7,
/// 0.986 against 0.968).
#[test]
fn the_rigid_check_labels_the_occluded_real_sample_better() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/nexgen-walk.c3d");
    let trial = mocap_label::io::read_trial(&sample).unwrap();
    let model = Model::builtin("plug-in-gait").expect("built in");
    let with = one_thread(model.clone());
    let mut settings = LabelSettings::default().with_threads(1);
    settings.rigid.enabled = false;
    let without = Labeler::new(model, settings).unwrap();
    let c = Corruption {
        occlusions: 5.0,
        ghosts: 3.0,
        seed: 1,
        ..Corruption::default()
    };
    let (a, b) = (
        label_and_score(&with, &trial, &c),
        label_and_score(&without, &trial, &c),
    );
    eprintln!(
        "occluded real sample: accuracy {:.4} with the rigid check, {:.4} without; ghost rejection {:.4} / {:.4}",
        a.accuracy, b.accuracy, a.ghost_rejection, b.ghost_rejection
    );
    assert!(
        a.accuracy >= b.accuracy + 0.005,
        "{} vs {}",
        a.accuracy,
        b.accuracy
    );
    assert!(a.accuracy >= 0.96, "accuracy {}", a.accuracy);
    assert!(
        a.ghost_rejection >= b.ghost_rejection - 0.005,
        "ghost rejection {} against {}",
        a.ghost_rejection,
        b.ghost_rejection
    );
}

/// The built-in plug-in-gait model has the facing feature. The real sample is a standing
/// trial (no direction of motion), so every window is labelled a second time knowing
/// which way the first pass's labels face; that labels it better than the first pass
/// alone (the shipped model: 1.000 against 0.974; the one before it, 1.000 against 0.842,
/// the head markers turned by half a turn, LFHD for RBHD, put right).
#[test]
fn builtin_plug_in_gait_labels_a_standing_trial_twice() {
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/nexgen-walk.c3d");
    let trial = mocap_label::io::read_trial(&sample).unwrap();
    let model = Model::builtin("plug-in-gait").expect("built in");
    assert!(
        model.meta().features.facing,
        "the shipped model has the facing feature"
    );
    let twice = one_thread(model.clone());
    let once = Labeler::new(
        model,
        LabelSettings {
            still: StillSettings {
                refine: false,
                ..StillSettings::default()
            },
            ..LabelSettings::default().with_threads(1)
        },
    )
    .unwrap();
    let c = Corruption {
        seed: 1,
        ..Corruption::default()
    };
    let set = twice.model().meta().markerset.clone();
    let case = prepare(&trial, &set, &c);
    let out = twice.label(&case.trial).unwrap();
    assert!(out.windows > 1000);
    assert_eq!(out.refined_windows, out.windows, "every frame is still");
    assert_eq!(once.label(&case.trial).unwrap().refined_windows, 0);
    let (a2, a1) = (
        label_and_score(&twice, &trial, &c).accuracy,
        label_and_score(&once, &trial, &c).accuracy,
    );
    eprintln!("standing sample: {a2:.4} labelled twice, {a1:.4} once");
    // The shipped model labels the standing sample right twice (1.000) and nearly so once
    // (0.974): the second pass must still add, and leave at most one marker in 40 wrong.
    assert!(a2 > a1 && a2 >= 0.975, "twice {a2} once {a1}");
}

/// Floors set below the figures measured when the models were shipped (`mocap-label models`, docs/HISTORY.md),
/// so that a regression in features, network or assignment fails these tests.
const ACCURACY_FLOOR: f64 = 0.95;
const REAL_FLOOR: f64 = 0.85;

/// The built-in ior-full model (local features) on a held-out synthetic squat: accurate
/// with occlusions and ghosts, and the same labels when the whole trial is turned about
/// the vertical (the local heading makes the features independent of where the subject
/// faces).
#[test]
fn builtin_ior_full_labels_a_held_out_trial_however_it_is_turned() {
    let model = Model::builtin("ior-full").expect("the ior-full model is built in");
    let set = model.meta().markerset.clone();
    let labeler = one_thread(model);
    let cfg = SynthConfig {
        markerset: set.clone(),
        tasks: vec![TaskWeight {
            task: Task::Squat,
            weight: 1.0,
        }],
        frames: 400,
        frames_max: None,
        rate: 100.0,
        vertical: mocap_label::synth::Vertical::Z,
        ..SynthConfig::default()
    };
    // A seed outside the training seeds (2000001 and up).
    let trial = generate(&cfg, 777_101).expect("generate").trial;
    let hard = Corruption {
        occlusions: 5.0,
        ghosts: 3.0,
        seed: 5,
        ..Corruption::default()
    };
    let s = label_and_score(&labeler, &trial, &hard);
    eprintln!(
        "ior-full squat, occluded + ghosts: accuracy {:.4}",
        s.accuracy
    );
    assert!(s.accuracy >= 0.9, "accuracy {} below 0.9", s.accuracy);
    // Turned by 2 rad about Z: the same pieces (same shuffle seed) get the same labels.
    let mut turned = trial.clone();
    let (c, sn) = (2.0f32.cos(), 2.0f32.sin());
    for f in 0..trial.frames() {
        for p in 0..trial.n_points() {
            if let Some(v) = trial.point(f, p) {
                turned.set_point(
                    f,
                    p,
                    Some([c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2]]),
                );
            }
        }
    }
    let clean = Corruption {
        seed: 9,
        ..Corruption::default()
    };
    let a = prepare(&trial, &set, &clean);
    let b = prepare(&turned, &set, &clean);
    let la = labeler.label(&a.trial).expect("label");
    let lb = labeler.label(&b.trial).expect("label");
    assert_eq!(la.pieces.len(), lb.pieces.len());
    let same = la
        .pieces
        .iter()
        .zip(&lb.pieces)
        .filter(|(x, y)| x.label == y.label)
        .count();
    assert!(
        same + 1 >= la.pieces.len(),
        "{same} of {} pieces kept their label when the trial was turned",
        la.pieces.len()
    );
}

/// Adaptive inference (the default) gives the labels of running the network on every
/// window, on a 12 s generated walk at 200 Hz (clean and with occlusions and ghosts) and
/// on the real sample, while the network sees far fewer windows of the long walk. The
/// occluded walk's pieces are short, so its sparse pass would hold most windows: it runs
/// every window (the labels are those of every window exactly), and adaptively only when
/// `adaptive.max_sparse_share` allows it.
#[test]
fn adaptive_inference_labels_as_every_window_does_with_fewer_windows() {
    let model = Model::builtin("plug-in-gait").expect("built in");
    let set = model.meta().markerset.clone();
    let adaptive = one_thread(model.clone());
    let mut all = LabelSettings::default().with_threads(1);
    all.adaptive.enabled = false;
    let every = Labeler::new(model, all).unwrap();
    let cfg = SynthConfig {
        markerset: set.clone(),
        tasks: vec![TaskWeight {
            task: Task::Gait,
            weight: 1.0,
        }],
        frames: 2400,
        frames_max: None,
        rate: 200.0,
        ..SynthConfig::default()
    };
    let walk = generate(&cfg, 77).expect("generate").trial;
    let sample = mocap_label::io::read_trial(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/nexgen-walk.c3d"),
    )
    .unwrap();
    for (name, trial, occlude) in [
        ("walk", &walk, 0.0),
        ("walk occluded", &walk, 5.0),
        ("sample", &sample, 0.0),
    ] {
        let c = Corruption {
            occlusions: occlude,
            ghosts: if occlude > 0.0 { 3.0 } else { 0.0 },
            seed: 3,
            ..Corruption::default()
        };
        let case = prepare(trial, &set, &c);
        let a = adaptive.label(&case.trial).unwrap();
        let b = every.label(&case.trial).unwrap();
        let la: Vec<Option<usize>> = a.pieces.iter().map(|p| p.label).collect();
        let lb: Vec<Option<usize>> = b.pieces.iter().map(|p| p.label).collect();
        let differ = la.iter().zip(&lb).filter(|(x, y)| x != y).count();
        eprintln!(
            "{name}: {} of {} windows, {differ} of {} pieces differ",
            a.windows,
            b.windows,
            la.len()
        );
        assert_eq!(b.windows, b.all_windows);
        assert_eq!(a.all_windows, b.all_windows);
        assert!(a.windows <= b.windows);
        // At most one short piece in a hundred may differ (none does today).
        assert!(differ * 100 <= la.len(), "{name}: {differ} pieces differ");
        if name == "walk occluded" {
            assert_eq!(a.windows, a.all_windows, "short pieces: every window runs");
            assert_eq!(la, lb);
            let mut always = LabelSettings::default().with_threads(1);
            always.adaptive.max_sparse_share = 1.0;
            let forced = Labeler::new(Model::builtin("plug-in-gait").unwrap(), always).unwrap();
            let f = forced.label(&case.trial).unwrap();
            assert!(
                f.windows < f.all_windows,
                "adaptive when allowed: {} of {} windows",
                f.windows,
                f.all_windows
            );
        }
        if name == "walk" {
            assert!(
                a.windows * 10 < b.windows * 6,
                "the clean walk needs under 60 % of the windows: {} of {}",
                a.windows,
                b.windows
            );
        }
    }
}
