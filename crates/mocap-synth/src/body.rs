//! The kinematic full-body model: segments named as in OpenSim's gait2392 / Rajagopal
//! models, joint centres and axes, subject scaling, and forward kinematics.
//!
//! Geometry of the pelvis and legs (joint centres, ankle, subtalar and MTP axes) is taken
//! from OpenSim's `gait2354_simbody.osim` (Delp et al. 1990, Anderson & Pandy; model by
//! Delp, Loan, Hoy, Zajac, Topp, Rosen, Thelen, Anderson, Seth; CC-BY 3.0), the knee's
//! translation at its extended position only (the model's spline varies < 2 cm over the
//! range). The arms follow the Rajagopal et al. (2016) full-body model (after Holzbaur et
//! al. 2005): shoulder, elbow and radio-ulnar joint centres and axes. The generic model is
//! 1.70 m tall (floor to vertex); a subject scales it per segment.
//!
//! Frames follow OpenSim: x forward, y up, z to the right (of the right side; the left
//! side is the mirror image about the sagittal plane).

use crate::math::{self, M3, V3};

/// Number of segments.
pub const N_SEG: usize = 21;

/// Segment names in model order (a parent always precedes its children).
pub const SEGMENTS: [&str; N_SEG] = [
    "pelvis",
    "femur_r",
    "tibia_r",
    "talus_r",
    "calcn_r",
    "toes_r",
    "femur_l",
    "tibia_l",
    "talus_l",
    "calcn_l",
    "toes_l",
    "torso",
    "head",
    "humerus_r",
    "ulna_r",
    "radius_r",
    "hand_r",
    "humerus_l",
    "ulna_l",
    "radius_l",
    "hand_l",
];

/// Segment indices.
#[allow(missing_docs)]
pub mod seg {
    pub const PELVIS: usize = 0;
    pub const FEMUR_R: usize = 1;
    pub const TIBIA_R: usize = 2;
    pub const TALUS_R: usize = 3;
    pub const CALCN_R: usize = 4;
    pub const TOES_R: usize = 5;
    pub const FEMUR_L: usize = 6;
    pub const TIBIA_L: usize = 7;
    pub const TALUS_L: usize = 8;
    pub const CALCN_L: usize = 9;
    pub const TOES_L: usize = 10;
    pub const TORSO: usize = 11;
    pub const HEAD: usize = 12;
    pub const HUMERUS_R: usize = 13;
    pub const ULNA_R: usize = 14;
    pub const RADIUS_R: usize = 15;
    pub const HAND_R: usize = 16;
    pub const HUMERUS_L: usize = 17;
    pub const ULNA_L: usize = 18;
    pub const RADIUS_L: usize = 19;
    pub const HAND_L: usize = 20;
    /// Each leg's segments, hip to toes (femur, tibia, talus, calcaneus, toes): the right
    /// leg's, then the left's.
    pub const LEGS: [[usize; 5]; 2] = [
        [FEMUR_R, TIBIA_R, TALUS_R, CALCN_R, TOES_R],
        [FEMUR_L, TIBIA_L, TALUS_L, CALCN_L, TOES_L],
    ];
}

/// The segment a marker on `segment` moves rigidly with: the ulna for the radius (a
/// forearm carries its markers as one body, turning only about its own axis), else the
/// segment itself.
pub fn rigid_body(segment: usize) -> usize {
    match segment {
        seg::RADIUS_R => seg::ULNA_R,
        seg::RADIUS_L => seg::ULNA_L,
        s => s,
    }
}

