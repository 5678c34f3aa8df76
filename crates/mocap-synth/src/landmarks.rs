//! Built-in landmark definitions: where the markers of the built-in sets (`ior-full`,
//! `ior-lower`, `plug-in-gait`) sit on the body model.
//!
//! Positions are skin-marker centres (marker radius and an average soft-tissue layer
//! included) in the frames of the generic 1.70 m model of [`crate::body`]. Where the
//! gait2354 scale marker set (OpenSim, CC-BY 3.0, Delp et al.) has the same landmark, its
//! location is used (ASIS, sacrum, knee epicondyles, malleoli, heel, toes, acromion,
//! sternum); the rest are placed after the anatomical descriptions of the thesis's IOR
//! table (chapter 5) and of the Vicon Plug-in Gait guide (head band markers, C7, T10,
//! CLAV, STRN, RBAK, UPA/FRM, wrist bar, FIN, THI/TIB).

use crate::body::{seg, V3Ext};
use crate::math::V3;

/// Where on the body a landmark is, for occlusion and skin-motion modelling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Region {
    /// Foot and ankle (often occluded).
    Foot,
    /// Shank.
    Shank,
    /// Thigh (large skin motion).
    Thigh,
    /// Pelvis.
    Pelvis,
    /// Trunk.
    Trunk,
    /// Head.
    Head,
    /// Arm and hand.
    Arm,
}

/// One landmark of the right side or the midline (left-side twins are mirrored).
#[derive(Debug, Clone, Copy)]
pub struct Landmark {
    /// Right-side (or midline) segment index.
    pub segment: usize,
    /// Nominal marker centre in the segment frame, metres.
    pub pos: V3,
    /// Outward skin normal (not necessarily unit; normalised on use).
    pub normal: V3,
    /// Nominal soft-tissue thickness under the marker, metres (varied per subject).
    pub tissue: f64,
    /// Body region.
    pub region: Region,
    /// A medial marker (between the legs or arms; more occluded).
    pub medial: bool,
    /// Largest extra outward offset, metres (wands, wrist bars; drawn per subject).
    pub wand: f64,
    /// Largest shift along the segment's long axis, metres (markers placed "on the lower
    /// third" rather than on a bony landmark; drawn per subject).
    pub slide: f64,
    /// Largest extra placement offset tangential to the skin, metres, drawn per subject
    /// (markers placed by eye over a wide area: the head band, the scapula).
    pub spread: f64,
}

const fn lm(
    segment: usize,
    pos: V3,
    normal: V3,
    tissue: f64,
    region: Region,
    medial: bool,
) -> Landmark {
    Landmark {
        segment,
        pos,
        normal,
        tissue,
        region,
        medial,
        wand: 0.0,
        slide: 0.0,
        spread: 0.0,
    }
}

/// A landmark on a wand or bar (`wand`) or freely placed along the segment (`slide`).
const fn free(l: Landmark, wand: f64, slide: f64) -> Landmark {
    Landmark { wand, slide, ..l }
}

/// A landmark placed by eye anywhere within `spread` metres of its nominal place.
const fn spread(l: Landmark, spread: f64) -> Landmark {
    Landmark { spread, ..l }
}

use Region::*;

