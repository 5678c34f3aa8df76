//! Stage 2, the kinematics: the body model at key frames (skin motion included), put on
//! the floor without slipping, with stance feet held still. No random draws.

use crate::body::{self, q, seg, Frame, Pose, N_SEG};
use crate::config::{SynthConfig, Task};
use crate::landmarks::Region;
use crate::markers::Placed;
use crate::math::{self, V3};

use super::interp::Interp;
use super::scene::Scene;

/// Contact points of a foot in the calcaneus (heel, ball) and toes frames.
const HEEL: V3 = [0.005, -0.01, 0.0];
const BALL: V3 = [0.17, -0.01, 0.0];
const TIP: V3 = [0.055, -0.005, 0.0];

/// Height (mm) under which a foot contact point counts as on the floor.
const FLAT_MM: f64 = 30.0;

/// Height (m) of a marker's centre above the floor when it rests on it (a 14 mm marker).
const RESTING_M: f64 = 0.007;

/// Height (mm) under which a marker other than a foot's is buried under the body lying,
/// kneeling or sitting on it: the cameras cannot see it.
const BURIED_MM: f32 = 30.0;

/// The clean marker positions at the key frames, and the key timing that maps them to
/// the trial's frames.
pub(super) struct KeyPostures {
    /// Key x marker x 3, mm, lab axes.
    pub keys: Vec<f32>,
    /// Key x marker: a foot marker near the floor (for occlusion).
    pub low: Vec<bool>,
    /// Key x marker: a marker other than a foot's at the floor, under the body (hidden).
    pub buried: Vec<bool>,
    /// Markers per key.
    pub m: usize,
    /// Number of keys.
    pub nkeys: usize,
    /// Key rate (Hz): the trial rate when `exact`.
    pub kr: f64,
    /// One key per frame (the key rate is at least the trial rate).
    pub exact: bool,
    /// Time (s) of the first key: one key before the trial's start unless `exact`.
    pub t_first: f64,
    /// The trial's rate (Hz).
    pub rate: f64,
    /// The trial's frames.
    pub frames: usize,
}

impl KeyPostures {
    /// Runs the body model of `scene` at every key frame: spins (axel, pirouette) at
    /// twice `cfg.kinematic_rate`, every other task at that rate, and one key per frame
    /// when that is at least the trial's rate (else four keys more than the trial
    /// spans, for the interpolation).
    pub fn compute(cfg: &SynthConfig, scene: &Scene) -> KeyPostures {
        let (frames, rate, m) = (scene.frames, scene.rate, scene.markers());
        let duration = (frames - 1) as f64 / rate;
        // Spins change marker directions fastest: twice the key rate.
        let key_rate = if matches!(scene.task, Task::Axel | Task::Pirouette) {
            2.0 * cfg.kinematic_rate
        } else {
            cfg.kinematic_rate
        };
        let exact = key_rate >= rate;
        let kr = if exact { rate } else { key_rate };
        let nkeys = if exact {
            frames
        } else {
            (duration * kr).floor() as usize + 4
        };
        let t_first = if exact { 0.0 } else { -1.0 / kr };
        let mut k = KeyPostures {
            keys: vec![0f32; nkeys * m * 3],
            low: vec![false; nkeys * m],
            buried: vec![false; nkeys * m],
            m,
            nkeys,
            kr,
            exact,
            t_first,
            rate,
            frames,
        };
        k.run(scene);
        k
    }

    /// The key nearest to frame `f`.
    pub fn key_of(&self, f: usize) -> usize {
        let k = ((f as f64 / self.rate - self.t_first) * self.kr).round() as usize;
        k.min(self.nkeys.saturating_sub(1))
    }

    /// The frame nearest to key `k` (clamped to the trial).
    pub fn frame_of(&self, k: usize) -> usize {
        let t = self.t_first + k as f64 / self.kr;
        ((t * self.rate).round().max(0.0) as usize).min(self.frames.saturating_sub(1))
    }

