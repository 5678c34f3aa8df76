//! Markers worn on the body that the marker set does not name, fixed to a segment of the
//! body model: what labs add to a protocol (medial knee, ankle and elbow markers; cluster
//! and plate markers beside a set's marker; wands standing off the skin; forefoot and
//! clavicle markers between two of the set's). Unlike the recipes of [`crate::config::ExtraneousConfig::body_markers_prob`]
//! (points on the line between two named markers), these know no marker set: each is
//! placed from one of the set's markers as it sits on its segment, so any set gets them.
//!
//! A worn marker moves with its segment and with the skin motion of the marker it was
//! placed from, is hidden, broken and ghosted like the set's markers, and is an
//! extraneous point of the trial (its label is not the set's).

use rand::Rng;

use crate::body::seg;
use crate::markers::{tangent, Placed};
use crate::math::{self, V3};

/// Least distance from a worn marker to every marker on its segment, metres (a marker
/// closer than this would be a duplicate rather than a second marker).
pub const WORN_CLEARANCE_M: f64 = 0.025;

/// Placements tried per worn marker before it is left out.
const TRIES: usize = 8;

/// How a worn marker is placed from the set's marker it starts at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Recipe {
    /// Across the limb from a lateral marker (its offset mirrored in the segment's
    /// sagittal plane): a medial epicondyle or malleolus.
    Medial,
    /// On the skin 3-10 cm from the marker: a cluster or plate marker, a forefoot one.
    Beside,
    /// Off the skin, 4-10 cm out from the marker's place: a wand or a knee alignment
    /// device.
    Wand,
    /// Between the marker and another of its segment 5-35 cm away, 25-75 % along the
    /// line, up to 15 mm beside it and 10 mm off the skin: a clavicle marker between
    /// the sternum and the shoulder, a fifth metatarsal between heel and toe, the
    /// middle marker of a plate (as `eval --extras` places its markers on rigid triads).
    Between,
}

/// Shortest and longest line from a set's marker to the other marker of its segment
/// that a [`Recipe::Between`] marker is placed on, metres.
const BETWEEN_SPAN_M: (f64, f64) = (0.05, 0.35);

/// Whether segment `s` is a limb's long bone, where a lateral marker has a medial
/// counterpart across the limb.
fn is_limb(s: usize) -> bool {
    matches!(
        s,
        seg::FEMUR_R
            | seg::TIBIA_R
            | seg::FEMUR_L
            | seg::TIBIA_L
            | seg::HUMERUS_R
            | seg::ULNA_R
            | seg::RADIUS_R
            | seg::HUMERUS_L
            | seg::ULNA_L
            | seg::RADIUS_L
    )
}

/// The outward direction at offset `local` of a segment: away from the segment's long
/// axis (its y axis), or along x when the offset lies on the axis.
fn outward(local: V3) -> V3 {
    let r = [local[0], 0.0, local[2]];
    if math::dot(r, r) > 1e-8 {
        math::normalize(r)
    } else {
        [1.0, 0.0, 0.0]
    }
}

