//! Body regions a trial does not wear: a lower-body trial labelled with the full-body
//! `plug-in-gait` model is given no head or arm label (found, or by `--markers`), and a
//! `--markers` label the model does not have is an error naming it.

mod common;

use common::{bin, text};

/// Plug-in Gait's lower-body markers (the Plug-in Gait lower-limb protocol).
const LOWER: [&str; 16] = [
    "LASI", "RASI", "LPSI", "RPSI", "LTHI", "LKNE", "LTIB", "LANK", "LHEE", "LTOE", "RTHI", "RKNE",
    "RTIB", "RANK", "RHEE", "RTOE",
];

/// Head and arm labels of Plug-in Gait.
const HEAD_AND_ARMS: [&str; 16] = [
    "LFHD", "RFHD", "LBHD", "RBHD", "LUPA", "LELB", "LFRM", "LWRA", "LWRB", "LFIN", "RUPA", "RELB",
    "RFRM", "RWRA", "RWRB", "RFIN",
];

/// A generated lower-body trial wearing markers outside the set (seed 5200,
/// `extraneous.worn_prob` 1: with regions off, one of them takes `LFRM`).
fn lower_body_trial(dir: &std::path::Path) -> std::path::PathBuf {
    let set = dir.join("pig-lower.json");
    let markers: Vec<String> = LOWER
        .iter()
        .map(|l| format!("{{\"label\":\"{l}\"}}"))
        .collect();
    std::fs::write(
        &set,
        format!(
            "{{\"name\":\"pig-lower\",\"markers\":[{}]}}",
            markers.join(",")
        ),
    )
    .unwrap();
    let trial = dir.join("lower.c3d");
    let o = bin()
        .arg("synth")
        .arg("--markerset")
        .arg(&set)
        .args(["--tasks", "gait:3,run,squat,jump", "--frames", "1000"])
        .args(["--seed", "5200", "--set", "extraneous.worn_prob=1", "-o"])
        .arg(&trial)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    trial
}

fn label(trial: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> serde_json::Value {
    let o = bin()
        .arg("label")
        .arg(trial)
        .arg("-o")
        .arg(out)
        .args(["--model", "plug-in-gait", "--json"])
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

fn strings(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_lower_body_trial_gets_no_head_or_arm_label() {
    let dir = tempfile::tempdir().unwrap();
    let trial = lower_body_trial(dir.path());
    let out = dir.path().join("out.c3d");

    // Regions off: an extra marker takes an arm label (what the check is for). The pass
    // among the labelled markers (`extras`, which mends this case too) is off in both runs,
    // so that the check is seen alone.
    let alone = ["--set", "extras.enabled=false"];
    let off = label(
        &trial,
        &out,
        &[&alone[..], &["--set", "regions.enabled=false"]].concat(),
    );
    let given = strings(&off["labels"]);
    assert!(
        given.iter().any(|l| HEAD_AND_ARMS.contains(&l.as_str())),
        "the case no longer shows the failure: {given:?}"
    );

    // On (the default): the head and both arms are found absent, none of their labels
    // is given, they are not reported missing, and the legs keep their labels.
    let on = label(&trial, &out, &alone);
    let given = strings(&on["labels"]);
    assert!(
        given.iter().all(|l| !HEAD_AND_ARMS.contains(&l.as_str())),
        "{given:?}"
    );
    assert_eq!(
        strings(&on["absent_regions"]),
        ["head", "left arm", "right arm"]
    );
    let not_worn = strings(&on["not_worn"]);
    assert_eq!(not_worn.len(), HEAD_AND_ARMS.len(), "{not_worn:?}");
    assert!(strings(&on["missing"])
        .iter()
        .all(|l| !HEAD_AND_ARMS.contains(&l.as_str())));
    let legs = given.iter().filter(|l| LOWER.contains(&l.as_str())).count();
    assert!(legs >= 14, "{given:?}");

    // By hand: only the lower-body labels.
    let only = label(&trial, &out, &["--markers", &LOWER.join(",")]);
    let given = strings(&only["labels"]);
    assert!(
        given.iter().all(|l| LOWER.contains(&l.as_str())),
        "{given:?}"
    );
    assert_eq!(strings(&only["not_worn"]).len(), 39 - LOWER.len());
}

#[test]
fn an_unknown_marker_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let trial = lower_body_trial(dir.path());
    let out = dir.path().join("out.c3d");
    let o = bin()
        .arg("label")
        .arg(&trial)
        .arg("-o")
        .arg(&out)
        .args(["--model", "plug-in-gait", "--markers", "LASI,LKNM"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(err.contains("no label LKNM"), "{err}");
    assert!(!out.exists(), "nothing is written on an error");
}
