//! Parametric motor tasks: each sets a [`Pose`] (joint angles plus the contact controls
//! `heading`, `lift`, `floor_r/l`, `anchor`, `vel_x/z`, `breath`) at any time.
//!
//! Gait and running use a five-harmonic Fourier fit of the normal gait cycle of
//! OpenSim's gait2392 tutorial (`normal.mot`, CC-BY 3.0, Delp et al.); the other tasks are
//! built from postures joined by smooth (C1) ramps. Horizontal progression is not
//! prescribed: the generator keeps the supporting foot still (no-slip contact), so step
//! length follows from the joint angles and the subject's leg length.

use rand::Rng;
use std::f64::consts::{PI, TAU};

use crate::body::{q, Pose};
use crate::config::{Side, Task};
use crate::mot::MotData;
use crate::subject::uniform;

mod floor;

/// Gravity, m/s^2.
const G: f64 = 9.81;

/// Fourier coefficients (degrees; mean, then cos/sin of harmonics 1..5 over one stride
/// starting at right heel strike) fitted to gait2392 `normal.mot`.
const GAIT_HIP_FLEX: [f64; 11] = [
    7.687, 20.705, -3.797, -3.693, -0.952, 0.075, 1.564, -0.114, -0.141, -0.184, 0.198,
];
const GAIT_HIP_ADD: [f64; 11] = [
    1.704, 0.524, 4.064, 0.155, -0.687, -1.215, 0.379, 0.080, 0.017, -0.148, -0.187,
];
const GAIT_HIP_ROT: [f64; 11] = [
    0.003, -0.437, 2.330, 0.196, 2.145, 0.146, 0.622, 0.129, -0.224, -0.648, -0.122,
];
const GAIT_KNEE: [f64; 11] = [
    -20.305, 1.814, 19.382, 13.836, -8.289, -0.007, -4.508, 0.703, -0.501, 0.340, -0.815,
];
const GAIT_ANKLE: [f64; 11] = [
    1.117, -2.311, 5.018, 0.895, -5.808, -3.592, 0.521, 1.841, -0.054, -0.389, -1.083,
];
const GAIT_PELVIS_LIST: [f64; 11] = [
    0.224, -1.646, -2.625, 0.020, -0.096, 1.069, -0.263, 0.003, -0.052, 0.033, 0.074,
];
const GAIT_PELVIS_ROT: [f64; 11] = [
    -0.680, 1.609, 2.670, -0.012, 0.226, 0.616, -0.120, 0.024, 0.173, 0.256, 0.143,
];
const GAIT_PELVIS_TILT: [f64; 11] = [
    -1.995, 0.123, -0.004, -0.003, 0.459, 0.005, -0.015, -0.049, 0.024, 0.008, 0.014,
];

/// Harmonics cos(k t), sin(k t), k = 1..5, by recurrence (one sin_cos).
#[inline]
fn harmonics(theta: f64) -> [(f64, f64); 5] {
    let (s1, c1) = theta.sin_cos();
    let mut h = [(c1, s1); 5];
    for k in 1..5 {
        let (c, s) = h[k - 1];
        h[k] = (c * c1 - s * s1, s * c1 + c * s1);
    }
    h
}

/// A Fourier series at the given harmonics, optionally with odd harmonics negated (the
/// half-cycle shift of the other leg), in radians.
#[inline]
fn series(c: &[f64; 11], h: &[(f64, f64); 5], shift_half: bool) -> f64 {
    let mut v = c[0];
    for (k, (hc, hs)) in h.iter().enumerate() {
        let sg = if shift_half && k % 2 == 0 { -1.0 } else { 1.0 };
        v += sg * (c[1 + 2 * k] * hc + c[2 + 2 * k] * hs);
    }
    v.to_radians()
}

/// C1 ramp from 0 at `x <= 0` to 1 at `x >= 1`.
#[inline]
fn smooth(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Ramp from `a` to `b` over `[t0, t1]`.
#[inline]
fn ramp(t: f64, t0: f64, t1: f64) -> f64 {
    smooth((t - t0) / (t1 - t0).max(1e-9))
}

#[inline]
fn d(x: f64) -> f64 {
    x.to_radians()
}

/// A task with its drawn parameters. Cheap to evaluate; no allocation.
#[derive(Debug, Clone)]
pub struct Motion {
    /// The task.
    pub task: Task,
    /// The side.
    pub side: Side,
    /// Initial heading, radians about the vertical.
    pub heading: f64,
    /// Speed factor (cadence, movement rate), around 1.
    pub speed: f64,
    /// Amplitude factor, around 1.
    pub amp: f64,
    /// Period of one repetition, seconds.
    pub period: f64,
    /// Time offset into the first repetition, seconds.
    pub offset: f64,
    /// Task-specific values (heights, durations, posture offsets).
    pub v: [f64; 16],
    /// Posture offsets added to every pose (small random joint offsets), radians.
    pub posture: [f64; 12],
    mot: Option<MotData>,
}

/// Task parameters drawn for one trial, recorded in the sidecar.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MotionParams {
    /// Initial heading, degrees.
    pub heading_deg: f64,
    /// Speed factor.
    pub speed: f64,
    /// Amplitude factor.
    pub amp: f64,
    /// Repetition period, seconds.
    pub period: f64,
    /// Time offset into the first repetition, seconds.
    pub offset: f64,
    /// Task-specific values (see `motion.rs`).
    pub values: Vec<f64>,
}

