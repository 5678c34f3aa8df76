//! A marker set from a labelled static trial: where each marker of a lab's own set sits on
//! the body model, so that the generator can make training trials of a set it has no
//! built-in landmarks for.
//!
//! The static trial is taken as a subject standing straight, the arms anywhere from
//! alongside the body to held out sideways. [`fit_static`]:
//!
//! 1. takes each labelled marker's median position over the trial (in metres);
//! 2. finds the vertical (the axis along which the markers other than the arms' range
//!    most: a standing body is taller than wide, pointing up) and the subject's left
//!    (from markers named on the left and on the right: `L_ASIS`/`R_ASIS`,
//!    `LKNE`/`RKNE`, `Left...`/`Right...`), so the forward direction;
//! 3. places the generic body model (neutral pose) in that frame, its size and position
//!    fitted so that the markers lie on the body's surface: every segment is a capsule
//!    around its bone, and the sum of the squared distances of the markers to the surface
//!    of the nearest capsule (of their own side, for a sided label) is made least;
//! 4. poses each arm as the static holds it (alongside the body to a T-pose:
//!    each arm's abduction, flexion and elbow flexion) and places the body again;
//! 5. gives each marker the segment of its nearest capsule and its offset in that
//!    segment's frame, in the generic model's size (the generator scales it per subject).
//!
//! A set fitted so places its markers where the lab put them, clusters and wands
//! included; it knows nothing of how they slide on the skin (the generator's default skin
//! motion applies), and it poses only the arms: the legs and trunk are taken as straight.

use mocap_io::markerset::{MarkerDef, MarkerSet};
use mocap_io::{is_generic_label, Trial};

use crate::body::{q, seg, Body, Frame, Pose, N_SEG, SEGMENTS};
use crate::math::{self, V3};
use crate::{Error, Result};

/// A marker set fitted to a static trial, with what the fit found.
#[derive(Debug, Clone)]
pub struct FittedSet {
    /// The set: every labelled marker of the trial with its segment and offset.
    pub set: MarkerSet,
    /// The subject's size relative to the generic model (1.70 m).
    pub scale: f64,
    /// Root-mean-square distance of the markers to the body surface after the fit, metres.
    pub rms_m: f64,
    /// Each marker's distance to its segment's surface, metres (set order).
    pub distances_m: Vec<f64>,
}

/// A capsule around a bone: the points within `radius` of the segment `a`-`b` (model
/// frame, generic size).
#[derive(Debug, Clone, Copy)]
struct Capsule {
    segment: usize,
    a: V3,
    b: V3,
    radius: f64,
    /// -1 left, 0 midline, +1 right.
    side: i8,
}

/// The side a label names: `L_ASIS`, `LKNE`, `l asis`, `Left...` -> -1; `R...` -> +1;
/// else 0.
fn side_of(label: &str) -> i8 {
    let l = label.trim();
    let l = mocap_io::bare_label(l);
    let lower = l.to_ascii_lowercase();
    if lower.starts_with("left") {
        return -1;
    }
    if lower.starts_with("right") {
        return 1;
    }
    // `LKNE`, `L_KNEE`, `l knee`, `l.knee`: a side letter, then a capital or a separator.
    let mut c = l.chars();
    let sep = |n: char| matches!(n, '_' | ' ' | '-' | '.');
    match (c.next(), c.next()) {
        (Some('L'), Some(n)) if sep(n) || n.is_ascii_uppercase() => -1,
        (Some('R'), Some(n)) if sep(n) || n.is_ascii_uppercase() => 1,
        (Some('l'), Some(n)) if sep(n) => -1,
        (Some('r'), Some(n)) if sep(n) => 1,
        _ => 0,
    }
}

