//! Points that copy another point (a trajectory exported twice, a virtual point repeating
//! a marker) are set aside with the model outputs, over the real corpus: exactly the
//! copies a reader can check by eye are found, and no marker.

use mocap_label::features::{copied_points, model_output_points, named_model_outputs};

#[test]
fn the_corpus_copies_are_found_and_nothing_else() {
    let Some(dir) = mocap_testkit::realdata::require_dir() else {
        return;
    };
    let files = mocap_label::io::collect_trial_files(std::slice::from_ref(&dir));
    let sets: Vec<mocap_label::io::markerset::MarkerSet> = mocap_label::io::markerset::BUILTIN_SETS
        .iter()
        .map(|n| mocap_label::io::markerset::MarkerSet::builtin(n).unwrap())
        .collect();
    let mut found: Vec<(String, Vec<String>)> = Vec::new();
    for path in &files {
        let Ok(trial) = mocap_label::io::read_trial(path) else {
            continue;
        };
        let all = model_output_points(&trial);
        let copies = copied_points(&trial, &named_model_outputs(&trial));
        assert!(copies.iter().all(|p| all.contains(p)), "{}", path.display());
        let labels: Vec<String> = copies.iter().map(|&p| trial.labels[p].clone()).collect();
        // A point named as a marker of a built-in set is never taken for a copy.
        for l in &labels {
            assert!(
                !sets.iter().any(|s| s.markers.iter().any(|m| m.matches(l))),
                "{}: marker {l} taken for a copy",
                path.display()
            );
        }
        if !labels.is_empty() {
            let rel = path
                .strip_prefix(&dir)
                .unwrap_or(path)
                .display()
                .to_string();
            found.push((rel.replace('\\', "/"), labels));
        }
    }
    let expected = [
        (
            "c3d.org/sample00/Motion_Analysis_Corporation/Sample_Jump2.c3d",
            vec!["VRTO", "VLTO", "VRAN", "VRHE"],
        ),
        // A foot model's virtual points: origins and axes that repeat markers or one
        // another, joint centres.
        (
            "c3d.org/sample33/bigparlove.c3d",
            vec![
                "AXISYVGlobal",
                "AXISZVGlobal",
                "ORIGINLCal",
                "ORIGINLCalNeu",
                "ORIGINLForefootNeu",
                "ORIGINLLine1Z",
                "ORIGINLLine2Z",
                "ORIGINLUpperLeg",
                "ORIGINRCalNeu",
                "ORIGINRForefootNeu",
                "ORIGINRLine1Z",
                "ORIGINRLine2Z",
                "RCalJC",
                "RKJC",
            ],
        ),
        // The HDM05 trial stores LFWT, CLAV and LFHD twice, the copies unlabelled.
        ("hdm05/HDM_bd_05-01_01_120.c3d", vec!["*0", "*1", "*2"]),
    ];
    for (file, labels) in expected {
        if !dir.join(file).exists() {
            continue;
        }
        let got = found.iter().find(|(f, _)| f == file);
        assert_eq!(
            got.map(|g| g.1.clone()),
            Some(labels.iter().map(|s| s.to_string()).collect::<Vec<_>>()),
            "{file}"
        );
    }
    // No other trial of the corpus has a copy outside its named model outputs.
    assert!(found.len() <= 3, "{found:?}");
}