impl Motion {
    /// Draws the parameters of `task` on `side`. `mot` is required for [`Task::Replay`].
    pub fn new<R: Rng>(task: Task, side: Side, mot: Option<MotData>, rng: &mut R) -> Motion {
        let mut v = [0.0; 16];
        for x in v.iter_mut() {
            *x = rng.random_range(0.0..1.0);
        }
        let mut posture = [0.0; 12];
        for x in posture.iter_mut() {
            *x = d(rng.random_range(-4.0..=4.0));
        }
        let speed = uniform(rng, [0.85, 1.15]);
        let amp = uniform(rng, [0.8, 1.15]);
        let period = match task {
            Task::Static => 1.0,
            Task::Gait | Task::Run => 1.0,
            Task::HipRotation => uniform(rng, [2.5, 4.0]),
            Task::Squat => uniform(rng, [2.2, 4.0]),
            Task::Drop => uniform(rng, [3.5, 5.0]),
            Task::Step => uniform(rng, [3.5, 5.5]),
            Task::Jump => uniform(rng, [2.8, 4.5]),
            Task::Axel => uniform(rng, [3.5, 5.0]),
            Task::Pirouette => uniform(rng, [5.0, 8.0]),
            Task::Arms => 1.0,
            Task::Stairs => 1.0,
            Task::Replay => 1.0,
            Task::Kneel | Task::Floor | Task::Lunge | Task::SitStand | Task::Rom => 1.0,
        };
        let offset = match task {
            Task::Gait | Task::Run | Task::Stairs | Task::Static | Task::Arms | Task::Rom => {
                rng.random_range(0.0..10.0)
            }
            // A short trial starts anywhere in the sequence of key poses (about 10-30 s).
            Task::Kneel | Task::Floor | Task::Lunge | Task::SitStand => rng.random_range(0.0..40.0),
            _ => rng.random_range(0.0..0.3),
        };
        Motion {
            task,
            side,
            heading: rng.random_range(-PI..PI),
            speed,
            amp,
            period,
            offset,
            v,
            posture,
            mot,
        }
    }

    /// The drawn parameters, for the sidecar.
    pub fn params(&self) -> MotionParams {
        MotionParams {
            heading_deg: self.heading.to_degrees(),
            speed: self.speed,
            amp: self.amp,
            period: self.period,
            offset: self.offset,
            values: self.v.to_vec(),
        }
    }

    /// Sets `pose` at time `t` seconds from the trial start.
    pub fn pose(&self, t: f64, pose: &mut Pose) {
        *pose = Pose::default();
        let p = &mut pose.0;
        // Small per-trial posture offsets.
        p[q::HIP_ROT_R] += self.posture[0] * 2.0;
        p[q::HIP_ROT_L] += self.posture[1] * 2.0;
        p[q::HIP_ADD_R] += self.posture[2] * 0.5 - d(2.0);
        p[q::HIP_ADD_L] += self.posture[3] * 0.5 - d(2.0);
        p[q::SUBTALAR_R] += self.posture[4];
        p[q::SUBTALAR_L] += self.posture[5];
        p[q::NECK_FLEX] += self.posture[6];
        p[q::NECK_ROT] += self.posture[7];
        p[q::ARM_ADD_R] += self.posture[8] - d(8.0);
        p[q::ARM_ADD_L] += self.posture[9] - d(8.0);
        p[q::ELBOW_R] += d(12.0) + self.posture[10];
        p[q::ELBOW_L] += d(12.0) + self.posture[11];
        p[q::HEADING] = self.heading;
        let t = t + self.offset;
        match self.task {
            Task::Static => self.stand(t, pose),
            Task::Gait => self.locomotion(t, pose, false),
            Task::Run => self.locomotion(t, pose, true),
            Task::HipRotation => self.hip_rotation(t, pose),
            Task::Squat => self.squat(t, pose),
            Task::Drop => self.drop(t, pose),
            Task::Step => self.step(t, pose),
            Task::Jump => self.jump(t, pose),
            Task::Axel => self.axel(t, pose),
            Task::Pirouette => self.pirouette(t, pose),
            Task::Arms => self.arms(t, pose),
            Task::Stairs => self.stairs(t, pose),
            Task::Kneel => self.kneel(t, pose),
            Task::Floor => self.floor(t, pose),
            Task::Lunge => self.lunge(t, pose),
            Task::SitStand => self.sit_stand(t, pose),
            Task::Rom => self.rom(t, pose),
            Task::Replay => {
                if let Some(m) = &self.mot {
                    m.apply(t - self.offset, pose);
                }
            }
        }
    }

    fn breath(&self, t: f64, pose: &mut Pose) {
        let f = 0.2 + 0.15 * self.v[15];
        pose.0[q::BREATH] = 0.5 + 0.5 * (TAU * f * t).sin();
    }

