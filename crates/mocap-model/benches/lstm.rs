//! LSTM forward pass on 3,000 windows of 10 frames (F=120, 3 x 256, FC 256, 39 classes):
//! the fused path at 1 and 2 threads and candle's stock path, with throughput in FLOP/s
//! (criterion's "elem/s" = FLOP/s) next to a single-threaded sgemm peak of the same `gemm`
//! crate measured here (1024^3).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mocap_model::{Architecture, Backend, Output};
use mocap_testkit::{random_input, random_model};

const N: usize = 3000;
const T: usize = 10;

fn arch() -> Architecture {
    Architecture {
        input_size: 120,
        hidden: 256,
        layers: 3,
        fc: 256,
        classes: 39,
        dropout: 0.0,
    }
}

/// Multiply-adds x 2 of the forward pass.
fn flops(a: &Architecture, n: usize, t: usize) -> u64 {
    let (h, f) = (a.hidden as u64, a.input_size as u64);
    let steps = (n * t) as u64;
    let mut fl = 2 * steps * f * 4 * h; // layer 0 input projection
    fl += (a.layers as u64 - 1) * 2 * steps * h * 4 * h; // other input projections
    fl += a.layers as u64 * 2 * steps * h * 4 * h; // recurrent products
    fl + 2 * n as u64 * (h * a.fc as u64 + a.fc as u64 * a.classes as u64)
}

fn sgemm(c: &mut Criterion) {
    let n = 1024;
    let a = vec![0.5f32; n * n];
    let b = vec![0.25f32; n * n];
    let mut d = vec![0f32; n * n];
    let mut g = c.benchmark_group("sgemm_peak");
    g.sample_size(10);
    g.throughput(Throughput::Elements(2 * (n * n * n) as u64));
    g.bench_function("1024^3_1thread", |bch| {
        bch.iter(|| unsafe {
            gemm::gemm(
                n,
                n,
                n,
                d.as_mut_ptr(),
                1,
                n as isize,
                false,
                a.as_ptr(),
                1,
                n as isize,
                b.as_ptr(),
                1,
                n as isize,
                0.0,
                1.0,
                false,
                false,
                false,
                gemm::Parallelism::None,
            )
        })
    });
    g.finish();
}

fn lstm(c: &mut Criterion) {
    let a = arch();
    let model = random_model(a, serde_json::Value::Null, 3).expect("model");
    let (x, lengths) = random_input(N, T, a.input_size, 4);
    let mut out = vec![0f32; N * a.classes];
    let mut g = c.benchmark_group("lstm_3000x10");
    g.sample_size(10);
    g.throughput(Throughput::Elements(flops(&a, N, T)));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        g.bench_function(format!("fused_{threads}thread"), |b| {
            b.iter(|| {
                pool.install(|| model.run(Backend::Fused, &x, &lengths, T, &mut out, Output::Probs))
                    .expect("run")
            })
        });
    }
    g.bench_function("candle_stock_default_threads", |b| {
        b.iter(|| {
            model
                .run(Backend::Candle, &x, &lengths, T, &mut out, Output::Probs)
                .expect("run")
        })
    });
    g.finish();
}

criterion_group!(benches, sgemm, lstm);
criterion_main!(benches);
