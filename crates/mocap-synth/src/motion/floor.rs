//! Floor and transition tasks: kneeling, lying, rolling, sitting, getting up, lunges,
//! sit-to-stand, and whole-body range-of-motion sweeps in any orientation.
//!
//! The transitions are key poses joined by smooth (C1) blends, each key held for a drawn
//! time. The body is put on the floor by its lowest marker ([`q::ANCHOR`] = 2, see
//! `generate::kinematics`), not by its feet, wherever the task may rest on knees, hands,
//! trunk or back: the pelvis height follows from the pose. Angles are in degrees here and
//! follow the model's signs: a negative pelvis tilt leans the trunk forward, a negative
//! knee angle is flexion, a positive ankle angle dorsiflexion, a negative arm adduction
//! abduction.

use std::f64::consts::TAU;

use super::{d, smooth, Motion};
use crate::body::{q, Pose};
use crate::config::Side;

/// [`q::ANCHOR`] value: the lowest marker rests on the floor (whole-body contact).
pub(crate) const ANCHOR_LOWEST: f64 = 2.0;

/// One key pose (degrees; `[right, left]` pairs) and how it is reached and held.
#[derive(Debug, Clone, Copy, Default)]
struct Key {
    tilt: f64,
    list: f64,
    rot: f64,
    hip_flex: [f64; 2],
    hip_add: [f64; 2],
    knee: [f64; 2],
    ankle: [f64; 2],
    lumbar_ext: f64,
    neck_flex: f64,
    arm_flex: [f64; 2],
    arm_add: [f64; 2],
    elbow: [f64; 2],
    /// Seconds the blend from the previous key takes.
    move_s: f64,
    /// Seconds the key is held.
    hold_s: f64,
}

impl Key {
    fn lerp(a: &Key, b: &Key, w: f64) -> Key {
        let l = |x: f64, y: f64| x + (y - x) * w;
        let l2 = |x: [f64; 2], y: [f64; 2]| [l(x[0], y[0]), l(x[1], y[1])];
        Key {
            tilt: l(a.tilt, b.tilt),
            list: l(a.list, b.list),
            rot: l(a.rot, b.rot),
            hip_flex: l2(a.hip_flex, b.hip_flex),
            hip_add: l2(a.hip_add, b.hip_add),
            knee: l2(a.knee, b.knee),
            ankle: l2(a.ankle, b.ankle),
            lumbar_ext: l(a.lumbar_ext, b.lumbar_ext),
            neck_flex: l(a.neck_flex, b.neck_flex),
            arm_flex: l2(a.arm_flex, b.arm_flex),
            arm_add: l2(a.arm_add, b.arm_add),
            elbow: l2(a.elbow, b.elbow),
            move_s: 0.0,
            hold_s: 0.0,
        }
    }

    /// Adds the key to `p` (radians), over the small posture offsets already there.
    fn apply(&self, p: &mut [f64]) {
        p[q::PELVIS_TILT] += d(self.tilt);
        p[q::PELVIS_LIST] += d(self.list);
        p[q::PELVIS_ROT] += d(self.rot);
        for (s, (leg, arm)) in [(0, 0), (q::LEG_L, q::ARM_L)].into_iter().enumerate() {
            p[q::HIP_FLEX_R + leg] += d(self.hip_flex[s]);
            p[q::HIP_ADD_R + leg] += d(self.hip_add[s]);
            p[q::KNEE_R + leg] -= d(self.knee[s]);
            p[q::ANKLE_R + leg] += d(self.ankle[s]);
            p[q::ARM_FLEX_R + arm] += d(self.arm_flex[s]);
            p[q::ARM_ADD_R + arm] -= d(self.arm_add[s]);
            p[q::ELBOW_R + arm] += d(self.elbow[s]);
        }
        p[q::LUMBAR_EXT] += d(self.lumbar_ext);
        p[q::NECK_FLEX] += d(self.neck_flex);
    }
}

/// The pose at `t` of a cycle of `keys` (the last blends back into the first).
fn sequence(keys: &[Key], t: f64) -> Key {
    let total: f64 = keys.iter().map(|k| k.move_s + k.hold_s).sum();
    if keys.is_empty() || total <= 0.0 {
        return Key::default();
    }
    let mut u = t.rem_euclid(total);
    for (i, k) in keys.iter().enumerate() {
        let prev = &keys[(i + keys.len() - 1) % keys.len()];
        if u < k.move_s {
            return Key::lerp(prev, k, smooth(u / k.move_s));
        }
        u -= k.move_s;
        if u < k.hold_s {
            return *k;
        }
        u -= k.hold_s;
    }
    keys[keys.len() - 1]
}