    /// Quiet standing: ankle/hip sway (two sines each plane), breathing, arm posture
    /// from alongside the body to a T-pose.
    fn stand(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        let p = &mut pose.0;
        let ap = d(0.6 + 1.2 * v[0])
            * ((TAU * (0.1 + 0.2 * v[1]) * t).sin() * 0.7
                + (TAU * (0.35 + 0.3 * v[2]) * t + 1.0).sin() * 0.3);
        let ml = d(0.4 + 0.8 * v[3]) * ((TAU * (0.12 + 0.2 * v[4]) * t).sin());
        // The body's lean over the feet: 3 degrees back to 3 forward about the ankles (the
        // real static trials have their ankles from 2 mm ahead of the pelvis centre to
        // 82 mm behind it), plus the sway.
        let lean = d(6.0 * v[12] - 3.0);
        p[q::ANKLE_R] += ap + lean;
        p[q::ANKLE_L] += ap + lean;
        p[q::HIP_FLEX_R] -= 0.5 * (ap + lean);
        p[q::HIP_FLEX_L] -= 0.5 * (ap + lean);
        p[q::HIP_ADD_R] += ml;
        p[q::HIP_ADD_L] -= ml;
        p[q::PELVIS_LIST] -= ml;
        let knee = d(6.0 * v[5]);
        p[q::KNEE_R] -= knee;
        p[q::KNEE_L] -= knee;
        // Arms: in 45 % of trials hanging at the sides (6 degrees of adduction to 10 of
        // abduction in all: the hands against or in front of the thighs), else 10-90
        // degrees of abduction (calibration trials often use a T-pose or a wide A-pose);
        // the elbows 12 degrees behind the shoulders to 2 in front (real static Plug-in
        // Gait trials have the elbow markers 3-4 cm behind the shoulder markers). The
        // posture offsets already give about 8 degrees.
        let abd = if v[6] < 0.45 {
            d(16.0 * v[6] / 0.45 - 14.0)
        } else {
            let u = (v[6] - 0.45) / 0.55;
            d(2.0 + 80.0 * u * u)
        };
        p[q::ARM_ADD_R] -= abd;
        p[q::ARM_ADD_L] -= abd;
        p[q::ARM_FLEX_R] += d(14.0 * v[7] - 12.0);
        p[q::ARM_FLEX_L] += d(14.0 * v[7] - 12.0);
        // Stance: feet together (3 degrees of hip adduction) to wide apart (7 of
        // abduction), toes in by 4 degrees of hip rotation to out by 10.
        let width = d(7.0 * v[10] - 4.0);
        p[q::HIP_ADD_R] += width;
        p[q::HIP_ADD_L] += width;
        let toe_out = d(4.0 - 14.0 * v[11]);
        p[q::HIP_ROT_R] += toe_out;
        p[q::HIP_ROT_L] += toe_out;
        p[q::PRO_SUP_R] += d(40.0 + 40.0 * v[8]);
        p[q::PRO_SUP_L] += d(40.0 + 40.0 * v[8]);
        self.breath(t, pose);
        // Trunk posture: 2 degrees of extension to 4 of flexion, and breathing.
        pose.0[q::LUMBAR_EXT] += d(2.0 - 6.0 * v[9]) + d(1.0) * (pose.0[q::BREATH] - 0.5);
    }

    /// Walking or running back and forth: straight stretches of 2.5-4.5 s (1.2-2 s running)
    /// joined by 180-degree turns.
    /// The timing of [`Motion::locomotion`]: strides per second, and the seconds of the
    /// straight part and of the whole cycle (straight, then a turn).
    fn locomotion_timing(&self, run: bool) -> (f64, f64, f64) {
        let v = &self.v;
        let freq = if run {
            (1.3 + 0.2 * v[0]) * self.speed
        } else {
            (0.85 + 0.15 * v[0]) * self.speed
        };
        let walk = if run {
            1.2 + 0.8 * v[1]
        } else {
            2.5 + 2.0 * v[1]
        };
        let turn = 2.0 + 1.0 * v[2];
        (freq, walk, walk + turn)
    }

    fn locomotion(&self, t: f64, pose: &mut Pose, run: bool) {
        let v = &self.v;
        let (freq, walk, cycle) = self.locomotion_timing(run);
        let n = (t / cycle).floor();
        let u = t - n * cycle;
        let dir = if v[3] < 0.5 { 1.0 } else { -1.0 };
        let turning = ramp(u, walk, cycle);
        let in_turn = (turning * (1.0 - turning) * 4.0).min(1.0);
        let a = self.amp * (1.0 - 0.55 * in_turn);
        let phase = TAU * freq * t;
        let hr = harmonics(phase);
        let p = &mut pose.0;
        p[q::HEADING] = self.heading + dir * PI * (n + turning);
        let lean = if run { d(-8.0 - 8.0 * v[4]) } else { 0.0 };
        let (hip_a, knee_a, knee_o) = if run {
            (1.45, 1.5, d(-18.0))
        } else {
            (1.0, 1.0, 0.0)
        };
        for (base, shift) in [(0usize, false), (q::LEG_L, true)] {
            let hf = series(&GAIT_HIP_FLEX, &hr, shift);
            let m = d(GAIT_HIP_FLEX[0]);
            p[q::HIP_FLEX_R + base] += m + (hf - m) * a * hip_a - lean;
            p[q::HIP_ADD_R + base] += series(&GAIT_HIP_ADD, &hr, shift) * a;
            p[q::HIP_ROT_R + base] += series(&GAIT_HIP_ROT, &hr, shift) * a;
            let k = series(&GAIT_KNEE, &hr, shift);
            let km = d(GAIT_KNEE[0]);
            let knee = km + (k - km) * a * knee_a + knee_o;
            p[q::KNEE_R + base] += knee;
            let an = series(&GAIT_ANKLE, &hr, shift);
            // Keep the foot's pitch that of the template (sum of the sagittal angles), so
            // that scaling the amplitudes does not tilt a foot that should be flat.
            let hip = m + (hf - m) * a * hip_a;
            let ankle = (hf + k + an) - (hip + knee);
            p[q::ANKLE_R + base] += ankle;
            // Arm swing opposite to the same-side hip.
            let arm = -(hf - m) * (0.45 + 0.3 * v[5]) * a * if run { 1.6 } else { 1.0 };
            let ab = if base == 0 { 0 } else { q::ARM_L };
            p[q::ARM_FLEX_R + ab] += arm;
            p[q::ELBOW_R + ab] += if run {
                d(75.0 + 20.0 * v[6])
            } else {
                d(10.0 * v[6])
            } + arm.max(0.0) * 0.6;
            p[q::PRO_SUP_R + ab] += d(60.0);
        }
        p[q::PELVIS_LIST] += series(&GAIT_PELVIS_LIST, &hr, false) * a;
        p[q::PELVIS_ROT] += series(&GAIT_PELVIS_ROT, &hr, false) * a * if run { 1.5 } else { 1.0 };
        p[q::PELVIS_TILT] += series(&GAIT_PELVIS_TILT, &hr, false) + lean;
        p[q::LUMBAR_BEND] -= series(&GAIT_PELVIS_LIST, &hr, false) * a;
        p[q::LUMBAR_ROT] -= series(&GAIT_PELVIS_ROT, &hr, false) * a;
        // Trunk posture: from 3 degrees of extension to 8 of flexion (real walkers lean
        // forward a little; a Plug-in Gait walking trial's C7 is 8 cm ahead of the
        // generated ones without it).
        p[q::LUMBAR_EXT] += d(3.0 - 11.0 * v[7]);
        if run {
            // Flight phases after each toe-off (two per stride).
            let s = (2.0 * phase - 1.9).sin();
            p[q::LIFT] = (0.03 + 0.04 * v[8]) * s.max(0.0) * s.max(0.0) * a;
        }
        self.breath(t, pose);
    }