/// The segments a marker's name allows: the head, the trunk, an arm or the pelvis and
/// legs, by the words labs name markers with (`HEAD`, `C7`, `ELB`, `THIGH`, `ASIS`, ...);
/// `None` for a name that says nothing.
fn region_of_name(label: &str) -> Option<&'static [usize]> {
    const HEAD: &[usize] = &[seg::HEAD];
    const TRUNK: &[usize] = &[seg::TORSO];
    const ARM: &[usize] = &[
        seg::HUMERUS_R,
        seg::ULNA_R,
        seg::RADIUS_R,
        seg::HAND_R,
        seg::HUMERUS_L,
        seg::ULNA_L,
        seg::RADIUS_L,
        seg::HAND_L,
        seg::TORSO,
    ];
    const LEG: &[usize] = &[
        seg::PELVIS,
        seg::FEMUR_R,
        seg::TIBIA_R,
        seg::CALCN_R,
        seg::TOES_R,
        seg::FEMUR_L,
        seg::TIBIA_L,
        seg::CALCN_L,
        seg::TOES_L,
    ];
    let l = mocap_io::bare_label(label).to_ascii_uppercase();
    let has = |words: &[&str]| words.iter().any(|w| l.contains(w));
    if has(&["HEAD", "HD", "EAR", "TEMPLE", "FOREHEAD"]) {
        Some(HEAD)
    } else if has(&[
        "C7", "T10", "T8", "CLAV", "STRN", "STERN", "BACK", "XIPH", "SPINE", "THORAX",
    ]) {
        Some(TRUNK)
    } else if has(&[
        "SHO", "ELB", "WR", "FIN", "HAND", "ARM", "UPA", "FRM", "HUM", "ACROM", "OLEC",
    ]) {
        Some(ARM)
    } else if has(&[
        "ASI", "PSI", "SACR", "ILIA", "TROC", "THI", "KNE", "TIB", "SHANK", "SHIN", "ANK", "MALL",
        "HEE", "TOE", "MT", "MET", "CALC", "FOOT", "FEM", "PELV", "HIP", "LEG",
    ]) {
        Some(LEG)
    } else {
        None
    }
}

/// Metres per unit of a trial's unit string (millimetres when unknown).
fn metres_per_unit(units: &str) -> f64 {
    match units.trim().to_ascii_lowercase().as_str() {
        "m" => 1.0,
        "cm" => 0.01,
        _ => 0.001,
    }
}

/// The segment frames of the generic model in `pose` (x forward, y up, z right; pelvis
/// origin at 0).
fn frames_of(pose: &Pose) -> [Frame; N_SEG] {
    let mut f = [Frame::default(); N_SEG];
    Body::new([[1.0; 3]; N_SEG]).forward(pose, &mut f);
    f
}

/// The arm coordinates [`fit_arms`] fits, per side: abduction (as OpenSim's `arm_add`,
/// negative away from the body), flexion, elbow flexion.
const ARM_COORDS: [[usize; 3]; 2] = [
    [q::ARM_ADD_R, q::ARM_FLEX_R, q::ELBOW_R],
    [q::ARM_ADD_L, q::ARM_FLEX_L, q::ELBOW_L],
];

/// Whether a name's region ([`region_of_name`]) is an arm's.
fn is_arm_region(region: Option<&[usize]>) -> bool {
    region.is_some_and(|r| r.contains(&seg::HUMERUS_R))
}

/// The pose of both arms that puts each side's arm markers (model frame, generic size;
/// the subject `s` times the generic size) nearest the surfaces of their arm's capsules:
/// statics hold the arms anywhere from alongside the body to a T-pose, and an offset
/// measured on an arm held out in the hanging model's frame is 0.2-0.5 m wrong. A grid
/// over abduction, then coordinate descent over abduction, flexion and elbow flexion,
/// degrees. The rest of the body stays in the neutral pose.
fn fit_arms(model_points: &[V3], hints: &[Hint], s: f64) -> Pose {
    let mut pose = Pose::default();
    for (k, side) in [(0usize, 1i8), (1, -1)] {
        let arm: Vec<(V3, Hint)> = model_points
            .iter()
            .zip(hints)
            .filter(|(_, h)| h.side == side && is_arm_region(h.region))
            .map(|(&p, &h)| (p, h))
            .collect();
        if arm.len() < 2 {
            continue;
        }
        let coords = ARM_COORDS[k];
        let cost = |angles: [f64; 3]| -> f64 {
            let mut p = pose;
            for (c, a) in coords.iter().zip(angles) {
                p.0[*c] = a.to_radians();
            }
            let caps = capsules(&frames_of(&p));
            arm.iter()
                .map(|&(m, h)| nearest(&caps, m, h, s).1.powi(2))
                .sum()
        };
        let mut best = [0.0, 0.0, 0.0];
        let mut best_cost = cost(best);
        for add in (-24..=4).map(|i| f64::from(i) * 5.0) {
            let c = cost([add, 0.0, 0.0]);
            if c < best_cost {
                (best, best_cost) = ([add, 0.0, 0.0], c);
            }
        }
        // Elbows flex 0-150 degrees; shoulders within the model's range.
        let bounds = |a: &mut [f64; 3]| {
            a[0] = a[0].clamp(-120.0, 20.0);
            a[1] = a[1].clamp(-60.0, 120.0);
            a[2] = a[2].clamp(0.0, 150.0);
        };
        let best = descend(best, &[0, 1, 2], &[8.0, 4.0, 2.0, 1.0], bounds, cost);
        for (c, a) in coords.iter().zip(best) {
            pose.0[*c] = a.to_radians();
        }
    }
    pose
}

