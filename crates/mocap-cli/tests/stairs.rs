//! The floor under each frame: a generated trial walking down and up a flight of stairs
//! (seed 880008: with one floor level for the whole trial, `plug-in-gait` labels 0.915 of
//! its marker-frames: on the upper stairs the legs stand high above that level, and
//! shank, thigh, knee and toe markers are taken for forearm, elbow and finger markers) is
//! labelled as well as a level walk.

mod common;

use common::{bin, synth, text};

#[test]
fn a_trial_on_stairs_is_labelled_as_a_level_walk() {
    let dir = tempfile::tempdir().unwrap();
    let trial = dir.path().join("stairs.c3d");
    synth(
        &trial,
        &[
            "--markerset",
            "plug-in-gait",
            "--tasks",
            "stairs",
            "--frames",
            "1500",
            "--rate",
            "100",
            "--seed",
            "880008",
        ],
    );
    let o = bin()
        .arg("eval")
        .arg("--truth")
        .arg(&trial)
        .args(["--model", "plug-in-gait", "--seed", "1", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let acc = v["accuracy"].as_f64().unwrap();
    assert!(acc >= 0.99, "accuracy {acc} on stairs");
}