/// Bilateral landmarks by name without the side prefix (IOR and Plug-in Gait names).
const BILATERAL: &[(&str, Landmark)] = &[
    // IOR (thesis table): foot
    (
        "CA",
        lm(
            seg::CALCN_R,
            [-0.005, 0.03, 0.0],
            [-1.0, 0.1, 0.0],
            0.006,
            Foot,
            false,
        ),
    ),
    (
        "IMH",
        lm(
            seg::CALCN_R,
            [0.17, 0.01, -0.04],
            [0.0, 0.3, -1.0],
            0.003,
            Foot,
            true,
        ),
    ),
    (
        "IIT",
        lm(
            seg::TOES_R,
            [0.055, 0.02, -0.01],
            [0.6, 1.0, 0.0],
            0.003,
            Foot,
            false,
        ),
    ),
    (
        "VMH",
        lm(
            seg::CALCN_R,
            [0.15, 0.005, 0.05],
            [0.0, 0.3, 1.0],
            0.003,
            Foot,
            false,
        ),
    ),
    (
        "MM",
        lm(
            seg::TIBIA_R,
            [0.006, -0.3888, -0.038],
            [0.0, 0.0, -1.0],
            0.003,
            Foot,
            true,
        ),
    ),
    (
        "LM",
        lm(
            seg::TIBIA_R,
            [-0.005, -0.41, 0.053],
            [0.0, 0.0, 1.0],
            0.003,
            Foot,
            false,
        ),
    ),
    // shank
    (
        "TT",
        lm(
            seg::TIBIA_R,
            [0.05, -0.075, 0.0],
            [1.0, 0.0, 0.0],
            0.004,
            Shank,
            false,
        ),
    ),
    (
        "HF",
        lm(
            seg::TIBIA_R,
            [-0.005, -0.07, 0.052],
            [0.0, 0.0, 1.0],
            0.005,
            Shank,
            false,
        ),
    ),
    // thigh
    (
        "ME",
        lm(
            seg::FEMUR_R,
            [0.0, -0.404, -0.05],
            [0.0, 0.0, -1.0],
            0.005,
            Thigh,
            true,
        ),
    ),
    (
        "LE",
        lm(
            seg::FEMUR_R,
            [0.0, -0.404, 0.05],
            [0.0, 0.0, 1.0],
            0.005,
            Thigh,
            false,
        ),
    ),
    (
        "GT",
        lm(
            seg::FEMUR_R,
            [-0.005, -0.06, 0.095],
            [0.0, 0.0, 1.0],
            0.015,
            Thigh,
            false,
        ),
    ),
    // pelvis
    (
        "ASIS",
        lm(
            seg::PELVIS,
            [0.02, 0.03, 0.128],
            [0.6, 0.1, 0.8],
            0.012,
            Pelvis,
            false,
        ),
    ),
    (
        "PSIS",
        lm(
            seg::PELVIS,
            [-0.145, 0.045, 0.047],
            [-1.0, 0.2, 0.3],
            0.008,
            Pelvis,
            false,
        ),
    ),
    // upper body
    (
        "A",
        lm(
            seg::TORSO,
            [-0.02, 0.415, 0.15],
            [0.0, 1.0, 0.4],
            0.004,
            Trunk,
            false,
        ),
    ),
    // Plug-in Gait
    (
        "FHD",
        spread(
            lm(
                seg::HEAD,
                [0.1, 0.17, 0.06],
                [0.8, 0.3, 0.5],
                0.004,
                Head,
                false,
            ),
            0.015,
        ),
    ),
    (
        "BHD",
        spread(
            lm(
                seg::HEAD,
                [-0.055, 0.15, 0.072],
                [-0.8, 0.3, 0.5],
                0.004,
                Head,
                false,
            ),
            0.03,
        ),
    ),
    (
        "SHO",
        lm(
            seg::TORSO,
            [-0.02, 0.415, 0.15],
            [0.0, 1.0, 0.4],
            0.004,
            Trunk,
            false,
        ),
    ),
    (
        "UPA",
        free(
            lm(
                seg::HUMERUS_R,
                [0.0, -0.15, 0.045],
                [0.0, 0.0, 1.0],
                0.01,
                Arm,
                false,
            ),
            0.03,
            0.04,
        ),
    ),
    (
        "ELB",
        lm(
            seg::HUMERUS_R,
            [0.005, -0.265, 0.035],
            [0.0, 0.0, 1.0],
            0.004,
            Arm,
            false,
        ),
    ),
    (
        "FRM",
        free(
            lm(
                seg::RADIUS_R,
                [0.0, -0.12, 0.045],
                [0.0, 0.0, 1.0],
                0.008,
                Arm,
                false,
            ),
            0.03,
            0.04,
        ),
    ),
    (
        "FRA",
        free(
            lm(
                seg::RADIUS_R,
                [0.0, -0.12, 0.045],
                [0.0, 0.0, 1.0],
                0.008,
                Arm,
                false,
            ),
            0.03,
            0.04,
        ),
    ),
    (
        "WRA",
        free(
            lm(
                seg::RADIUS_R,
                [0.0, -0.24, 0.045],
                [0.0, 0.0, 1.0],
                0.003,
                Arm,
                false,
            ),
            0.05,
            0.0,
        ),
    ),
    (
        "WRB",
        free(
            lm(
                seg::RADIUS_R,
                [-0.015, -0.24, -0.03],
                [-0.3, 0.0, -1.0],
                0.003,
                Arm,
                true,
            ),
            0.05,
            0.0,
        ),
    ),
    (
        "FIN",
        lm(
            seg::HAND_R,
            [-0.015, -0.085, 0.025],
            [-1.0, 0.0, 0.2],
            0.003,
            Arm,
            false,
        ),
    ),
    // Pelvis: the captured Plug-in Gait trials of the corpus have their PSIS (or SACR)
    // 18-20 cm behind the ASIS for an ASIS width of 23-25 cm (depth / width 0.76-0.83, test
    // `pelvis_depth_matches_real_plug_in_gait`); the IOR ASIS / PSIS above (shallower,
    // 0.67) are those the shipped IOR models were trained on.
    (
        "ASI",
        lm(
            seg::PELVIS,
            [0.02, 0.03, 0.12],
            [0.6, 0.1, 0.8],
            0.012,
            Pelvis,
            false,
        ),
    ),
    (
        "PSI",
        lm(
            seg::PELVIS,
            [-0.168, 0.045, 0.047],
            [-1.0, 0.2, 0.3],
            0.008,
            Pelvis,
            false,
        ),
    ),
    (
        "THI",
        free(
            lm(
                seg::FEMUR_R,
                [0.01, -0.23, 0.085],
                [0.0, 0.0, 1.0],
                0.015,
                Thigh,
                false,
            ),
            0.05,
            0.07,
        ),
    ),
    (
        "KNE",
        lm(
            seg::FEMUR_R,
            [0.0, -0.404, 0.05],
            [0.0, 0.0, 1.0],
            0.005,
            Thigh,
            false,
        ),
    ),
    (
        "TIB",
        free(
            lm(
                seg::TIBIA_R,
                [0.005, -0.225, 0.06],
                [0.2, 0.0, 1.0],
                0.008,
                Shank,
                false,
            ),
            0.05,
            // From mid-shank to the lower third (Plug-in Gait's guide): 9-26 cm above
            // the ankle marker on a gait2354-sized tibia (the real trials: 11-26 cm).
            0.085,
        ),
    ),
    (
        "ANK",
        lm(
            seg::TIBIA_R,
            [-0.005, -0.41, 0.053],
            [0.0, 0.0, 1.0],
            0.003,
            Foot,
            false,
        ),
    ),
    (
        "HEE",
        lm(
            seg::CALCN_R,
            [-0.005, 0.03, 0.0],
            [-1.0, 0.1, 0.0],
            0.006,
            Foot,
            false,
        ),
    ),
    (
        "TOE",
        lm(
            seg::CALCN_R,
            [0.175, 0.02, 0.005],
            [0.0, 1.0, 0.0],
            0.003,
            Foot,
            false,
        ),
    ),
    (
        "MT5",
        lm(
            seg::CALCN_R,
            [0.15, 0.005, 0.05],
            [0.0, 0.3, 1.0],
            0.003,
            Foot,
            false,
        ),
    ),
];

