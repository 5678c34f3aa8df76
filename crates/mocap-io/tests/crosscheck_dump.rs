//! Writes C3D files with our writer plus a JSON dump of what they hold, for the
//! independent cross-check `tests/py/check_c3d_written.py` (py-c3d, and ezc3d when
//! installed). Runs only when `MOCAP_C3D_CROSSCHECK_DIR` names the output folder:
//!
//! ```sh
//! MOCAP_C3D_CROSSCHECK_DIR=/tmp/xc cargo test -p mocap-io --test crosscheck_dump
//! python crates/mocap-io/tests/py/check_c3d_written.py /tmp/xc
//! ```

mod common;

use std::path::Path;

use mocap_io::c3d::{self, Processor, Storage, WriteOptions};
use mocap_io::{Event, Trial};
use serde_json::{json, Value};

/// A deterministic trial with gaps, residuals, camera masks, analog channels and events.
fn synthetic(np: usize, nf: usize, nc: usize) -> Trial {
    let mut t = Trial::new(nf, np, 120.0);
    for f in 0..nf {
        for p in 0..np {
            if (f * 13 + p * 7) % 11 == 0 {
                continue;
            }
            let v = [
                p as f32 * 25.0 + (f as f32 * 0.05).cos() * 40.0,
                -500.0 + p as f32 * 3.5 + f as f32 * 0.5,
                900.0 + (f as f32 * 0.02 + p as f32).sin() * 150.0,
            ];
            t.set_point(f, p, Some(v));
            t.residuals[[f, p]] = ((f + 3 * p) % 100) as f32 * 0.05;
            t.camera_masks[[f, p]] = ((f + p) % 128) as u8;
        }
    }
    t.labels = (0..np).map(|i| format!("Subj:MK{i}")).collect();
    t.descriptions = (0..np).map(|i| format!("marker number {i}")).collect();
    t.analog.labels = (0..nc).map(|i| format!("Force.F{i}")).collect();
    t.analog.descriptions = vec!["plate".into(); nc];
    t.analog.units = vec!["N".into(); nc];
    t.analog.rate = 480.0;
    t.analog.data = ndarray::Array2::from_shape_fn((nf * 4, nc), |(s, c)| {
        ((s as f32 * 0.1 + c as f32).sin() * 300.0 * (c + 1) as f32).round() / 4.0
    });
    t.events = vec![
        Event {
            label: "Foot Strike".into(),
            context: "Left".into(),
            time: 0.25,
            description: "Heel".into(),
        },
        Event {
            label: "Foot Off".into(),
            context: "Right".into(),
            time: 0.5,
            description: String::new(),
        },
    ];
    t
}

fn num(v: f32) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The JSON dump of a trial as our reader sees the written file.
fn dump(t: &Trial, file: &str) -> Value {
    let info = match &t.extra {
        mocap_io::FormatExtra::C3d(i) => i,
        _ => unreachable!(),
    };
    let points: Vec<Value> = (0..t.frames())
        .map(|f| {
            Value::Array(
                (0..t.n_points())
                    .map(|p| match t.point(f, p) {
                        Some(v) => json!([v[0], v[1], v[2]]),
                        None => Value::Null,
                    })
                    .collect(),
            )
        })
        .collect();
    let residuals: Vec<Vec<Value>> = (0..t.frames())
        .map(|f| {
            (0..t.n_points())
                .map(|p| num(t.residuals[[f, p]]))
                .collect()
        })
        .collect();
    let cameras: Vec<Vec<u8>> = (0..t.frames())
        .map(|f| (0..t.n_points()).map(|p| t.camera_masks[[f, p]]).collect())
        .collect();
    let analog: Vec<Vec<Value>> = t
        .analog
        .data
        .rows()
        .into_iter()
        .map(|r| r.iter().map(|v| num(*v)).collect())
        .collect();
    json!({
        "file": file,
        "processor": info.processor.name(),
        "storage": format!("{:?}", info.storage).to_lowercase(),
        "point_scale": info.point_scale,
        "frames": t.frames(),
        "first_frame": t.first_frame,
        "rate": t.rate,
        "labels": t.labels,
        "units": t.units,
        "points": points,
        "residuals": residuals,
        "cameras": cameras,
        "analog_labels": t.analog.labels,
        "analog_rate": t.analog.rate,
        "analog": analog,
        "events": t.events.iter().map(|e| json!({
            "label": e.label, "context": e.context, "time": e.time, "description": e.description
        })).collect::<Vec<_>>(),
    })
}