    /// Walking down a flight of stairs (or up: `v[11]`), turning on the landing, and back
    /// the other way: the walking gait of [`Motion::locomotion`] with each foot's floor at
    /// the stair it last landed on (it moves to the next during the swing), the swing leg
    /// lifted to clear the nosing, and the stance knee bent while the lead foot reaches
    /// down. Risers of 14-19 cm, 3-6 steps, one flat step before the first.
    fn stairs(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        self.locomotion(t, pose, false);
        let riser = 0.14 + 0.05 * v[9];
        let steps = 3.0 + (4.0 * v[10]).floor().min(3.0);
        let down_first = v[11] < 0.5;
        let (freq, walk, cycle) = self.locomotion_timing(false);
        let n = (t / cycle).floor();
        let start = n * cycle;
        let down = ((n as i64) % 2 == 0) == down_first;
        let top = steps * riser;
        // A foot's floor after the step (heel strike of either foot, every half stride)
        // numbered `j` from the trial start: the flat before the flight, then one stair per
        // step, then the landing. Strikes after the straight part stay on the landing.
        let first = (start * 2.0 * freq).ceil();
        let last = ((start + walk) * 2.0 * freq).floor();
        let level_after = |j: f64| -> f64 {
            let i = (j.min(last) - first).clamp(-1.0, steps); // -1: before this cycle's walk
            let climbed = i.max(0.0) * riser;
            if down {
                top - climbed
            } else {
                climbed
            }
        };
        let p = &mut pose.0;
        let scale = riser / 0.17;
        for (foot, base, half) in [(q::FLOOR_R, 0usize, 0.0), (q::FLOOR_L, q::LEG_L, 0.5)] {
            // This foot's strikes are the steps j = 2k + 2 half (k whole strides).
            let k = (t * freq - half).floor();
            let j = 2.0 * k + 2.0 * half;
            let phase = t * freq - half - k; // 0 at this foot's strike, toe-off at 0.6
            let now = level_after(j);
            let next = level_after(j + 2.0);
            let swing = ((phase - 0.6) / 0.4).clamp(0.0, 1.0);
            // Going up, the foot is lifted before it is over the next stair; going down,
            // it reaches the lower stair by the end of the swing.
            let moved = if down {
                smooth((swing - 0.2) / 0.8)
            } else {
                smooth((swing - 0.3) / 0.5)
            };
            p[foot] = now + (next - now) * moved;
            let change = (next - now).abs() > 1e-9;
            if change {
                let lift = (PI * swing).sin() * if down { 0.5 } else { 1.0 } * scale;
                p[q::HIP_FLEX_R + base] += d(30.0) * lift;
                p[q::KNEE_R + base] -= d(45.0) * lift;
                p[q::ANKLE_R + base] += d(15.0) * lift;
            }
            // Going down, the other (stance) leg bends while this foot reaches down, and
            // the ankle keeps its foot flat.
            let other = if base == 0 { q::LEG_L } else { 0 };
            if down && change {
                let bend =
                    smooth((swing - 0.3) / 0.5) * (1.0 - smooth((swing - 0.85) / 0.15)) * scale;
                p[q::KNEE_R + other] -= d(35.0) * bend;
                p[q::HIP_FLEX_R + other] += d(15.0) * bend;
                p[q::ANKLE_R + other] += d(20.0) * bend;
            }
        }
    }

    fn legs(&self) -> (bool, bool) {
        match self.side {
            Side::Both => (true, true),
            Side::Right => (true, false),
            Side::Left => (false, true),
        }
    }

    /// A crouch of depth `s` (0 stand, 1 deep squat) on the legs selected, with the trunk
    /// leaning and the arms reaching forward by `arms`.
    fn crouch(p: &mut [f64], s: f64, right: bool, left: bool, arms: f64) {
        let thigh = d(90.0) * s;
        let shank = d(38.0) * s;
        let trunk = d(40.0) * s;
        let tilt = -d(25.0) * s;
        p[q::PELVIS_TILT] += tilt;
        p[q::LUMBAR_EXT] += -trunk - tilt;
        for (on, base) in [(right, 0usize), (left, q::LEG_L)] {
            if on {
                p[q::HIP_FLEX_R + base] += thigh - tilt;
                p[q::KNEE_R + base] += -(thigh + shank);
                p[q::ANKLE_R + base] += shank;
            } else {
                p[q::HIP_FLEX_R + base] += -tilt;
            }
        }
        p[q::ARM_FLEX_R] += arms * (thigh + trunk);
        p[q::ARM_FLEX_L] += arms * (thigh + trunk);
    }