    /// The interpolation of these keys at the trial's frames.
    pub fn interp(&self) -> Interp<'_> {
        Interp {
            keys: &self.keys,
            kw: self.m * 3,
            exact: self.exact,
            t_first: self.t_first,
            kr: self.kr,
            rate: self.rate,
        }
    }

    /// Contact, no-slip anchoring, markers with skin motion, lab axes: fills `keys` and
    /// `low`.
    ///
    /// The postures are independent of each other once the pelvis is put at the origin,
    /// so they are evaluated in parallel (rayon); the anchoring that places the body on
    /// the floor is a translation per key, found in a sequential pass and then added.
    /// The result does not depend on the number of threads.
    fn run(&mut self, scene: &Scene) {
        let contact = self.postures_at_origin(scene);
        let flat = self.anchor(scene, &contact);
        lock_flat_feet(&scene.placed, &flat, &mut self.keys);
    }

    /// Phase 1 (parallel): every key's markers with the pelvis at the origin into
    /// `keys`, and what the anchoring needs of that posture.
    fn postures_at_origin(&mut self, scene: &Scene) -> Vec<KeyContact> {
        use rayon::prelude::*;
        let (body, motion, placed, z_up) = (&scene.body, &scene.motion, &scene.placed, scene.z_up);
        let m = self.m;
        let (t_first, dt) = (self.t_first, 1.0 / self.kr);
        let feet = [
            (seg::CALCN_R, HEEL),
            (seg::CALCN_R, BALL),
            (seg::TOES_R, TIP),
            (seg::CALCN_L, HEEL),
            (seg::CALCN_L, body::mirror_point(BALL)),
            (seg::TOES_L, TIP),
        ];
        // Without markers the keys hold no posture, and there is nothing to anchor.
        let nkeys = if m == 0 { 0 } else { self.nkeys };
        let mut contact = vec![KeyContact::default(); nkeys];
        self.keys
            .par_chunks_mut(3 * m.max(1))
            .zip(contact.par_iter_mut())
            .enumerate()
            .with_min_len(32)
            .for_each(|(k, (out, kc))| {
                let mut pose = Pose::default();
                let mut fr = [Frame::default(); N_SEG];
                motion.pose(t_first + k as f64 * dt, &mut pose);
                let p = &mut pose.0;
                p[q::PELVIS_TX] = 0.0;
                p[q::PELVIS_TY] = 0.0;
                p[q::PELVIS_TZ] = 0.0;
                body.forward(&pose, &mut fr);
                let p = &pose.0;
                for (c, (s, loc)) in kc.cp.iter_mut().zip(feet.iter()) {
                    *c = fr[*s].apply([
                        loc[0] * body.scale[*s][0],
                        loc[1] * body.scale[*s][1],
                        loc[2],
                    ]);
                }
                kc.floor = [p[q::FLOOR_R], p[q::FLOOR_L]];
                kc.lift = p[q::LIFT];
                kc.anchor = p[q::ANCHOR];
                kc.vel = [p[q::VEL_X], p[q::VEL_Z]];
                let breath = p[q::BREATH];
                kc.lowest = (f64::INFINITY, usize::MAX, [0.0; 3]);
                for (j, (mk, o)) in placed.iter().zip(out.chunks_exact_mut(3)).enumerate() {
                    let qv = p[mk.sta_coord];
                    let mut l = mk.local;
                    for (c, lc) in l.iter_mut().enumerate() {
                        *lc +=
                            mk.sta_lin[c] * qv + mk.sta_quad[c] * qv * qv + mk.breath[c] * breath;
                    }
                    let g = fr[mk.segment].apply(l);
                    if g[1] < kc.lowest.0 {
                        kc.lowest = (g[1], j, g);
                    }
                    o.copy_from_slice(&to_lab(g, z_up));
                }
            });
        contact
    }

    /// Phase 2 (sequential): contact, no-slip anchoring and rate limits give each key's
    /// translation; markers are moved by it and `low` is set. Returns per key whether
    /// the right heel, right ball, left heel, left ball are flat on the floor.
    fn anchor(&mut self, scene: &Scene, contact: &[KeyContact]) -> Vec<[bool; 4]> {
        let (placed, z_up) = (&scene.placed, scene.z_up);
        let m = self.m;
        let dt = 1.0 / self.kr;
        let mut pos = scene.start; // pelvis x, z (OpenSim ground)
        let mut prev: Option<[V3; 6]> = None;
        let mut vel = [0.0f64; 2];
        let mut prev_dy: Option<f64> = None;
        // The marker the body rested on at the last key, and where (lowest-marker mode).
        let mut rest: Option<(usize, V3)> = None;
        let up = if z_up { 2 } else { 1 };
        let mut flat = vec![[false; 4]; self.nkeys];
        for (k, kc) in contact.iter().enumerate() {
            let mut cp = kc.cp;
            for c in cp.iter_mut() {
                c[0] += pos[0];
                c[2] += pos[1];
            }
            // Lowest point of each foot relative to its floor.
            let mut best = (f64::INFINITY, 0usize);
            for (i, c) in cp.iter().enumerate() {
                let r = c[1] - kc.floor[i / 3];
                if r < best.0 {
                    best = (r, i);
                }
            }
            let on_lowest = kc.anchor > 1.5;
            let mut dy = kc.lift - best.0;
            let mut dxz = [0.0, 0.0];
            let anchored = kc.anchor > 0.5 && kc.lift <= 1e-4;
            if on_lowest {
                // The lowest of the feet's contact points and the markers' surfaces
                // rests on the floor; the marker it is stays where it is (no slip).
                let (y, j, g) = kc.lowest;
                let low = best.0.min(y - RESTING_M);
                dy = kc.lift - low;
                let at = [g[0] + pos[0], g[1], g[2] + pos[1]];
                if let Some((_, pat)) = rest.filter(|r| r.0 == j && prev.is_some()) {
                    dxz = [pat[0] - at[0], pat[2] - at[2]];
                }
                rest = Some((j, [at[0] + dxz[0], at[1], at[2] + dxz[1]]));
            } else if let Some(pr) = prev {
                if anchored {
                    // The supporting point: low, and still on the ground (small
                    // displacement when the body moves on at the current velocity), so
                    // that a swinging foot brushing the floor does not become the anchor.
                    let mut a = best.1;
                    let mut score = f64::INFINITY;
                    for (i, c) in cp.iter().enumerate() {
                        let gx = c[0] + vel[0] * dt - pr[i][0];
                        let gz = c[2] + vel[1] * dt - pr[i][2];
                        let sc =
                            (c[1] - kc.floor[i / 3] - best.0) + 0.5 * (gx * gx + gz * gz).sqrt();
                        if sc < score {
                            score = sc;
                            a = i;
                        }
                    }
                    dxz = [pr[a][0] - cp[a][0], pr[a][2] - cp[a][2]];
                    let inst = [dxz[0] / dt, dxz[1] / dt];
                    // Velocity estimate for later flight phases (moving average, 0.1 s).
                    let w = (dt / 0.1).min(1.0);
                    vel = [
                        vel[0] + w * (inst[0] - vel[0]),
                        vel[1] + w * (inst[1] - vel[1]),
                    ];
                } else {
                    let v = if kc.vel[0] != 0.0 || kc.vel[1] != 0.0 {
                        kc.vel
                    } else {
                        vel
                    };
                    dxz = [v[0] * dt, v[1] * dt];
                }
            }
            // Rate limits (contact changes between key postures must not teleport the
            // body): 3 m/s vertically while supported, 7 m/s horizontally.
            let dy = match prev_dy {
                Some(py) if anchored => {
                    let lim = 3.0 * dt;
                    py + (dy - py).clamp(-lim, lim)
                }
                _ => dy,
            };
            prev_dy = Some(dy);
            let hl = (dxz[0] * dxz[0] + dxz[1] * dxz[1]).sqrt();
            if hl > 7.0 * dt {
                let f = 7.0 * dt / hl;
                dxz = [dxz[0] * f, dxz[1] * f];
            }
            let shift = [dxz[0], dy, dxz[1]];
            for c in cp.iter_mut() {
                *c = math::add(*c, shift);
            }
            prev = Some(cp);
            pos = [pos[0] + dxz[0], pos[1] + dxz[1]];
            for (i, fl) in flat[k].iter_mut().enumerate() {
                let (side, point) = (i / 2, i % 2);
                // On the lowest marker the body is held by it, not by its feet.
                *fl = anchored
                    && !on_lowest
                    && cp[side * 3 + point][1] - kc.floor[side] < FLAT_MM * 1e-3;
            }
            let t = to_lab([pos[0], dy, pos[1]], z_up);
            let out = &mut self.keys[k * m * 3..(k + 1) * m * 3];
            for (((o, mk), lw), bu) in out
                .chunks_exact_mut(3)
                .zip(placed)
                .zip(&mut self.low[k * m..(k + 1) * m])
                .zip(&mut self.buried[k * m..(k + 1) * m])
            {
                o[0] += t[0];
                o[1] += t[1];
                o[2] += t[2];
                let foot = mk.region == Region::Foot;
                *lw = foot && o[up] < 80.0;
                *bu = !foot && o[up] < BURIED_MM;
            }
        }
        flat
    }
}

