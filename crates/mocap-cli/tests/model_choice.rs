//! Choosing the built-in model by fit: a trial whose labels name no set (a tracker's
//! `*n` trajectories) is labelled by the built-in model that explains a sample of it
//! best. Plug-in Gait (39 markers) and the CMU set (41) cannot be told apart by counting
//! trajectories, nor the IOR full set (30) from its lower-body part (26) with extras.

mod common;

use common::bin;

#[test]
fn unlabelled_trials_of_each_built_in_set_get_their_own_model() {
    let d = tempfile::tempdir().unwrap();
    let out = String::from_utf8(bin().args(["models", "--json"]).output().unwrap().stdout).unwrap();
    let models: serde_json::Value = serde_json::from_str(&out).unwrap();
    let names: Vec<String> = models
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap().to_string())
        .collect();
    for (k, set) in names.iter().enumerate() {
        let trial = d.path().join(format!("{set}.c3d"));
        let o = bin()
            .args([
                "synth",
                "--markerset",
                set,
                "--task",
                "gait",
                "--frames",
                "300",
            ])
            .args([
                "--seed",
                &(70 + k).to_string(),
                "--set",
                "layout=tracker",
                "-o",
            ])
            .arg(&trial)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let tracker = d.path().join(format!("{set}.tracker.c3d"));
        let o = bin()
            .arg("label")
            .arg(&tracker)
            .arg("-o")
            .arg(d.path().join(format!("{set}.labelled.c3d")))
            .arg("--json")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["model"]["name"], set.as_str(), "{}", v["model"]["chosen"]);
        let why = v["model"]["chosen"].as_str().unwrap();
        assert!(why.contains("explains"), "{why}");
    }
    assert!(names.len() >= 3, "{names:?}");
}