impl Motion {
    /// A draw in `[lo, hi]` from the trial's values (`k` picks which).
    fn pick(&self, k: usize, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.extra(k)
    }

    /// Seconds scaled by the trial's speed.
    fn secs(&self, k: usize, lo: f64, hi: f64) -> f64 {
        self.pick(k, lo, hi) / self.speed
    }

    /// The lead leg (0 right, 1 left) of a one-sided transition.
    fn lead(&self) -> usize {
        match self.side {
            Side::Left => 1,
            Side::Right => 0,
            Side::Both => usize::from(self.extra(99) < 0.5),
        }
    }

    /// Standing, arms by the sides.
    fn stand_key(&self, k: usize) -> Key {
        Key {
            arm_add: [self.pick(k, 5.0, 15.0); 2],
            elbow: [self.pick(k + 1, 5.0, 20.0); 2],
            move_s: self.secs(k + 2, 1.0, 1.6),
            hold_s: self.secs(k + 3, 0.5, 1.5),
            ..Key::default()
        }
    }

    /// Half-kneeling: the lead foot in front (hip and knee about 90 degrees), the other
    /// knee on the floor under the hip.
    fn half_kneel_key(&self, k: usize, lead: usize) -> Key {
        let mut key = Key {
            arm_add: [self.pick(k, 5.0, 25.0); 2],
            elbow: [self.pick(k + 1, 10.0, 60.0); 2],
            lumbar_ext: self.pick(k + 2, -10.0, 5.0),
            move_s: self.secs(k + 3, 1.0, 1.8),
            hold_s: self.secs(k + 4, 0.5, 2.0),
            ..Key::default()
        };
        let back = 1 - lead;
        key.hip_flex[lead] = self.pick(k + 5, 80.0, 100.0);
        key.knee[lead] = self.pick(k + 6, 80.0, 100.0);
        key.ankle[lead] = self.pick(k + 7, 0.0, 15.0);
        key.hip_flex[back] = self.pick(k + 8, -15.0, 5.0);
        key.knee[back] = self.pick(k + 9, 85.0, 105.0);
        // The back foot pointed, its instep on the floor.
        key.ankle[back] = -self.pick(k + 10, 45.0, 65.0);
        key
    }

    /// Kneeling upright on both knees, or sitting back on the heels.
    fn kneel_key(&self, k: usize) -> Key {
        let heels = self.extra(k) < 0.4;
        let (hip, knee) = if heels {
            (self.pick(k + 1, 60.0, 90.0), self.pick(k + 2, 130.0, 145.0))
        } else {
            (self.pick(k + 1, -5.0, 20.0), self.pick(k + 2, 85.0, 105.0))
        };
        Key {
            tilt: if heels {
                -self.pick(k + 3, 0.0, 20.0)
            } else {
                0.0
            },
            hip_flex: [hip; 2],
            hip_add: [-self.pick(k + 4, 0.0, 8.0); 2],
            knee: [knee; 2],
            // Feet pointed, the insteps on the floor.
            ankle: [-self.pick(k + 5, 50.0, 70.0); 2],
            lumbar_ext: self.pick(k + 6, -15.0, 5.0),
            arm_add: [self.pick(k + 7, 5.0, 30.0); 2],
            elbow: [self.pick(k + 8, 10.0, 90.0); 2],
            move_s: self.secs(k + 9, 1.0, 1.8),
            hold_s: self.secs(k + 10, 0.5, 2.0),
            ..Key::default()
        }
    }

    /// On hands and knees: trunk forward about 80-90 degrees, thighs and arms down.
    fn quadruped_key(&self, k: usize) -> Key {
        let tilt = -self.pick(k, 75.0, 90.0);
        Key {
            tilt,
            hip_flex: [-tilt + self.pick(k + 1, -5.0, 10.0); 2],
            knee: [self.pick(k + 2, 85.0, 100.0); 2],
            ankle: [-self.pick(k + 3, 50.0, 70.0); 2],
            lumbar_ext: self.pick(k + 4, -10.0, 15.0),
            neck_flex: -self.pick(k + 5, 0.0, 30.0),
            arm_flex: [-tilt + self.pick(k + 6, -10.0, 10.0); 2],
            arm_add: [self.pick(k + 7, 0.0, 15.0); 2],
            elbow: [self.pick(k + 8, 0.0, 20.0); 2],
            move_s: self.secs(k + 9, 1.2, 2.0),
            hold_s: self.secs(k + 10, 0.4, 1.5),
            ..Key::default()
        }
    }

