//! Whole-pipeline benchmarks through the facade crate: reading the shipped sample trial,
//! and labelling it end to end (read excluded) with the built-in Plug-in Gait model on one
//! thread; and labelling a generated 40-marker x 1,000-frame trial (Plug-in Gait + SACR,
//! 100 Hz, all corruptions on: ghosts and extraneous points come on top) on one thread. When the build has no built-in model, a random-weight model of the same
//! architecture stands in (same cost, meaningless labels). The stage timings of one run
//! are printed first, so the share of each stage can be read off.
//!
//! The 62-marker benches label a generated 62-marker x 1,745-frame gait at 240 Hz with
//! a model trained for that set (`benches/fixtures/pig-62`), with adaptive inference (the
//! default) and with the network on every window, side by side.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mocap_label::features::FeatureConfig;
use mocap_label::io::read_trial;
use mocap_label::model::{LabelSettings, Labeler, Model};
use mocap_testkit::random_model_for;

fn sample() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/nexgen-walk.c3d")
}

fn model() -> Model {
    if let Ok(m) = Model::builtin("plug-in-gait") {
        return m;
    }
    random_model_for(&FeatureConfig::default(), 128, 3, 40, 1).expect("model")
}

fn synthetic_40x1000() -> mocap_label::io::Trial {
    use mocap_label::synth::{generate, SynthConfig, Task, TaskWeight};
    let mut set = mocap_label::io::markerset::MarkerSet::builtin("plug-in-gait").expect("set");
    set.markers
        .push(mocap_label::io::markerset::MarkerDef::new("SACR", "sacrum"));
    let mut cfg = SynthConfig {
        markerset: set,
        tasks: vec![TaskWeight {
            task: Task::Gait,
            weight: 1.0,
        }],
        frames: 1000,
        rate: 100.0,
        ..SynthConfig::default()
    };
    cfg.occlusion.reduced_protocol_prob = 0.0; // all 40 markers
    generate(&cfg, 7).expect("synthetic trial").trial
}

/// The trained 62-marker fixture model.
fn model_62() -> Model {
    Model::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/fixtures/pig-62"))
        .expect("the pig-62 bench fixture loads")
}

/// A generated 62-marker x 1,745-frame gait at 240 Hz (the fixture's marker set).
fn synthetic_62x1745(model: &Model) -> mocap_label::io::Trial {
    use mocap_label::synth::{generate, SynthConfig, Task, TaskWeight};
    let cfg = SynthConfig {
        markerset: model.meta().markerset.clone(),
        tasks: vec![TaskWeight {
            task: Task::Gait,
            weight: 1.0,
        }],
        frames: 1745,
        rate: 240.0,
        ..SynthConfig::default()
    };
    generate(&cfg, 11).expect("synthetic trial").trial
}

/// Labels `trial` once and prints its size and the stage timings.
fn describe(name: &str, labeler: &Labeler, trial: &mocap_label::io::Trial) {
    let once = labeler.label(trial).expect("label");
    eprintln!(
        "{name}: {} points x {} frames, {} pieces, {} of {} windows ({} again with the direction faced); timings {:?}",
        trial.n_points(),
        trial.frames(),
        once.pieces.len(),
        once.windows,
        once.all_windows,
        once.refined_windows,
        once.timings
    );
}

fn bench(c: &mut Criterion) {
    let bytes = std::fs::read(sample()).expect("sample trial");
    let trial = read_trial(sample()).expect("sample trial reads");
    let labeler = Labeler::new(model(), LabelSettings::default().with_threads(1)).expect("labeler");
    describe("sample", &labeler, &trial);
    let mut g = c.benchmark_group("pipeline");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("read_sample_c3d", |b| {
        b.iter(|| mocap_label::io::c3d::read(&bytes).expect("read"))
    });
    g.throughput(Throughput::Elements(trial.frames() as u64));
    g.sample_size(10);
    g.bench_function("label_sample_1thread", |b| {
        b.iter(|| labeler.label(&trial).expect("label"))
    });
    let big = synthetic_40x1000();
    describe("synthetic", &labeler, &big);
    g.throughput(Throughput::Elements(big.frames() as u64));
    g.bench_function("label_synthetic_40x1000_1thread", |b| {
        b.iter(|| labeler.label(&big).expect("label"))
    });
    let every = |model: Model| {
        let mut s = LabelSettings::default().with_threads(1);
        s.adaptive.enabled = false;
        Labeler::new(model, s).expect("labeler")
    };
    let labeler_all = every(labeler.model().clone());
    describe("synthetic, every window", &labeler_all, &big);
    g.bench_function("label_synthetic_40x1000_1thread_all_windows", |b| {
        b.iter(|| labeler_all.label(&big).expect("label"))
    });
    let m62 = model_62();
    let t62 = synthetic_62x1745(&m62);
    let l62 = Labeler::new(m62.clone(), LabelSettings::default().with_threads(1)).expect("labeler");
    let l62_all = every(m62);
    describe("62 markers", &l62, &t62);
    describe("62 markers, every window", &l62_all, &t62);
    g.throughput(Throughput::Elements(t62.frames() as u64));
    g.bench_function("label_synthetic_62x1745_240hz_1thread", |b| {
        b.iter(|| l62.label(&t62).expect("label"))
    });
    g.bench_function("label_synthetic_62x1745_240hz_1thread_all_windows", |b| {
        b.iter(|| l62_all.label(&t62).expect("label"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
