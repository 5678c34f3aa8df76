//! Placing a marker set on a subject: built-in landmarks or `MarkerDef` segment + offset,
//! soft tissue, placement error and skin-motion parameters, and the cluster plates among
//! the markers given by offset ([`plates`]: one placement error, mostly one skin motion).

use rand::Rng;
use rand_distr::{Distribution, Normal, UnitSphere};

use crate::body::{self, q, seg};
use crate::landmarks::{self, Region};
use crate::math::{self, V3};
use crate::subject::Subject;
use crate::{Error, Result};
use mocap_io::markerset::MarkerSet;

/// One marker placed on the subject.
#[derive(Debug, Clone)]
pub struct Placed {
    /// Label.
    pub label: String,
    /// Description.
    pub description: String,
    /// Segment index.
    pub segment: usize,
    /// Marker centre in the segment frame, metres (subject-scaled, with tissue and error).
    pub local: V3,
    /// Body region.
    pub region: Region,
    /// Medial marker.
    pub medial: bool,
    /// Side: -1 left, 0 midline, +1 right.
    pub side: i8,
    /// Coordinate driving the skin-motion artefact.
    pub sta_coord: usize,
    /// Linear skin-motion coefficients (metres per radian) in the segment frame.
    pub sta_lin: V3,
    /// Quadratic skin-motion coefficients (metres per radian squared).
    pub sta_quad: V3,
    /// Breathing displacement (metres at full breath) in the segment frame.
    pub breath: V3,
}

/// A random unit direction tangent to the skin of unit normal `n` (one draw).
pub(crate) fn tangent<R: Rng>(n: V3, rng: &mut R) -> V3 {
    let e: [f64; 3] = UnitSphere.sample(rng);
    math::normalize(math::sub(e, math::scale(n, math::dot(e, n))))
}

/// The segment and offset a marker's definition places it at, when it gives both and
/// they are meant: a marker fixed to `ground`, or at the very origin of its segment (a
/// placeholder of some published sets, which puts every such marker of a segment at one
/// point), falls back to the built-in landmark of its name when there is one.
fn defined_place(m: &mocap_io::markerset::MarkerDef) -> Option<(&str, [f64; 3])> {
    let (s, o) = match (&m.segment, m.offset) {
        (Some(s), Some(o)) => (s.as_str(), o),
        _ => return None,
    };
    let placeholder =
        s.trim_start_matches('/').eq_ignore_ascii_case("ground") || o.iter().all(|v| *v == 0.0);
    (!(placeholder && landmarks::landmark(&m.label).is_some())).then_some((s, o))
}

/// The body segment (an index into [`crate::body::SEGMENTS`]) each marker of `set` is
/// placed on, as [`place`] places it: its definition's segment when the definition has
/// one with an offset (and not the ground), else the built-in landmark of its label;
/// `None` when neither is known.
pub fn segments(set: &MarkerSet) -> Vec<Option<usize>> {
    set.markers
        .iter()
        .map(|m| {
            let from_def = defined_place(m).and_then(|(s, _)| body::segment_index(s));
            from_def.or_else(|| landmarks::landmark(&m.label).map(|l| l.segment))
        })
        .collect()
}