    /// Lying prone (face down): arms overhead, or bent with the hands by the head.
    fn prone_key(&self, k: usize) -> Key {
        let overhead = self.extra(k) < 0.5;
        Key {
            tilt: -90.0 + self.pick(k + 1, -3.0, 3.0),
            hip_flex: [self.pick(k + 2, -5.0, 5.0); 2],
            hip_add: [-self.pick(k + 3, 0.0, 12.0); 2],
            knee: [self.pick(k + 4, 0.0, 25.0); 2],
            ankle: [-self.pick(k + 5, 20.0, 45.0); 2],
            lumbar_ext: self.pick(k + 6, 0.0, 15.0),
            neck_flex: -self.pick(k + 7, 10.0, 40.0),
            arm_flex: [if overhead { 160.0 } else { 100.0 }; 2],
            arm_add: [if overhead { 10.0 } else { 70.0 }; 2],
            elbow: [if overhead { 10.0 } else { 100.0 }; 2],
            move_s: self.secs(k + 8, 1.3, 2.2),
            hold_s: self.secs(k + 9, 0.8, 2.5),
            ..Key::default()
        }
    }

    /// Lying supine (face up), rolled over from prone about the body's long axis; bent
    /// knees are raised (the hips flexed about half as much) so that the feet stay on the
    /// floor.
    fn supine_key(&self, k: usize, roll: f64) -> Key {
        let knee = [self.pick(k + 3, 0.0, 70.0), self.pick(k + 10, 0.0, 70.0)];
        Key {
            tilt: -90.0 + self.pick(k, -3.0, 3.0),
            rot: roll,
            hip_flex: [
                0.5 * knee[0] + self.pick(k + 1, -3.0, 5.0),
                0.5 * knee[1] + self.pick(k + 11, -3.0, 5.0),
            ],
            hip_add: [-self.pick(k + 2, 0.0, 12.0); 2],
            knee,
            ankle: [-self.pick(k + 4, 0.0, 30.0); 2],
            neck_flex: self.pick(k + 5, 0.0, 20.0),
            arm_add: [self.pick(k + 6, 5.0, 60.0); 2],
            elbow: [self.pick(k + 7, 0.0, 60.0); 2],
            move_s: self.secs(k + 8, 1.5, 2.5),
            hold_s: self.secs(k + 9, 0.8, 2.5),
            ..Key::default()
        }
    }

    /// Sitting on the floor (legs ahead, hands behind), after sitting up from supine.
    fn floor_sit_key(&self, k: usize, roll: f64) -> Key {
        let lean = self.pick(k, -20.0, 10.0);
        Key {
            tilt: lean,
            rot: roll,
            hip_flex: [self.pick(k + 1, 75.0, 95.0) - lean; 2],
            hip_add: [-self.pick(k + 2, 0.0, 15.0); 2],
            knee: [self.pick(k + 3, 0.0, 60.0); 2],
            ankle: [-self.pick(k + 4, 0.0, 25.0); 2],
            lumbar_ext: -self.pick(k + 5, 0.0, 20.0),
            arm_flex: [-self.pick(k + 6, 20.0, 45.0); 2],
            arm_add: [self.pick(k + 7, 10.0, 30.0); 2],
            move_s: self.secs(k + 8, 1.3, 2.2),
            hold_s: self.secs(k + 9, 0.8, 2.5),
            ..Key::default()
        }
    }