/// Midline landmarks.
const MIDLINE: &[(&str, Landmark)] = &[
    (
        "TV2",
        lm(
            seg::TORSO,
            [-0.09, 0.41, 0.0],
            [-1.0, 0.3, 0.0],
            0.005,
            Trunk,
            false,
        ),
    ),
    (
        "L5",
        lm(
            seg::PELVIS,
            [-0.165, 0.085, 0.0],
            [-1.0, 0.0, 0.0],
            0.01,
            Pelvis,
            false,
        ),
    ),
    (
        "C7",
        lm(
            seg::TORSO,
            [-0.08, 0.45, 0.0],
            [-1.0, 0.4, 0.0],
            0.005,
            Trunk,
            false,
        ),
    ),
    (
        "T10",
        free(
            lm(
                seg::TORSO,
                [-0.115, 0.17, 0.0],
                [-1.0, 0.0, 0.0],
                0.006,
                Trunk,
                false,
            ),
            0.0,
            0.03,
        ),
    ),
    (
        "CLAV",
        lm(
            seg::TORSO,
            [0.05, 0.41, 0.0],
            [1.0, 0.3, 0.0],
            0.004,
            Trunk,
            false,
        ),
    ),
    (
        "STRN",
        free(
            lm(
                seg::TORSO,
                [0.1, 0.22, 0.0],
                [1.0, 0.0, 0.0],
                0.008,
                Trunk,
                false,
            ),
            0.0,
            0.03,
        ),
    ),
    (
        "SACR",
        lm(
            seg::PELVIS,
            [-0.18, 0.04, 0.0],
            [-1.0, 0.0, 0.0],
            0.008,
            Pelvis,
            false,
        ),
    ),
];