/// Places every marker of `set` on `subject`. Markers are found by their built-in
/// landmark (by label) first, else by `MarkerDef::segment` + `offset` (an OpenSim marker
/// location, scaled with the segment). A marker with neither is an error naming it.
pub fn place<R: Rng>(
    set: &MarkerSet,
    subject: &Subject,
    diameter_mm: f64,
    rng: &mut R,
) -> Result<Vec<Placed>> {
    let mut out = Vec::with_capacity(set.len());
    // Per marker: given by segment + offset (not a built-in landmark), and the placement
    // error added to it (for the plates below).
    let mut by_offset = Vec::with_capacity(set.len());
    let mut errors = Vec::with_capacity(set.len());
    let err_sd = subject.placement_sd_mm / 1000.0;
    let radius_extra = (diameter_mm - 14.0) / 2000.0;
    for m in &set.markers {
        let from_def = defined_place(m);
        let mut wand = 0.0;
        let mut slide = 0.0;
        let mut spread = 0.0;
        let (segment, pos, normal, tissue, region, medial) =
            if let Some(lm) = landmarks::landmark(&m.label).filter(|_| from_def.is_none()) {
                wand = lm.wand;
                slide = lm.slide;
                spread = lm.spread;
                (
                    lm.segment, lm.pos, lm.normal, lm.tissue, lm.region, lm.medial,
                )
            } else if let Some((s, o)) = from_def {
                let si = body::segment_index(s).ok_or_else(|| Error::Unplaceable {
                    label: m.label.clone(),
                    reason: if s.trim_start_matches('/').eq_ignore_ascii_case("ground") {
                        "fixed to the ground, not to a body segment (give it one)".to_string()
                    } else {
                        format!("unknown segment {s:?}")
                    },
                })?;
                if !o.iter().all(|v| v.is_finite() && v.abs() < 2.0) {
                    return Err(Error::Unplaceable {
                        label: m.label.clone(),
                        reason: format!("offset {o:?} not finite or beyond 2 m"),
                    });
                }
                let (region, normal) = region_of(si, o);
                (si, o, normal, 0.005, region, false)
            } else {
                return Err(Error::Unplaceable {
                    label: m.label.clone(),
                    reason: "no built-in landmark of this name and no segment + offset".into(),
                });
            };
        let sc = subject.scales[segment];
        let n = math::normalize(normal);
        let mut local = [pos[0] * sc[0], pos[1] * sc[1], pos[2] * sc[2]];
        local = math::add(
            local,
            math::scale(n, tissue * (subject.tissue - 1.0) + radius_extra),
        );
        if wand > 0.0 {
            // Half the markers sit on the skin, the others on wands or bars of any length.
            let u: f64 = rng.random_range(0.0..=1.0);
            let on_wand = rng.random_bool(0.5);
            local = math::add(local, math::scale(n, if on_wand { wand * u } else { 0.0 }));
        }
        if slide > 0.0 {
            local[1] += rng.random_range(-slide..=slide) * sc[1];
        }
        if spread > 0.0 {
            // Placed by eye: uniform over a disc of radius `spread` on the skin.
            let e = tangent(n, rng);
            let r = spread * rng.random_range(0.0..=1.0f64).sqrt();
            local = math::add(local, math::scale(e, r));
        }
        // Placement error: mostly tangential to the skin (palpation), clamped to 20 mm.
        let e = tangent(n, rng);
        let mag = Normal::new(0.0, err_sd)
            .map(|d| d.sample(rng))
            .unwrap_or(0.0)
            .abs()
            .min(0.02);
        local = math::add(local, math::scale(e, mag));
        by_offset.push(from_def.is_some() && landmarks::landmark(&m.label).is_none());
        errors.push(math::scale(e, mag));
        let side = body::side_of(segment);
        let (sta_coord, amp) = sta_source(segment, region, &m.label);
        let amp = amp * subject.skin_motion * (0.5 + subject.tissue * 0.5);
        let mut lin = [0.0; 3];
        let mut quad = [0.0; 3];
        for c in 0..3 {
            lin[c] = amp * rng.random_range(-1.0..=1.0);
            quad[c] = 0.5 * amp * rng.random_range(-1.0..=1.0);
        }
        let breath = if segment == seg::TORSO {
            math::scale(n, 0.004 * subject.tissue * rng.random_range(0.5..=1.5))
        } else {
            [0.0; 3]
        };
        out.push(Placed {
            label: m.label.clone(),
            description: m.description.clone(),
            segment,
            local,
            region,
            medial,
            side,
            sta_coord,
            sta_lin: lin,
            sta_quad: quad,
            breath,
        });
    }
    for plate in plates(&out, &by_offset) {
        // One plate: its markers share the first one's placement error (the plate's
        // shape is kept) and the skin motion is mostly the plate's, a share
        // [`PLATE_OWN_MOTION`] each marker's own (a plate flexes: the distances between
        // a real thigh or shank plate's markers vary by 1-4 mm over a walk).
        let first = plate[0];
        let (err, lin, quad) = (errors[first], out[first].sta_lin, out[first].sta_quad);
        let mix = |shared: V3, own: V3| {
            math::add(
                math::scale(shared, 1.0 - PLATE_OWN_MOTION),
                math::scale(own, PLATE_OWN_MOTION),
            )
        };
        for &i in &plate[1..] {
            out[i].local = math::add(math::sub(out[i].local, errors[i]), err);
            out[i].sta_coord = out[first].sta_coord;
            out[i].sta_lin = mix(lin, out[i].sta_lin);
            out[i].sta_quad = mix(quad, out[i].sta_quad);
        }
    }
    Ok(out)
}

/// Markers of one segment given by offset whose centres lie within this distance of
/// another of the group, metres: a cluster plate's markers (8-12 cm apart on thigh and
/// shank plates, 5 cm on a head band).
pub const PLATE_LINK_M: f64 = 0.15;

/// The share of a plate marker's skin motion that is its own rather than the plate's.
pub const PLATE_OWN_MOTION: f64 = 0.5;

/// Fewest markers of a plate.
pub const PLATE_MIN_MARKERS: usize = 3;