    /// A deep squat on the way up from the floor.
    fn deep_squat_key(&self, k: usize, roll: f64) -> Key {
        // With the body turned half round (`roll` 180), leaning forward is a positive tilt.
        let sign = if roll.abs() > 90.0 { 1.0 } else { -1.0 };
        let lean = self.pick(k, 25.0, 45.0);
        Key {
            tilt: sign * lean,
            rot: roll,
            hip_flex: [self.pick(k + 1, 70.0, 90.0) + lean; 2],
            knee: [self.pick(k + 2, 110.0, 130.0); 2],
            ankle: [self.pick(k + 3, 15.0, 30.0); 2],
            lumbar_ext: -self.pick(k + 4, 0.0, 20.0),
            arm_flex: [self.pick(k + 5, 30.0, 90.0); 2],
            arm_add: [self.pick(k + 6, 0.0, 20.0); 2],
            elbow: [self.pick(k + 7, 10.0, 60.0); 2],
            move_s: self.secs(k + 8, 1.2, 2.0),
            hold_s: self.secs(k + 9, 0.2, 0.8),
            ..Key::default()
        }
    }

    /// Kneeling: stand, half-kneel on the lead side, kneel on both knees (upright or on
    /// the heels), half-kneel again, stand; repeated.
    pub(super) fn kneel(&self, t: f64, pose: &mut Pose) {
        let lead = self.lead();
        let keys = [
            self.stand_key(100),
            self.half_kneel_key(110, lead),
            self.kneel_key(130),
            self.half_kneel_key(150, if self.extra(98) < 0.5 { lead } else { 1 - lead }),
            self.stand_key(170),
        ];
        sequence(&keys, t).apply(&mut pose.0);
        pose.0[q::ANCHOR] = ANCHOR_LOWEST;
        self.breath(t, pose);
    }

    /// Down to the floor and up again: stand, half-kneel, kneel, hands and knees, lie
    /// prone, roll over to supine, sit up, a deep squat, stand turned half round (the
    /// next cycle starts with a turn on the spot).
    pub(super) fn floor(&self, t: f64, pose: &mut Pose) {
        let lead = self.lead();
        let roll = if self.extra(97) < 0.5 { 180.0 } else { -180.0 };
        let mut stand_turned = self.stand_key(260);
        stand_turned.rot = roll;
        let keys = [
            self.stand_key(200),
            self.half_kneel_key(210, lead),
            self.kneel_key(225),
            self.quadruped_key(240),
            self.prone_key(270),
            self.supine_key(285, roll),
            self.floor_sit_key(300, roll),
            self.deep_squat_key(315, roll),
            stand_turned,
        ];
        // A cycle ends turned half round: the next begins with a turn on the spot.
        let key = sequence(&keys, t);
        key.apply(&mut pose.0);
        pose.0[q::ANCHOR] = ANCHOR_LOWEST;
        self.breath(t, pose);
    }

    /// A split-stance lunge: the lead foot ahead, the back knee lowered towards the floor
    /// and up again; repeated.
    pub(super) fn lunge(&self, t: f64, pose: &mut Pose) {
        let lead = self.lead();
        let back = 1 - lead;
        let depth = self.pick(400, 0.6, 1.0) * self.amp.min(1.1);
        let mut up = Key {
            arm_add: [self.pick(401, 5.0, 20.0); 2],
            move_s: self.secs(402, 0.8, 1.4),
            hold_s: self.secs(403, 0.2, 0.8),
            ..Key::default()
        };
        up.hip_flex[lead] = self.pick(404, 20.0, 35.0);
        up.knee[lead] = self.pick(405, 5.0, 15.0);
        up.hip_flex[back] = -self.pick(406, 10.0, 20.0);
        up.ankle[back] = -self.pick(407, 0.0, 15.0);
        let mut down = up;
        down.hip_flex[lead] = 30.0 + 60.0 * depth;
        down.knee[lead] = 20.0 + 70.0 * depth;
        down.ankle[lead] = 15.0 * depth;
        down.hip_flex[back] = -10.0 + 5.0 * depth;
        down.knee[back] = 20.0 + 75.0 * depth;
        down.ankle[back] = -self.pick(408, 20.0, 40.0);
        down.lumbar_ext = self.pick(409, -10.0, 5.0);
        down.hold_s = self.secs(410, 0.3, 1.2);
        let keys = [up, down];
        sequence(&keys, t).apply(&mut pose.0);
        pose.0[q::ANCHOR] = ANCHOR_LOWEST;
        self.breath(t, pose);
    }

