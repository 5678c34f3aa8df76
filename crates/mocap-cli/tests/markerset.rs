//! `markerset`: a set fitted to a labelled static trial, written as an OpenSim MarkerSet
//! that `synth` (and so `train`) reads back.

mod common;

use common::{bin, synth, text};

#[test]
fn a_static_trial_gives_a_set_that_synth_wears() {
    let dir = tempfile::tempdir().unwrap();
    let stat = dir.path().join("static.c3d");
    synth(
        &stat,
        &[
            "--markerset",
            "plug-in-gait",
            "--task",
            "static",
            "--clean",
            "--frames",
            "120",
            "--seed",
            "3",
        ],
    );
    let set = dir.path().join("lab.xml");
    let o = bin()
        .arg("markerset")
        .arg(&stat)
        .arg("-o")
        .arg(&set)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let markers = r["markers"].as_array().unwrap();
    assert_eq!(markers.len(), 39);
    let seg = |l: &str| {
        markers
            .iter()
            .find(|m| m["label"] == l)
            .map(|m| m["segment"].as_str().unwrap_or("").to_string())
            .unwrap_or_default()
    };
    assert_eq!(seg("LASI"), "pelvis");
    assert_eq!(seg("RTHI"), "femur_r");
    let xml = std::fs::read_to_string(&set).unwrap();
    assert!(xml.contains("<OpenSimDocument") && xml.contains("/bodyset/pelvis"));
    // The set is read back and worn by synthetic trials.
    let o = bin()
        .arg("synth")
        .arg("--markerset")
        .arg(&set)
        .args(["--task", "gait", "--frames", "100", "-o"])
        .arg(dir.path().join("walk.c3d"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    // --markers and --like keep the markers named or worn: the set of the trials to label.
    let lower = dir.path().join("lower.json");
    let kept = |extra: &[std::ffi::OsString]| -> usize {
        let o = bin()
            .arg("markerset")
            .arg(&stat)
            .args(extra)
            .arg("-o")
            .arg(&lower)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o.stderr));
        let set: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&lower).unwrap()).unwrap();
        set["markers"].as_array().unwrap().len()
    };
    let walk = dir.path().join("walk.c3d");
    let like = [
        "--markers".into(),
        "LASI,RASI".into(),
        "--like".into(),
        walk.into(),
    ];
    assert_eq!(kept(&like), 39);
    assert_eq!(kept(&["--markers".into(), "LASI,RASI,LPSI,RPSI".into()]), 4);
    // An output that is neither .xml nor .json is refused, naming it.
    let o = bin()
        .arg("markerset")
        .arg(&stat)
        .arg("-o")
        .arg(dir.path().join("lab.txt"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("lab.txt"), "{}", text(&o.stderr));
}

/// A real Plug-in Gait calibration trial stores the model's outputs (angles, powers,
/// forces, moments) as points beside its 35 markers: the set is fitted to the markers only.
#[test]
fn the_model_outputs_of_a_real_static_are_not_markers() {
    let Some(stat) =
        mocap_testkit::realdata::real_path("BTKData/PiG/PiG_Calibration-FlatFoot-One.c3d")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set.xml");
    let o = bin()
        .arg("markerset")
        .arg(&stat)
        .arg("-o")
        .arg(&set)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let xml = std::fs::read_to_string(&set).unwrap();
    let names: Vec<&str> = xml
        .split("<Marker name=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert_eq!(names.len(), 35, "{names:?}");
    for bad in ["Angles", "Power", "Force", "Moment"] {
        assert!(!names.iter().any(|n| n.contains(bad)), "{names:?}");
    }
    assert!(
        names.contains(&"LASI") && names.contains(&"RTOE"),
        "{names:?}"
    );
    // A malleolus is nearer the foot's capsule than the shank's; its landmark says shank.
    for (marker, body) in [
        ("LANK", "tibia_l"),
        ("RANK", "tibia_r"),
        ("LKNE", "femur_l"),
    ] {
        let at = xml.find(&format!("<Marker name=\"{marker}\">")).unwrap();
        let frame = xml[at..].split("<socket_parent_frame>").nth(1).unwrap();
        assert!(
            frame.starts_with(&format!("/bodyset/{body}")),
            "{marker}: {frame:.40}"
        );
    }
}
