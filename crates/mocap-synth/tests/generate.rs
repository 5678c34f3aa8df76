//! Behaviour of the generator on generated data with known answers.

use mocap_io::markerset::{MarkerDef, MarkerSet};
use mocap_io::Trial;
use mocap_synth::truth::Kind;
use mocap_synth::{
    generate, generate_with_motion, mot, Layout, Side, SynthConfig, Task, TaskWeight, Vertical,
    TASKS,
};

fn cfg(task: Task, frames: usize) -> SynthConfig {
    SynthConfig {
        tasks: vec![TaskWeight { task, weight: 1.0 }],
        frames,
        rate: 100.0,
        ..SynthConfig::default()
    }
}

/// A clean gait config whose only extraneous points are body markers outside the set
/// (in every trial).
fn body_markers_only(frames: usize) -> SynthConfig {
    let mut c = cfg(Task::Gait, frames).clean();
    c.extraneous.enabled = true;
    c.extraneous.static_max = 0;
    c.extraneous.reflections_max = 0;
    c.extraneous.second_person_prob = 0.0;
    c.extraneous.body_markers_prob = 1.0;
    c
}

fn same(a: &Trial, b: &Trial) -> bool {
    a.labels == b.labels
        && a.points.shape() == b.points.shape()
        && a.points
            .iter()
            .zip(b.points.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

fn idx(t: &Trial, l: &str) -> usize {
    t.labels.iter().position(|x| x == l).unwrap()
}

#[test]
fn deterministic_for_a_seed() {
    let c = cfg(Task::Gait, 500);
    let a = generate(&c, 42).unwrap();
    let b = generate(&c, 42).unwrap();
    let d = generate(&c, 43).unwrap();
    assert!(same(&a.trial, &b.trial));
    assert_eq!(
        serde_json::to_string(&a.truth).unwrap(),
        serde_json::to_string(&b.truth).unwrap()
    );
    assert!(!same(&a.trial, &d.trial));
}

#[test]
fn clean_trials_are_complete_and_stand_on_the_floor() {
    for (vertical, up) in [(Vertical::Z, 2), (Vertical::Y, 1)] {
        for task in TASKS {
            let mut c = cfg(task, 600).clean();
            c.vertical = vertical;
            let s = generate(&c, 5).unwrap();
            let t = &s.trial;
            assert_eq!(t.n_points(), 39, "{task:?}");
            assert_eq!(t.labels, c.markerset.labels());
            assert!(t.points.iter().all(|v| v.is_finite()), "{task:?}");
            t.validate().unwrap();
            let h = s.truth.subject.height * 1000.0;
            let (lh, rh) = (idx(t, "LHEE"), idx(t, "RHEE"));
            let head = idx(t, "LFHD");
            let min_heel = (0..t.frames())
                .map(|f| t.points[[f, lh, up]].min(t.points[[f, rh, up]]))
                .fold(f32::INFINITY, f32::min);
            let max_head = (0..t.frames())
                .map(|f| t.points[[f, head, up]])
                .fold(f32::MIN, f32::max);
            assert!((10.0..90.0).contains(&min_heel), "{task:?} heel {min_heel}");
            assert!(
                max_head as f64 > 0.8 * h && (max_head as f64) < 1.5 * h,
                "{task:?} head {max_head} h {h}"
            );
        }
    }
}

#[test]
fn gait_goes_back_and_forth_and_jumps_leave_the_ground() {
    let mut c = cfg(Task::Gait, 3000).clean();
    c.vertical = Vertical::Z;
    let s = generate(&c, 9).unwrap();
    let t = &s.trial;
    let p = idx(t, "LASI");
    let start = [t.points[[0, p, 0]], t.points[[0, p, 1]]];
    let far = (0..t.frames())
        .map(|f| ((t.points[[f, p, 0]] - start[0]).hypot(t.points[[f, p, 1]] - start[1])) as f64)
        .fold(0.0, f64::max);
    assert!(far > 2000.0 && far < 9000.0, "walked {far} mm");
    // Mean speed of the pelvis is a walking speed.
    let mut path = 0.0f64;
    for f in 1..t.frames() {
        path += ((t.points[[f, p, 0]] - t.points[[f - 1, p, 0]]) as f64)
            .hypot((t.points[[f, p, 1]] - t.points[[f - 1, p, 1]]) as f64);
    }
    let v = path / 1000.0 / 30.0;
    assert!((0.6..2.0).contains(&v), "mean speed {v} m/s");

    let mut c = cfg(Task::Jump, 800).clean();
    c.vertical = Vertical::Z;
    c.side = Some(Side::Both);
    let s = generate(&c, 2).unwrap();
    let t = &s.trial;
    let heel = idx(t, "LHEE");
    let z: Vec<f32> = (0..t.frames()).map(|f| t.points[[f, heel, 2]]).collect();
    let lo = z.iter().cloned().fold(f32::INFINITY, f32::min);
    let hi = z.iter().cloned().fold(f32::MIN, f32::max);
    assert!(hi - lo > 100.0, "heel rises {} mm", hi - lo);
}

#[test]
fn corruption_is_marked_in_labels_and_truth() {
    let mut c = cfg(Task::Gait, 6000);
    c.layout = Layout::Both;
    c.ghosts.per_min = 60.0;
    c.extraneous.static_max = 3;
    c.extraneous.second_person_prob = 1.0;
    c.occlusion.reduced_protocol_prob = 0.0; // tested on its own below
    c.occlusion.sacrum_prob = 0.0;
    c.occlusion.no_heels_prob = 0.0;
    c.occlusion.no_arm_wands_prob = 0.0;
    let s = generate(&c, 11).unwrap();
    let t = &s.trial;
    let set = &c.markerset;
    assert_eq!(s.truth.points.len(), t.n_points());
    // Markers first, then ghosts and extras.
    for (j, pt) in s.truth.points.iter().enumerate() {
        assert_eq!(pt.label, t.labels[j]);
        match pt.kind {
            Kind::Marker => assert!(set.index_of(&pt.label).is_some()),
            Kind::Ghost => {
                assert!(pt.label.starts_with("GHOST_"));
                assert!(t.descriptions[j].starts_with("ghost"));
                assert!(set.index_of(&pt.label).is_none());
                // Every ghost sample is near its source marker.
                for sp in &pt.spans {
                    let src = idx(t, sp.source.as_deref().unwrap());
                    for f in sp.first..=sp.last {
                        if let (Some(g), Some(m)) = (t.point(f, j), t.point(f, src)) {
                            let d = ((g[0] - m[0]).powi(2)
                                + (g[1] - m[1]).powi(2)
                                + (g[2] - m[2]).powi(2))
                            .sqrt();
                            assert!(d < 45.0, "ghost {d} mm from its source");
                        }
                    }
                }
            }
            Kind::Extraneous => {
                assert!(pt.label.starts_with("EXTRA_"));
                assert!(t.descriptions[j].starts_with("extraneous"));
            }
        }
        // Spans are exactly the visible runs.
        let vis: usize = (0..t.frames()).filter(|&f| t.is_visible(f, j)).count();
        let span_frames: usize = pt.spans.iter().map(|s| s.last - s.first + 1).sum();
        if pt.kind != Kind::Ghost {
            assert_eq!(vis, span_frames, "{}", pt.label);
        }
    }
    let ghosts = s
        .truth
        .points
        .iter()
        .filter(|p| p.kind == Kind::Ghost)
        .count();
    let extras = s
        .truth
        .points
        .iter()
        .filter(|p| p.kind == Kind::Extraneous)
        .count();
    assert!(
        ghosts >= 1 && extras >= 3,
        "{ghosts} ghost tracks, {extras} extras"
    );
    // Occlusion: some, not most; feet more than the trunk.
    let m = set.len();
    let missing = |labels: &[&str]| -> f64 {
        let mut n = 0;
        for l in labels {
            let j = idx(t, l);
            n += (0..t.frames()).filter(|&f| !t.is_visible(f, j)).count();
        }
        n as f64 / (labels.len() * t.frames()) as f64
    };
    let all: Vec<&str> = set.labels();
    let frac = missing(&all);
    assert!(frac > 0.002 && frac < 0.3, "missing fraction {frac}");
    let feet = missing(&["LHEE", "RHEE", "LTOE", "RTOE", "LANK", "RANK"]);
    let trunk = missing(&["C7", "T10", "CLAV", "STRN", "LFHD", "RFHD"]);
    assert!(feet > trunk, "feet {feet} trunk {trunk}");
    // Tracker view: every visible sample of the labelled trial is in exactly one track.
    let tr = s.tracker.as_ref().unwrap();
    let vis_l = t.points.iter().filter(|v| v.is_finite()).count();
    let vis_t = tr.points.iter().filter(|v| v.is_finite()).count();
    assert_eq!(vis_l, vis_t);
    assert!(tr.labels.iter().all(|l| mocap_io::is_generic_label(l)));
    assert_eq!(s.truth.tracks.len(), tr.n_points());
    assert!(
        tr.n_points() > t.n_points(),
        "fragmentation makes more tracks"
    );
    // A track's spans reproduce its samples from the labelled trial.
    for (i, track) in s.truth.tracks.iter().enumerate().take(50) {
        for sp in &track.spans {
            let j = match sp.kind {
                Kind::Marker => idx(t, sp.label.as_deref().unwrap()),
                _ => continue,
            };
            for f in [sp.first, sp.last] {
                assert_eq!(tr.point(f, i), t.point(f, j));
            }
        }
    }
    assert!(m == 39);
}

#[test]
fn reduced_protocols_leave_whole_regions_out() {
    let mut c = cfg(Task::Gait, 300);
    c.occlusion.reduced_protocol_prob = 1.0;
    let (mut lower_only, mut no_arms) = (0, 0);
    for seed in 0..12 {
        let t = generate(&c, seed).unwrap().trial;
        let never = |l: &str| (0..t.frames()).all(|f| !t.is_visible(f, idx(&t, l)));
        // Legs and pelvis always stay (visible most of the time).
        for l in ["LASI", "RKNE", "LTHI", "RTIB"] {
            assert!(!never(l), "seed {seed}: {l} left out");
        }
        assert!(never("LWRA") && never("RELB"), "seed {seed}: arms present");
        if never("C7") && never("STRN") {
            lower_only += 1;
        } else {
            no_arms += 1;
        }
    }
    assert!(lower_only > 0 && no_arms > 0, "{lower_only} {no_arms}");
    // Off: every marker appears.
    c.occlusion.reduced_protocol_prob = 0.0;
    c.occlusion.sacrum_prob = 0.0;
    c.occlusion.no_heels_prob = 0.0;
    c.occlusion.no_arm_wands_prob = 0.0;
    c.occlusion.no_rbak_prob = 0.0;
    let t = generate(&c, 1).unwrap().trial;
    let m = c.markerset.len();
    assert!((0..m).all(|j| (0..t.frames()).any(|f| t.is_visible(f, j))));
}

#[test]
fn a_sacrum_marker_replaces_the_psis_and_heels_can_be_left_off() {
    // No gaps, noise, ghosts or other extras: the two trials differ only by protocol.
    let mut c = cfg(Task::Gait, 400);
    c.occlusion.rate_per_s = 0.0;
    c.occlusion.reduced_protocol_prob = 0.0;
    c.noise.enabled = false;
    c.ghosts.enabled = false;
    c.extraneous.static_max = 0;
    c.extraneous.reflections_max = 0;
    c.extraneous.second_person_prob = 0.0;
    c.extraneous.body_markers_prob = 0.0;
    c.occlusion.sacrum_prob = 0.0;
    c.occlusion.no_heels_prob = 0.0;
    c.occlusion.no_arm_wands_prob = 0.0;
    c.occlusion.no_rbak_prob = 0.0;
    let full = generate(&c, 5).unwrap();
    c.occlusion.sacrum_prob = 1.0;
    c.occlusion.no_heels_prob = 1.0;
    c.occlusion.no_arm_wands_prob = 1.0;
    c.occlusion.no_rbak_prob = 1.0;
    let s = generate(&c, 5).unwrap();
    let (a, t) = (&full.trial, &s.trial);
    assert_eq!(t.n_points(), a.n_points() + 1, "one extra point");
    let sacr = idx(t, "SACR");
    let pt = &s.truth.points[sacr];
    assert_eq!(pt.kind, Kind::Extraneous);
    let never = |l: &str| (0..t.frames()).all(|f| !t.is_visible(f, idx(t, l)));
    for l in [
        "LPSI", "RPSI", "LHEE", "RHEE", "LUPA", "RUPA", "LFRM", "RFRM", "RBAK",
    ] {
        assert!(never(l), "{l} worn");
    }
    assert!(
        !never("LELB") && !never("RWRA") && !never("T10"),
        "the arms' other markers and the trunk's are worn"
    );
    // The SACR sits midway between where the PSIS would be; every other marker is
    // where it is in the full protocol.
    let (lp, rp) = (idx(a, "LPSI"), idx(a, "RPSI"));
    for f in 0..t.frames() {
        let (p, q, m) = (
            a.point(f, lp).unwrap(),
            a.point(f, rp).unwrap(),
            t.point(f, sacr).unwrap(),
        );
        for k in 0..3 {
            assert!((m[k] - 0.5 * (p[k] + q[k])).abs() < 1e-3, "frame {f}");
        }
        assert_eq!(t.point(f, idx(t, "LKNE")), a.point(f, idx(a, "LKNE")));
    }
    // Sets without both PSIS get no sacrum marker.
    c.markerset = MarkerSet::builtin("ior-lower").unwrap();
    let t = generate(&c, 5).unwrap().trial;
    assert!(!t.labels.iter().any(|l| l == "SACR"));
}

#[test]
fn every_corruption_switches_off() {
    let mut c = cfg(Task::Squat, 2000).clean();
    c.layout = Layout::Both;
    let s = generate(&c, 3).unwrap();
    assert_eq!(s.trial.n_points(), 39);
    assert!(s.trial.points.iter().all(|v| v.is_finite()));
    assert_eq!(s.truth.noise_sd_mm, 0.0);
    assert_eq!(
        s.tracker.unwrap().n_points(),
        39,
        "no fragments without gaps and breaks"
    );
}

#[test]
fn noise_has_the_drawn_sigma() {
    let mut clean = cfg(Task::Static, 3000).clean();
    clean.subject.skin_motion = 0.0;
    let mut noisy = clean.clone();
    noisy.noise.enabled = true;
    noisy.noise.sigma_mm = [1.0, 1.0];
    let a = generate(&clean, 8).unwrap().trial;
    let b = generate(&noisy, 8).unwrap();
    let (mut s2, mut n) = (0.0f64, 0);
    for (x, y) in a.points.iter().zip(b.trial.points.iter()) {
        s2 += ((x - y) as f64).powi(2);
        n += 1;
    }
    let sd = (s2 / n as f64).sqrt();
    assert!((sd - 1.0).abs() < 0.05, "noise sd {sd}");
}

#[test]
fn opensim_style_markers_scale_with_the_subject() {
    let def = |l: &str, s: &str, o: [f64; 3]| MarkerDef {
        segment: Some(s.into()),
        offset: Some(o),
        ..MarkerDef::new(l, "")
    };
    let set = MarkerSet::new(
        "custom",
        vec![
            def("R.Knee.Lat", "femur_r", [0.0, -0.404, 0.05]),
            def("R.Thigh.Upper", "femur_r", [0.018, -0.2, 0.064]),
            def("Top.Head", "torso", [0.00084, 0.657, 0.0]),
            def("R.Heel", "calcn_r", [-0.02, 0.02, 0.0]),
        ],
    );
    let mut c = cfg(Task::Static, 200).clean();
    c.markerset = set;
    c.vertical = Vertical::Y;
    c.subject.skin_motion = 0.0;
    c.subject.placement_error_mm = [0.0, 0.0];
    let mut ratios = Vec::new();
    for seed in 0..6 {
        let s = generate(&c, seed).unwrap();
        let t = &s.trial;
        let head = t.points[[0, 2, 1]] as f64 / 1000.0;
        ratios.push(head / s.truth.subject.height);
        let d = |a: usize, b: usize| {
            let (p, q) = (t.point(0, a).unwrap(), t.point(0, b).unwrap());
            (((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)) as f64).sqrt()
        };
        let expect = 0.2054 * 1000.0 * s.truth.subject.scales[1][1];
        assert!(
            (d(0, 1) - expect).abs() < 0.1 * expect,
            "{} vs {expect}",
            d(0, 1)
        );
    }
    // The head-top marker at about the height of every subject (segment proportions vary).
    for r in &ratios {
        assert!((0.93..1.06).contains(r), "{ratios:?}");
    }
    // A marker fixed to the ground falls back to its built-in landmark, else is an error.
    c.markerset = MarkerSet::new("g", vec![def("TV2", "ground", [0.0, 1.4, 0.0])]);
    assert!(generate(&c, 0).is_ok());
    c.markerset = MarkerSet::new("g", vec![def("L_SIA", "/ground", [0.0, 1.0, 0.0])]);
    let e = generate(&c, 0).unwrap_err().to_string();
    assert!(e.contains("L_SIA") && e.contains("ground"), "{e}");
    // Markers at the very origin of their segment (a placeholder some published sets
    // carry) are placed at their built-in landmarks, not all at one point.
    c.markerset = MarkerSet::new(
        "zero",
        ["LASI", "RASI", "LPSI", "RPSI"]
            .iter()
            .map(|l| def(l, "/bodyset/pelvis", [0.0, 0.0, 0.0]))
            .collect(),
    );
    let t = generate(&c, 0).unwrap().trial;
    let (p, q) = (t.point(0, 0).unwrap(), t.point(0, 1).unwrap());
    let asis =
        (((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)) as f64).sqrt();
    assert!((150.0..350.0).contains(&asis), "LASI-RASI {asis} mm");
    // A marker without landmark or segment is an error naming it.
    c.markerset = MarkerSet::new("bad", vec![MarkerDef::new("NOPE", "")]);
    let e = generate(&c, 0).unwrap_err().to_string();
    assert!(e.contains("NOPE"), "{e}");
}

#[test]
fn replays_a_mot_file() {
    let Some(p) = mocap_testkit::realdata::real_path("opensim/Gait2392-motions/normal.mot") else {
        return;
    };
    let m = mot::read_mot(&p).unwrap();
    let mut c = cfg(Task::Replay, 400).clean();
    c.vertical = Vertical::Z;
    let s = generate_with_motion(&c, 1, Some(&m)).unwrap();
    let t = &s.trial;
    assert!(t.points.iter().all(|v| v.is_finite()));
    // A walking cycle: the heel rises and the body progresses.
    let heel = idx(t, "RHEE");
    let z: Vec<f32> = (0..t.frames()).map(|f| t.points[[f, heel, 2]]).collect();
    let range = z.iter().cloned().fold(f32::MIN, f32::max)
        - z.iter().cloned().fold(f32::INFINITY, f32::min);
    assert!(range > 100.0, "heel range {range}");
    let p = idx(t, "LASI");
    let dx = (t.points[[399, p, 0]] - t.points[[0, p, 0]])
        .hypot(t.points[[399, p, 1]] - t.points[[0, p, 1]]);
    assert!(dx > 2000.0, "progressed {dx} mm in 4 s");
    assert!(
        generate(&c, 1).is_err(),
        "replay without a motion is an error"
    );
}

#[test]
fn rates_lengths_and_sides_vary() {
    let c = SynthConfig {
        tasks: vec![],
        frames: 100,
        frames_max: Some(400),
        rate_choices: vec![50.0, 120.0, 500.0],
        ..SynthConfig::default()
    };
    let mut rates = std::collections::BTreeSet::new();
    let mut lens = std::collections::BTreeSet::new();
    let mut tasks = std::collections::BTreeSet::new();
    for seed in 0..30 {
        let s = generate(&c, seed).unwrap();
        rates.insert(s.trial.rate as u32);
        lens.insert(s.trial.frames());
        tasks.insert(s.truth.task.name());
        assert!(s.trial.frames() >= 100 && s.trial.frames() <= 400);
    }
    assert_eq!(rates.len(), 3);
    assert!(lens.len() > 10 && tasks.len() >= 6, "{tasks:?}");
}

#[test]
fn static_trials_stand_with_hanging_and_raised_arms() {
    let c = cfg(Task::Static, 100).clean();
    let (mut hanging, mut raised) = (0, 0);
    for seed in 0..20 {
        let t = generate(&c, seed).unwrap().trial;
        let (w, a) = (idx(&t, "LWRA"), idx(&t, "LASI"));
        let (p, q) = (t.point(50, w).unwrap(), t.point(50, a).unwrap());
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        // Hands against the thighs: the wrist a hand's breadth from the ASIS (real
        // static trials: 10-16 cm); an A- or T-pose: half a metre and more.
        if d < 200.0 {
            hanging += 1;
        }
        if d > 450.0 {
            raised += 1;
        }
    }
    assert!(
        hanging >= 4 && raised >= 2,
        "hanging {hanging}, raised {raised}"
    );
}

#[test]
fn body_markers_outside_the_set_move_with_the_body() {
    let c = body_markers_only(300);
    let mut seen = 0;
    for seed in 0..6 {
        let s = generate(&c, seed).unwrap();
        let t = &s.trial;
        let m = c.markerset.len();
        for (j, pt) in s.truth.points.iter().enumerate().skip(m) {
            assert_eq!(pt.kind, Kind::Extraneous);
            assert!(t.labels[j].starts_with("EXTRA_"), "{}", t.labels[j]);
            assert!(
                t.descriptions[j].contains("body marker"),
                "{}",
                t.descriptions[j]
            );
            seen += 1;
            // Within a segment's length of a set marker in every frame (on a line between
            // two of them), and never at the same place as one.
            for f in 0..t.frames() {
                let p = t.point(f, j).unwrap();
                let near = (0..m)
                    .filter_map(|q| t.point(f, q))
                    .map(|q| {
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                            .sqrt()
                    })
                    .fold(f32::INFINITY, f32::min);
                assert!(
                    near < 250.0 && near > 5.0,
                    "seed {seed} frame {f}: {near} mm"
                );
            }
        }
    }
    assert!(seen >= 6, "{seen} body markers in 6 trials");
}

/// The fifth-metatarsal body marker comes on both feet, behind the toe marker and
/// 35-70 mm to the outside of the heel-toe line (as test1.c3d's LMT5/RMT5: 25 mm behind
/// the toe, 59 mm lateral), not on the line.
#[test]
fn fifth_metatarsal_markers_sit_outside_both_feet() {
    let mut c = body_markers_only(200);
    c.vertical = mocap_synth::Vertical::Z;
    let mut seen = 0;
    for seed in 0..20 {
        let s = generate(&c, seed).unwrap();
        let t = &s.trial;
        let idx = |l: &str| t.labels.iter().position(|x| x == l).unwrap();
        let mt5: Vec<(usize, char)> = (0..t.labels.len())
            .filter_map(|j| {
                let d = &t.descriptions[j];
                ["L", "R"].iter().find_map(|side| {
                    d.ends_with(&format!("(between {side}TOE and {side}HEE)"))
                        .then(|| (j, side.chars().next().unwrap()))
                })
            })
            .collect();
        if mt5.is_empty() {
            continue;
        }
        assert_eq!(mt5.len(), 2, "seed {seed}: {mt5:?}");
        assert_ne!(mt5[0].1, mt5[1].1, "seed {seed}: both feet");
        for &(j, side) in &mt5 {
            seen += 1;
            let (toe, hee) = (idx(&format!("{side}TOE")), idx(&format!("{side}HEE")));
            // Horizontal offset from the toe marker in the foot's frame (Z up): behind
            // (along toe -> heel) and to the left (up x forward).
            let (mut back, mut left, mut n) = (0.0f64, 0.0f64, 0usize);
            for f in 0..t.frames() {
                let (Some(p), Some(a), Some(b)) = (t.point(f, j), t.point(f, toe), t.point(f, hee))
                else {
                    continue;
                };
                let (fx, fy) = ((a[0] - b[0]) as f64, (a[1] - b[1]) as f64);
                let l = (fx * fx + fy * fy).sqrt();
                let (dx, dy) = ((p[0] - a[0]) as f64, (p[1] - a[1]) as f64);
                back -= (dx * fx + dy * fy) / l;
                left += (-fy * dx + fx * dy) / l;
                n += 1;
            }
            let (back, left) = (back / n as f64, left / n as f64);
            let outward = if side == 'L' { left } else { -left };
            assert!(
                (5.0..80.0).contains(&back),
                "seed {seed} {side}: {back} mm behind"
            );
            assert!(
                (30.0..75.0).contains(&outward),
                "seed {seed} {side}: {outward} mm to the outside"
            );
        }
    }
    assert!(seen >= 2, "no fifth metatarsal in 20 trials");
}

/// The plug-in-gait training recipe (`training/configs/plug-in-gait-synth.json`, read by
/// `scripts/train-default-models`) changes the occlusion only: more and longer gaps and
/// more reduced and heel-less protocols than the generator's defaults.
#[test]
fn the_plug_in_gait_training_recipe_occludes_more_and_changes_nothing_else() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../training/configs/plug-in-gait-synth.json"
    );
    let recipe: SynthConfig =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let base = SynthConfig::default();
    let mut same_but_occlusion = recipe.clone();
    same_but_occlusion.occlusion = base.occlusion.clone();
    assert_eq!(
        same_but_occlusion, base,
        "only the occlusion section differs"
    );
    let (o, d) = (&recipe.occlusion, &base.occlusion);
    assert!(o.rate_per_s > d.rate_per_s && o.median_s > d.median_s);
    assert!(o.reduced_protocol_prob > d.reduced_protocol_prob);
    assert!(o.no_heels_prob > d.no_heels_prob);
    // Missing marker-frames of the set's markers over the same gait trials.
    let missing = |c: &SynthConfig| -> usize {
        (0..8u64)
            .map(|seed| {
                let mut c = c.clone();
                c.tasks = vec![TaskWeight {
                    task: Task::Gait,
                    weight: 1.0,
                }];
                c.frames = 400;
                c.rate = 100.0;
                let t = generate(&c, 900 + seed).unwrap().trial;
                let n = c.markerset.len().min(t.n_points());
                let vis = t.visibility();
                (0..t.frames())
                    .map(|f| (0..n).filter(|&p| !vis[[f, p]]).count())
                    .sum::<usize>()
            })
            .sum()
    };
    let (heavy, light) = (missing(&recipe), missing(&base));
    assert!(
        4 * heavy > 5 * light,
        "recipe {heavy} missing marker-frames, defaults {light}"
    );
}