/// The index of a segment name (OpenSim body names; a few common aliases accepted:
/// `calcaneus_r`, `foot_r`, `thorax`, `humerus`, `ulna`/`radius` of Rajagopal names,
/// `lunate_r`).
pub fn segment_index(name: &str) -> Option<usize> {
    let n = name.trim().to_ascii_lowercase();
    if let Some(i) = SEGMENTS.iter().position(|s| *s == n) {
        return Some(i);
    }
    let alias = match n.as_str() {
        "foot_r" | "calcaneus_r" => "calcn_r",
        "foot_l" | "calcaneus_l" => "calcn_l",
        "thorax" | "trunk" | "torso_r" => "torso",
        "skull" => "head",
        "lunate_r" | "hand_r_" => "hand_r",
        "lunate_l" => "hand_l",
        "toe_r" => "toes_r",
        "toe_l" => "toes_l",
        "tibia_r_" | "shank_r" => "tibia_r",
        "shank_l" => "tibia_l",
        "thigh_r" => "femur_r",
        "thigh_l" => "femur_l",
        _ => return None,
    };
    SEGMENTS.iter().position(|s| *s == alias)
}

/// Number of generalised coordinates.
pub const N_COORD: usize = 48;

/// Coordinate names (gait2392 / Rajagopal names; angles in radians inside the crate).
pub const COORDS: [&str; N_COORD] = [
    "pelvis_tilt",
    "pelvis_list",
    "pelvis_rotation",
    "pelvis_tx",
    "pelvis_ty",
    "pelvis_tz",
    "hip_flexion_r",
    "hip_adduction_r",
    "hip_rotation_r",
    "knee_angle_r",
    "ankle_angle_r",
    "subtalar_angle_r",
    "mtp_angle_r",
    "hip_flexion_l",
    "hip_adduction_l",
    "hip_rotation_l",
    "knee_angle_l",
    "ankle_angle_l",
    "subtalar_angle_l",
    "mtp_angle_l",
    "lumbar_extension",
    "lumbar_bending",
    "lumbar_rotation",
    "neck_flexion",
    "neck_bending",
    "neck_rotation",
    "arm_flex_r",
    "arm_add_r",
    "arm_rot_r",
    "elbow_flex_r",
    "pro_sup_r",
    "wrist_flex_r",
    "wrist_dev_r",
    "arm_flex_l",
    "arm_add_l",
    "arm_rot_l",
    "elbow_flex_l",
    "pro_sup_l",
    "wrist_flex_l",
    "wrist_dev_l",
    // Not in OpenSim: the generator's global heading (rad, about the vertical) and the
    // ground-contact controls, kept with the pose so that tasks set everything in one place.
    "heading",
    "lift",
    "floor_r",
    "floor_l",
    "anchor",
    "breath",
    "vel_x",
    "vel_z",
];

/// Coordinate indices (see [`COORDS`]).
#[allow(missing_docs)]
pub mod q {
    pub const PELVIS_TILT: usize = 0;
    pub const PELVIS_LIST: usize = 1;
    pub const PELVIS_ROT: usize = 2;
    pub const PELVIS_TX: usize = 3;
    pub const PELVIS_TY: usize = 4;
    pub const PELVIS_TZ: usize = 5;
    pub const HIP_FLEX_R: usize = 6;
    pub const HIP_ADD_R: usize = 7;
    pub const HIP_ROT_R: usize = 8;
    pub const KNEE_R: usize = 9;
    pub const ANKLE_R: usize = 10;
    pub const SUBTALAR_R: usize = 11;
    pub const MTP_R: usize = 12;
    /// Offset from a right-leg coordinate to its left twin.
    pub const LEG_L: usize = 7;
    pub const HIP_FLEX_L: usize = 13;
    pub const HIP_ADD_L: usize = 14;
    pub const HIP_ROT_L: usize = 15;
    pub const KNEE_L: usize = 16;
    pub const ANKLE_L: usize = 17;
    pub const SUBTALAR_L: usize = 18;
    pub const MTP_L: usize = 19;
    pub const LUMBAR_EXT: usize = 20;
    pub const LUMBAR_BEND: usize = 21;
    pub const LUMBAR_ROT: usize = 22;
    pub const NECK_FLEX: usize = 23;
    pub const NECK_BEND: usize = 24;
    pub const NECK_ROT: usize = 25;
    pub const ARM_FLEX_R: usize = 26;
    pub const ARM_ADD_R: usize = 27;
    pub const ARM_ROT_R: usize = 28;
    pub const ELBOW_R: usize = 29;
    pub const PRO_SUP_R: usize = 30;
    pub const WRIST_FLEX_R: usize = 31;
    pub const WRIST_DEV_R: usize = 32;
    /// Offset from a right-arm coordinate to its left twin.
    pub const ARM_L: usize = 7;
    pub const ARM_FLEX_L: usize = 33;
    pub const ARM_ADD_L: usize = 34;
    pub const ARM_ROT_L: usize = 35;
    pub const ELBOW_L: usize = 36;
    pub const PRO_SUP_L: usize = 37;
    pub const WRIST_FLEX_L: usize = 38;
    pub const WRIST_DEV_L: usize = 39;
    pub const HEADING: usize = 40;
    pub const LIFT: usize = 41;
    pub const FLOOR_R: usize = 42;
    pub const FLOOR_L: usize = 43;
    pub const ANCHOR: usize = 44;
    pub const BREATH: usize = 45;
    pub const VEL_X: usize = 46;
    pub const VEL_Z: usize = 47;
}

