//! A single subject beside a bystander's few markers: `label` sets the bystander apart
//! (unlabelled, samples kept), writes the subject's labels without a subject prefix, and
//! loses no point.

mod common;

use common::{bin, synth, text};

#[test]
fn a_bystander_is_set_apart_and_the_subject_keeps_plain_labels() {
    let dir = tempfile::tempdir().unwrap();
    let trial = dir.path().join("jump.c3d");
    // The generator's default corruptions put a second person's 3-10 markers in this
    // trial (10 here).
    synth(
        &trial,
        &[
            "--markerset",
            "plug-in-gait",
            "--task",
            "jump",
            "--frames",
            "600",
            "--rate",
            "100",
            "--seed",
            "500060",
        ],
    );
    let out = dir.path().join("out.c3d");
    let o = bin()
        .arg("label")
        .arg(&trial)
        .arg("-o")
        .arg(&out)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let chosen = s["model"]["chosen"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(chosen.contains("bystander set apart"), "{chosen}");
    assert!(s.get("subjects").is_none(), "one subject: {s}");
    let labels: Vec<&str> = s["labels"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    assert_eq!(labels.len(), 39, "{labels:?}");
    assert!(labels.iter().all(|l| !l.contains(':')), "{labels:?}");
    // Every input point is in the output: the labelled ones, the subject's unlabelled
    // pieces and the bystander's points.
    let info = |p: &std::path::Path| {
        let o = bin().arg("info").arg(p).output().unwrap();
        text(&o.stdout)
    };
    let pieces = s["unlabelled"].as_u64().unwrap() as usize;
    let points = |t: String| -> usize {
        let line = t
            .lines()
            .find(|l| l.trim_start().starts_with("points"))
            .unwrap()
            .to_string();
        line.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    let apart: usize = chosen
        .split("; ")
        .find_map(|part| part.strip_suffix(" points of a bystander set apart, unlabelled"))
        .and_then(|n| n.parse().ok())
        .unwrap();
    assert!((3..=10).contains(&apart), "{chosen}");
    assert_eq!(points(info(&out)), 39 + pieces + apart);
    assert!(points(info(&trial)) >= 39 + apart);
}