/// The `arms` task moves the hands through most of their range (reaches, overhead,
/// across the body) while the feet stay put, and a forearm keeps its length.
#[test]
fn arms_task_moves_the_hands_not_the_feet() {
    let range = |t: &Trial, l: &str, axis: usize| {
        let p = idx(t, l);
        let v: Vec<f32> = (0..t.frames())
            .filter_map(|f| t.point(f, p).map(|x| x[axis]))
            .collect();
        v.iter().cloned().fold(f32::MIN, f32::max) - v.iter().cloned().fold(f32::MAX, f32::min)
    };
    let mut c = cfg(Task::Arms, 600).clean();
    c.vertical = Vertical::Z;
    c.side = Some(Side::Both);
    let arms = generate(&c, 7).unwrap().trial;
    let mut s = cfg(Task::Static, 600).clean();
    s.vertical = Vertical::Z;
    let still = generate(&s, 7).unwrap().trial;
    // The wrist's height varies by more than half a metre; at rest by a few millimetres.
    assert!(
        range(&arms, "LWRA", 2) > 500.0,
        "{}",
        range(&arms, "LWRA", 2)
    );
    assert!(
        range(&still, "LWRA", 2) < 60.0,
        "{}",
        range(&still, "LWRA", 2)
    );
    // The feet stay on the floor where they are.
    assert!(
        range(&arms, "LHEE", 2) < 40.0,
        "{}",
        range(&arms, "LHEE", 2)
    );
    // Elbow to wrist stays within the skin motion of a rigid forearm.
    let (e, w) = (idx(&arms, "LELB"), idx(&arms, "LWRA"));
    let d: Vec<f32> = (0..arms.frames())
        .filter_map(|f| {
            let (a, b) = (arms.point(f, e)?, arms.point(f, w)?);
            Some(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt())
        })
        .collect();
    let (lo, hi) = d
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), x| (lo.min(*x), hi.max(*x)));
    assert!(hi - lo < 40.0, "forearm length {lo}-{hi}");
    assert_eq!(Task::from_name("arms"), Some(Task::Arms));
    assert!(!TASKS.contains(&Task::Arms));
}