/// The index of a coordinate name (case-insensitive; `knee_flexion_r` style aliases of
/// other models are not guessed).
pub fn coord_index(name: &str) -> Option<usize> {
    let n = name.trim();
    COORDS.iter().position(|c| c.eq_ignore_ascii_case(n))
}

/// One pose: a value per coordinate (radians, metres). `Default` is the anatomical
/// position standing at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose(pub [f64; N_COORD]);

impl Default for Pose {
    fn default() -> Self {
        let mut p = [0.0; N_COORD];
        p[q::ANCHOR] = 1.0;
        Pose(p)
    }
}

/// A rigid transform: `x_parent = rot * x_local + pos`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Rotation (columns = local axes in the global frame).
    pub rot: M3,
    /// Origin in the global frame.
    pub pos: V3,
}

impl Default for Frame {
    fn default() -> Self {
        Frame {
            rot: math::IDENTITY,
            pos: [0.0; 3],
        }
    }
}

impl Frame {
    /// A local point in the global frame.
    #[inline]
    pub fn apply(&self, p: V3) -> V3 {
        math::add(math::mul_v(&self.rot, p), self.pos)
    }
}

// Generic model (metres), right side. See the module docs for sources.
/// Hip joint centre in the pelvis frame (gait2354 `hip_r`).
pub const HIP_R: V3 = [-0.0707, -0.0661, 0.0835];
/// Knee (tibia origin) in the femur frame at full extension (gait2354 `knee_r` splines at 0).
pub const KNEE: V3 = [-0.0052, -0.3953, 0.0];
/// Ankle (talus origin) in the tibia frame (gait2354 `ankle_r`).
/// Right side; [`ANKLE_MEDIAL`] medial of gait2354's.
pub const ANKLE: V3 = [0.0, -0.43, -ANKLE_MEDIAL];
/// Medial shift of the ankle joint (metres, tibia frame, right side) from gait2354's
/// straight shank: the shank leans inward so that the ankle and heel markers of real
/// trials, 8-13 cm from the midline in standing and walking, are not 15-17 cm away.
/// Tibia landmarks move with the shank in proportion to their depth below the knee
/// (see `landmarks`).
pub const ANKLE_MEDIAL: f64 = 0.035;

