//! End-to-end tests of `label`, `batch`, `eval`, `models` and `report` on real files, with
//! the small committed parity model (its marker set is generic, so these tests check the
//! plumbing, files and JSON; accuracy is measured by `eval` with the built-in models).

mod common;

use std::path::PathBuf;

use common::{parity_model, run, sample, text};

/// The sample copied into `d` as walk.c3d, and its bytes (to check it is never changed).
fn copy_sample(d: &tempfile::TempDir) -> (PathBuf, Vec<u8>) {
    let input = d.path().join("walk.c3d");
    std::fs::copy(sample(), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    (input, before)
}

#[test]
fn label_writes_trial_and_sidecar_and_json() {
    let d = tempfile::tempdir().unwrap();
    let (input, before) = copy_sample(&d);
    let m = parity_model();
    let o = run(&[
        "label",
        input.to_str().unwrap(),
        "--model",
        &m,
        "--threads",
        "1",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    for key in [
        "labels",
        "unlabelled",
        "mean_confidence",
        "windows",
        "model",
        "timings_ms",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in ["name", "layers", "hidden", "inputs", "window"] {
        assert!(v["model"].get(key).is_some(), "missing model.{key}");
    }
    for key in [
        "read",
        "preprocess",
        "features",
        "network",
        "assignment",
        "write",
        "total",
    ] {
        assert!(
            v["timings_ms"][key].as_f64().is_some(),
            "missing timings_ms.{key}"
        );
    }
    assert_eq!(v["model"]["layers"], 3);
    assert_eq!(v["model"]["inputs"], 38);
    assert!(v["windows"].as_u64().unwrap() > 1000);
    // Default output name, input untouched.
    let out = d.path().join("walk.labelled.c3d");
    assert!(out.exists());
    assert_eq!(std::fs::read(&input).unwrap(), before);
    // The labelled trial reads back with every input sample kept (labelled + unlabelled).
    let o = run(&["info", "--json", out.to_str().unwrap()]);
    let info: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    assert_eq!(info["frames"], 721);
    let found = v["labels"].as_array().unwrap().len() as u64;
    assert_eq!(
        info["points"].as_u64().unwrap(),
        found + v["unlabelled"].as_u64().unwrap()
    );
    // The sidecar feeds the report.
    let side = d.path().join("walk.labelled.json");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&side).unwrap()).unwrap();
    assert_eq!(s["format"], "mocap-label-result/1");
    let html = d.path().join("r.html");
    let o = run(&[
        "report",
        out.to_str().unwrap(),
        "-o",
        html.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let r: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    assert_eq!(r["sidecar"], true);
    assert_eq!(r["labels"].as_u64().unwrap(), found);
}

/// The built-in plug-in-gait model has the facing feature: the standing sample's windows
/// are all labelled again with the direction faced (`refined_windows`), and
/// `--set still.refine=false` labels once. A parity-fixture model (no facing) never refines.
#[test]
fn label_reports_the_second_pass_and_a_setting_turns_it_off() {
    let d = tempfile::tempdir().unwrap();
    let (input, _) = copy_sample(&d);
    let json = |extra: &[&str]| {
        let out = d.path().join("o.c3d");
        let mut args = vec![
            "label",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--threads",
            "1",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", text(&o.stderr));
        serde_json::from_str::<serde_json::Value>(&text(&o.stdout)).unwrap()
    };
    let v = json(&["--model", "plug-in-gait"]);
    assert!(v["windows"].as_u64().unwrap() > 1000);
    if cfg!(target_os = "linux") {
        // The process's peak memory: the model, the trial and its output, well under 1 GB.
        let mb = v["peak_rss_mb"].as_f64().expect("peak_rss_mb on Linux");
        assert!(mb > 5.0 && mb < 1000.0, "{mb}");
    }
    assert_eq!(v["refined_windows"], v["windows"]);
    let v = json(&["--model", "plug-in-gait", "--set", "still.refine=false"]);
    assert_eq!(v["refined_windows"], 0);
    // A settings file and --set after it; --min-confidence last. The least confidence
    // leaves more pieces unlabelled.
    let file = d.path().join("settings.json");
    std::fs::write(
        &file,
        r#"{"min_confidence": 0.2, "still": {"refine": false}}"#,
    )
    .unwrap();
    let all = json(&["--model", "plug-in-gait"]);
    let sure = json(&[
        "--model",
        "plug-in-gait",
        "--settings",
        file.to_str().unwrap(),
        "--set",
        "still.refine=true",
        "--min-confidence",
        "0.999",
    ]);
    assert_eq!(sure["refined_windows"], sure["windows"]);
    assert!(
        sure["unlabelled"].as_u64().unwrap() > all["unlabelled"].as_u64().unwrap(),
        "{sure} vs {all}"
    );
    let m = parity_model();
    let v = json(&["--model", &m]);
    assert_eq!(v["refined_windows"], 0);
}

/// A misspelt or out-of-range setting is refused before anything is written, naming
/// the key.
#[test]
fn label_refuses_unknown_and_out_of_range_settings() {
    let d = tempfile::tempdir().unwrap();
    let (input, _) = copy_sample(&d);
    let out = d.path().join("o.c3d");
    for (set, needle) in [
        ("rigid.sprad_mm=10", "rigid.sprad_mm"),
        ("rigid.spread_mm=-3", "rigid.spread_mm"),
        ("links.max_gap_s=soon", "links.max_gap_s"),
    ] {
        let o = run(&[
            "label",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--model",
            "plug-in-gait",
            "--set",
            set,
        ]);
        assert_eq!(o.status.code(), Some(1), "{set}");
        let err = text(&o.stderr);
        assert!(err.contains(needle), "{set}: {err}");
        assert!(!out.exists(), "{set}: an output was written");
    }
}

#[test]
fn label_refuses_to_overwrite_its_input() {
    let d = tempfile::tempdir().unwrap();
    let (input, before) = copy_sample(&d);
    let m = parity_model();
    let o = run(&[
        "label",
        input.to_str().unwrap(),
        "-o",
        input.to_str().unwrap(),
        "--model",
        &m,
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("overwrite"), "{}", text(&o.stderr));
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

#[test]
fn label_errors_name_the_file() {
    let d = tempfile::tempdir().unwrap();
    let bad = d.path().join("bad.c3d");
    std::fs::write(&bad, vec![7u8; 2048]).unwrap();
    let m = parity_model();
    let o = run(&["label", bad.to_str().unwrap(), "--model", &m]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("bad.c3d"), "{}", text(&o.stderr));
    let o = run(&[
        "label",
        sample().to_str().unwrap(),
        "--model",
        "no-such-model",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let o = run(&["label", sample().to_str().unwrap(), "--min-confidence", "2"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "out-of-range option is a usage error"
    );
}

#[test]
fn batch_goes_on_after_a_corrupt_trial_and_resumes() {
    let d = tempfile::tempdir().unwrap();
    let data = d.path().join("data");
    std::fs::create_dir_all(data.join("sub")).unwrap();
    std::fs::copy(sample(), data.join("a.c3d")).unwrap();
    std::fs::write(data.join("b.c3d"), b"corrupt corrupt corrupt").unwrap();
    std::fs::copy(sample(), data.join("sub/c.c3d")).unwrap();
    let out = d.path().join("out");
    let m = parity_model();
    let args = [
        "batch",
        data.to_str().unwrap(),
        "--out-dir",
        out.to_str().unwrap(),
        "--jobs",
        "2",
        "--model",
        &m,
        "--json",
    ];
    let o = run(&args);
    assert_eq!(o.status.code(), Some(1), "a failed trial gives exit code 1");
    let rows: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    let status: Vec<&str> = rows.iter().map(|r| r["status"].as_str().unwrap()).collect();
    assert_eq!(status, ["ok", "error", "ok"]);
    assert!(rows[1]["error"].as_str().unwrap().contains("b.c3d"));
    assert!(out.join("a.labelled.c3d").exists());
    assert!(out.join("sub/c.labelled.c3d").exists());
    let csv = std::fs::read_to_string(out.join("batch-report.csv")).unwrap();
    assert!(csv.starts_with("input,output,status,error,labels"));
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with(",time_ms,linked,rigid"));
    assert!(
        rows[0]["linked"].is_u64() && rows[0]["rigid"].is_u64(),
        "each row counts its linked and rigid-check pieces"
    );
    assert_eq!(csv.lines().count(), 4);
    // Resume: done trials are skipped, the broken one is tried again.
    let o = run(&[&args[..], &["--resume"]].concat());
    let rows: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    let status: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["status"].as_str().unwrap())
        .collect();
    assert_eq!(status, ["skipped", "error", "skipped"]);
}

#[test]
fn eval_reports_the_protocol_keys() {
    let m = parity_model();
    let s = sample();
    let o = run(&[
        "eval",
        "--truth",
        s.to_str().unwrap(),
        "--model",
        &m,
        "--occlude",
        "2",
        "--ghosts",
        "1",
        "--seed",
        "3",
        "--threads",
        "1",
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    for key in [
        "accuracy",
        "precision",
        "recall",
        "f1_macro",
        "ghost_rejection",
        "ece",
        "per_label",
        "confused",
        "counts",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    // The parity model's marker set (M0..) names none of the PiG labels: every real
    // marker is extraneous for it.
    assert_eq!(v["counts"]["true_marker_frames"], 0);
    assert!(v["counts"]["extraneous_frames"].as_u64().unwrap() > 20_000);
    let g = v["ghost_rejection"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&g));
}

#[test]
fn models_lists_json() {
    let o = run(&["models", "--json"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    for m in v.as_array().unwrap() {
        assert!(m["markers"].as_u64().unwrap() > 0);
        assert!(m["inputs"].as_u64().unwrap() > 0);
    }
}

/// `label --static`: the static's agreement in the JSON and the text, and a static that
/// cannot be read named in the error.
#[test]
fn label_static_reports_whether_the_static_was_used() {
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n).to_str().unwrap().to_string();
    // One subject (the side set, so that both tasks draw the same subject), and another.
    for (task, frames, seed, out) in [
        ("static", "200", "9500", "static.c3d"),
        ("gait", "600", "9500", "walk.c3d"),
        ("static", "200", "9501", "other.c3d"),
    ] {
        let o = run(&[
            "synth",
            "--markerset",
            "plug-in-gait",
            "--task",
            task,
            "--frames",
            frames,
            "--rate",
            "100",
            "--seed",
            seed,
            "--set",
            "side=both",
            "-o",
            &p(out),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let label = |st: &str, json: bool| {
        let mut args = vec![
            "label".to_string(),
            p("walk.c3d"),
            "-o".into(),
            p("out.c3d"),
            "--model".into(),
            "plug-in-gait".into(),
            "--threads".into(),
            "1".into(),
            "--static".into(),
            st.into(),
        ];
        if json {
            args.push("--json".into());
        }
        run(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let o = label(&p("static.c3d"), true);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    let st = &v["static"];
    assert_eq!(st["used"], true, "{st}");
    assert!(st["pairs"].as_u64().unwrap() > 20, "{st}");
    assert!(st["agreeing"].as_u64().unwrap() * 10 >= st["pairs"].as_u64().unwrap() * 9);

    let o = label(&p("other.c3d"), false);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("NOT used"), "{}", text(&o.stdout));

    let o = label(&p("missing.c3d"), false);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("missing.c3d"),
        "{}",
        text(&o.stderr)
    );
}