/// Coordinate descent from `x`: for each step of `steps` in turn, moves one coordinate of
/// `axes` by plus or minus the step (kept within `bounds`) while that lowers `cost`.
fn descend<const N: usize>(
    mut x: [f64; N],
    axes: &[usize],
    steps: &[f64],
    bounds: impl Fn(&mut [f64; N]),
    cost: impl Fn([f64; N]) -> f64,
) -> [f64; N] {
    let mut best = cost(x);
    for &step in steps {
        loop {
            let mut improved = false;
            for &k in axes {
                for dir in [-1.0, 1.0] {
                    let mut y = x;
                    y[k] += dir * step;
                    bounds(&mut y);
                    let c = cost(y);
                    if c < best - 1e-12 {
                        (x, best) = (y, c);
                        improved = true;
                    }
                }
            }
            if !improved {
                break;
            }
        }
    }
    x
}

/// The capsules of the generic model in the segment frames `f` ([`frames_of`]).
fn capsules(f: &[Frame; N_SEG]) -> Vec<Capsule> {
    let o = |s: usize| f[s].pos;
    let at = |s: usize, p: V3| f[s].apply(p);
    let mut c = Vec::new();
    let mut add = |segment: usize, a: V3, b: V3, radius: f64, side: i8| {
        c.push(Capsule {
            segment,
            a,
            b,
            radius,
            side,
        })
    };
    // Pelvis: the triangle of its origin and hip centres, and the iliac crests.
    add(seg::PELVIS, o(seg::FEMUR_R), o(seg::FEMUR_L), 0.09, 0);
    add(seg::PELVIS, o(seg::PELVIS), o(seg::FEMUR_R), 0.09, 0);
    add(seg::PELVIS, o(seg::PELVIS), o(seg::FEMUR_L), 0.09, 0);
    for (side, s) in [(1i8, 1.0), (-1, -1.0)] {
        let [femur, tibia, talus, calcn, toes] = seg::LEGS[usize::from(side < 0)];
        add(femur, o(femur), o(tibia), 0.075, side);
        add(tibia, o(tibia), o(talus), 0.055, side);
        // The heel behind the ankle down to the floor, the foot to the toes.
        add(calcn, at(calcn, [-0.01, 0.01, 0.0]), o(toes), 0.045, side);
        add(toes, o(toes), at(toes, [0.06, 0.0, 0.005 * s]), 0.03, side);
        let (hum, ulna, hand) = if side > 0 {
            (seg::HUMERUS_R, seg::ULNA_R, seg::HAND_R)
        } else {
            (seg::HUMERUS_L, seg::ULNA_L, seg::HAND_L)
        };
        add(hum, o(hum), o(ulna), 0.055, side);
        add(ulna, o(ulna), o(hand), 0.045, side);
        add(hand, o(hand), at(hand, [0.0, -0.09, 0.0]), 0.04, side);
    }
    add(seg::TORSO, o(seg::TORSO), o(seg::HEAD), 0.13, 0);
    add(seg::TORSO, o(seg::HUMERUS_R), o(seg::HUMERUS_L), 0.06, 0);
    add(
        seg::HEAD,
        at(seg::HEAD, [0.02, 0.08, 0.0]),
        at(seg::HEAD, [0.0, 0.2, 0.0]),
        0.1,
        0,
    );
    c
}