/// The plates of `placed` (indices, ascending): groups of at least [`PLATE_MIN_MARKERS`]
/// markers given by offset (`by_offset`) on one segment, each within [`PLATE_LINK_M`] of
/// another of its group. Built-in landmarks are never on a plate: they sit on the skin
/// over bone, each with its own skin motion.
pub fn plates(placed: &[Placed], by_offset: &[bool]) -> Vec<Vec<usize>> {
    let n = placed.len().min(by_offset.len());
    let mut group: Vec<Option<usize>> = vec![None; n];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in (0..n).filter(|&i| by_offset[i]) {
        if group[i].is_some() {
            continue;
        }
        // Single linkage from i.
        let g = groups.len();
        let mut members = vec![i];
        group[i] = Some(g);
        let mut k = 0;
        while k < members.len() {
            let a = members[k];
            for j in 0..n {
                if by_offset[j]
                    && group[j].is_none()
                    && placed[j].segment == placed[a].segment
                    && math::norm(math::sub(placed[j].local, placed[a].local)) <= PLATE_LINK_M
                {
                    group[j] = Some(g);
                    members.push(j);
                }
            }
            k += 1;
        }
        members.sort_unstable();
        groups.push(members);
    }
    groups.retain(|g| g.len() >= PLATE_MIN_MARKERS);
    groups
}

/// Region and outward direction of a marker given only by segment and offset.
fn region_of(s: usize, o: V3) -> (Region, V3) {
    let region = match s {
        seg::PELVIS => Region::Pelvis,
        seg::FEMUR_R | seg::FEMUR_L => Region::Thigh,
        seg::TIBIA_R | seg::TIBIA_L => Region::Shank,
        seg::TALUS_R | seg::TALUS_L | seg::CALCN_R | seg::CALCN_L | seg::TOES_R | seg::TOES_L => {
            Region::Foot
        }
        seg::TORSO => Region::Trunk,
        seg::HEAD => Region::Head,
        _ => Region::Arm,
    };
    // Outward = away from the segment's long axis.
    let n = [o[0], 0.0, o[2]];
    (
        region,
        if math::norm(n) > 1e-6 {
            n
        } else {
            [0.0, 1.0, 0.0]
        },
    )
}

/// The coordinate whose angle drives a marker's skin motion, and the amplitude (metres
/// per radian) after Cappozzo et al. (1996) and Leardini et al. (2005): thigh markers up
/// to 2-3 cm over the knee's range, shank about 1 cm, foot and head a few mm.
fn sta_source(s: usize, region: Region, label: &str) -> (usize, f64) {
    let right = body::side_of(s) >= 0;
    let leg = |r: usize| if right { r } else { r + q::LEG_L };
    let arm = |r: usize| if right { r } else { r + q::ARM_L };
    match region {
        Region::Thigh => (leg(q::KNEE_R), 0.012),
        Region::Shank => (leg(q::KNEE_R), 0.006),
        Region::Foot => (leg(q::ANKLE_R), 0.003),
        Region::Pelvis => (leg(q::HIP_FLEX_R), 0.005),
        Region::Head => (q::NECK_FLEX, 0.001),
        Region::Trunk => {
            let l = label.to_ascii_uppercase();
            if l.starts_with('L') && (l.contains("SHO") || l == "LA") {
                (q::ARM_FLEX_L, 0.008)
            } else if l.contains("SHO") || l == "RA" || l == "RBAK" {
                (q::ARM_FLEX_R, 0.008)
            } else {
                (q::LUMBAR_EXT, 0.004)
            }
        }
        Region::Arm => (arm(q::ELBOW_R), 0.005),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn marker(segment: usize, local: V3) -> Placed {
        Placed {
            label: String::new(),
            description: String::new(),
            segment,
            local,
            region: Region::Thigh,
            medial: false,
            side: 1,
            sta_coord: q::KNEE_R,
            sta_lin: [0.0; 3],
            sta_quad: [0.0; 3],
            breath: [0.0; 3],
        }
    }

    /// Four markers 10-12 cm apart on a thigh make a plate (linked in a chain, not all
    /// within reach of one another); two on the shank are too few; a landmark beside the
    /// plate and a marker of another segment at the same place stay out of it.
    #[test]
    fn plates_are_near_markers_given_by_offset_on_one_segment() {
        let placed = vec![
            marker(seg::FEMUR_R, [0.08, -0.28, 0.07]),
            marker(seg::FEMUR_R, [-0.02, -0.28, 0.08]),
            marker(seg::FEMUR_R, [-0.02, -0.17, 0.09]),
            marker(seg::FEMUR_R, [0.08, -0.17, 0.09]),
            marker(seg::TIBIA_R, [0.0, -0.2, 0.09]),
            marker(seg::TIBIA_R, [0.0, -0.12, 0.09]),
            marker(seg::FEMUR_R, [0.03, -0.22, 0.1]),
            marker(seg::FEMUR_L, [0.08, -0.28, 0.07]),
        ];
        let by_offset = [true, true, true, true, true, true, false, true];
        assert_eq!(plates(&placed, &by_offset), vec![vec![0, 1, 2, 3]]);
    }
}
