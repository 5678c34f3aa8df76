//! Read and write throughput (MB/s of file bytes) of the TDF and TRC formats on a large
//! generated trial: 60 markers x 12,000 frames (2 minutes at 100 Hz), 10 % missing
//! samples in runs.
//!
//! Run: `cargo bench -p mocap-io --bench tdf_trc -- --quick`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mocap_io::{tdf, trc, Trial};

fn large_trial() -> Trial {
    let (nf, np) = (12_000, 60);
    let mut t = Trial::new(nf, np, 100.0);
    t.units = "mm".into();
    for p in 0..np {
        t.labels[p] = format!("M{p:02}");
        for f in 0..nf {
            // Gaps of 30 frames every 300 frames, staggered by marker.
            if (f + 37 * p) % 300 < 30 {
                continue;
            }
            let ph = f as f32 * 0.01 + p as f32;
            t.set_point(
                f,
                p,
                Some([
                    1000.0 * ph.sin(),
                    500.0 + 250.0 * ph.cos(),
                    900.0 + p as f32 * 10.0,
                ]),
            );
        }
    }
    t
}

fn bench(c: &mut Criterion) {
    let t = large_trial();
    let tdf_bytes = tdf::to_bytes(&t).expect("tdf write");
    let trc_bytes = trc::to_bytes(&t).expect("trc write");
    let from_tdf = tdf::read(&tdf_bytes).expect("tdf read");

    let mut g = c.benchmark_group("tdf");
    g.throughput(Throughput::Bytes(tdf_bytes.len() as u64));
    g.bench_function("read", |b| b.iter(|| tdf::read(&tdf_bytes).unwrap()));
    g.bench_function("write_new", |b| b.iter(|| tdf::to_bytes(&t).unwrap()));
    // Write-back of a trial read from the file, with one label changed.
    let mut relabelled = from_tdf.clone();
    relabelled.labels[0] = "LASI".into();
    g.bench_function("write_back_relabelled", |b| {
        b.iter(|| tdf::to_bytes(&relabelled).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("trc");
    g.throughput(Throughput::Bytes(trc_bytes.len() as u64));
    g.bench_function("read", |b| b.iter(|| trc::read(&trc_bytes).unwrap()));
    g.bench_function("write", |b| b.iter(|| trc::to_bytes(&t).unwrap()));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
