//! Generator speed: frames of a 40-marker trial per millisecond.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mocap_synth::{generate, SynthConfig, Task, TaskWeight};

fn config(task: Task, frames: usize) -> SynthConfig {
    let mut set = mocap_io::markerset::MarkerSet::builtin("plug-in-gait").unwrap();
    // 40 markers: Plug-in Gait (39) plus SACR.
    set.markers
        .push(mocap_io::markerset::MarkerDef::new("SACR", "sacrum"));
    SynthConfig {
        markerset: set,
        tasks: vec![TaskWeight { task, weight: 1.0 }],
        frames,
        rate: 100.0,
        ..SynthConfig::default()
    }
}

fn bench(c: &mut Criterion) {
    let frames = 10_000;
    let mut g = c.benchmark_group("synth");
    g.throughput(Throughput::Elements(frames as u64));
    for task in [Task::Gait, Task::Static, Task::Jump] {
        let cfg = config(task, frames);
        assert_eq!(cfg.markerset.len(), 40);
        g.bench_function(
            format!("{}_40markers_100hz_{frames}frames", task.name()),
            |b| b.iter(|| generate(&cfg, 7).unwrap()),
        );
    }
    let mut clean = config(Task::Gait, frames).clean();
    clean.subject.skin_motion = 0.0;
    g.bench_function("gait_clean", |b| b.iter(|| generate(&clean, 7).unwrap()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
