//! Realism check: marker-pair distances (within segments and across joints) and marker
//! speeds of synthetic Plug-in Gait gait and static trials must cover those of the real
//! labelled Plug-in Gait trials in `../shared/realdata`.
//!
//! Coverage rule (documented tolerance): for every pair, the real 5th-95th percentile
//! range of the distance must lie inside the synthetic [min, max] range widened by 10 %;
//! for every marker, the real 5th-95th percentile range of the speed (walking trial) must
//! lie inside the synthetic gait range [min of 5th percentiles, max of 95th percentiles]
//! widened by 15 % or 30 mm/s, whichever is more (the slowest frames of a still marker
//! are its noise and the capture software's filtering; and the synthetic stance foot is
//! not perfectly still, its 10th percentile speed is 40-70 mm/s above the real one, which
//! the table shows). Synthetic trials use the default settings but for measurement noise,
//! drawn in 0.2-0.4 mm (the low end of the generator's range) because the real trials were
//! filtered by their capture software, and a still marker's speed is its noise. The table is printed (`cargo test -p mocap-synth --test realism --
//! --nocapture`).

use std::path::PathBuf;

use mocap_io::{read_trial, Trial};
use mocap_synth::math::{add, cross, dot, normalize, scale, sub};
use mocap_synth::{generate, SynthConfig, Task, TaskWeight, Vertical};
use mocap_testkit::realdata::real_path;

const DIST_TOL: f64 = 0.10;
const SPEED_TOL: f64 = 0.15;
const SPEED_ABS: f64 = 30.0;

/// (segment pair kind, a, b).
const PAIRS: &[(&str, &str, &str)] = &[
    ("pelvis", "LASI", "RASI"),
    ("pelvis", "LPSI", "RPSI"),
    ("pelvis", "LASI", "LPSI"),
    ("pelvis", "RASI", "RPSI"),
    ("head", "LFHD", "RFHD"),
    ("head", "LFHD", "LBHD"),
    ("head", "RFHD", "RBHD"),
    ("thorax", "C7", "CLAV"),
    ("thorax", "C7", "T10"),
    ("thorax", "CLAV", "STRN"),
    ("thorax", "LSHO", "RSHO"),
    ("forearm", "LWRA", "LWRB"),
    ("forearm", "RWRA", "RWRB"),
    ("thigh", "LKNE", "LTHI"),
    ("thigh", "RKNE", "RTHI"),
    ("shank", "LANK", "LTIB"),
    ("shank", "RANK", "RTIB"),
    ("foot", "LHEE", "LTOE"),
    ("foot", "RHEE", "RTOE"),
    ("hip", "LASI", "LKNE"),
    ("hip", "RASI", "RKNE"),
    ("knee", "LKNE", "LANK"),
    ("knee", "RKNE", "RANK"),
    ("ankle", "LANK", "LHEE"),
    ("ankle", "RANK", "RHEE"),
    ("ankle", "LANK", "LTOE"),
    ("ankle", "RANK", "RTOE"),
    ("shoulder", "LSHO", "LELB"),
    ("shoulder", "RSHO", "RELB"),
    ("elbow", "LELB", "LWRA"),
    ("elbow", "RELB", "RWRA"),
    ("wrist", "LWRA", "LFIN"),
    ("wrist", "RWRA", "RFIN"),
    ("neck", "LFHD", "C7"),
    ("sh-girdle", "C7", "LSHO"),
    ("sh-girdle", "C7", "RSHO"),
];

const SPEED_MARKERS: &[&str] = &[
    "LASI", "RPSI", "C7", "LFHD", "LSHO", "LELB", "LWRA", "LFIN", "LKNE", "RKNE", "LANK", "RANK",
    "LHEE", "RHEE", "LTOE", "RTOE",
];

/// Points in mm.
fn mm(t: &Trial) -> f64 {
    match t.units.trim().to_ascii_lowercase().as_str() {
        "m" => 1000.0,
        "cm" => 10.0,
        _ => 1.0,
    }
}

fn index(t: &Trial, l: &str) -> Option<usize> {
    (0..t.n_points()).find(|&p| t.bare_label(p).eq_ignore_ascii_case(l))
}

