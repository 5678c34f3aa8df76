//! Long trials labelled in blocks (`blocks.frames`) get the labels the whole trial gets.

use mocap_label::model::{LabelSettings, Labeler, Model};
use mocap_label::synth::{generate, SynthConfig, Task, TaskWeight};
use mocap_testkit::label_accuracy as accuracy;

/// A 30 s walk with occlusions and ghosts, in three blocks of 10 s and at once: both
/// label it as well, and the blocked run merges one label per piece.
#[test]
fn a_trial_in_blocks_is_labelled_as_well_as_at_once() {
    let model = Model::builtin("plug-in-gait").expect("built in");
    let set: Vec<String> = model.meta().classes[..model.meta().n_markers()].to_vec();
    let cfg = SynthConfig {
        markerset: model.meta().markerset.clone(),
        tasks: vec![TaskWeight {
            task: Task::Gait,
            weight: 1.0,
        }],
        frames: 3_000,
        frames_max: None,
        rate: 100.0,
        ..SynthConfig::default()
    };
    let trial = generate(&cfg, 41).expect("generate").trial;
    let truth = trial.labels.clone();
    let label = |frames: usize| {
        let mut s = LabelSettings::default().with_threads(1);
        s.blocks.frames = frames;
        s.blocks.margin_s = 2.0;
        Labeler::new(model.clone(), s)
            .unwrap()
            .label(&trial)
            .unwrap()
    };
    let whole = label(0);
    let blocked = label(1_000);
    assert!(
        !whole.assignment.frames.segments.is_empty(),
        "at once: per-frame choices"
    );
    assert!(
        blocked.assignment.frames.segments.is_empty(),
        "in blocks: merged, no per-frame choices"
    );
    assert_eq!(whole.pieces.len(), blocked.pieces.len(), "the same pieces");
    let (a, b) = (
        accuracy(&whole, &truth, &set),
        accuracy(&blocked, &truth, &set),
    );
    eprintln!("at once {a:.4}, in blocks {b:.4}");
    assert!(a > 0.97, "at once {a}");
    assert!(b > a - 0.01, "in blocks {b} against {a}");
    // One label per frame: no two overlapping pieces share a label unless a ghost pair.
    let ghosts = &blocked.assignment.ghosts;
    for (i, p) in blocked.pieces.iter().enumerate() {
        for (j, q) in blocked.pieces.iter().enumerate().skip(i + 1) {
            if p.label.is_some() && p.label == q.label && p.first <= q.last && q.first <= p.last {
                assert!(ghosts.contains(&(i, j)), "pieces {i} and {j} share a label");
            }
        }
    }
    // Written, the blocked trial has each label once.
    let out = blocked.to_trial();
    let mut names: Vec<&String> = out.labels.iter().filter(|l| set.contains(l)).collect();
    let n = names.len();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), n);
}
