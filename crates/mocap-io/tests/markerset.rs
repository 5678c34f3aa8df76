//! Marker sets from real OpenSim and Qualisys files (committed copies always; the rest
//! when the real-data folder is present), the own schema, JSON and `MarkerSet::load`.

use std::path::PathBuf;

use mocap_io::markerset::MarkerSet;
use mocap_io::trc;
use mocap_testkit::realdata::real_path as real;

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data")).join(name)
}

#[test]
fn gait2354_scale_set_committed_copy() {
    let s = MarkerSet::load(data("gait2354_Scale_MarkerSet.xml")).unwrap();
    assert_eq!(s.name, "gait2354_Scale");
    assert_eq!(s.len(), 39);
    assert_eq!(s.markers[0].label, "Sternum");
    assert_eq!(s.markers[0].segment.as_deref(), Some("torso"));
    assert_eq!(s.markers[0].offset, Some([0.07, 0.3, 0.0]));
    assert_eq!(s.markers[38].label, "L.Toe.Tip");
    // OpenSim 3 `<body>` elements: 6+6 calcn, 5+5 femur, 5+5 tibia, 3 pelvis, 4 torso.
    let count = |seg: &str| {
        s.markers
            .iter()
            .filter(|m| m.segment.as_deref() == Some(seg))
            .count()
    };
    assert_eq!(
        (
            count("calcn_l"),
            count("femur_r"),
            count("pelvis"),
            count("torso")
        ),
        (6, 5, 3, 4)
    );
    // Generic schema comments are not descriptions.
    assert!(s.markers.iter().all(|m| m.description.is_empty()));
}

#[test]
fn qualisys_ior_committed_copy() {
    let s = MarkerSet::load(data("qualisys-IOR.xml")).unwrap();
    // OpenSim's default name "markerset" is replaced by the file stem.
    assert_eq!(s.name, "qualisys-IOR");
    assert_eq!(s.len(), 39);
    let head = &s.markers[0];
    assert_eq!(head.label, "L_HEAD");
    assert_eq!(head.segment.as_deref(), Some("torso"));
    assert_eq!(head.offset, Some([0.033, 0.57, -0.066]));
    assert_eq!(head.description, "Left head over left ear");
    assert_eq!(s.markers[38].label, "R_FM5");
    assert!(s
        .markers
        .iter()
        .all(|m| m.offset.is_some() && m.segment.is_some()));
}

#[test]
fn qualisys_and_osim_real_files() {
    for (rel, n) in [
        ("qualisys-paf/IOR.xml", 39),
        ("qualisys-paf/CAST.xml", 45),
        ("qualisys-paf/Sports.xml", 29),
        ("opensim/Gait2354/gait2354_Scale_MarkerSet.xml", 39),
    ] {
        let Some(p) = real(rel) else { return };
        let s = MarkerSet::load(&p).unwrap();
        assert_eq!(s.len(), n, "{rel}");
        assert!(s.markers.iter().all(|m| m.segment.is_some()), "{rel}");
    }
    // The gait2354 model's own MarkerSet is empty: it reads as a set of 0 markers.
    if let Some(p) = real("opensim/Gait2354/gait2354_simbody.osim") {
        let s = MarkerSet::load(&p).unwrap();
        assert_eq!(s.len(), 0);
        assert_eq!(s.name, "gait2354_simbody");
    }
}

#[test]
fn osim_model_with_markers() {
    // An OpenSim 4 model: markers under Model/MarkerSet.
    let osim = r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <Model name="tiny">
    <BodySet name="bodyset"><objects/></BodySet>
    <MarkerSet name="markerset">
      <objects>
        <Marker name="RASI"> <!--right ASIS-->
          <socket_parent_frame>/bodyset/pelvis</socket_parent_frame>
          <location>0.0128 -0.0254 0.1284</location>
          <fixed>false</fixed>
        </Marker>
        <Marker name="RKNE">
          <socket_parent_frame>/bodyset/femur_r</socket_parent_frame>
          <location>0 -0.404 0.05</location>
        </Marker>
      </objects>
      <groups/>
    </MarkerSet>
  </Model>
</OpenSimDocument>"#;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("tiny.osim");
    std::fs::write(&p, osim).unwrap();
    let s = MarkerSet::load(&p).unwrap();
    assert_eq!(s.name, "tiny");
    assert_eq!(s.labels(), ["RASI", "RKNE"]);
    assert_eq!(s.markers[0].description, "right ASIS");
    assert_eq!(s.markers[1].segment.as_deref(), Some("femur_r"));
    assert_eq!(s.markers[1].offset, Some([0.0, -0.404, 0.05]));
}