fn distances(t: &Trial, a: &str, b: &str) -> Vec<f64> {
    let (Some(i), Some(j)) = (index(t, a), index(t, b)) else {
        return Vec::new();
    };
    let s = mm(t);
    (0..t.frames())
        .filter_map(|f| {
            let (p, q) = (t.point(f, i)?, t.point(f, j)?);
            let d = ((p[0] - q[0]) as f64)
                .hypot((p[1] - q[1]) as f64)
                .hypot((p[2] - q[2]) as f64)
                * s;
            (d > 0.0).then_some(d)
        })
        .collect()
}

/// Speeds by central differences over 40 ms (frames f-h and f+h, h = 20 ms), so that
/// the speed of a still marker is not just its frame-to-frame noise (same for real and
/// synthetic data).
fn speeds(t: &Trial, m: &str) -> Vec<f64> {
    let Some(i) = index(t, m) else {
        return Vec::new();
    };
    let h = ((0.02 * t.rate).round() as usize).max(1);
    let s = mm(t) * t.rate / (2 * h) as f64;
    (h..t.frames().saturating_sub(h))
        .filter_map(|f| {
            let (p, q) = (t.point(f - h, i)?, t.point(f + h, i)?);
            Some(
                ((p[0] - q[0]) as f64)
                    .hypot((p[1] - q[1]) as f64)
                    .hypot((p[2] - q[2]) as f64)
                    * s,
            )
        })
        .collect()
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let k = ((v.len() - 1) as f64 * p / 100.0).round() as usize;
    v[k]
}

/// The trials `files` (paths under `../shared/realdata`), or `None` after printing which
/// one is missing or unreadable (the test then skips).
fn real_trials(files: &[&str]) -> Option<Vec<Trial>> {
    let mut out = Vec::new();
    for f in files {
        let p = real_path(f)?;
        match read_trial(&p) {
            Ok(t) => out.push(t),
            Err(e) => {
                println!("SKIP: {} unreadable ({e})", p.display());
                return None;
            }
        }
    }
    Some(out)
}

fn synthetic(task: Task, n: u64) -> Vec<Trial> {
    (0..n)
        .map(|s| {
            let mut cfg = SynthConfig {
                tasks: vec![TaskWeight { task, weight: 1.0 }],
                frames: 1000,
                rate: 100.0,
                vertical: Vertical::Random,
                ..SynthConfig::default()
            };
            // The real trials are Vicon-processed (filtered): compare at the low end of
            // the noise range, which dominates the speed of a still marker.
            cfg.noise.sigma_mm = [0.2, 0.4];
            // Distributions are compared marker by marker: every marker present.
            cfg.occlusion.reduced_protocol_prob = 0.0;
            cfg.occlusion.sacrum_prob = 0.0;
            cfg.occlusion.no_heels_prob = 0.0;
            cfg.occlusion.no_arm_wands_prob = 0.0;
            cfg.occlusion.no_rbak_prob = 0.0;
            generate(&cfg, 1000 + s).expect("generation").trial
        })
        .collect()
}