/// Subtalar (calcaneus origin) in the talus frame (gait2354 `subtalar_r`).
pub const SUBTALAR_R: V3 = [-0.04877, -0.04195, 0.00792];
/// MTP (toes origin) in the calcaneus frame (gait2354 `mtp_r`).
pub const MTP_R: V3 = [0.1788, -0.002, 0.00108];
/// Lumbar joint (torso origin) in the pelvis frame: gait2354's `back` moved 50 mm
/// forward (x -0.1007 there). With gait2354's, the C7, T10, CLAV, STRN, shoulder and head
/// markers stood 4-9 cm further back relative to the four pelvis markers than in three
/// real Plug-in Gait trials (two static, one walking), which agree within 2-3 cm.
pub const BACK: V3 = [-0.0507, 0.0815, 0.0];
/// Neck joint (head origin) in the torso frame (estimated at the C7/T1 level from the
/// gait2354 acromion and head-top markers).
pub const NECK: V3 = [-0.02, 0.45, 0.0];
/// Glenohumeral centre in the torso frame (Rajagopal 2016 `acromial_r`, width adjusted to
/// the gait2354 acromion markers).
pub const SHOULDER_R: V3 = [0.003, 0.3715, 0.165];
/// Elbow (ulna origin) in the humerus frame (Rajagopal 2016 `elbow_r`).
pub const ELBOW_R: V3 = [0.013144, -0.286273, -0.009595];
/// Radio-ulnar joint (radius origin) in the ulna frame (Rajagopal 2016 `radioulnar_r`).
pub const RADIOULNAR_R: V3 = [-0.006727, -0.013007, 0.026083];
/// Wrist (hand origin) in the radius frame (Rajagopal 2016 `radius_lunate_r`).
pub const WRIST_R: V3 = [-0.008797, -0.235841, 0.01361];

/// Ankle axis in the tibia frame, right (gait2354 `ankle_r`).
pub const ANKLE_AXIS_R: V3 = [-0.10501355, -0.17402245, 0.97912632];
/// Subtalar axis in the talus frame, right (gait2354).
pub const SUBTALAR_AXIS_R: V3 = [0.78717961, 0.60474746, -0.12094949];
/// MTP axis in the calcaneus frame, right (gait2354).
pub const MTP_AXIS_R: V3 = [-0.5809544, 0.0, 0.81393611];
/// Elbow flexion axis in the humerus frame, right (Rajagopal 2016).
pub const ELBOW_AXIS_R: V3 = [0.226047, 0.022269, 0.973862];
/// Pronation axis in the ulna frame, right (Rajagopal 2016).
pub const PRO_SUP_AXIS_R: V3 = [0.056398, 0.998406, 0.001952];

/// Height of the generic model, floor to vertex, in metres.
pub const GENERIC_HEIGHT: f64 = 1.70;

/// The mirror image of a right-side point for the left side.
#[inline]
pub fn mirror_point(p: V3) -> V3 {
    [p[0], p[1], -p[2]]
}

/// The mirror image of a right-side rotation axis for the left side (an axial vector).
#[inline]
pub fn mirror_axis(a: V3) -> V3 {
    [-a[0], -a[1], a[2]]
}

/// Per-segment scale factors and fixed geometry of one subject.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Scale per segment (x, y, z) applied to landmarks and to the offsets of child joints.
    pub scale: [V3; N_SEG],
    /// Joint offset of each segment in its parent's frame (scaled), metres.
    pub offset: [V3; N_SEG],
    /// Parent of each segment (`usize::MAX` for the pelvis).
    pub parent: [usize; N_SEG],
}

/// The parent of each segment.
pub const PARENT: [usize; N_SEG] = [
    usize::MAX,
    seg::PELVIS,
    seg::FEMUR_R,
    seg::TIBIA_R,
    seg::TALUS_R,
    seg::CALCN_R,
    seg::PELVIS,
    seg::FEMUR_L,
    seg::TIBIA_L,
    seg::TALUS_L,
    seg::CALCN_L,
    seg::PELVIS,
    seg::TORSO,
    seg::TORSO,
    seg::HUMERUS_R,
    seg::ULNA_R,
    seg::RADIUS_R,
    seg::TORSO,
    seg::HUMERUS_L,
    seg::ULNA_L,
    seg::RADIUS_L,
];