/// Stairs: the heels come down (or up) a flight of at least three risers, one riser per
/// step: the lowest heel's height changes by 0.4-1.2 m over the trial, never in a jump
/// of more than a riser and a half per 0.1 s, and the head keeps its height above the
/// feet (the subject walks upright).
#[test]
fn stairs_task_changes_the_floor_under_the_feet() {
    let mut c = cfg(Task::Stairs, 1500).clean();
    c.vertical = Vertical::Z;
    for seed in [3u64, 8] {
        let t = generate(&c, seed).unwrap().trial;
        let (lh, rh, head) = (idx(&t, "LHEE"), idx(&t, "RHEE"), idx(&t, "LFHD"));
        let low: Vec<f32> = (0..t.frames())
            .map(|f| t.point(f, lh).unwrap()[2].min(t.point(f, rh).unwrap()[2]))
            .collect();
        let (lo, hi) = low
            .iter()
            .fold((f32::MAX, f32::MIN), |(lo, hi), x| (lo.min(*x), hi.max(*x)));
        assert!(
            (400.0..1300.0).contains(&(hi - lo)),
            "seed {seed}: {lo}-{hi}"
        );
        for f in 10..t.frames() {
            assert!(
                (low[f] - low[f - 10]).abs() < 290.0,
                "seed {seed} frame {f}"
            );
            let above = t.point(f, head).unwrap()[2] - low[f];
            assert!(
                (1300.0..2100.0).contains(&above),
                "seed {seed} frame {f}: {above}"
            );
        }
    }
    assert_eq!(Task::from_name("stairs"), Some(Task::Stairs));
    assert!(!TASKS.contains(&Task::Stairs));
}

