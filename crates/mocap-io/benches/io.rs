//! C3D read and write throughput (MB/s of file bytes) on a large generated trial:
//! 100 points x 20,000 frames at 100 Hz (5% of samples missing) plus 16 analog channels
//! at 1 kHz, in Intel float, Intel integer and DEC float files.
//!
//! `cargo bench -p mocap-io --bench io -- --quick`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mocap_io::c3d::{self, Processor, Storage, WriteOptions};
use mocap_io::Trial;

fn large_trial() -> Trial {
    let (nf, np, nc, spf) = (20_000, 100, 16, 10);
    let mut t = Trial::new(nf, np, 100.0);
    for f in 0..nf {
        for p in 0..np {
            if (f * 7 + p * 13) % 20 == 0 {
                continue;
            }
            let a = f as f32 * 0.01 + p as f32;
            t.set_point(
                f,
                p,
                Some([a.sin() * 500.0, a.cos() * 500.0, 900.0 + p as f32]),
            );
            t.residuals[[f, p]] = 0.5;
        }
    }
    t.labels = (0..np).map(|i| format!("M{i}")).collect();
    t.analog.labels = (0..nc).map(|i| format!("A{i}")).collect();
    t.analog.descriptions = vec![String::new(); nc];
    t.analog.units = vec!["V".into(); nc];
    t.analog.rate = 1000.0;
    t.analog.data = ndarray::Array2::from_shape_fn((nf * spf, nc), |(s, c)| {
        ((s as f32) * 0.001 * (c + 1) as f32).sin()
    });
    t
}

fn bench(c: &mut Criterion) {
    let trial = large_trial();
    let mut g = c.benchmark_group("c3d");
    g.sample_size(10);
    for (name, processor, storage) in [
        ("intel-float", Processor::Intel, Storage::Float),
        ("intel-integer", Processor::Intel, Storage::Integer),
        ("dec-float", Processor::Dec, Storage::Float),
    ] {
        let opts = WriteOptions { processor, storage };
        let bytes = c3d::to_bytes(&trial, &opts).expect("write");
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.bench_with_input(BenchmarkId::new("read", name), &bytes, |b, bytes| {
            b.iter(|| c3d::read(std::hint::black_box(bytes)).expect("read"))
        });
        g.bench_with_input(BenchmarkId::new("write", name), &opts, |b, opts| {
            b.iter(|| c3d::to_bytes(std::hint::black_box(&trial), opts).expect("write"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