/// `n` markers worn outside the set, each placed from a random marker of `placed` (the
/// set as placed on the subject) by a random recipe, labelled `WORN_1`, `WORN_2`, ...
/// A worn marker keeps [`WORN_CLEARANCE_M`] from every marker of its segment (the set's
/// and the worn ones before it); one that cannot is left out, so fewer than `n` may
/// come back. The skin motion is that of the marker it was placed from, scaled by
/// 0.5-1.5 (a wand amplifies it, a medial marker has its own tissue).
pub fn worn_markers<R: Rng>(placed: &[Placed], n: usize, rng: &mut R) -> Vec<Placed> {
    let mut out: Vec<Placed> = Vec::with_capacity(n);
    if placed.is_empty() {
        return out;
    }
    for k in 0..n {
        for _ in 0..TRIES {
            let from = &placed[rng.random_range(0..placed.len())];
            let recipe = match rng.random_range(0..4) {
                0 if is_limb(from.segment) && from.local[2].abs() > 0.02 => Recipe::Medial,
                0 | 1 => Recipe::Beside,
                2 => Recipe::Wand,
                _ => Recipe::Between,
            };
            let n_out = outward(from.local);
            let local = match recipe {
                Recipe::Medial => {
                    let l = from.local;
                    let e = tangent(n_out, rng);
                    math::add(
                        [l[0], l[1], -l[2]],
                        math::scale(e, rng.random_range(0.0..0.01)),
                    )
                }
                Recipe::Beside => {
                    let e = tangent(n_out, rng);
                    let d = rng.random_range(0.03..=0.10);
                    math::add(
                        math::add(from.local, math::scale(e, d)),
                        math::scale(n_out, rng.random_range(0.0..=0.015)),
                    )
                }
                Recipe::Wand => {
                    let e = tangent(n_out, rng);
                    math::add(
                        math::add(
                            from.local,
                            math::scale(n_out, rng.random_range(0.04..=0.10)),
                        ),
                        math::scale(e, rng.random_range(0.0..=0.03)),
                    )
                }
                Recipe::Between => {
                    let partners = || {
                        placed
                            .iter()
                            .filter(|m| m.segment == from.segment)
                            .map(|m| m.local)
                            .filter(|l| {
                                let d = math::norm(math::sub(*l, from.local));
                                (BETWEEN_SPAN_M.0..=BETWEEN_SPAN_M.1).contains(&d)
                            })
                    };
                    let count = partners().count();
                    if count == 0 {
                        continue;
                    }
                    let Some(to) = partners().nth(rng.random_range(0..count)) else {
                        continue;
                    };
                    let along = math::sub(to, from.local);
                    let on_line = math::add(
                        from.local,
                        math::scale(along, rng.random_range(0.25..=0.75)),
                    );
                    let across = tangent(math::normalize(along), rng);
                    math::add(
                        math::add(on_line, math::scale(across, rng.random_range(0.0..=0.015))),
                        math::scale(outward(on_line), rng.random_range(0.0..=0.01)),
                    )
                }
            };
            let clear = placed
                .iter()
                .chain(out.iter())
                .filter(|m| m.segment == from.segment)
                .all(|m| math::norm(math::sub(m.local, local)) >= WORN_CLEARANCE_M);
            if !clear {
                continue;
            }
            let gain = rng.random_range(0.5..=1.5);
            out.push(Placed {
                label: format!("WORN_{}", k + 1),
                description: format!("worn outside the set ({:?} of {})", recipe, from.label)
                    .to_lowercase(),
                segment: from.segment,
                local,
                region: from.region,
                medial: recipe == Recipe::Medial,
                side: from.side,
                sta_coord: from.sta_coord,
                sta_lin: math::scale(from.sta_lin, gain),
                sta_quad: math::scale(from.sta_quad, gain),
                breath: from.breath,
            });
            break;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SubjectConfig;
    use crate::subject::Subject;
    use mocap_io::markerset::MarkerSet;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn pig() -> Vec<Placed> {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let subject = Subject::random(&SubjectConfig::default(), &mut rng);
        let set = MarkerSet::builtin("plug-in-gait").unwrap();
        crate::markers::place(&set, &subject, 14.0, &mut rng).unwrap()
    }

    /// Worn markers sit on the segment of a set's marker, clear of every marker there,
    /// within 12 cm of the marker they came from (or across the limb from it), or within
    /// 2 cm of the line between two of its markers, with labels the set does not have.
    #[test]
    fn worn_markers_keep_clear_of_the_segments_markers() {
        let placed = pig();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let worn = worn_markers(&placed, 40, &mut rng);
        assert!(worn.len() >= 30, "{} of 40 placed", worn.len());
        let mut medial = 0;
        let mut between = 0;
        for (i, w) in worn.iter().enumerate() {
            assert!(!placed.iter().any(|p| p.label == w.label));
            for m in placed.iter().chain(&worn[..i]) {
                if m.segment == w.segment {
                    let d = math::norm(math::sub(m.local, w.local));
                    assert!(
                        d >= WORN_CLEARANCE_M,
                        "{} {} mm from {}",
                        w.label,
                        d * 1e3,
                        m.label
                    );
                }
            }
            let near = placed
                .iter()
                .filter(|p| p.segment == w.segment)
                .map(|p| {
                    let mirrored = [p.local[0], p.local[1], -p.local[2]];
                    math::norm(math::sub(p.local, w.local))
                        .min(math::norm(math::sub(mirrored, w.local)))
                })
                .fold(f64::INFINITY, f64::min);
            if w.description.contains("between") {
                between += 1;
                let on_segment: Vec<V3> = placed
                    .iter()
                    .filter(|p| p.segment == w.segment)
                    .map(|p| p.local)
                    .collect();
                let off_line = on_segment
                    .iter()
                    .flat_map(|a| on_segment.iter().map(move |b| (*a, *b)))
                    .filter(|(a, b)| a != b)
                    .map(|(a, b)| {
                        let ab = math::sub(b, a);
                        let t = math::dot(math::sub(w.local, a), ab) / math::dot(ab, ab);
                        let foot = math::add(a, math::scale(ab, t));
                        if (0.2..=0.8).contains(&t) {
                            math::norm(math::sub(w.local, foot))
                        } else {
                            f64::INFINITY
                        }
                    })
                    .fold(f64::INFINITY, f64::min);
                assert!(off_line <= 0.02, "{}: {} mm off", w.label, off_line * 1e3);
                continue;
            }
            assert!(
                near <= 0.125,
                "{}: {} mm from its marker",
                w.label,
                near * 1e3
            );
            medial += w.medial as usize;
        }
        assert!(medial > 0, "some are medial markers");
        assert!(between > 0, "some lie between two markers");
        // The same seed places the same markers.
        let again = worn_markers(&placed, 40, &mut ChaCha8Rng::seed_from_u64(11));
        assert_eq!(again.len(), worn.len());
        assert!(again.iter().zip(&worn).all(|(a, b)| a.local == b.local));
    }
}