/// The markers of the set (not ghosts or extras) visible at frame `f`, with their heights
/// (Z up, mm).
fn set_heights(t: &Trial, n_set: usize, f: usize) -> Vec<(usize, f32)> {
    (0..n_set)
        .filter_map(|p| t.point(f, p).map(|x| (p, x[2])))
        .collect()
}

/// Floor and transition tasks: named in a mix only; the body goes down to the floor and
/// up again resting on its lowest marker (never floating, never through the floor), and
/// the markers under a body lying face down are hidden even on a clean trial.
#[test]
fn floor_tasks_rest_on_the_floor_and_hide_what_lies_under_the_body() {
    for (name, task) in [
        ("kneel", Task::Kneel),
        ("floor", Task::Floor),
        ("lunge", Task::Lunge),
        ("sit-stand", Task::SitStand),
        ("rom", Task::Rom),
    ] {
        assert_eq!(Task::from_name(name), Some(task));
        assert!(!TASKS.contains(&task));
        assert!(mocap_synth::FLOOR_TASKS.contains(&task));
    }
    let mut c = cfg(Task::Floor, 3000).clean();
    c.vertical = Vertical::Z;
    let n_set = c.markerset.len();
    let t = generate(&c, 5).unwrap().trial;
    let (head, strn) = (idx(&t, "LFHD"), idx(&t, "STRN"));
    let (mut low_head, mut high_head, mut strn_hidden) = (f32::MAX, f32::MIN, 0);
    let mut lows = Vec::new();
    for f in 0..t.frames() {
        let h = set_heights(&t, n_set, f);
        let lowest = h.iter().map(|x| x.1).fold(f32::MAX, f32::min);
        // A marker centre rests 7 mm above the floor; on tiptoe the toe marker rides
        // some 60 mm above the toes' tips, and the markers the body lies on are hidden.
        assert!(
            (-1.0..150.0).contains(&lowest),
            "frame {f}: lowest marker at {lowest} mm"
        );
        lows.push(lowest);
        if let Some(x) = t.point(f, head) {
            low_head = low_head.min(x[2]);
            high_head = high_head.max(x[2]);
        }
        strn_hidden += usize::from(t.point(f, strn).is_none());
    }
    lows.sort_by(f32::total_cmp);
    assert!(
        lows[lows.len() / 2] < 40.0,
        "median lowest {}",
        lows[lows.len() / 2]
    );
    assert!(
        low_head < 400.0 && high_head > 1200.0,
        "{low_head} {high_head}"
    );
    assert!(
        strn_hidden > 20 && strn_hidden < t.frames() / 2,
        "the sternum lying face down: hidden in {strn_hidden} frames"
    );
    // Kneeling: a knee marker comes within 10 cm of the floor, the head stays high.
    let mut k = cfg(Task::Kneel, 2000).clean();
    k.vertical = Vertical::Z;
    let t = generate(&k, 3).unwrap().trial;
    let knees = [idx(&t, "LKNE"), idx(&t, "RKNE")];
    let lowest_knee = (0..t.frames())
        .flat_map(|f| knees.iter().map(move |&p| (f, p)))
        .filter_map(|(f, p)| t.point(f, p).map(|x| x[2]))
        .fold(f32::MAX, f32::min);
    assert!(lowest_knee < 100.0, "{lowest_knee}");
}

