//! The protocols labs run besides 100 Hz millimetres, Z up: 25 and 50 Hz, metres and
//! centimetres, Y up, labelled as well as the usual trial by the built-in model.

use mocap_label::model::{LabelSettings, Labeler, Model};
use mocap_label::synth::{generate, SynthConfig, Task, TaskWeight, Vertical};
use mocap_testkit::label_accuracy as accuracy;

#[test]
fn low_rates_other_units_and_y_up_are_labelled_as_well() {
    let model = Model::builtin("plug-in-gait").expect("built in");
    let set: Vec<String> = model.meta().classes[..model.meta().n_markers()].to_vec();
    let labeler = Labeler::new(model.clone(), LabelSettings::default().with_threads(1)).unwrap();
    for (rate, vertical, unit, scale) in [
        (25.0, Vertical::Y, "m", 0.001f32),
        (50.0, Vertical::Z, "cm", 0.1),
        (100.0, Vertical::Y, "mm", 1.0),
    ] {
        let cfg = SynthConfig {
            markerset: model.meta().markerset.clone(),
            tasks: vec![TaskWeight {
                task: Task::Gait,
                weight: 1.0,
            }],
            frames: (12.0 * rate) as usize,
            frames_max: None,
            rate,
            vertical,
            ..SynthConfig::default()
        };
        let mut trial = generate(&cfg, 77).expect("generate").trial;
        trial.points.mapv_inplace(|v| v * scale);
        trial.units = unit.to_string();
        let truth = trial.labels.clone();
        let a = accuracy(&labeler.label(&trial).unwrap(), &truth, &set);
        eprintln!("{rate} Hz, {vertical:?} up, {unit}: {a:.4}");
        assert!(a > 0.98, "{rate} Hz, {vertical:?} up, {unit}: {a}");
    }
}
