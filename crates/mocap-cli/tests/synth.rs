//! End-to-end test of `mocap-label synth`: files written, read back, truth sidecar parsed.

mod common;

use common::bin;

#[test]
fn synth_writes_labelled_c3d_tracker_and_truth() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("walk.c3d");
    let o = bin()
        .args([
            "synth",
            "--markerset",
            "plug-in-gait",
            "--task",
            "gait",
            "--frames",
            "400",
            "--rate",
            "120",
            "--seed",
            "3",
            "--layout",
            "both",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = mocap_io::read_trial(&out).unwrap();
    assert_eq!(t.frames(), 400);
    assert_eq!(t.rate, 120.0);
    let set = mocap_io::markerset::MarkerSet::builtin("plug-in-gait").unwrap();
    assert_eq!(&t.labels[..39], &set.labels()[..]);
    for (l, d) in t.labels.iter().zip(&t.descriptions).skip(39) {
        assert!(l.starts_with("GHOST_") || l.starts_with("EXTRA_"), "{l}");
        assert!(d.starts_with("ghost") || d.starts_with("extraneous"), "{d}");
    }
    let tr = mocap_io::read_trial(d.path().join("walk.tracker.c3d")).unwrap();
    assert!(tr.labels.iter().all(|l| mocap_io::is_generic_label(l)));
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("walk.truth.json")).unwrap())
            .unwrap();
    assert_eq!(truth["format"], "mocap-label-synth/1");
    assert_eq!(truth["task"], "gait");
    assert_eq!(truth["points"].as_array().unwrap().len(), t.n_points());
    assert_eq!(truth["tracks"].as_array().unwrap().len(), tr.n_points());

    // A data set with a task mix; bad arguments are usage or runtime errors.
    let dir = d.path().join("set");
    let o = bin()
        .args([
            "synth",
            "--markerset",
            "ior-lower",
            "--tasks",
            "squat,jump:2",
            "--frames",
            "200",
            "--count",
            "3",
            "--out-dir",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for i in 0..3 {
        let t = mocap_io::read_trial(dir.join(format!("synth-{i:05}.c3d"))).unwrap();
        assert_eq!(t.labels[0], "LCA");
        assert!(dir.join(format!("synth-{i:05}.truth.json")).exists());
    }
    let o = bin()
        .args(["synth", "--task", "walk", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown task"));
    let o = bin()
        .args(["synth", "--side", "up", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
