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
            "--set",
            "layout=both",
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
        .args(["synth", "--set", "side=up", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("side"));
    let o = bin()
        .args(["synth", "--set", "sid=left", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown setting"));
}

/// The labels of the trial `synth --print-config` describes with these arguments.
fn configured_labels(args: &[&str]) -> Vec<String> {
    let o = bin()
        .args(["synth", "--print-config"])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cfg: mocap_synth::SynthConfig = serde_json::from_slice(&o.stdout).unwrap();
    cfg.markerset
        .labels()
        .iter()
        .map(|l| l.to_string())
        .collect()
}

#[test]
fn an_explicit_markerset_overrides_the_config_and_the_config_the_default() {
    let d = tempfile::tempdir().unwrap();
    let config = d.path().join("ior.json");
    let ior = mocap_synth::SynthConfig {
        markerset: mocap_io::markerset::MarkerSet::builtin("ior-lower").unwrap(),
        ..mocap_synth::SynthConfig::default()
    };
    std::fs::write(&config, serde_json::to_string(&ior).unwrap()).unwrap();
    let labels = |name: &str| -> Vec<String> {
        let set = mocap_io::markerset::MarkerSet::builtin(name).unwrap();
        set.labels().iter().map(|l| l.to_string()).collect()
    };
    let config = config.to_str().unwrap();
    assert_eq!(
        configured_labels(&["--config", config, "--markerset", "plug-in-gait"]),
        labels("plug-in-gait")
    );
    assert_eq!(
        configured_labels(&["--config", config]),
        labels("ior-lower")
    );
    assert_eq!(configured_labels(&[]), labels("plug-in-gait"));
    assert_eq!(
        configured_labels(&["--markerset", "ior-full"]),
        labels("ior-full")
    );
}
