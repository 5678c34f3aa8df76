//! Whole-pipeline benchmarks through the facade crate: reading the shipped sample trial,
//! and labelling it end to end (read excluded) with the built-in Plug-in Gait model on one
//! thread; and labelling a generated 40-marker x 1,000-frame trial (Plug-in Gait + SACR,
//! 100 Hz, all corruptions on: ghosts and extraneous points come on top) on one thread. When the build has no built-in model, a random-weight model of the same
//! architecture stands in (same cost, meaningless labels). The stage timings of one run
//! are printed first, so the share of each stage can be read off.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mocap_label::features::FeatureConfig;
use mocap_label::io::read_trial;
use mocap_label::model::testdata::random_model;
use mocap_label::model::{Architecture, LabelSettings, Labeler, Model};

fn sample() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/samples/nexgen-walk.c3d")
}

fn model() -> Model {
    if let Ok(m) = Model::builtin("plug-in-gait") {
        return m;
    }
    let cfg = FeatureConfig::default();
    let arch = Architecture {
        input_size: cfg.n_features(),
        hidden: 128,
        layers: 3,
        fc: 128,
        classes: 40,
        dropout: 0.0,
    };
    random_model(arch, serde_json::to_value(&cfg).expect("config"), 1).expect("model")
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

/// Labels `trial` once and prints its size and the stage timings.
fn describe(name: &str, labeler: &Labeler, trial: &mocap_label::io::Trial) {
    let once = labeler.label(trial).expect("label");
    eprintln!(
        "{name}: {} points x {} frames, {} pieces, {} windows ({} again with the direction faced); timings {:?}",
        trial.n_points(),
        trial.frames(),
        once.pieces.len(),
        once.windows,
        once.refined_windows,
        once.timings
    );
}

fn bench(c: &mut Criterion) {
    let bytes = std::fs::read(sample()).expect("sample trial");
    let trial = read_trial(sample()).expect("sample trial reads");
    let labeler = Labeler::new(
        model(),
        LabelSettings {
            threads: 1,
            ..LabelSettings::default()
        },
    )
    .expect("labeler");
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
