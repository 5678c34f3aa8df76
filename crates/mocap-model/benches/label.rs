//! A whole `label` run: a generated 30-marker trial of 1,000 frames (100 Hz, gaps in every
//! third marker) with a 3 x 256 random-weight model on the default features, 1 thread.
//! Prints the stage timings once, so the post-processing share can be read off.

use criterion::{criterion_group, criterion_main, Criterion};
use mocap_features::FeatureConfig;
use mocap_model::testdata::{random_model, trial};
use mocap_model::{Architecture, LabelSettings, Labeler};

fn bench(c: &mut Criterion) {
    let cfg = FeatureConfig::default();
    let arch = Architecture {
        input_size: cfg.n_features(),
        hidden: 256,
        layers: 3,
        fc: 256,
        classes: 31,
        dropout: 0.0,
    };
    let model = random_model(arch, serde_json::to_value(&cfg).expect("cfg"), 5).expect("model");
    let labeler = Labeler::new(model, LabelSettings::default().with_threads(1)).expect("labeler");
    let t = trial(30, 1000, 2);
    let out = labeler.label(&t).expect("label");
    eprintln!(
        "{} pieces, {} windows, timings {:?}",
        out.pieces.len(),
        out.windows,
        out.timings
    );
    let mut g = c.benchmark_group("label");
    g.sample_size(10);
    g.bench_function("30x1000_1thread", |b| {
        b.iter(|| labeler.label(&t).expect("label"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