#[test]
fn load_builtins_files_and_formats() {
    assert_eq!(MarkerSet::load("plug-in-gait").unwrap().len(), 39);
    assert_eq!(MarkerSet::load("IOR-LOWER").unwrap().len(), 26);
    let e = MarkerSet::load("no-such-set").unwrap_err().to_string();
    assert!(
        e.contains("no-such-set") && e.contains("plug-in-gait"),
        "{e}"
    );

    let dir = tempfile::tempdir().unwrap();
    let mut set = MarkerSet::load(data("qualisys-IOR.xml")).unwrap();
    set.markers[3].aliases.push("SJN2".into());
    // Own schema through a file.
    let own = dir.path().join("ior.xml");
    std::fs::write(&own, set.to_xml()).unwrap();
    assert_eq!(MarkerSet::load(&own).unwrap(), set);
    // JSON through a file.
    let json = dir.path().join("ior.json");
    std::fs::write(&json, serde_json::to_string(&set).unwrap()).unwrap();
    assert_eq!(MarkerSet::load(&json).unwrap(), set);
    // A built-in name given as a path loads the file.
    let shadow = dir.path().join("ior-full");
    std::fs::write(&shadow, set.to_xml()).unwrap();
    assert_eq!(MarkerSet::load(&shadow).unwrap().len(), 39);
    // Errors name the file.
    let bad = dir.path().join("broken.xml");
    std::fs::write(&bad, "<MarkerSet name=\"x\"><Marker/>").unwrap();
    let e = MarkerSet::load(&bad).unwrap_err().to_string();
    assert!(e.contains("broken.xml"), "{e}");
    // The plug-in-gait JSON keeps its substitute rule; sets without one omit the key.
    let pig = MarkerSet::builtin("plug-in-gait").unwrap();
    let j = serde_json::to_string(&pig).unwrap();
    assert!(j.contains("SACR"));
    assert_eq!(MarkerSet::from_json(&j).unwrap(), pig);
    let ior = serde_json::to_string(&MarkerSet::builtin("ior-full").unwrap()).unwrap();
    assert!(!ior.contains("substitutes"));
    // JSON written before `substitutes` existed still reads.
    let old = r#"{"name":"s","markers":[{"label":"A"}]}"#;
    assert_eq!(MarkerSet::from_json(old).unwrap().len(), 1);
}

#[test]
fn trc_labels_score_against_gait2354_set() {
    // subject01_walk1.trc names 41 markers; 31 are in the gait2354 scale set (the 10
    // others are arm and temple markers), and the set's other 8 markers are absent.
    let Some(trc_path) = real("opensim/Gait2354/subject01_walk1.trc") else {
        return;
    };
    let t = trc::read(&std::fs::read(trc_path).unwrap()).unwrap();
    let set = MarkerSet::load(data("gait2354_Scale_MarkerSet.xml")).unwrap();
    let m = set.match_labels(&t.labels);
    assert_eq!(m.matched, 31);
    assert_eq!(m.extra.len(), 10);
    assert_eq!(m.missing.len(), 8);
    assert!(m.extra.iter().any(|&i| t.labels[i] == "R.Bicep"));
    assert!((m.score() - 31.0 / 49.0).abs() < 1e-12);
    // Against Plug-in Gait (different naming) it scores far lower.
    let pig = MarkerSet::builtin("plug-in-gait")
        .unwrap()
        .match_labels(&t.labels);
    assert!(pig.score() < 0.1);
}