#[test]
fn synthetic_covers_real_plug_in_gait() {
    let files = [
        "c3d.org/sample00/NexGen_Ergonomics/test1.c3d",
        "BTKData/PiG/PiG_Motion-FlatFoot-One.c3d",
        "BTKData/PiG/PiG_Calibration-FlatFoot-One.c3d",
    ];
    let Some(real) = real_trials(&files) else {
        return;
    };
    let mut synth = synthetic(Task::Gait, 16);
    synth.extend(synthetic(Task::Static, 12));
    let mut failures = Vec::new();
    println!(
        "distances (mm): real p5..p95 over {} files vs synthetic min..max over {} trials",
        real.len(),
        synth.len()
    );
    println!(
        "{:<10} {:<11} {:>14} {:>14}  ok",
        "kind", "pair", "real", "synthetic"
    );
    for (kind, a, b) in PAIRS {
        let mut r: Vec<f64> = real.iter().flat_map(|t| distances(t, a, b)).collect();
        let mut s: Vec<f64> = synth.iter().flat_map(|t| distances(t, a, b)).collect();
        if r.is_empty() {
            continue;
        }
        assert!(!s.is_empty(), "no synthetic data for {a}-{b}");
        let (r5, r95) = (pct(&mut r, 5.0), pct(&mut r, 95.0));
        let (s0, s1) = (pct(&mut s, 0.0), pct(&mut s, 100.0));
        let ok = r5 >= s0 * (1.0 - DIST_TOL) && r95 <= s1 * (1.0 + DIST_TOL);
        println!(
            "{kind:<10} {:<11} {:>6.0}..{:<6.0} {:>6.0}..{:<6.0}  {}",
            format!("{a}-{b}"),
            r5,
            r95,
            s0,
            s1,
            if ok { "yes" } else { "NO" }
        );
        if !ok {
            failures.push(format!("{a}-{b}"));
        }
    }
    // Speeds: the walking trial against synthetic gait.
    let walk = &real[1];
    let gait = &synth[..16];
    println!("speeds (mm/s, 40 ms central differences): real walk vs synthetic gait");
    for m in SPEED_MARKERS {
        let mut r = speeds(walk, m);
        if r.len() < 10 {
            continue;
        }
        let (r5, r10, r50, r95) = (
            pct(&mut r, 5.0),
            pct(&mut r, 10.0),
            pct(&mut r, 50.0),
            pct(&mut r, 95.0),
        );
        let mut lo5 = f64::INFINITY;
        let mut lo = f64::INFINITY;
        let mut hi: f64 = 0.0;
        let mut mids = Vec::new();
        for t in gait {
            let mut s = speeds(t, m);
            lo5 = lo5.min(pct(&mut s, 5.0));
            lo = lo.min(pct(&mut s, 10.0));
            hi = hi.max(pct(&mut s, 95.0));
            mids.push(pct(&mut s, 50.0));
        }
        let (m0, m1) = (pct(&mut mids, 0.0), pct(&mut mids, 100.0));
        let ok =
            r5 >= (lo5 * (1.0 - SPEED_TOL)).min(lo5 - SPEED_ABS) && r95 <= hi * (1.0 + SPEED_TOL);
        println!(
            "{m:<6} real p5 {r5:>5.0} p10 {r10:>5.0} p50 {r50:>5.0} p95 {r95:>5.0} | synth min p5 {lo5:>5.0} min p10 {lo:>5.0} p50 {m0:>5.0}..{m1:<5.0} max p95 {hi:>5.0}  {}",
            if ok { "yes" } else { "NO" }
        );
        if !ok {
            failures.push(format!("speed {m}"));
        }
    }
    assert!(
        failures.is_empty(),
        "synthetic ranges miss the real ones: {failures:?}"
    );
}

/// Markers whose mean position relative to the pelvis markers is compared in standing.
/// Not the head (neck posture varies between subjects by more than the tolerance), the
/// arms (static trials are taken from arms-down to T-pose), the toes (toe-out) or the
/// wand markers THI and TIB (placed freely along the segment).
const POSTURE_MARKERS: &[&str] = &[
    "C7", "T10", "CLAV", "STRN", "LSHO", "RSHO", "LKNE", "RKNE", "LANK", "RANK", "LHEE", "RHEE",
];

/// Tolerance of the standing posture check, mm (forward and lateral separately).
const POSTURE_TOL: f64 = 50.0;

/// The feet's forward place must lie within the synthetic subjects' range widened by this,
/// mm.
const FEET_TOL: f64 = 20.0;

/// Per marker, the mean over frames of its position in the per-frame pelvis frame
/// (origin the mean of LASI, RASI, LPSI, RPSI; left from RASI to LASI, horizontal;
/// forward = left x up), as (forward, left, height) in mm; the up axis is the lab axis
/// along which the head is farthest from the ankles.
fn pelvis_frame_means(t: &Trial) -> Option<Vec<(String, [f64; 3])>> {
    let s = mm(t);
    let idx = |l: &str| index(t, l);
    let (a, b, c, d) = (idx("LASI")?, idx("RASI")?, idx("LPSI")?, idx("RPSI")?);
    let mean_of = |p: usize| -> Option<[f64; 3]> {
        let mut m = [0.0; 3];
        let mut n = 0.0;
        for f in 0..t.frames() {
            if let Some(v) = t.point(f, p) {
                for k in 0..3 {
                    m[k] += v[k] as f64;
                }
                n += 1.0;
            }
        }
        (n > 0.0).then(|| m.map(|x| x / n))
    };
    let (c7, ank) = (mean_of(idx("C7")?)?, mean_of(idx("LANK")?)?);
    let rise = sub(c7, ank);
    let up_axis = (0..3).max_by(|&i, &j| rise[i].abs().total_cmp(&rise[j].abs()))?;
    let mut up = [0.0; 3];
    up[up_axis] = rise[up_axis].signum();
    let mut out = Vec::new();
    for m in POSTURE_MARKERS {
        let Some(q) = idx(m) else { continue };
        let (mut acc, mut n) = ([0.0; 3], 0.0);
        for f in 0..t.frames() {
            let pts: Option<Vec<[f32; 3]>> =
                [a, b, c, d, q].iter().map(|&i| t.point(f, i)).collect();
            let Some(pts) = pts else { continue };
            let v = |i: usize| pts[i].map(|x| x as f64 * s);
            let centre = scale(add(add(v(0), v(1)), add(v(2), v(3))), 0.25);
            let across = sub(v(0), v(1));
            let left = normalize(sub(across, scale(up, dot(across, up))));
            let forward = cross(left, up);
            let r = sub(v(4), centre);
            acc = add(acc, [dot(forward, r), dot(left, r), dot(up, v(4))]);
            n += 1.0;
        }
        if n > 0.0 {
            out.push((m.to_string(), acc.map(|x| x / n)));
        }
    }
    Some(out)
}

