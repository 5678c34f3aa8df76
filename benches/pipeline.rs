//! Whole-pipeline benchmarks through the facade crate: reading the shipped sample trial,
//! and labelling it end to end (read excluded) with the built-in Plug-in Gait model on one
//! thread. When the build has no built-in model, a random-weight model of the same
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
        hidden: 256,
        layers: 3,
        fc: 256,
        classes: 40,
        dropout: 0.0,
    };
    random_model(arch, serde_json::to_value(&cfg).expect("config"), 1).expect("model")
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
    let once = labeler.label(&trial).expect("label");
    eprintln!(
        "sample: {} points x {} frames, {} pieces, {} windows; timings {:?}",
        trial.n_points(),
        trial.frames(),
        once.pieces.len(),
        once.windows,
        once.timings
    );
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
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
