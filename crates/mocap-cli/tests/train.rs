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
            "--set",
            "hidden=32",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("model.json")).unwrap()).unwrap();
    // The network has the units asked for.
    assert_eq!(
        meta["architecture"]["hidden"], 32,
        "{}",
        meta["architecture"]
    );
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

/// `train --init` fine-tunes a built-in model: the model it writes keeps the built-in's
/// marker set, network, features and label settings, your trials always train, and a
/// marker set other than the model's is refused.
#[test]
fn train_init_fine_tunes_a_built_in_model() {
    let Some(py) = python_with_torch() else {
        println!("SKIP: no Python with torch ($MOCAP_PYTHON or .venv): train --init not run");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let own = dir.path().join("lab");
    std::fs::create_dir_all(&own).unwrap();
    let o = bin()
        .args(["synth", "--markerset", "ior-lower", "--task", "squat"])
        .args(["--frames", "200", "--seed", "78", "-o"])
        .arg(own.join("squat.c3d"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = dir.path().join("tuned");
    let o = bin()
        .env("MOCAP_PYTHON", &py)
        .args(["train", "--init", "ior-lower", "--trials"])
        .arg(&own)
        .arg("--out")
        .arg(&out)
        .args(["--synthetic", "8", "--epochs", "1"])
        .args(["--set", "calibration_trials=0", "--set", "threads=2"])
        .output()
        .unwrap();
    let log = text(&o.stderr);
    assert!(o.status.success(), "{log}");
    assert!(log.contains("starting from the weights of"), "{log}");
    assert!(log.contains("1 trial(s) under"), "{log}");
    let read = |p: PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let tuned = read(out.join("model.json"));
    let base = read(out.join("data/init/model.json"));
    assert_eq!(tuned["architecture"], base["architecture"]);
    assert_eq!(tuned["classes"], base["classes"]);
    assert_eq!(tuned["features"]["scales"], base["features"]["scales"]);
    assert_eq!(tuned["settings"], base["settings"]);
    // It labels a trial of its set.
    let o = bin()
        .arg("label")
        .arg(own.join("squat.c3d"))
        .arg("--model")
        .arg(&out)
        .arg("-o")
        .arg(dir.path().join("squat.labelled.c3d"))
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    // A marker set other than the model's, and other units, are refused: fine-tuning
    // keeps the model's classes and network.
    let refused = |extra: [&str; 2], says: &str| {
        let o = bin()
            .env("MOCAP_PYTHON", &py)
            .args(["train", "--init", "ior-lower"])
            .args(extra)
            .arg("--out")
            .arg(dir.path().join("refused"))
            .output()
            .unwrap();
        assert!(!o.status.success());
        assert!(text(&o.stderr).contains(says), "{}", text(&o.stderr));
    };
    refused(
        ["--markerset", "plug-in-gait"],
        "is not the marker set of --init",
    );
    refused(
        ["--set", "hidden=64"],
        "fine-tuning keeps the model's network",
    );
}