/// Standing posture: in synthetic static trials, the trunk, shoulder and leg markers
/// stand where they do relative to the pelvis markers in the two real static Plug-in Gait
/// trials (the shipped sample, and the FlatFoot calibration trial of `../shared/realdata`
/// when present), within 50 mm forward and sideways of the synthetic subjects' mean
/// (feet: forward, within their range widened by 20 mm) after scaling the synthetic
/// subjects to the real one's C7 height. (With gait2354's lumbar joint, the
/// trunk markers were 6-8 cm behind.)
#[test]
fn standing_posture_matches_real_static_trials() {
    let sample = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/samples/nexgen-walk.c3d"
    ));
    let mut reals = vec![sample];
    match real_path("BTKData/PiG/PiG_Calibration-FlatFoot-One.c3d") {
        Some(cal) => reals.push(cal),
        None => println!("(going on with the shipped sample only)"),
    }
    let synth: Vec<Vec<(String, [f64; 3])>> = synthetic(Task::Static, 24)
        .iter()
        .map(|t| pelvis_frame_means(t).expect("synthetic pelvis"))
        .collect();
    let mut failures = Vec::new();
    for path in &reals {
        let real = pelvis_frame_means(&read_trial(path).expect("real trial")).expect("pelvis");
        let height = |v: &[(String, [f64; 3])]| {
            v.iter()
                .find(|(n, _)| n == "C7")
                .map(|(_, p)| p[2])
                .unwrap()
        };
        let hr = height(&real);
        println!(
            "{}: forward, left (mm), real vs synthetic mean",
            path.display()
        );
        for (name, r) in &real {
            let mut m = [0.0; 2];
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for s in &synth {
                let k = hr / height(s);
                let p = s.iter().find(|(n, _)| n == name).unwrap().1;
                m[0] += p[0] * k / synth.len() as f64;
                m[1] += p[1] * k / synth.len() as f64;
                lo = lo.min(p[0] * k);
                hi = hi.max(p[0] * k);
            }
            // Stance is the subject's choice (ankles 84 and 174 mm from the midline, 2 and
            // -82 mm forward of the pelvis centre in the two real trials): feet are
            // compared forward only, against the range of the synthetic subjects.
            let foot = name.ends_with("ANK") || name.ends_with("HEE");
            let ok = if foot {
                (lo - FEET_TOL..=hi + FEET_TOL).contains(&r[0])
            } else {
                (r[0] - m[0]).abs() <= POSTURE_TOL && (r[1] - m[1]).abs() <= POSTURE_TOL
            };
            println!(
                "  {name:<5} real {:>6.0} {:>6.0}  synthetic {:>6.0} {:>6.0}  {}",
                r[0],
                r[1],
                m[0],
                m[1],
                if ok { "yes" } else { "NO" }
            );
            if !ok {
                failures.push(format!("{name} ({})", path.display()));
            }
        }
    }
    assert!(failures.is_empty(), "posture differs: {failures:?}");
}