/// Plug-in Gait's asymmetric right-back (scapula) marker.
const RBAK: Landmark = spread(
    lm(
        seg::TORSO,
        [-0.1, 0.33, 0.08],
        [-1.0, 0.0, 0.3],
        0.01,
        Trunk,
        false,
    ),
    0.05,
);

/// The CMU / HDM05 set's front waist marker: over the iliac spine like Plug-in Gait's
/// ASI, 2 cm nearer the midline (a belt marker: 213 mm between the two front waist
/// markers of CMU subject 85, against about 250 mm for ASI markers).
const FWT: Landmark = lm(
    seg::PELVIS,
    [0.02, 0.03, 0.1],
    [0.6, 0.1, 0.8],
    0.012,
    Pelvis,
    false,
);

/// The CMU / HDM05 set's back waist marker: over the posterior iliac spine (105 mm
/// between the two on CMU subject 85; Plug-in Gait's PSI markers about 100 mm).
const BWT: Landmark = lm(
    seg::PELVIS,
    [-0.168, 0.045, 0.05],
    [-1.0, 0.2, 0.3],
    0.008,
    Pelvis,
    false,
);

/// The CMU / HDM05 set's shin marker: on the lateral shank, nearer the knee than
/// Plug-in Gait's tibia wand (knee to shin 206 mm, shin to ankle 260 mm on CMU subject
/// 85), placed by eye.
const SHN: Landmark = free(
    lm(
        seg::TIBIA_R,
        [0.005, -0.185, 0.06],
        [0.2, 0.0, 1.0],
        0.008,
        Shank,
        false,
    ),
    0.0,
    0.05,
);

/// The CMU / HDM05 set's right back marker: on the scapula like RBAK, lower and
/// further out (175 mm from C7 and 136 mm from RSHO on CMU subject 85).
const RBAC: Landmark = spread(
    lm(
        seg::TORSO,
        [-0.1, 0.3, 0.09],
        [-1.0, 0.0, 0.3],
        0.01,
        Trunk,
        false,
    ),
    0.05,
);

/// The built-in landmark of a marker label (`LASI`, `RCA`, `C7`, `RBAK`, `LFWT`, ... ;
/// case-insensitive), mirrored for the left side, or `None` when unknown.
pub fn landmark(label: &str) -> Option<Landmark> {
    let l = label.trim().to_ascii_uppercase();
    if l == "RBAK" {
        return Some(RBAK);
    }
    if l == "RBAC" {
        return Some(RBAC);
    }
    if let Some((_, m)) = MIDLINE.iter().find(|(n, _)| *n == l) {
        return Some(adjusted(*m));
    }
    let (side, rest) = l.split_at(1.min(l.len()));
    let right = match side {
        "R" => true,
        "L" => false,
        _ => return None,
    };
    let m = match rest {
        "FWT" => FWT,
        "BWT" => BWT,
        "SHN" => SHN,
        _ => BILATERAL.iter().find(|(n, _)| *n == rest)?.1,
    };
    let m = adjusted(m);
    Some(if right { m } else { m.mirrored() })
}

/// A built-in right-side or midline landmark; tibia landmarks follow the shank's inward
/// lean ([`crate::body::ANKLE_MEDIAL`]) in proportion to their depth below the knee.
fn adjusted(mut m: Landmark) -> Landmark {
    if m.segment == seg::TIBIA_R {
        let depth = (m.pos[1] / crate::body::ANKLE[1]).clamp(0.0, 1.2);
        m.pos[2] -= crate::body::ANKLE_MEDIAL * depth;
    }
    m
}

impl Landmark {
    /// The left-side twin of a right-side landmark.
    pub fn mirrored(&self) -> Landmark {
        Landmark {
            segment: crate::body::left_of(self.segment),
            pos: self.pos.mirror(),
            normal: self.normal.mirror(),
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mocap_io::markerset::MarkerSet;

    #[test]
    fn every_builtin_marker_has_a_landmark() {
        for set in mocap_io::markerset::BUILTIN_SETS {
            let ms = MarkerSet::builtin(set).unwrap();
            for m in &ms.markers {
                assert!(landmark(&m.label).is_some(), "{set}: {}", m.label);
            }
        }
        let l = landmark("LASI").unwrap();
        let r = landmark("RASI").unwrap();
        assert_eq!(l.segment, r.segment);
        assert!(l.pos[2] < 0.0 && r.pos[2] > 0.0);
        assert_eq!(landmark("LKNE").unwrap().segment, seg::FEMUR_L);
        assert!(landmark("XYZ").is_none());
    }
}