fn emit(dir: &Path, name: &str, t: &Trial, opts: &WriteOptions) {
    let bytes = c3d::to_bytes(t, opts).expect("write");
    let back = c3d::read(&bytes).expect("re-read");
    let file = format!("{name}.c3d");
    std::fs::write(dir.join(&file), &bytes).unwrap();
    let j = serde_json::to_string(&dump(&back, &file)).unwrap();
    std::fs::write(dir.join(format!("{name}.json")), j).unwrap();
    println!("wrote {file}");
}

#[test]
fn write_crosscheck_files() {
    let Some(dir) = std::env::var_os("MOCAP_C3D_CROSSCHECK_DIR") else {
        println!("SKIP: MOCAP_C3D_CROSSCHECK_DIR not set");
        return;
    };
    let dir = Path::new(&dir);
    std::fs::create_dir_all(dir).unwrap();
    let opts = |processor, storage| WriteOptions { processor, storage };
    let t = synthetic(20, 150, 6);
    emit(dir, "synthetic_intel_float", &t, &WriteOptions::default());
    emit(
        dir,
        "synthetic_intel_integer",
        &t,
        &opts(Processor::Intel, Storage::Integer),
    );
    emit(
        dir,
        "synthetic_dec_float",
        &t,
        &opts(Processor::Dec, Storage::Float),
    );
    emit(
        dir,
        "synthetic_dec_integer",
        &t,
        &opts(Processor::Dec, Storage::Integer),
    );
    emit(
        dir,
        "synthetic_mips_float",
        &t,
        &opts(Processor::Mips, Storage::Float),
    );
    emit(
        dir,
        "synthetic_labels2_300pts",
        &synthetic(300, 20, 0),
        &WriteOptions::default(),
    );
    let mut no_analog = synthetic(5, 30, 0);
    no_analog.events.clear();
    emit(
        dir,
        "synthetic_no_analog_no_events",
        &no_analog,
        &WriteOptions::default(),
    );
    // A trial that never had analog data (generated, TRC, TDF): analog rate 0.
    let mut never_analog = synthetic(5, 30, 0);
    never_analog.analog.rate = 0.0;
    emit(
        dir,
        "synthetic_no_analog_rate_0",
        &never_analog,
        &WriteOptions::default(),
    );
    // No points, only analog data (an EMG-only acquisition).
    emit(
        dir,
        "synthetic_no_points_analog_only",
        &synthetic(0, 200, 4),
        &WriteOptions::default(),
    );
    // No points and no analog: only frames, parameters and events.
    let mut nothing = synthetic(0, 50, 0);
    nothing.analog.rate = 0.0;
    emit(
        dir,
        "synthetic_no_points_no_analog",
        &nothing,
        &WriteOptions::default(),
    );
    // A point rate that is not a whole number (ART's 60.0033 Hz) with 3 analog samples
    // per frame: ANALOG:RATE / POINT:RATE must not fall below 3 in float arithmetic.
    let mut odd = synthetic(4, 40, 2);
    odd.rate = 60.003_288;
    odd.analog.rate = 60.003_288 * 3.0;
    odd.analog.data = ndarray::Array2::from_shape_fn((40 * 3, 2), |(s, c)| (s + c) as f32);
    emit(
        dir,
        "synthetic_odd_rate_3_samples",
        &odd,
        &WriteOptions::default(),
    );
    // More than 65,535 frames: TRIAL:ACTUAL_START_FIELD/END_FIELD and a float POINT:FRAMES.
    let mut long = synthetic(1, 70_000, 0);
    long.events.clear();
    emit(
        dir,
        "synthetic_long_70000_frames",
        &long,
        &WriteOptions::default(),
    );
    // Real trials rewritten (Intel float), from the committed samples.
    for f in common::c3d_files(&common::committed_dir()) {
        let t = c3d::read(&std::fs::read(&f).unwrap()).expect("committed sample reads");
        let stem = f.file_stem().unwrap().to_string_lossy().to_string();
        emit(
            dir,
            &format!("rewritten_{stem}"),
            &t,
            &WriteOptions::default(),
        );
    }
}
