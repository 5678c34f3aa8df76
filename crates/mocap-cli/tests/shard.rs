//! `batch --shard I/N` and `batch --merge-reports`: three shards of a few small synthetic
//! trials labelled into one folder, their reports merged back into one run's report.

use std::collections::BTreeSet;
mod common;

use std::path::Path;
use std::process::Output;

use common::{bin, parity_model, run, text};

/// `count` clean 200-frame gait trials in `dir` (synth-00000.c3d, ...).
fn synth(dir: &Path, count: usize, seed: u64) {
    let o = bin()
        .args(["synth", "--task", "gait", "--frames", "200", "--clean"])
        .args(["--count", &count.to_string(), "--seed", &seed.to_string()])
        .arg("--out-dir")
        .arg(dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_str(&text(&o.stdout)).expect("JSON on standard output")
}

fn inputs(rows: &serde_json::Value) -> Vec<String> {
    rows.as_array()
        .unwrap()
        .iter()
        .map(|r| r["input"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn three_shards_label_every_trial_once_and_merge_into_one_report() {
    let d = tempfile::tempdir().unwrap();
    let data = d.path().join("data");
    synth(&data, 3, 1);
    synth(&data.join("sub"), 2, 11);
    let out = d.path().join("out");
    let (data_s, out_s, m) = (
        data.to_str().unwrap(),
        out.to_str().unwrap(),
        parity_model(),
    );
    let mut all: Vec<String> = Vec::new();
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let o = run(&[
            "batch",
            data_s,
            "--out-dir",
            out_s,
            "--shard",
            &shard,
            "--model",
            &m,
            "--jobs",
            "1",
            "--json",
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let report = json(&o);
        assert_eq!(report["shard"]["index"], i);
        assert_eq!(report["shard"]["count"], 3);
        assert_eq!(report["planned"], 5);
        let rows = inputs(&report["rows"]);
        assert_eq!(
            rows.len(),
            if i <= 2 { 2 } else { 1 },
            "5 trials dealt to 3 shards"
        );
        let on_disk: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("batch-report.shard-{i}-of-3.json")))
                .unwrap(),
        )
        .unwrap();
        assert_eq!(on_disk, report, "the report written is the one printed");
        assert!(out
            .join(format!("batch-report.shard-{i}-of-3.csv"))
            .exists());
        all.extend(rows);
    }
    assert!(
        !out.join("batch-report.json").exists(),
        "shards write only their own reports"
    );
    let unique: BTreeSet<&String> = all.iter().collect();
    assert_eq!(unique.len(), 5, "no trial in two shards: {all:?}");

    // The merge: every input exactly once, sorted like one run's report; its CSV agrees.
    let o = run(&["batch", "--merge-reports", out_s, "--json"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("5 trials from 3 reports: 5 labelled"),
        "{}",
        text(&o.stderr)
    );
    let merged = json(&o);
    let merged_inputs = inputs(&merged);
    let mut expected: Vec<String> = unique.into_iter().cloned().collect();
    expected.sort_by(|a, b| Path::new(a).cmp(Path::new(b)));
    assert_eq!(merged_inputs, expected);
    assert!(
        merged_inputs.iter().any(|i| i.contains("sub")),
        "{merged_inputs:?}"
    );
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("batch-report.json")).unwrap())
            .unwrap();
    assert_eq!(on_disk, merged);
    let csv = std::fs::read_to_string(out.join("batch-report.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 5,
        "a header and one line per trial"
    );
    // Merging again reads the shard reports, not the merged report beside them.
    let o = run(&["batch", "--merge-reports", out_s, "--json"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(json(&o), merged);

    // A missing shard: warned by name, exit code 1, the rest still merged.
    let partial = d.path().join("partial");
    let (s1, s3) = (
        out.join("batch-report.shard-1-of-3.json"),
        out.join("batch-report.shard-3-of-3.json"),
    );
    let o = run(&[
        "batch",
        "--merge-reports",
        s1.to_str().unwrap(),
        s3.to_str().unwrap(),
        "--out-dir",
        partial.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("shard 2 of 3 is missing (no batch-report.shard-2-of-3.json)"),
        "{err}"
    );
    let csv = std::fs::read_to_string(partial.join("batch-report.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3);

    // The same trial in two reports is an error that names both.
    let copy = d.path().join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(&s1, copy.join("batch-report.shard-1-of-3.json")).unwrap();
    let o = run(&[
        "batch",
        "--merge-reports",
        out_s,
        copy.to_str().unwrap(),
        "--out-dir",
        partial.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("is in two reports") && err.contains("copy"),
        "{err}"
    );

    // Usage errors: shard 0, shard past N, neither inputs nor --merge-reports.
    for bad in ["0/3", "4/3", "1/0", "two/3"] {
        let o = run(&["batch", data_s, "--out-dir", out_s, "--shard", bad]);
        assert_eq!(o.status.code(), Some(2), "--shard {bad}");
    }
    let o = run(&["batch", "--out-dir", out_s]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--merge-reports"),
        "{}",
        text(&o.stderr)
    );
}
