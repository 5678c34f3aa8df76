//! `eval --extras N`: markers outside the set, each fixed to a segment of the truth trial,
//! are added to the case and scored as extraneous; the set's markers are scored as before.

mod common;

use common::{bin, synth, text};

/// A clean 400-frame Plug-in Gait walk at 100 Hz (every marker seen on every frame, no
/// extraneous point of its own) at `path`.
fn walk(path: &std::path::Path, seed: &str) {
    walk_with(path, seed, &["--clean"]);
}

/// A 400-frame Plug-in Gait walk at 100 Hz at `path`, generated with `extra` options.
fn walk_with(path: &std::path::Path, seed: &str, extra: &[&str]) {
    let args = [
        "--markerset",
        "plug-in-gait",
        "--task",
        "gait",
        "--frames",
        "400",
        "--rate",
        "100",
        "--seed",
        seed,
    ];
    synth(path, &[&args[..], extra].concat());
}

fn eval(trial: &std::path::Path, extra: &[&str]) -> serde_json::Value {
    let o = bin()
        .arg("eval")
        .arg("--truth")
        .arg(trial)
        .args(["--model", "plug-in-gait", "--seed", "3", "--json"])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn added_markers_outside_the_set_are_extraneous_frames() {
    let dir = tempfile::tempdir().unwrap();
    let trial = dir.path().join("walk.c3d");
    walk(&trial, "12");
    let plain = eval(&trial, &[]);
    let dressed = eval(&trial, &["--extras", "8"]);
    let count = |v: &serde_json::Value, k: &str| v["counts"][k].as_u64().unwrap();
    assert_eq!(count(&plain, "extraneous_frames"), 0);
    // Eight markers seen where their segment's three markers are: all 400 frames.
    assert_eq!(count(&dressed, "extraneous_frames"), 8 * 400);
    assert_eq!(
        count(&dressed, "true_marker_frames"),
        count(&plain, "true_marker_frames")
    );
    assert_eq!(dressed["settings"]["extras"].as_u64(), Some(8));
    // The same seed gives the same case.
    let again = eval(&trial, &["--extras", "8"]);
    assert_eq!(dressed["accuracy"], again["accuracy"]);
}

/// The pass that sets aside the sure extras (`extras.aside = "sure-extras"`) is undone
/// when its labels are less sure than before it (`extras.keep_if_surer`, the default): on
/// this walk wearing eight added markers the pass, kept, loses a marker's labels; undone,
/// the labels are those without the pass.
#[test]
fn a_pass_that_makes_the_labels_less_sure_is_undone() {
    let dir = tempfile::tempdir().unwrap();
    let trial = dir.path().join("walk.c3d");
    walk(&trial, "20");
    let acc = |extra: &[&str]| {
        let args = [&["--extras", "8"][..], extra].concat();
        eval(&trial, &args)["accuracy"].as_f64().unwrap()
    };
    let sure = ["--set", "extras.aside=sure-extras"];
    let without = acc(&["--set", "extras.enabled=false"]);
    let undone = acc(&sure);
    let kept = acc(&[&sure[..], &["--set", "extras.keep_if_surer=false"]].concat());
    assert_eq!(undone, without);
    assert!(kept < without, "kept {kept}, without {without}");
}

/// The pass among the labelled markers (the default): on a walk wearing eight added
/// markers, the labels are found again once the pieces left unlabelled are out of the
/// neighbours (seed 16: 0.872 without the pass, 0.974 with it; of eight walk seeds
/// 12-24 it raises five, lowers one); the clean walk is labelled as without it.
#[test]
fn the_labels_again_among_the_labelled_mend_a_walk_wearing_added_markers() {
    let dir = tempfile::tempdir().unwrap();
    let trial = dir.path().join("walk.c3d");
    walk(&trial, "16");
    let acc = |extra: &[&str]| eval(&trial, extra)["accuracy"].as_f64().unwrap();
    let off = ["--set", "extras.enabled=false"];
    let dressed = ["--extras", "8"];
    let (without, with) = (acc(&[&dressed[..], &off[..]].concat()), acc(&dressed));
    assert!(with >= without + 0.05, "with {with}, without {without}");
    assert_eq!(acc(&[]), acc(&off));
}

/// `label --json` reports the windows the pass ran again: a generated walk crowded with
/// extra body markers runs some again, never more than it ran.
#[test]
fn label_reports_the_windows_run_again_among_the_labelled() {
    let dir = tempfile::tempdir().unwrap();
    let trial = dir.path().join("crowded.c3d");
    let crowd = [
        "--set",
        "extraneous.body_markers_prob=1",
        "--set",
        "extraneous.body_markers_max=7",
    ];
    walk_with(&trial, "31", &crowd);
    let o = bin()
        .arg("label")
        .arg(&trial)
        .arg("-o")
        .arg(dir.path().join("out.c3d"))
        .args(["--model", "plug-in-gait", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let again = v["pass_windows"].as_u64().unwrap();
    let windows = v["windows"].as_u64().unwrap();
    assert!(again > 0 && again <= windows, "{again} of {windows}");
}