/// The range-of-motion task turns the trunk through every orientation: upright, lying
/// and upside down in one trial.
#[test]
fn the_range_of_motion_task_turns_the_body_every_way() {
    let mut c = cfg(Task::Rom, 4000).clean();
    c.vertical = Vertical::Z;
    let t = generate(&c, 9).unwrap().trial;
    let (c7, l, r) = (idx(&t, "C7"), idx(&t, "LPSI"), idx(&t, "RPSI"));
    let (mut up, mut down) = (0usize, 0usize);
    for f in 0..t.frames() {
        let (Some(a), Some(b), Some(e)) = (t.point(f, c7), t.point(f, l), t.point(f, r)) else {
            continue;
        };
        let mid = [
            (b[0] + e[0]) / 2.0,
            (b[1] + e[1]) / 2.0,
            (b[2] + e[2]) / 2.0,
        ];
        let v = [a[0] - mid[0], a[1] - mid[1], a[2] - mid[2]];
        let cos = v[2] / (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        up += usize::from(cos > 0.8);
        down += usize::from(cos < -0.5);
    }
    assert!(
        up > 50 && down > 50,
        "trunk up in {up} frames, down in {down}"
    );
}

/// Markers worn outside the set (`extraneous.worn_prob`): columns `WORN_n` after the
/// set's, extraneous in the truth, fixed to a segment (their distance to the nearest of
/// the set's markers changes by at most a few centimetres of skin motion over the
/// trial, and never falls under 15 mm). Without them (the default) a trial is the one
/// it always was.
#[test]
fn worn_markers_ride_on_a_segment_and_are_extraneous() {
    let mut c = cfg(Task::Gait, 400).clean();
    c.extraneous.enabled = true;
    c.extraneous.static_max = 0;
    c.extraneous.reflections_max = 0;
    c.extraneous.second_person_prob = 0.0;
    c.extraneous.body_markers_prob = 0.0;
    let plain = generate(&c, 21).unwrap().trial;
    c.extraneous.worn_prob = 1.0;
    c.extraneous.worn_max = 6;
    let m = c.markerset.len();
    let mut seen = 0;
    for seed in [21u64, 22, 23] {
        let s = generate(&c, seed).unwrap();
        let t = &s.trial;
        if seed == 21 {
            // The set's markers move as without worn ones (the same draws before them).
            assert!((0..m).all(|j| t.labels[j] == plain.labels[j]));
            let f = 100;
            for j in 0..m {
                assert_eq!(t.point(f, j), plain.point(f, j), "{}", t.labels[j]);
            }
        }
        for (j, pt) in s.truth.points.iter().enumerate().skip(m) {
            if !t.labels[j].starts_with("WORN_") {
                continue;
            }
            seen += 1;
            assert_eq!(pt.kind, Kind::Extraneous);
            assert!(pt.spans.iter().all(|sp| sp.label.is_none()));
            // Its nearest set marker at the first frame keeps nearly its distance.
            let dist = |f: usize, q: usize| {
                let (p, q) = (t.point(f, j).unwrap(), t.point(f, q).unwrap());
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
            };
            let q = (0..m)
                .min_by(|&a, &b| dist(0, a).total_cmp(&dist(0, b)))
                .unwrap();
            let d0 = dist(0, q);
            assert!(
                d0 > 15.0 && d0 < 200.0,
                "seed {seed} {}: {d0} mm",
                t.labels[j]
            );
            for f in 0..t.frames() {
                assert!(
                    (dist(f, q) - d0).abs() < 60.0,
                    "seed {seed} {} frame {f}: {} against {d0} mm from {}",
                    t.labels[j],
                    dist(f, q),
                    t.labels[q]
                );
            }
        }
    }
    assert!(seen >= 3, "{seen} worn markers in 3 trials");
    assert!(plain.labels.iter().all(|l| !l.starts_with("WORN_")));
}
