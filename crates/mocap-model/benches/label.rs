//! A whole `label` run: a generated 30-marker trial of 1,000 frames (100 Hz, gaps in every
//! third marker) with a 3 x 256 random-weight model on the default features, 1 thread.
//! Prints the stage timings once, so the post-processing share can be read off.

use criterion::{criterion_group, criterion_main, Criterion};
use mocap_features::FeatureConfig;
use mocap_model::{LabelSettings, Labeler};
use mocap_testkit::{moving_trial, random_model_for};

fn bench(c: &mut Criterion) {
    let model = random_model_for(&FeatureConfig::default(), 256, 3, 31, 5).expect("model");
    let labeler = Labeler::new(model, LabelSettings::default().with_threads(1)).expect("labeler");
    let t = moving_trial(30, 1000, 2);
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
