//! Post-processing hot path (assignment steps 1-6) on synthetic probability tables with
//! realistic gaps: 30 markers x 1,000 frames and 62 markers x 10,000 frames.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mocap_model::assign::{assign, join, AssignSettings, Classes, GhostPolicy};
use mocap_testkit::problem;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("assign");
    g.sample_size(10);
    for &(markers, frames) in &[(30usize, 1_000usize), (62, 1_000), (62, 10_000)] {
        let pb = problem(markers, frames, 1);
        let classes = Classes {
            labels: markers,
            unlabelled_class: true,
        };
        let s = AssignSettings::default();
        let a = assign(
            pb.points.view(),
            &pb.spans,
            &pb.windows,
            &pb.probs,
            classes,
            &s,
        );
        let correct = a
            .label
            .iter()
            .zip(&pb.truth)
            .filter(|(l, t)| l == t)
            .count();
        eprintln!(
            "{markers} markers x {frames} frames: {} pieces, {} windows, {} segments, {} rounds, {correct}/{} pieces right",
            pb.spans.len(),
            pb.windows.len(),
            a.frames.segments.len(),
            a.rounds,
            pb.spans.len()
        );
        g.throughput(Throughput::Elements(frames as u64));
        g.bench_function(format!("{markers}x{frames}"), |b| {
            b.iter(|| {
                let a = assign(
                    pb.points.view(),
                    &pb.spans,
                    &pb.windows,
                    &pb.probs,
                    classes,
                    &s,
                );
                join(
                    pb.points.view(),
                    &pb.spans,
                    &a,
                    markers,
                    GhostPolicy::KeepBoth,
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