/// Distance from `p` to the segment `a`-`b`.
fn to_segment(p: V3, a: V3, b: V3) -> f64 {
    let ab = math::sub(b, a);
    let len2 = math::dot(ab, ab);
    let t = if len2 > 0.0 {
        (math::dot(math::sub(p, a), ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    math::norm(math::sub(p, math::add(a, math::scale(ab, t))))
}

/// What a marker's label says of where it is: its side and the segments it may be on.
#[derive(Debug, Clone, Copy)]
struct Hint {
    side: i8,
    region: Option<&'static [usize]>,
}

/// The capsule nearest to `p` (model frame, generic size) among those allowed for a
/// marker of hint `h` on a subject `s` times the generic size, and the signed distance to
/// its surface in metres (bones scale with the subject, soft tissue does not).
fn nearest(caps: &[Capsule], p: V3, h: Hint, s: f64) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (i, c) in caps.iter().enumerate() {
        if h.side != 0 && c.side != 0 && c.side != h.side {
            continue;
        }
        if h.region.is_some_and(|r| !r.contains(&c.segment)) {
            continue;
        }
        let d = to_segment(p, c.a, c.b) * s - c.radius;
        if d.abs() < best.1.abs() || (best.1.is_infinite()) {
            best = (i, d);
        }
    }
    best
}

/// Fits the labelled markers of the static trial `trial` to the body model (see the
/// module documentation) and returns the set named `name`. Fails when the trial has fewer
/// than four labelled markers with data, or no markers named on both sides.
pub fn fit_static(trial: &Trial, name: &str) -> Result<FittedSet> {
    let unit = metres_per_unit(&trial.units);
    let mut labels = Vec::new();
    let mut points: Vec<V3> = Vec::new();
    for p in 0..trial.n_points() {
        let label = trial.labels.get(p).map(|l| l.trim()).unwrap_or("");
        if is_generic_label(label) {
            continue;
        }
        let mut xs: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        for f in 0..trial.frames() {
            if let Some(v) = trial.point(f, p) {
                if v != [0.0; 3] {
                    for a in 0..3 {
                        xs[a].push(v[a] as f64 * unit);
                    }
                }
            }
        }
        if xs[0].is_empty() {
            continue;
        }
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let [mut x, mut y, mut z] = xs;
        let bare = mocap_io::bare_label(label).to_string();
        if labels.contains(&bare) {
            continue;
        }
        labels.push(bare);
        points.push([med(&mut x), med(&mut y), med(&mut z)]);
    }
    if points.len() < 4 {
        return Err(Error::Config(format!(
            "a static trial needs at least 4 labelled markers with data to fit a marker set, this one has {}",
            points.len()
        )));
    }
    // The vertical: the axis along which the markers range most, leaving out the arms
    // (a T-pose is as wide as it is tall) when enough others remain.
    let body: Vec<V3> = points
        .iter()
        .zip(&labels)
        .filter(|(_, l)| !is_arm_region(region_of_name(l)))
        .map(|(p, _)| *p)
        .collect();
    let upright = if body.len() >= 4 { &body } else { &points };
    let range = |a: usize| {
        let (lo, hi) = upright
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p[a]), h.max(p[a]))
            });
        hi - lo
    };
    let up_axis = (0..3)
        .max_by(|&a, &b| range(a).total_cmp(&range(b)))
        .unwrap_or(2);
    let mut up = [0.0; 3];
    up[up_axis] = 1.0;
    // The subject's left, from the markers named on each side.
    let sides: Vec<i8> = labels.iter().map(|l| side_of(l)).collect();
    let hints: Vec<Hint> = labels
        .iter()
        .zip(&sides)
        .map(|(l, &side)| Hint {
            side,
            region: region_of_name(l),
        })
        .collect();
    let mean_of = |s: i8| {
        let sel: Vec<V3> = points
            .iter()
            .zip(&sides)
            .filter(|(_, &k)| k == s)
            .map(|(p, _)| *p)
            .collect();
        (!sel.is_empty()).then(|| {
            math::scale(
                sel.iter().fold([0.0; 3], |a, &p| math::add(a, p)),
                1.0 / sel.len() as f64,
            )
        })
    };
    let (Some(left_mean), Some(right_mean)) = (mean_of(-1), mean_of(1)) else {
        return Err(Error::Config(
            "the static trial's labels name no markers on both sides (L.../R..., Left.../Right...): its left cannot be told from its right".into(),
        ));
    };
    let lr = math::sub(right_mean, left_mean);
    let right = math::normalize(math::sub(lr, math::scale(up, math::dot(lr, up))));
    let forward = math::cross(up, right);
    // Lab point -> model frame (x forward, y up, z right), before scale and translation.
    let to_model = |p: V3| [math::dot(p, forward), math::dot(p, up), math::dot(p, right)];
    let local: Vec<V3> = points.iter().map(|&p| to_model(p)).collect();
    let mut frames = frames_of(&Pose::default());
    let mut caps = capsules(&frames);
    // The feet stand on the floor: the lowest marker is 3 cm above the sole, whatever the
    // size. The fit: scale s and horizontal translation, model point = (lab - t) / s.
    let sole =
        frames[seg::CALCN_R].apply([0.0, -0.03, 0.0])[1].min(frames[seg::TOES_R].pos[1] - 0.02);
    let n = local.len() as f64;
    let lowest = local.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    let placed = |s: f64, t: V3| [t[0], lowest - 0.03 - s * sole, t[2]];
    let cost = |caps: &[Capsule], s: f64, t: V3| -> f64 {
        let t = placed(s, t);
        local
            .iter()
            .zip(&hints)
            .map(|(&p, &h)| {
                let m = math::scale(math::sub(p, t), 1.0 / s);
                let d = nearest(caps, m, h, s).1;
                d.clamp(-0.15, 0.15).powi(2)
            })
            .sum()
    };
    let mut s = 1.0;
    let mut t = [
        local.iter().map(|p| p[0]).sum::<f64>() / n,
        0.0,
        local.iter().map(|p| p[2]).sum::<f64>() / n,
    ];
    // The horizontal position at a size: coordinate descent on the cost.
    let settle = |caps: &[Capsule], s: f64, t: V3| -> V3 {
        let steps = [0.04, 0.02, 0.01, 0.005, 0.002];
        descend(t, &[0, 2], &steps, |_| {}, |t2| cost(caps, s, t2))
    };
    // The size: markers on clusters and wands stand far from the bones, so the surface
    // distance does not tell the size well; the pelvis does. The generic pelvis markers
    // (ASIS, PSIS, iliac crests) are at the pelvis origin's height, so the markers found
    // on the pelvis at the generic size give the subject's floor-to-pelvis height.
    t = settle(&caps, s, t);
    let pelvic: Vec<f64> = local
        .iter()
        .zip(&hints)
        .filter(|(&p, &h)| {
            let m = math::sub(p, placed(s, t));
            caps[nearest(&caps, m, h, s).0].segment == seg::PELVIS
        })
        .map(|(p, _)| p[1])
        .collect();
    if !pelvic.is_empty() {
        let height = pelvic.iter().sum::<f64>() / pelvic.len() as f64 - (lowest - 0.03);
        s = (height / -sole).clamp(0.7, 1.3);
        t = settle(&caps, s, t);
    }
    // The arms as the static holds them, then the position again with them.
    let at_size: Vec<V3> = local
        .iter()
        .map(|&p| math::scale(math::sub(p, placed(s, t)), 1.0 / s))
        .collect();
    let arms = fit_arms(&at_size, &hints, s);
    if arms != Pose::default() {
        frames = frames_of(&arms);
        caps = capsules(&frames);
        t = settle(&caps, s, t);
    }
    // Each marker's segment and offset (generic size).
    let t = placed(s, t);
    let mut markers = Vec::with_capacity(labels.len());
    let mut distances = Vec::with_capacity(labels.len());
    for ((label, &p), &h) in labels.iter().zip(&local).zip(&hints) {
        let m = math::scale(math::sub(p, t), 1.0 / s);
        let (ci, d) = nearest(&caps, m, h, s);
        // A label with a built-in landmark goes on its landmark's segment: the nearest
        // capsule to a malleolus or an epicondyle may be the wrong side of the joint.
        let segment = crate::landmarks::landmark(label).map_or(caps[ci].segment, |l| l.segment);
        let fr = &frames[segment];
        let rel = math::sub(m, fr.pos);
        // The rotation's transpose takes the model frame into the segment's.
        let off = [
            fr.rot[0][0] * rel[0] + fr.rot[1][0] * rel[1] + fr.rot[2][0] * rel[2],
            fr.rot[0][1] * rel[0] + fr.rot[1][1] * rel[1] + fr.rot[2][1] * rel[2],
            fr.rot[0][2] * rel[0] + fr.rot[1][2] * rel[1] + fr.rot[2][2] * rel[2],
        ];
        let round = |v: f64| (v * 1e5).round() / 1e5;
        markers.push(MarkerDef {
            label: label.clone(),
            description: String::new(),
            segment: Some(SEGMENTS[segment].to_string()),
            offset: Some([round(off[0]), round(off[1]), round(off[2])]),
            aliases: Vec::new(),
        });
        distances.push(d);
    }
    let rms = (distances.iter().map(|d| d * d).sum::<f64>() / distances.len() as f64).sqrt();
    Ok(FittedSet {
        set: MarkerSet::new(name, markers),
        scale: s,
        rms_m: rms,
        distances_m: distances,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{SynthConfig, Task, TaskWeight};

    /// Clean static trials of `frames` frames of the built-in Plug-in Gait set.
    fn clean_pig_statics(frames: usize) -> SynthConfig {
        SynthConfig {
            markerset: MarkerSet::load("plug-in-gait").unwrap(),
            tasks: vec![TaskWeight {
                task: Task::Static,
                weight: 1.0,
            }],
            frames,
            frames_max: None,
            ..SynthConfig::default()
        }
        .clean()
    }

    /// A clean synthetic static trial of the built-in Plug-in Gait set (markers placed on
    /// their landmarks): the fit finds the subject's size and puts every marker on the
    /// segment of its landmark; a set fitted from it gives the same fit again.
    #[test]
    fn a_static_trial_gives_each_marker_its_segment() {
        let cfg = clean_pig_statics(100);
        let s = crate::generate(&cfg, 11).unwrap();
        let fitted = fit_static(&s.trial, "pig-static").unwrap();
        let truth_scale = s.truth.subject.height / crate::body::GENERIC_HEIGHT;
        assert!(
            (fitted.scale - truth_scale).abs() < 0.08,
            "scale {} against {truth_scale}",
            fitted.scale
        );
        let seg_of = |l: &str| {
            fitted
                .set
                .markers
                .iter()
                .find(|m| m.label == l)
                .and_then(|m| m.segment.clone())
                .unwrap_or_default()
        };
        let expect: [(&str, &[&str]); 12] = [
            ("LASI", &["pelvis"]),
            ("RPSI", &["pelvis"]),
            ("LTHI", &["femur_l"]),
            ("RKNE", &["femur_r", "tibia_r"]),
            ("LTIB", &["tibia_l"]),
            ("RANK", &["tibia_r", "calcn_r"]),
            ("LHEE", &["calcn_l"]),
            ("RTOE", &["calcn_r", "toes_r"]),
            ("LFHD", &["head"]),
            ("C7", &["torso"]),
            ("STRN", &["torso"]),
            ("RELB", &["humerus_r", "ulna_r"]),
        ];
        for (label, segs) in expect {
            assert!(
                segs.contains(&seg_of(label).as_str()),
                "{label} on {}",
                seg_of(label)
            );
        }
        // Thigh and shank wands stand off the skin.
        assert!(fitted.rms_m < 0.06, "rms {}", fitted.rms_m);
        // The fitted set makes trials, and its own static fits the same way.
        let cfg2 = SynthConfig {
            markerset: fitted.set.clone(),
            ..cfg
        };
        let again = fit_static(&crate::generate(&cfg2, 12).unwrap().trial, "again").unwrap();
        let same = fitted
            .set
            .markers
            .iter()
            .zip(&again.set.markers)
            .filter(|(a, b)| a.segment == b.segment)
            .count();
        assert!(
            same * 10 >= fitted.set.len() * 9,
            "{same} of {}",
            fitted.set.len()
        );
    }

    /// Statics hold the arms anywhere from alongside the body to a T-pose (the generator
    /// draws 2-82 degrees of abduction in half of them): the elbow, wrist and finger
    /// markers get the same offsets in their segments whatever the arms' pose.
    #[test]
    fn arm_offsets_do_not_depend_on_how_far_the_static_holds_the_arms_out() {
        let cfg = clean_pig_statics(50);
        let labels = ["RELB", "RWRA", "RWRB", "RFIN", "LELB", "LWRA", "LFIN"];
        let mut offsets: Vec<Vec<V3>> = vec![Vec::new(); labels.len()];
        let mut abductions = Vec::new();
        for seed in 20..36 {
            let trial = crate::generate(&cfg, seed).unwrap().trial;
            // How far out the right arm is: the angle at the shoulder between the wrist
            // and the hip (whichever axis the trial has up).
            let at = |l: &str| {
                let p = trial.labels.iter().position(|x| x == l).unwrap();
                let v = trial.point(0, p).unwrap();
                [v[0] as f64, v[1] as f64, v[2] as f64]
            };
            let (sh, wr, hip) = (at("RSHO"), at("RWRA"), at("RASI"));
            let (a, b) = (math::sub(wr, sh), math::sub(hip, sh));
            let cos = math::dot(a, b) / (math::norm(a) * math::norm(b));
            abductions.push(cos.acos().to_degrees());
            let fitted = fit_static(&trial, "s").unwrap();
            for (k, l) in labels.iter().enumerate() {
                let m = fitted.set.markers.iter().find(|m| m.label == *l).unwrap();
                offsets[k].push(m.offset.unwrap());
            }
        }
        assert!(
            abductions.iter().any(|&a| a > 50.0) && abductions.iter().any(|&a| a < 20.0),
            "{abductions:?}"
        );
        // Hanging-arm offsets used on arms held out were up to 0.65 m wrong (0.18 m on
        // average); with the arms posed, at most 0.12 (0.036): the rest is the subjects'
        // own proportions and forearm rotation, which the fit does not pose.
        let (mut worst, mut sum, mut n) = (0f64, 0f64, 0usize);
        for (k, l) in labels.iter().enumerate() {
            let o = &offsets[k];
            let med = |a: usize| {
                let mut v: Vec<f64> = o.iter().map(|p| p[a]).collect();
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            let m = [med(0), med(1), med(2)];
            for (p, a) in o.iter().zip(&abductions) {
                let d = math::norm(math::sub(*p, m));
                assert!(
                    d < 0.15,
                    "{l}: {d:.3} m from the median offset, arm out {a:.0} degrees"
                );
                worst = worst.max(d);
                sum += d;
                n += 1;
            }
        }
        assert!(
            sum / (n as f64) < 0.05,
            "mean {:.3} m (worst {worst:.3})",
            sum / n as f64
        );
    }

    #[test]
    fn sides_are_read_from_the_ways_labs_name_them() {
        for l in [
            "LASI",
            "L_ASIS",
            "l asis",
            "l.knee",
            "LeftKnee",
            "Anna:LKNE",
        ] {
            assert_eq!(side_of(l), -1, "{l}");
        }
        for l in ["RASI", "R_THIGH_1", "r bar 1", "RightHeel"] {
            assert_eq!(side_of(l), 1, "{l}");
        }
        for l in ["C7", "SACRUM", "LEFT", "lumbar", "Rib"] {
            assert_eq!(side_of(l), if l == "LEFT" { -1 } else { 0 }, "{l}");
        }
    }

    #[test]
    fn a_trial_without_sides_or_markers_is_refused() {
        let mut t = Trial::new(10, 5, 100.0);
        for p in 0..5 {
            t.labels[p] = format!("M{p}X");
            for f in 0..10 {
                t.set_point(f, p, Some([p as f32 * 100.0, 0.0, p as f32 * 300.0]));
            }
        }
        let e = fit_static(&t, "x").unwrap_err().to_string();
        assert!(e.contains("both sides"), "{e}");
        let e = fit_static(&Trial::new(10, 2, 100.0), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 4"), "{e}");
    }
}