impl Body {
    /// The body of a subject with the given per-segment scales.
    pub fn new(scale: [V3; N_SEG]) -> Body {
        let m = mirror_point;
        let generic: [V3; N_SEG] = [
            [0.0; 3],
            HIP_R,
            KNEE,
            ANKLE,
            SUBTALAR_R,
            MTP_R,
            m(HIP_R),
            KNEE,
            m(ANKLE),
            m(SUBTALAR_R),
            m(MTP_R),
            BACK,
            NECK,
            SHOULDER_R,
            ELBOW_R,
            RADIOULNAR_R,
            WRIST_R,
            m(SHOULDER_R),
            m(ELBOW_R),
            m(RADIOULNAR_R),
            m(WRIST_R),
        ];
        let mut offset = [[0.0; 3]; N_SEG];
        for s in 1..N_SEG {
            let ps = scale[PARENT[s]];
            let g = generic[s];
            offset[s] = [g[0] * ps[0], g[1] * ps[1], g[2] * ps[2]];
        }
        Body {
            scale,
            offset,
            parent: PARENT,
        }
    }

    /// Forward kinematics: the global frame of every segment for `pose`, in OpenSim's
    /// Y-up ground frame, with the pelvis origin at (`pelvis_tx`, `pelvis_ty`, `pelvis_tz`)
    /// and the whole body turned by `heading` about the vertical. No allocation.
    pub fn forward(&self, pose: &Pose, out: &mut [Frame; N_SEG]) {
        let p = &pose.0;
        // Every coordinate's sine and cosine at once (vectorised); a sign flip of an
        // angle flips its sine only.
        let (sn, cs) = math::sin_cos_all(p);
        let sc = |i: usize| (sn[i], cs[i]);
        let scs = |side: f64, i: usize| (side * sn[i], cs[i]);
        let rh = math::rot_y_sc(sc(q::HEADING));
        let rp = math::zxy_sc(sc(q::PELVIS_TILT), sc(q::PELVIS_LIST), sc(q::PELVIS_ROT));
        out[seg::PELVIS] = Frame {
            rot: math::mul_m(&rh, &rp),
            pos: [p[q::PELVIS_TX], p[q::PELVIS_TY], p[q::PELVIS_TZ]],
        };
        for (side, base) in [(1.0f64, 0usize), (-1.0, q::LEG_L)] {
            let [femur, tibia, talus, calcn, toes] = seg::LEGS[usize::from(side < 0.0)];
            let hip = math::zxy_sc(
                sc(q::HIP_FLEX_R + base),
                scs(side, q::HIP_ADD_R + base),
                scs(side, q::HIP_ROT_R + base),
            );
            self.child(out, femur, &hip);
            let knee = math::axis_angle_sc([0.0, 0.0, 1.0], sc(q::KNEE_R + base));
            self.child(out, tibia, &knee);
            let ax = |a: V3| if side > 0.0 { a } else { mirror_axis(a) };
            let ankle = math::axis_angle_sc(ax(ANKLE_AXIS_R), sc(q::ANKLE_R + base));
            self.child(out, talus, &ankle);
            let sub = math::axis_angle_sc(ax(SUBTALAR_AXIS_R), sc(q::SUBTALAR_R + base));
            self.child(out, calcn, &sub);
            let mtp = math::axis_angle_sc(ax(MTP_AXIS_R), sc(q::MTP_R + base));
            self.child(out, toes, &mtp);
        }
        let back = math::zxy_sc(sc(q::LUMBAR_EXT), sc(q::LUMBAR_BEND), sc(q::LUMBAR_ROT));
        self.child(out, seg::TORSO, &back);
        let neck = math::zxy_sc(sc(q::NECK_FLEX), sc(q::NECK_BEND), sc(q::NECK_ROT));
        self.child(out, seg::HEAD, &neck);
        for (side, base) in [(1.0f64, 0usize), (-1.0, q::ARM_L)] {
            let (hum, ulna, radius, hand) = if side > 0.0 {
                (seg::HUMERUS_R, seg::ULNA_R, seg::RADIUS_R, seg::HAND_R)
            } else {
                (seg::HUMERUS_L, seg::ULNA_L, seg::RADIUS_L, seg::HAND_L)
            };
            let ax = |a: V3| if side > 0.0 { a } else { mirror_axis(a) };
            let sh = math::zxy_sc(
                sc(q::ARM_FLEX_R + base),
                scs(side, q::ARM_ADD_R + base),
                scs(side, q::ARM_ROT_R + base),
            );
            self.child(out, hum, &sh);
            let el = math::axis_angle_sc(ax(ELBOW_AXIS_R), sc(q::ELBOW_R + base));
            self.child(out, ulna, &el);
            let ps = math::axis_angle_sc(ax(PRO_SUP_AXIS_R), sc(q::PRO_SUP_R + base));
            self.child(out, radius, &ps);
            let wr = math::zxy_sc(
                sc(q::WRIST_FLEX_R + base),
                scs(side, q::WRIST_DEV_R + base),
                (0.0, 1.0),
            );
            self.child(out, hand, &wr);
        }
    }