    /// Lifts the free leg (hip flexion, knee flexion in degrees).
    fn free_leg(p: &mut [f64], base: usize, hip: f64, knee: f64, w: f64) {
        p[q::HIP_FLEX_R + base] += d(hip) * w;
        p[q::KNEE_R + base] += d(-knee) * w;
        p[q::ANKLE_R + base] += d(-10.0) * w;
    }

    fn hip_rotation(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        let w = TAU / self.period;
        // Which leg moves: alternating every two periods when both.
        let (r_on, l_on) = match self.side {
            Side::Right => (1.0, 0.0),
            Side::Left => (0.0, 1.0),
            Side::Both => {
                let u = (t / (2.0 * self.period)) % 2.0;
                let wr = smooth(u * 4.0) * (1.0 - smooth((u - 0.75) * 4.0));
                let wl = smooth((u - 1.0) * 4.0) * (1.0 - smooth((u - 1.75) * 4.0));
                (wr, wl)
            }
        };
        let p = &mut pose.0;
        for (on, base) in [(r_on, 0usize), (l_on, q::LEG_L)] {
            if on > 0.0 {
                let a = self.amp * on;
                p[q::HIP_FLEX_R + base] += a * d(20.0 + 25.0 * (w * t).sin());
                p[q::HIP_ADD_R + base] += a * d(-5.0 + (15.0 + 10.0 * v[0]) * (w * t).cos());
                p[q::HIP_ROT_R + base] +=
                    a * d((20.0 + 15.0 * v[1]) * (2.0 * w * t + v[2] * TAU).sin());
                p[q::KNEE_R + base] += a * d(-10.0 - 15.0 * v[3]);
            }
        }
        // Hands on the hips.
        for ab in [0usize, q::ARM_L] {
            p[q::ARM_ADD_R + ab] -= d(30.0);
            p[q::ARM_ROT_R + ab] += d(20.0);
            p[q::ELBOW_R + ab] += d(90.0 + 20.0 * v[4]);
        }
        let s = (t * 0.7).sin() * d(1.0);
        p[q::ANKLE_R] += s;
        p[q::ANKLE_L] += s;
        self.breath(t, pose);
    }

    fn squat(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        let (r, l) = self.legs();
        let single = !(r && l);
        let u = (t / self.period).fract();
        let hold = 0.1 + 0.2 * v[0];
        let s = if u < 0.5 - hold / 2.0 {
            smooth(u / (0.5 - hold / 2.0))
        } else if u < 0.5 + hold / 2.0 {
            1.0
        } else {
            1.0 - smooth((u - 0.5 - hold / 2.0) / (0.5 - hold / 2.0))
        };
        let depth = if single {
            0.3 + 0.35 * v[1]
        } else {
            0.5 + 0.5 * v[1]
        } * self.amp;
        let p = &mut pose.0;
        Self::crouch(p, s * depth.min(1.05), r, l, 0.5 + 0.5 * v[2]);
        if single {
            let base = if r { q::LEG_L } else { 0 };
            Self::free_leg(p, base, 25.0 + 20.0 * v[3], 50.0 + 40.0 * v[4], 1.0);
            // Arms out for balance.
            p[q::ARM_ADD_R] -= d(30.0 * v[5]);
            p[q::ARM_ADD_L] -= d(30.0 * v[5]);
        }
        self.breath(t, pose);
    }

    /// Ballistic lift of a flight of duration `tf` starting at `t0`.
    fn flight(t: f64, t0: f64, tf: f64) -> f64 {
        let tau = t - t0;
        if tau <= 0.0 || tau >= tf {
            0.0
        } else {
            let v0 = G * tf / 2.0;
            v0 * tau - 0.5 * G * tau * tau
        }
    }

    /// Counter-movement jump profile: crouch depth, ankle push, lift, arm swing.
    /// Local time `u` from the start of the counter-movement.
    fn cmj(u: f64, depth: f64, tf: f64) -> (f64, f64, f64, f64) {
        let down = 0.45;
        let push = 0.25;
        let t_off = down + push;
        let land = t_off + tf;
        let s = if u < down {
            depth * smooth(u / down)
        } else if u < t_off {
            depth * (1.0 - smooth((u - down) / push))
        } else if u < land {
            0.0
        } else if u < land + 0.25 {
            0.6 * depth * smooth((u - land) / 0.25)
        } else {
            0.6 * depth * (1.0 - smooth((u - land - 0.25) / 0.5))
        };
        let ankle = if (down..land).contains(&u) {
            -d(30.0) * smooth((u - down) / push) * (1.0 - smooth((u - land + 0.1) / 0.1))
        } else {
            0.0
        };
        let arms = if u < down {
            -d(50.0) * smooth(u / down)
        } else if u < land {
            -d(50.0) + d(200.0) * smooth((u - down) / (push + 0.1))
        } else {
            d(150.0) * (1.0 - smooth((u - land) / 0.6))
        };
        (s, ankle, Self::flight(u, t_off, tf), arms)
    }

