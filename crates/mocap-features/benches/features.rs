//! Feature computation speed: 62 markers x 10,000 frames and 30 markers x 1,000 frames,
//! 10-frame windows (step 5, K = 10, relative and body variants), on a prepared trial
//! with gaps. Preparation (gap fill + filtfilt) is benchmarked separately.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mocap_features::{prepare, windows, FeatureConfig, FeatureExtractor, Variant};
use mocap_io::Trial;

/// A walking-like cloud: markers on a 1.7 m body moving at 1.3 m/s with oscillating
/// limbs, 2% of samples missing in short gaps.
fn trial(markers: usize, frames: usize) -> Trial {
    let mut t = Trial::new(frames, markers, 100.0);
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 33) as f64) / (1u64 << 31) as f64
    };
    let offs: Vec<[f64; 3]> = (0..markers)
        .map(|_| [rnd() * 300.0 - 150.0, rnd() * 400.0 - 200.0, rnd() * 1700.0])
        .collect();
    let mut gap = vec![0usize; markers];
    for f in 0..frames {
        let time = f as f64 / 100.0;
        for (p, o) in offs.iter().enumerate() {
            if gap[p] > 0 {
                gap[p] -= 1;
                continue;
            }
            if rnd() < 0.004 {
                gap[p] = 1 + (rnd() * 8.0) as usize;
                continue;
            }
            let swing = (time * 6.0 + p as f64).sin() * 100.0 * (1.0 - o[2] / 1700.0);
            t.set_point(
                f,
                p,
                Some([
                    (1300.0 * time + o[0] + swing) as f32,
                    o[1] as f32,
                    (o[2] + 20.0 * (time * 12.0).sin()) as f32,
                ]),
            );
        }
    }
    t
}

fn bench(c: &mut Criterion) {
    for (markers, frames) in [(62usize, 10_000usize), (30, 1_000)] {
        let t = trial(markers, frames);
        for variant in [Variant::Relative, Variant::Body] {
            let cfg = FeatureConfig {
                variant,
                ..FeatureConfig::default()
            };
            let p = prepare(&t, &cfg);
            let w = windows(&p, 0, &cfg);
            let mut fx = FeatureExtractor::new(&cfg);
            let mut out = vec![0.0f32; w.len() * fx.window_size()];
            let mut g = c.benchmark_group(format!("features_{markers}x{frames}"));
            g.throughput(Throughput::Elements(w.len() as u64));
            g.bench_function(format!("{variant:?}_{}_windows", w.len()), |b| {
                b.iter(|| fx.compute(&p, &w, &mut out).unwrap())
            });
            g.finish();
        }
        let cfg = FeatureConfig::default();
        c.bench_function(&format!("prepare_{markers}x{frames}"), |b| {
            b.iter(|| prepare(&t, &cfg))
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
