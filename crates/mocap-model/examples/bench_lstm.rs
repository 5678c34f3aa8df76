//! Times the LSTM forward pass with random weights, for comparison with
//! `training/scripts/bench_torch_lstm.py` (same shapes, same threads).
//!
//! `cargo run --release -p mocap-model --example bench_lstm -- [--windows 3000] [--frames 10]
//! [--features 120] [--hidden 256] [--layers 3] [--fc 256] [--classes 39] [--threads 1]
//! [--backend fused|candle] [--reps 3] [--block 64]`
//! Prints one line: `backend threads windows/s seconds GFLOP/s` (best of `reps`).

use std::time::Instant;

use mocap_model::{Architecture, Backend, Output};
use mocap_testkit::{random_input, random_model};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str, default: usize| -> usize {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let backend = match args
        .iter()
        .position(|a| a == "--backend")
        .and_then(|i| args.get(i + 1))
    {
        Some(b) if b == "candle" => Backend::Candle,
        _ => Backend::Fused,
    };
    let n = get("--windows", 3000);
    let t = get("--frames", 10);
    let threads = get("--threads", 1);
    let reps = get("--reps", 3).max(1);
    let arch = Architecture {
        input_size: get("--features", 120),
        hidden: get("--hidden", 256),
        layers: get("--layers", 3),
        fc: get("--fc", 256),
        classes: get("--classes", 39),
        dropout: 0.0,
    };
    let mut model = match random_model(arch, serde_json::Value::Null, 3) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    model.set_block(get("--block", mocap_model::fused::FusedNet::DEFAULT_BLOCK));
    let (x, lengths) = random_input(n, t, arch.input_size, 4);
    let lengths: Vec<usize> = lengths.iter().map(|_| t).collect();
    let mut out = vec![0f32; n * arch.classes];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let (h, f) = (arch.hidden as f64, arch.input_size as f64);
    let steps = (n * t) as f64;
    let flops =
        2.0 * steps * 4.0 * h * (f + (arch.layers as f64 - 1.0) * h + arch.layers as f64 * h);
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        let r = pool.install(|| model.run(backend, &x, &lengths, t, &mut out, Output::Probs));
        if let Err(e) = r {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
        best = best.min(t0.elapsed().as_secs_f64());
    }
    println!(
        "{} threads={threads} windows/s={:.0} seconds={:.3} GFLOP/s={:.1}",
        match backend {
            Backend::Fused => "rust-fused",
            Backend::Candle => "rust-candle-stock",
        },
        n as f64 / best,
        best,
        flops / best / 1e9
    );
}