    fn jump(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        let (r, l) = self.legs();
        let single = !(r && l);
        let n = (t / self.period).floor();
        let u = t - n * self.period - 0.4;
        let tf = if single {
            0.25 + 0.15 * v[0]
        } else {
            0.35 + 0.2 * v[0]
        } * self.amp.min(1.0);
        let (s, ankle, lift, arms) = Self::cmj(u, 0.35 + 0.25 * v[1], tf);
        let p = &mut pose.0;
        Self::crouch(p, s, r, l, 0.0);
        for (on, base) in [(r, 0usize), (l, q::LEG_L)] {
            if on {
                p[q::ANKLE_R + base] += ankle;
            } else {
                Self::free_leg(p, base, 30.0, 70.0, 1.0);
            }
        }
        p[q::ARM_FLEX_R] += arms;
        p[q::ARM_FLEX_L] += arms;
        p[q::LIFT] = lift;
        self.breath(t, pose);
    }

    fn drop(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        let (r, l) = self.legs();
        let single = !(r && l);
        let box_h = 0.2 + 0.25 * v[0];
        let n = (t / self.period).floor();
        let u = t - n * self.period;
        let t_off = 0.4 + 0.3 * v[1];
        let first = n == 0.0;
        let fall = if first { (2.0 * box_h / G).sqrt() } else { 0.3 };
        let land = t_off + fall;
        let p = &mut pose.0;
        let h0 = if first { box_h } else { 0.0 };
        // Lean forward before stepping off.
        let lean = smooth((u - t_off + 0.3) / 0.3) * (1.0 - smooth((u - land) / 0.2));
        p[q::LUMBAR_EXT] -= d(12.0) * lean;
        p[q::HIP_FLEX_R] += d(12.0) * lean;
        p[q::HIP_FLEX_L] += d(12.0) * lean;
        p[q::ARM_FLEX_R] += d(30.0) * lean;
        p[q::ARM_FLEX_L] += d(30.0) * lean;
        if u < t_off {
            p[q::FLOOR_R] = h0;
            p[q::FLOOR_L] = h0;
        } else if u < land {
            // Falling: lowest point follows the ballistic path from the box height.
            let tau = u - t_off;
            p[q::LIFT] = (h0 - 0.5 * G * tau * tau).max(0.0)
                + if first {
                    0.0
                } else {
                    Self::flight(u, t_off, 0.3)
                };
            p[q::ANCHOR] = 0.0;
            let (s, c) = self.heading.sin_cos();
            let vf = 0.5 + 0.5 * v[2];
            p[q::VEL_X] = vf * c;
            p[q::VEL_Z] = -vf * s;
        }
        // Landing and rebound.
        let ul = u - land;
        if ul >= 0.0 {
            let absorb = 0.45 + 0.25 * v[3];
            if single {
                let s = 0.5 * absorb * smooth(ul / 0.2) * (1.0 - smooth((ul - 0.4) / 0.8));
                Self::crouch(p, s, r, l, 0.2);
            } else {
                let tf = 0.3 + 0.2 * v[4];
                let (s, ankle, lift, arms) = Self::cmj(ul, absorb, tf);
                Self::crouch(p, s, r, l, 0.0);
                p[q::ANKLE_R] += ankle;
                p[q::ANKLE_L] += ankle;
                p[q::ARM_FLEX_R] += arms * 0.7;
                p[q::ARM_FLEX_L] += arms * 0.7;
                p[q::LIFT] = lift;
            }
        }
        if single {
            let base = if r { q::LEG_L } else { 0 };
            let w = smooth((u - t_off + 0.2) / 0.2) * (1.0 - smooth((u - land - 1.0) / 0.4));
            Self::free_leg(p, base, 30.0, 60.0, w);
        }
        self.breath(t, pose);
    }

