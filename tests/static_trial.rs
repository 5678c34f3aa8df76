//! `label --static`: the subject's own distances, from a static trial, find labels the
//! network gives wrongly for a whole trial; a static of another subject is not used.

use mocap_label::model::{LabelSettings, Labeler, Model, Template};
use mocap_label::synth::{generate, Side, SynthConfig, Task, TaskWeight};
use mocap_testkit::label_accuracy as accuracy;

/// A trial of `task` by the subject of `seed`, its markers placed 25-40 mm off (further
/// than the built-in model was trained on, as in a lab it never saw).
fn trial(task: Task, frames: usize, seed: u64, clean: bool) -> mocap_io::Trial {
    let model = Model::builtin("plug-in-gait").expect("built in");
    let mut cfg = SynthConfig {
        markerset: model.meta().markerset.clone(),
        tasks: vec![TaskWeight { task, weight: 1.0 }],
        frames,
        frames_max: None,
        rate: 100.0,
        // Drawn for every task, so that the static and the dynamic trial of one seed are
        // of one subject.
        side: Some(Side::Both),
        ..SynthConfig::default()
    };
    cfg.subject.placement_error_mm = [25.0, 40.0];
    if clean {
        cfg = cfg.clean();
    }
    generate(&cfg, seed).expect("generate").trial
}

#[test]
fn a_static_of_the_subject_mends_whole_trial_errors_and_another_changes_nothing() {
    let model = Model::builtin("plug-in-gait").expect("built in");
    let set_labels: Vec<String> = model.meta().classes[..model.meta().n_markers()].to_vec();
    let set = model.meta().markerset.clone();
    let plain = Labeler::new(model.clone(), LabelSettings::default().with_threads(1)).unwrap();
    let bodies = Template::bodies(&set);
    let own = Template::from_trial(&trial(Task::Static, 300, 9500, true), &set, &bodies).unwrap();
    let other = Template::from_trial(&trial(Task::Static, 300, 9501, true), &set, &bodies).unwrap();
    assert!(own.known_pairs() > 30, "{}", own.known_pairs());
    let with = |t: &Template| {
        Labeler::new(model.clone(), LabelSettings::default().with_threads(1))
            .unwrap()
            .with_static(t.clone(), "static".into())
            .unwrap()
    };
    // Seed 9500: an extra marker on the shank takes RTIB for the whole walk.
    let walk = trial(Task::Gait, 1000, 9500, false);
    let truth = walk.labels.clone();
    let before = plain.label(&walk).unwrap();
    let a0 = accuracy(&before, &truth, &set_labels);
    let mended = with(&own).label(&walk).unwrap();
    let a1 = accuracy(&mended, &truth, &set_labels);
    let g = mended
        .assignment
        .rigid
        .static_agreement
        .expect("a static was given");
    eprintln!("without {a0:.4}, with its own static {a1:.4} ({g:?})");
    assert!(g.used && g.agreeing * 10 >= g.pairs * 9, "{g:?}");
    assert!(a0 < 0.97 && a1 > 0.99, "{a0} -> {a1}");

    let unmoved = with(&other).label(&walk).unwrap();
    let g = unmoved.assignment.rigid.static_agreement.unwrap();
    eprintln!("with another subject's static: {g:?}");
    assert!(!g.used, "{g:?}");
    assert_eq!(unmoved.assignment.label, before.assignment.label);
}