    /// Sit-to-stand from a seat (not drawn) of knee height: seated, lean forward, rise,
    /// stand, sit down again; repeated. The feet stay on the floor.
    pub(super) fn sit_stand(&self, t: f64, pose: &mut Pose) {
        let knee = self.pick(500, 80.0, 100.0);
        let seat = Key {
            tilt: self.pick(501, -5.0, 10.0),
            hip_flex: [self.pick(502, 80.0, 95.0); 2],
            hip_add: [-self.pick(503, 0.0, 8.0); 2],
            knee: [knee; 2],
            ankle: [self.pick(504, 0.0, 15.0); 2],
            arm_flex: [self.pick(505, 0.0, 40.0); 2],
            arm_add: [self.pick(506, 5.0, 20.0); 2],
            elbow: [self.pick(507, 30.0, 90.0); 2],
            move_s: self.secs(508, 1.0, 1.6),
            hold_s: self.secs(509, 0.5, 2.0),
            ..Key::default()
        };
        let lean = self.pick(510, 30.0, 50.0);
        let rise = Key {
            tilt: -lean,
            hip_flex: [seat.hip_flex[0] + lean; 2],
            lumbar_ext: -self.pick(511, 0.0, 15.0),
            knee: [knee - 5.0; 2],
            ankle: [self.pick(512, 10.0, 20.0); 2],
            move_s: self.secs(513, 0.6, 1.0),
            hold_s: 0.0,
            ..seat
        };
        let stand = Key {
            move_s: self.secs(514, 0.8, 1.4),
            ..self.stand_key(520)
        };
        let keys = [seat, rise, stand, rise];
        sequence(&keys, t).apply(&mut pose.0);
        self.breath(t, pose);
    }

    /// Whole-body range of motion in any orientation: every joint and the pelvis's three
    /// angles sweep smoothly (sums of two slow sines about drawn centres) through most of
    /// their range, the lowest marker on the floor: standing, bent, lying and inverted
    /// bodies in one trial.
    pub(super) fn rom(&self, t: f64, pose: &mut Pose) {
        let wave = |k: usize| -> f64 {
            let f1 = 0.05 + 0.35 * self.extra(k);
            let f2 = 0.1 + 0.5 * self.extra(k + 1);
            let (a, b) = (self.extra(k + 2) * TAU, self.extra(k + 3) * TAU);
            0.6 * (TAU * f1 * self.speed * t + a).sin()
                + 0.4 * (TAU * f2 * self.speed * t + b).sin()
        };
        // (coordinate, low, high) in degrees: the sweep stays inside.
        let range = |k: usize, lo: f64, hi: f64| -> f64 {
            let mid = 0.5 * (lo + hi);
            let half = 0.5 * (hi - lo);
            d(mid + half * wave(k).clamp(-1.0, 1.0))
        };
        let p = &mut pose.0;
        p[q::PELVIS_TILT] += range(600, -180.0, 180.0);
        p[q::PELVIS_LIST] += range(610, -90.0, 90.0);
        p[q::PELVIS_ROT] += range(620, -180.0, 180.0);
        for (s, (leg, arm)) in [(0, 0), (q::LEG_L, q::ARM_L)].into_iter().enumerate() {
            let k = 700 + 100 * s;
            p[q::HIP_FLEX_R + leg] += range(k, -20.0, 120.0);
            p[q::HIP_ADD_R + leg] += range(k + 5, -40.0, 20.0);
            p[q::HIP_ROT_R + leg] += range(k + 10, -35.0, 35.0);
            p[q::KNEE_R + leg] -= range(k + 15, 0.0, 140.0);
            p[q::ANKLE_R + leg] += range(k + 20, -40.0, 25.0);
            p[q::ARM_FLEX_R + arm] += range(k + 25, -40.0, 170.0);
            p[q::ARM_ADD_R + arm] -= range(k + 30, 0.0, 120.0);
            p[q::ARM_ROT_R + arm] += range(k + 35, -50.0, 50.0);
            p[q::ELBOW_R + arm] += range(k + 40, 0.0, 140.0);
            p[q::PRO_SUP_R + arm] += range(k + 45, 0.0, 90.0);
        }
        p[q::LUMBAR_EXT] += range(900, -50.0, 25.0);
        p[q::LUMBAR_BEND] += range(905, -25.0, 25.0);
        p[q::LUMBAR_ROT] += range(910, -35.0, 35.0);
        p[q::NECK_FLEX] += range(915, -40.0, 40.0);
        p[q::ANCHOR] = ANCHOR_LOWEST;
        self.breath(t, pose);
    }
}