    fn step(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        let step_h = 0.12 + 0.1 * v[0];
        let n = (t / self.period).floor();
        let u = t / self.period - n;
        let lead_right = match self.side {
            Side::Right => true,
            Side::Left => false,
            Side::Both => (n as i64) % 2 == 0,
        };
        // Key postures (lead hip, knee, ankle; trail hip, knee, ankle), degrees.
        const K: [(f64, [f64; 6]); 9] = [
            (0.00, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            (0.12, [70.0, -90.0, 5.0, 0.0, 0.0, 0.0]),
            (0.25, [55.0, -75.0, 12.0, -5.0, 0.0, 5.0]),
            (0.42, [5.0, -5.0, 0.0, 35.0, -75.0, -10.0]),
            (0.50, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            (0.56, [10.0, -20.0, 5.0, 20.0, -45.0, -5.0]),
            (0.68, [50.0, -90.0, 25.0, -15.0, -5.0, -5.0]),
            (0.82, [45.0, -65.0, -5.0, 0.0, 0.0, 0.0]),
            (1.00, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ];
        let i = K
            .iter()
            .rposition(|k| k.0 <= u)
            .unwrap_or(0)
            .min(K.len() - 2);
        let w = smooth((u - K[i].0) / (K[i + 1].0 - K[i].0));
        let mut a = [0.0; 6];
        for (j, x) in a.iter_mut().enumerate() {
            *x = d(K[i].1[j] * (1.0 - w) + K[i + 1].1[j] * w) * self.amp.min(1.0);
        }
        let (lb, tb) = if lead_right {
            (0, q::LEG_L)
        } else {
            (q::LEG_L, 0)
        };
        let (lf, tf) = if lead_right {
            (q::FLOOR_R, q::FLOOR_L)
        } else {
            (q::FLOOR_L, q::FLOOR_R)
        };
        let p = &mut pose.0;
        p[q::HIP_FLEX_R + lb] += a[0];
        p[q::KNEE_R + lb] += a[1];
        p[q::ANKLE_R + lb] += a[2];
        p[q::HIP_FLEX_R + tb] += a[3];
        p[q::KNEE_R + tb] += a[4];
        p[q::ANKLE_R + tb] += a[5];
        p[lf] = if (0.2..0.78).contains(&u) {
            step_h
        } else {
            0.0
        };
        p[tf] = if (0.45..0.6).contains(&u) {
            step_h
        } else {
            0.0
        };
        let lean = (a[0].max(0.0) + a[3].max(0.0)) * 0.25;
        p[q::LUMBAR_EXT] -= lean;
        p[q::ARM_FLEX_R] += d(10.0) * (u * TAU).sin();
        p[q::ARM_FLEX_L] -= d(10.0) * (u * TAU).sin();
        self.breath(t, pose);
    }

    /// Arms pulled in for a spin, weight `w`.
    fn arms_in(p: &mut [f64], w: f64) {
        for ab in [0usize, q::ARM_L] {
            p[q::ARM_FLEX_R + ab] += d(45.0) * w;
            p[q::ARM_ADD_R + ab] += d(25.0) * w;
            p[q::ELBOW_R + ab] += d(100.0) * w;
            p[q::ARM_ROT_R + ab] += d(30.0) * w;
        }
    }

    fn axel(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        // Take off from the left foot (counter-clockwise jumpers) unless side is left,
        // which means a clockwise jumper taking off from the right.
        let cw = self.side == Side::Left;
        let (tb, lb) = if cw { (0, q::LEG_L) } else { (q::LEG_L, 0) };
        let n = (t / self.period).floor();
        let u = t - n * self.period;
        let tf = 0.45 + 0.15 * v[0];
        let t_prep = 0.6;
        let t_off = t_prep + 0.35;
        let land = t_off + tf;
        let turns = 1.5;
        let dir = if cw { -1.0 } else { 1.0 };
        let p = &mut pose.0;
        // Heading accumulates 1.5 turns per jump (so the next jump starts backwards,
        // as after a skater's landing).
        let spin = ramp(u, t_off - 0.05, land + 0.05);
        p[q::HEADING] = self.heading + dir * TAU * turns * (n + spin);
        let prep = smooth((u - t_prep) / 0.3) * (1.0 - smooth((u - t_off) / 0.08));
        let stance_s = 0.3 * prep;
        // Free leg swings up at take-off.
        let swing = smooth((u - t_prep - 0.15) / 0.25) * (1.0 - smooth((u - land + 0.1) / 0.15));
        let (r, l) = if cw { (true, false) } else { (false, true) };
        let takeoff_leg = if u < land { (r, l) } else { (!r, !l) };
        let landing = if u >= land {
            0.35 * smooth((u - land) / 0.15) * (1.0 - smooth((u - land - 0.3) / 0.6))
        } else {
            0.0
        };
        Self::crouch(p, stance_s + landing, takeoff_leg.0, takeoff_leg.1, 0.0);
        Self::free_leg(p, tb, 80.0 * swing, 90.0 * swing, 1.0);
        // After landing, the take-off leg extends backwards.
        let back = smooth((u - land) / 0.2) * (1.0 - smooth((u - land - 1.2) / 0.6));
        p[q::HIP_FLEX_R + lb] += -d(25.0) * back;
        p[q::HIP_ADD_R + lb] += -d(20.0) * back;
        Self::arms_in(
            p,
            smooth((u - t_off + 0.1) / 0.15) * (1.0 - smooth((u - land) / 0.3)),
        );
        let open = 1.0 - smooth((u - t_prep) / 0.3) + smooth((u - land) / 0.3);
        p[q::ARM_ADD_R] -= d(50.0) * open.min(1.0);
        p[q::ARM_ADD_L] -= d(50.0) * open.min(1.0);
        p[q::LIFT] = Self::flight(u, t_off, tf);
        if p[q::LIFT] > 0.0 {
            p[q::ANCHOR] = 0.0;
            let (s, c) = (self.heading + dir * TAU * turns * n).sin_cos();
            let vf = 0.6 + 0.6 * v[1];
            p[q::VEL_X] = vf * c;
            p[q::VEL_Z] = -vf * s;
        }
        self.breath(t, pose);
    }

    /// A pseudo-random number in [0, 1) drawn from the trial's values (`k` picks which):
    /// the tasks that need more than [`Motion::v`]'s 16 use it.
    fn extra(&self, k: usize) -> f64 {
        let x = self.v[k % 16] * (7919.0 + 104.729 * k as f64) + 0.618_034 * k as f64;
        x.fract()
    }

    /// Standing (the legs and trunk as in [`Motion::stand`]) with one or both arms moving
    /// smoothly through most of their range: shoulder flexion -40 to 170 degrees,
    /// abduction 0 to 120, rotation +-50, the elbow 0 to 140, forearm rotation; each a
    /// sum of two sines of 0.2-1.4 Hz about a drawn centre, and the trunk turning up to
    /// 30 degrees with the leading arm (punches, reaches, throws and waves in between).
    fn arms(&self, t: f64, pose: &mut Pose) {
        self.stand(t, pose);
        let p = &mut pose.0;
        let wave = |k: usize, t: f64| -> f64 {
            let f1 = 0.2 + 1.2 * self.extra(k);
            let f2 = 0.2 + 1.2 * self.extra(k + 1);
            let (a, b) = (self.extra(k + 2) * TAU, self.extra(k + 3) * TAU);
            0.6 * (TAU * f1 * self.speed * t + a).sin()
                + 0.4 * (TAU * f2 * self.speed * t + b).sin()
        };
        let sides: &[(usize, usize)] = match self.side {
            Side::Right => &[(0, 0)],
            Side::Left => &[(1, 8)],
            Side::Both => &[(0, 0), (1, 8)],
        };
        for &(s, k0) in sides {
            let k = 20 + 40 * s;
            let (flex, add, rot, elbow, pro) = if s == 0 {
                (
                    q::ARM_FLEX_R,
                    q::ARM_ADD_R,
                    q::ARM_ROT_R,
                    q::ELBOW_R,
                    q::PRO_SUP_R,
                )
            } else {
                (
                    q::ARM_FLEX_L,
                    q::ARM_ADD_L,
                    q::ARM_ROT_L,
                    q::ELBOW_L,
                    q::PRO_SUP_L,
                )
            };
            let centre = |j: usize, lo: f64, hi: f64| lo + (hi - lo) * self.extra(k + k0 + j);
            p[flex] = d(centre(0, 10.0, 80.0) + centre(1, 40.0, 90.0) * wave(k, t))
                .clamp(d(-40.0), d(170.0));
            p[add] = -d(centre(2, 10.0, 60.0) + centre(3, 10.0, 60.0) * wave(k + 4, t))
                .clamp(0.0, d(120.0));
            p[rot] = d(centre(4, 10.0, 50.0) * wave(k + 8, t));
            p[elbow] = d(centre(5, 40.0, 90.0) + 60.0 * wave(k + 12, t)).clamp(0.0, d(140.0));
            p[pro] = d(centre(6, 20.0, 80.0) + 40.0 * wave(k + 16, t));
        }
        let lead = if self.side == Side::Left { -1.0 } else { 1.0 };
        p[q::LUMBAR_ROT] += lead * d(30.0 * self.extra(90)) * wave(92, t);
        p[q::LUMBAR_BEND] += d(10.0 * self.extra(91)) * wave(96, t);
    }

    fn pirouette(&self, t: f64, pose: &mut Pose) {
        let v = &self.v;
        let cw = self.side == Side::Left;
        // Spin on the left foot (counter-clockwise) or the right (clockwise).
        let fb = if cw { q::LEG_L } else { 0 };
        let n = (t / self.period).floor();
        let u = t - n * self.period;
        let t_in = 1.0;
        let spin_len = (self.period - 2.2).max(1.0);
        let rev = (1.5 + 1.5 * v[0]) * self.speed;
        let dir = if cw { -1.0 } else { 1.0 };
        // Angular speed ramps up in 0.4 s, decays over the last third.
        let spin_t = |x: f64| -> f64 {
            let x = x.clamp(0.0, spin_len);
            let up = 0.4;
            let decay = spin_len / 3.0;
            // Integral of a trapezoid profile (revolutions).
            let a = if x < up {
                0.5 * x * x / up
            } else {
                0.5 * up + (x - up)
            };
            let start_decay = spin_len - decay;
            if x > start_decay {
                let y = x - start_decay;
                a - 0.5 * y * y / decay
            } else {
                a
            }
        };
        let full = spin_t(spin_len);
        let turns = rev * (n * full + spin_t(u - t_in));
        let p = &mut pose.0;
        p[q::HEADING] = self.heading + dir * TAU * turns
            - dir * d(30.0) * ramp(u, 0.3, t_in) * (1.0 - ramp(u, t_in, t_in + 0.3));
        let w = ramp(u, t_in - 0.3, t_in) * (1.0 - ramp(u, t_in + spin_len, t_in + spin_len + 0.5));
        Self::free_leg(p, fb, 45.0 + 30.0 * v[1], 90.0, w);
        p[q::HIP_ROT_R + fb] += d(35.0) * w;
        p[q::HIP_ADD_R + fb] -= d(20.0) * w;
        Self::arms_in(p, w);
        let open = ramp(u, 0.2, t_in - 0.3)
            * (1.0 - w)
            * (1.0 - ramp(u, t_in + spin_len + 0.5, self.period - 0.1));
        p[q::ARM_ADD_R] -= d(60.0) * open;
        p[q::ARM_ADD_L] -= d(60.0) * open;
        self.breath(t, pose);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn gait_fourier_matches_the_cycle() {
        // The fitted right hip flexion at heel strike is ~24.6 degrees (normal.mot row 0).
        let h = harmonics(0.0);
        let hf = series(&GAIT_HIP_FLEX, &h, false).to_degrees();
        assert!((hf - 24.6).abs() < 0.5, "{hf}");
        // The left leg is half a cycle later: at phase 0 it is in late stance (extended).
        let hl = series(&GAIT_HIP_FLEX, &h, true).to_degrees();
        assert!(hl < -5.0, "{hl}");
        let k = series(&GAIT_KNEE, &harmonics(0.7 * TAU), false).to_degrees();
        assert!(k < -50.0, "knee in swing {k}");
    }

    #[test]
    fn every_task_gives_finite_poses() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for task in crate::config::TASKS
            .into_iter()
            .chain(crate::config::FLOOR_TASKS)
        {
            for side in [Side::Left, Side::Right, Side::Both] {
                let m = Motion::new(task, side, None, &mut rng);
                let mut p = Pose::default();
                for i in 0..400 {
                    m.pose(i as f64 * 0.05, &mut p);
                    assert!(p.0.iter().all(|x| x.is_finite()), "{task:?}");
                    assert!(
                        p.0[q::LIFT] >= 0.0 && p.0[q::LIFT] < 0.8,
                        "{task:?} lift {}",
                        p.0[q::LIFT]
                    );
                }
            }
        }
    }
}
