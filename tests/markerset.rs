//! A marker set fitted to a real lab's static trial.

use mocap_label::synth::fit_static;

/// c3d.org sample26, a Qualisys lower-body set of cluster plates and anatomical markers:
/// the subject's size is a person's, and every marker of its static trial lands on the
/// segment its name says.
#[test]
fn the_real_hybrid_static_fits_clusters_to_their_segments() {
    let Some(stat) = mocap_testkit::realdata::real_path("c3d.org/sample26/Standing_Hybrid_1.c3d")
    else {
        return;
    };
    let trial = mocap_label::io::read_trial(&stat).unwrap();
    let fitted = fit_static(&trial, "hybrid").unwrap();
    assert!(
        (0.9..1.15).contains(&fitted.scale),
        "scale {}",
        fitted.scale
    );
    assert_eq!(fitted.set.len(), 37);
    let mut checked = 0;
    for m in &fitted.set.markers {
        let label = m.label.as_str();
        let seg = m.segment.as_deref().unwrap_or("");
        let side = if label.starts_with("R_") { "_r" } else { "_l" };
        let want: Vec<String> = if label.contains("THIGH") {
            vec![format!("femur{side}")]
        } else if label.contains("SHANK") {
            vec![format!("tibia{side}")]
        } else if label.contains("HEEL") || label.contains("MT_") {
            vec![format!("calcn{side}"), format!("toes{side}")]
        } else if label.contains("ASIS") || label.contains("ILIAC") || label == "SACRUM" {
            vec!["pelvis".into()]
        } else {
            continue;
        };
        assert!(want.iter().any(|w| w == seg), "{label} on {seg}");
        checked += 1;
    }
    assert_eq!(checked, 27);
}