/// Per frame where all are visible, the distance from the ASIS midpoint to the PSIS
/// midpoint (or to the SACR when the trial has one) over the ASIS width; the median.
fn pelvis_depth_ratio(t: &Trial) -> Option<f64> {
    let idx = |l: &str| index(t, l);
    let (la, ra) = (idx("LASI")?, idx("RASI")?);
    let back: Vec<usize> = match (idx("LPSI"), idx("RPSI"), idx("SACR")) {
        (Some(l), Some(r), _) => vec![l, r],
        (_, _, Some(s)) => vec![s],
        _ => return None,
    };
    let mut r: Vec<f64> = (0..t.frames())
        .filter_map(|f| {
            let v = |i: usize| t.point(f, i).map(|p| p.map(|x| x as f64));
            let (a, b) = (v(la)?, v(ra)?);
            let pts: Option<Vec<[f64; 3]>> = back.iter().map(|&i| v(i)).collect();
            let pts = pts?;
            let centre = scale(
                pts.iter().fold([0.0; 3], |s, p| add(s, *p)),
                1.0 / pts.len() as f64,
            );
            let front = scale(add(a, b), 0.5);
            let d = sub(centre, front);
            let w = sub(a, b);
            let width = dot(w, w).sqrt();
            (width > 0.0).then(|| dot(d, d).sqrt() / width)
        })
        .collect();
    (!r.is_empty()).then(|| pct(&mut r, 50.0))
}

/// Pelvis proportions: the depth of the pelvis markers (ASIS midpoint to PSIS midpoint or
/// SACR) over the ASIS width: the median over generated gait and static trials lies
/// within the range of the captured Plug-in Gait trials of `../shared/realdata` (per-trial
/// medians 0.76-0.83) widened by 0.05. The generator's pelvis gave 0.67 before its PSIS
/// moved back (0.81 now).
#[test]
fn pelvis_depth_matches_real_plug_in_gait() {
    let mut synth = synthetic(Task::Gait, 6);
    synth.extend(synthetic(Task::Static, 4));
    median_within_real_range(
        "pelvis depth / width",
        &[
            "BTKData/PiG/PiG_Motion-FlatFoot-One.c3d",
            "BTKData/PiG/PiG_Motion3_noFF.c3d",
            "c3d.org/sample03/gait-pig.c3d",
            "c3d.org/sample23/Vicon_analysis.c3d",
        ],
        pelvis_depth_ratio,
        &synth,
    );
}

/// Asserts that the median of `measure` over the generated trials `synth` lies within the
/// range of the real trials `files` (paths under `../shared/realdata`) widened by 0.05;
/// skips (with a message) when a real trial is missing. Every trial must have the
/// measure.
fn median_within_real_range(
    what: &str,
    files: &[&str],
    measure: fn(&Trial) -> Option<f64>,
    synth: &[Trial],
) {
    let Some(trials) = real_trials(files) else {
        return;
    };
    let mut real = Vec::new();
    for (f, t) in files.iter().zip(&trials) {
        let r = measure(t).unwrap_or_else(|| panic!("{f}: no {what}"));
        println!("{f}: {what} {r:.3}");
        real.push(r);
    }
    let (lo, hi) = (
        real.iter().copied().fold(f64::INFINITY, f64::min) - 0.05,
        real.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 0.05,
    );
    let mut values: Vec<f64> = synth.iter().filter_map(measure).collect();
    assert_eq!(values.len(), synth.len(), "a generated trial has no {what}");
    let m = pct(&mut values, 50.0);
    println!(
        "synthetic: median {m:.3}, range {:.3}..{:.3}; real widened {lo:.3}..{hi:.3}",
        values[0],
        values[values.len() - 1]
    );
    assert!(
        (lo..=hi).contains(&m),
        "synthetic {what} {m:.3} outside {lo:.3}..{hi:.3}"
    );
}

/// Median over frames of the back-head width over the front-head width
/// (|LBHD - RBHD| / |LFHD - RFHD|), or `None` without the four head markers.
fn head_band_ratio(t: &Trial) -> Option<f64> {
    let mut back = distances(t, "LBHD", "RBHD");
    let mut front = distances(t, "LFHD", "RFHD");
    if back.is_empty() || front.is_empty() {
        return None;
    }
    Some(pct(&mut back, 50.0) / pct(&mut front, 50.0))
}

/// The head band: the captured Plug-in Gait trials with head markers have their back-head
/// markers wider apart than the front ones (test1 1.14, FlatFoot 2.03 times); the median
/// generated trial lies within that range widened by 0.05. The generator had front and
/// back at one width (ratio 1.0) before the back markers moved out and the band's markers
/// were spread by eye (`crate::landmarks`, FHD / BHD); FlatFoot's head was then mostly
/// labelled wrong.
#[test]
fn head_band_matches_real_plug_in_gait() {
    median_within_real_range(
        "back / front head width",
        &[
            "c3d.org/sample00/NexGen_Ergonomics/test1.c3d",
            "BTKData/PiG/PiG_Motion-FlatFoot-One.c3d",
        ],
        head_band_ratio,
        &synthetic(Task::Static, 12),
    );
}