/// What the anchoring pass needs of one key posture evaluated at the origin.
#[derive(Clone, Copy, Default)]
struct KeyContact {
    /// Foot contact points (heel, ball, toe tip; right then left), pelvis at the origin.
    cp: [V3; 6],
    floor: [f64; 2],
    lift: f64,
    anchor: f64,
    vel: [f64; 2],
    /// The lowest marker centre, pelvis at the origin: height (m), marker, position.
    lowest: (f64, usize, V3),
}

/// Lab axes of an OpenSim-frame vector (metres in, mm out).
#[inline]
fn to_lab(g: V3, z_up: bool) -> [f32; 3] {
    let lab = if z_up { [g[0], -g[2], g[1]] } else { g };
    [
        (lab[0] * 1000.0) as f32,
        (lab[1] * 1000.0) as f32,
        (lab[2] * 1000.0) as f32,
    ]
}

/// Stance locking. The joint-angle templates do not keep a foot on the floor exactly
/// still, so while a foot's heel (or ball) is on the floor for at least 3 keys, the
/// markers of that foot near it (calcaneus markers behind mid-foot follow the heel, the
/// other calcaneus and all toe markers the ball) are pulled to their position at the
/// middle of that contact, with smooth ramps at both ends (a third of it, at most 3
/// keys): a real stance foot is still to within the measurement noise.
fn lock_flat_feet(placed: &[Placed], flat: &[[bool; 4]], keys: &mut [f32]) {
    let m = placed.len();
    let nk = flat.len();
    for (j, mk) in placed.iter().enumerate() {
        let side = match mk.segment {
            s if s == seg::CALCN_R || s == seg::TOES_R => 0,
            s if s == seg::CALCN_L || s == seg::TOES_L => 1,
            _ => continue,
        };
        let heel = (mk.segment == seg::CALCN_R || mk.segment == seg::CALCN_L) && mk.local[0] < 0.09;
        let flag = side * 2 + if heel { 0 } else { 1 };
        let o = j * 3;
        let mut k = 0;
        while k < nk {
            if !flat[k][flag] {
                k += 1;
                continue;
            }
            let k0 = k;
            while k < nk && flat[k][flag] {
                k += 1;
            }
            let k1 = k; // exclusive
            let len = k1 - k0;
            if len < 3 {
                continue;
            }
            let mid = (k0 + len / 2) * m * 3 + o;
            let target = [keys[mid], keys[mid + 1], keys[mid + 2]];
            let ramp = (len / 3).clamp(1, 3) as f32;
            for kk in k0..k1 {
                let edge = ((kk - k0 + 1) as f32).min((k1 - kk) as f32);
                let x = (edge / (ramp + 1.0)).min(1.0);
                let w = x * x * (3.0 - 2.0 * x);
                let at = kk * m * 3 + o;
                for c in 0..3 {
                    keys[at + c] += w * (target[c] - keys[at + c]);
                }
            }
        }
    }
}
