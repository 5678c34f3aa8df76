//! `eval --pieces` and `calibrate` (the scored pieces, the fit, a calibrated model's
//! confidences) and the ghost policy as `eval` counts it, on generated trials.

mod common;

use common::{root, run, text};
use std::path::Path;

fn lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn logit(p: f64) -> f64 {
    let p = p.clamp(1e-4, 1.0 - 1e-4);
    (p / (1.0 - p)).ln()
}

/// The probability the calibration's documented features and weights give.
fn probability(weights: &[f64], e: &serde_json::Value) -> f64 {
    let g = |k: &str| e[k].as_f64().unwrap();
    let x = [
        1.0,
        logit(g("vote")),
        logit(g("mean_prob")),
        logit(g("rival_prob")),
        logit(g("contest")),
        g("duration_s").max(0.01).ln(),
        g("crowding").max(1.0).ln(),
    ];
    let z: f64 = x.iter().zip(weights).map(|(a, b)| a * b).sum();
    1.0 / (1.0 + (-z).exp())
}

#[test]
fn pieces_fit_and_a_calibrated_model_reports_the_fitted_probability() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let trials = d.join("trials");
    let o = run(&[
        "synth",
        "--markerset",
        "plug-in-gait",
        "--tasks",
        "gait,squat,static",
        "--frames",
        "300",
        "--count",
        "3",
        "--seed",
        "31",
        "--out-dir",
        trials.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // Many ghosts, so that some labels are wrong and the fit has both outcomes.
    // `calibrated` as given: the first run scores vote shares.
    let eval = |model: &str, out: &Path, calibrated: bool| {
        let calibrated = format!("calibrated={calibrated}");
        let o = run(&[
            "eval",
            "--truth",
            trials.to_str().unwrap(),
            "--model",
            model,
            "--occlude",
            "5",
            "--ghosts",
            "12",
            "--seed",
            "2",
            "--threads",
            "1",
            "--set",
            &calibrated,
            "--pieces",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    };
    let before = d.join("before.jsonl");
    eval("plug-in-gait", &before, false);
    let scored = lines(&before);
    assert!(scored.len() > 100, "{} pieces", scored.len());
    for l in &scored {
        let e = &l["evidence"];
        match l["label"].as_str() {
            Some(label) => {
                assert_eq!(l["correct"], l["truth"].as_str() == Some(label), "{l}");
                for k in ["vote", "mean_prob", "rival_prob", "contest"] {
                    let v = e[k].as_f64().unwrap();
                    assert!((0.0..=1.0 + 1e-6).contains(&v), "{k} = {v} in {l}");
                }
                assert!(e["crowding"].as_f64().unwrap() >= 1.0, "{l}");
                // Uncalibrated, the confidence is the vote share.
                assert_eq!(l["confidence"], e["vote"], "{l}");
            }
            None => assert_eq!(l["correct"], false, "{l}"),
        }
        let frames = l["last"].as_u64().unwrap() + 1 - l["first"].as_u64().unwrap();
        let dur = e["duration_s"].as_f64().unwrap();
        if l["label"].is_string() {
            assert!((dur - frames as f64 / 100.0).abs() < 1e-4, "{l}");
        }
    }
    assert!(scored
        .iter()
        .any(|l| l["correct"] == false && l["label"].is_string()));

    // A copy of the built-in model, calibrated on those pieces.
    let model = d.join("model");
    std::fs::create_dir(&model).unwrap();
    let builtin = root().join("crates/mocap-model/models/plug-in-gait");
    for f in ["model.json", "model.safetensors"] {
        std::fs::copy(builtin.join(f), model.join(f)).unwrap();
    }
    let o = run(&[
        "calibrate",
        before.to_str().unwrap(),
        "--into",
        model.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let fit: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let weights: Vec<f64> = fit["calibration"]["weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_f64().unwrap())
        .collect();
    assert_eq!(weights.len(), 7);
    // In sample, the fit does not make the calibration worse than the vote share.
    for r in fit["per_file"].as_object().unwrap().values() {
        let (b, a) = (
            r["ece_before"].as_f64().unwrap(),
            r["ece_after"].as_f64().unwrap(),
        );
        assert!(a <= b + 0.05, "ECE {b} -> {a}");
    }
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model.join("model.json")).unwrap()).unwrap();
    assert_eq!(
        meta["calibration"]["weights"],
        fit["calibration"]["weights"]
    );

    // The calibrated model gives the same labels, each with the fitted probability.
    let after = d.join("after.jsonl");
    eval(model.to_str().unwrap(), &after, true);
    let rescored = lines(&after);
    assert_eq!(rescored.len(), scored.len());
    for (a, b) in scored.iter().zip(&rescored) {
        assert_eq!(a["label"], b["label"]);
        assert_eq!(a["evidence"], b["evidence"]);
        if b["label"].is_string() {
            let want = probability(&weights, &b["evidence"]);
            let got = b["confidence"].as_f64().unwrap();
            assert!((got - want).abs() < 1e-4, "{got} vs {want} for {b}");
        }
    }
}

#[test]
fn calibrate_names_the_bad_line_and_wants_an_output() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p.jsonl");
    std::fs::write(&p, "{\"file\": \"a.c3d\"}\n").unwrap();
    let o = run(&["calibrate", p.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(err.contains("p.jsonl: line 1"), "{err}");
    let o = run(&["calibrate", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("nothing to write"));
}

/// `eval --json` counts on generated trials with many ghosts, with `--set` options.
fn ghost_counts(trials: &Path, set: &[&str]) -> (u64, u64, u64) {
    let mut args = vec![
        "eval",
        "--truth",
        trials.to_str().unwrap(),
        "--model",
        "plug-in-gait",
        "--ghosts",
        "8",
        "--seed",
        "3",
        "--threads",
        "1",
        "--json",
    ];
    args.extend_from_slice(set);
    let o = run(&args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &r["counts"];
    (
        c["correct"].as_u64().unwrap(),
        c["extraneous_rejected"].as_u64().unwrap(),
        c["extraneous_frames"].as_u64().unwrap(),
    )
}

#[test]
fn the_drop_ghost_policy_only_takes_labels_off_ghosts_weaker_twins() {
    let dir = tempfile::tempdir().unwrap();
    let trials = dir.path().join("trials");
    let o = run(&[
        "synth",
        "--markerset",
        "plug-in-gait",
        "--tasks",
        "gait,run",
        "--frames",
        "400",
        "--count",
        "2",
        "--seed",
        "41",
        "--out-dir",
        trials.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (right_keep, rejected_keep, extraneous) = ghost_counts(&trials, &[]);
    let (right_drop, rejected_drop, extraneous_drop) =
        ghost_counts(&trials, &["--set", "assign.ghost_policy=drop"]);
    assert_eq!(extraneous, extraneous_drop);
    // Dropping labels after every other step never labels anything new ...
    assert!(right_drop <= right_keep);
    // ... and here it leaves ghosts that kept a label before unlabelled.
    assert!(
        rejected_drop > rejected_keep,
        "{rejected_keep} -> {rejected_drop} of {extraneous}"
    );
}