    #[inline]
    fn child(&self, out: &mut [Frame; N_SEG], s: usize, joint: &M3) {
        let par = out[self.parent[s]];
        out[s] = Frame {
            rot: math::mul_m(&par.rot, joint),
            pos: par.apply(self.offset[s]),
        };
    }
}

/// Mirroring of right-side points (z negated).
pub trait V3Ext {
    /// The mirror image about the sagittal plane.
    fn mirror(self) -> Self;
}

impl V3Ext for V3 {
    fn mirror(self) -> V3 {
        mirror_point(self)
    }
}

/// The left twin of a right-side segment (midline segments map to themselves).
pub fn left_of(s: usize) -> usize {
    match s {
        seg::FEMUR_R..=seg::TOES_R => s + 5,
        seg::HUMERUS_R..=seg::HAND_R => s + 4,
        other => other,
    }
}

/// Whether a segment is on the left (-1), right (+1) or the midline (0).
pub fn side_of(s: usize) -> i8 {
    match s {
        seg::FEMUR_R..=seg::TOES_R | seg::HUMERUS_R..=seg::HAND_R => 1,
        seg::FEMUR_L..=seg::TOES_L | seg::HUMERUS_L..=seg::HAND_L => -1,
        _ => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standing_geometry() {
        let body = Body::new([[1.0; 3]; N_SEG]);
        let mut fr = [Frame::default(); N_SEG];
        body.forward(&Pose::default(), &mut fr);
        // Hip to ankle along the vertical: femur + tibia lengths.
        let hip = fr[seg::FEMUR_R].pos;
        let ankle = fr[seg::TALUS_R].pos;
        assert!((hip[1] - ankle[1] - (0.3953 + 0.43)).abs() < 1e-9);
        assert!(fr[seg::FEMUR_R].pos[2] > 0.0 && fr[seg::FEMUR_L].pos[2] < 0.0);
        // Knee flexion (negative angle) moves the ankle backwards.
        let mut p = Pose::default();
        p.0[q::KNEE_R] = -1.0;
        body.forward(&p, &mut fr);
        assert!(fr[seg::TALUS_R].pos[0] < -0.3);
        // Heading turns the body about the vertical.
        let mut p = Pose::default();
        p.0[q::HEADING] = std::f64::consts::FRAC_PI_2;
        body.forward(&p, &mut fr);
        assert!(fr[seg::FEMUR_R].pos[0] > 0.08, "{:?}", fr[seg::FEMUR_R].pos);
        // Hip flexion moves the knee forward; elbow flexion moves the wrist forward.
        let mut p = Pose::default();
        p.0[q::HIP_FLEX_L] = 0.5;
        p.0[q::ELBOW_L] = 1.5;
        body.forward(&p, &mut fr);
        assert!(fr[seg::TIBIA_L].pos[0] > 0.1);
        assert!(fr[seg::HAND_L].pos[0] > 0.15);
        assert_eq!(segment_index("calcn_l"), Some(seg::CALCN_L));
        assert_eq!(coord_index("KNEE_ANGLE_L"), Some(q::KNEE_L));
    }
}
