//! `train` end to end on a small set: it trains, then fits the confidence calibration into
//! the model it wrote. Needs a Python with torch ($MOCAP_PYTHON, or the repository's
//! .venv); prints SKIP and passes without one.

mod common;

use common::{bin, root, text};
use std::path::PathBuf;
use std::process::Command;

/// A Python that imports torch, if there is one (never installs anything).
fn python_with_torch() -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("MOCAP_PYTHON").map(PathBuf::from),
        Some(root().join(".venv/bin/python")),
        Some(root().join("training/.venv/bin/python")),
    ];
    candidates.into_iter().flatten().find(|p| {
        p.exists()
            && Command::new(p)
                .args(["-c", "import torch, safetensors"])
                .output()
                .is_ok_and(|o| o.status.success())
    })
}

#[test]
fn train_fits_the_calibration_of_the_model_it_writes() {
    let Some(py) = python_with_torch() else {
        println!("SKIP: no Python with torch ($MOCAP_PYTHON or .venv): train not run");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("model");
    let o = bin()
        .env("MOCAP_PYTHON", &py)
        .args(["train", "--markerset", "ior-lower", "--out"])
        .arg(&out)
        .args(["--synthetic", "40", "--epochs", "4", "--json"])
        .args([
            "--set",
            "calibration_trials=4",
            "--set",
            "step=40",
            "--set",
            "threads=2",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("model.json")).unwrap()).unwrap();
    let cal = &meta["calibration"];
    assert_eq!(cal["method"], "logistic", "{}", text(&o.stderr));
    assert_eq!(cal["weights"].as_array().unwrap().len(), 7);
    assert!(out.join("data/calibration/occluded.jsonl").exists());
    // The calibrated model labels a trial of its set, with confidences in [0, 1].
    let trial = dir.path().join("t.c3d");
    let o = bin()
        .args([
            "synth",
            "--markerset",
            "ior-lower",
            "--task",
            "gait",
            "--frames",
            "300",
        ])
        .args(["--seed", "77", "-o"])
        .arg(&trial)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = bin()
        .arg("label")
        .arg(&trial)
        .arg("--model")
        .arg(&out)
        .arg("-o")
        .arg(dir.path().join("t.labelled.c3d"))
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = r["mean_confidence"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&c), "{c}");
}
