//! The body-aligned frame of [`crate::config::Variant::Body`]: vertical axis detected from
//! the trial, heading from the marker cloud's horizontal motion.
//!
//! - Up: with [`Vertical::Auto`], the lab axis along which the marker cloud is most
//!   spread out within a frame (mean over frames of the per-frame median absolute
//!   deviation from the median, which a minority of far-away extraneous points does not
//!   move; a body is taller than it is wide or deep), signed towards the side of the
//!   cloud's mean coordinate (markers are above a floor at 0). Z-up and Y-up labs both
//!   work.
//! - Heading: the cloud's horizontal velocity per frame (mean displacement of the points
//!   visible in both frames, so points appearing or vanishing do not move it), averaged
//!   over ±0.5 s; with [`crate::config::Variant::Body`], where its speed is at least
//!   `heading_min_speed` m/s, forward is its direction (the upright and local variants
//!   never take a heading from it). Frames where the cloud is (nearly) still take the nearest moving frame's
//!   heading; a trial that never moves (treadmill, static trial) uses the first
//!   horizontal lab axis (X for Z-up and Y-up labs, Y for X-up) as forward.
//! - Left = up x forward; body coordinates of a vector d are (d.forward, d.left, d.up).
//! - Floor: each frame's low height is the up coordinate of the visible point at the 10 %
//!   quantile (the lowest when fewer than ten are visible); the floor under a frame is
//!   the median of the low heights over the whole trial, unless their median over the
//!   [`crate::config::FeatureConfig::floor_window_s`] centred on the frame differs from it
//!   by at least [`crate::config::FeatureConfig::floor_min_change_m`] (a stair's riser):
//!   then that median. So a few points below the floor (a stray reconstruction, a
//!   lab-origin marker), a flight phase or a body rolling on the floor do not move it,
//!   and a subject walking down stairs or a ramp keeps the floor under their feet.
//!   It is the level of the foot markers, not the floor plane itself, and is used by
//!   [`crate::config::FeatureConfig::own_height`].
//! - Motion: per frame, the unit direction of the same ±0.5 s mean horizontal velocity
//!   where its speed is at least [`FACING_MIN_SPEED`] m/s, else the zero vector (not
//!   filled from other frames). It is where a walking or running subject faces, and
//!   is used by [`crate::config::FeatureConfig::facing`] whatever the heading threshold.

use ndarray::Array3;

use crate::config::{FeatureConfig, Vertical};

/// Per-frame body-aligned axes of a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyFrame {
    /// Index of the lab axis that points up (0 = X, 1 = Y, 2 = Z).
    pub up_axis: usize,
    /// +1 when the positive lab axis points up, -1 when the negative one does.
    pub up_sign: f64,
    /// Unit horizontal forward direction per frame, in lab coordinates.
    pub forward: Vec<[f64; 3]>,
    /// Whether any frame had enough motion to define the heading.
    pub moving: bool,
    /// Floor level along the up vector over the whole trial, metres (the median of every
    /// frame's low height, module docs); 0 when no frame has a visible point.
    pub floor: f64,
    /// Floor level under each frame along the up vector, metres (module docs): the
    /// median of the low heights over `floor_window_s` centred on the frame where that
    /// is at least `floor_min_change_m` from [`BodyFrame::floor`], else that level (on
    /// every frame when the window is 0).
    pub floors: Vec<f64>,
    /// Per frame, the unit horizontal direction of the cloud's motion where its speed is
    /// at least [`FACING_MIN_SPEED`], else `[0, 0, 0]` (module docs).
    pub motion: Vec<[f64; 3]>,
}

/// Slowest horizontal speed of the marker cloud, in metres per second, whose direction
/// [`BodyFrame::motion`] records (a slow walk is about 0.5 m/s; sway while standing is
/// far below this).
pub const FACING_MIN_SPEED: f64 = 0.2;

impl BodyFrame {
    /// The unit up vector.
    pub fn up(&self) -> [f64; 3] {
        let mut u = [0.0; 3];
        u[self.up_axis] = self.up_sign;
        u
    }

    /// Detects the frame from positions in metres (frames x points x 3, NaN = missing).
    pub fn detect(pts: &Array3<f64>, rate: f64, cfg: &FeatureConfig) -> BodyFrame {
        let (nf, np) = (pts.shape()[0], pts.shape()[1]);
        let vis = |f: usize, p: usize| pts[[f, p, 0]].is_finite();
        // Vertical axis.
        let (up_axis, up_sign) = match cfg.vertical {
            Vertical::X => (0, 1.0),
            Vertical::Y => (1, 1.0),
            Vertical::Z => (2, 1.0),
            Vertical::Auto => {
                // Per frame and axis, the median absolute deviation of the visible points
                // from their median: robust to a minority of far-away points (extraneous
                // markers, a second person's few markers), which made the standard
                // deviation pick a horizontal axis in a quarter of the synthetic trials.
                let mut spread = [0.0f64; 3];
                let mut mean = [0.0f64; 3];
                let mut nmean = 0usize;
                let mut col: Vec<f64> = Vec::with_capacity(np);
                for f in 0..nf {
                    for (c, sp) in spread.iter_mut().enumerate() {
                        col.clear();
                        col.extend((0..np).filter(|&p| vis(f, p)).map(|p| pts[[f, p, c]]));
                        if col.len() < 2 {
                            break;
                        }
                        mean[c] += col.iter().sum::<f64>();
                        if c == 0 {
                            nmean += col.len();
                        }
                        let med = median(&mut col);
                        for v in col.iter_mut() {
                            *v = (*v - med).abs();
                        }
                        *sp += median(&mut col);
                    }
                }
                let mut axis = 2;
                for c in [1usize, 0] {
                    if spread[c] > spread[axis] {
                        axis = c;
                    }
                }
                let sign = if nmean > 0 && mean[axis] < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                (axis, sign)
            }
        };
        let h1 = (up_axis + 1) % 3;
        let h2 = (up_axis + 2) % 3;
        // Cloud horizontal velocity per frame (m/s when rate is valid, else m/frame).
        let r = if rate.is_finite() && rate > 0.0 {
            rate
        } else {
            1.0
        };
        let mut vx = vec![0.0f64; nf + 1];
        let mut vy = vec![0.0f64; nf + 1];
        let mut w = vec![0.0f64; nf + 1];
        for f in 0..nf {
            let (mut a, mut b, mut n) = (0.0, 0.0, 0usize);
            if f > 0 {
                for p in 0..np {
                    if vis(f, p) && vis(f - 1, p) {
                        a += pts[[f, p, h1]] - pts[[f - 1, p, h1]];
                        b += pts[[f, p, h2]] - pts[[f - 1, p, h2]];
                        n += 1;
                    }
                }
            }
            let (ma, mb, wf) = if n > 0 {
                (a / n as f64 * r, b / n as f64 * r, 1.0)
            } else {
                (0.0, 0.0, 0.0)
            };
            vx[f + 1] = vx[f] + ma;
            vy[f + 1] = vy[f] + mb;
            w[f + 1] = w[f] + wf;
        }
        let half = ((0.5 * r).round() as usize).max(1);
        let heading_speed = cfg.variant.heading_speed(cfg.heading_min_speed);
        let mut fwd: Vec<Option<[f64; 2]>> = vec![None; nf];
        let mut motion = vec![[0.0f64; 3]; nf];
        for (f, (slot, mo)) in fwd.iter_mut().zip(motion.iter_mut()).enumerate() {
            let a = f.saturating_sub(half);
            let b = (f + half + 1).min(nf);
            let n = w[b] - w[a];
            if n > 0.0 {
                let (x, y) = ((vx[b] - vx[a]) / n, (vy[b] - vy[a]) / n);
                let s = (x * x + y * y).sqrt();
                if heading_speed.is_some_and(|min| s >= min) && s > 0.0 {
                    *slot = Some([x / s, y / s]);
                }
                if s >= FACING_MIN_SPEED {
                    mo[h1] = x / s;
                    mo[h2] = y / s;
                }
            }
        }
        let moving = fwd.iter().any(|v| v.is_some());
        // Fill still frames from the nearest moving frame (forward, then backward).
        let mut last = None;
        for v in fwd.iter_mut() {
            match v {
                Some(x) => last = Some(*x),
                None => *v = last,
            }
        }
        let mut next = None;
        for v in fwd.iter_mut().rev() {
            match v {
                Some(x) => next = Some(*x),
                None => *v = next,
            }
        }
        let forward = fwd
            .into_iter()
            .map(|v| {
                let [a, b] = v.unwrap_or([1.0, 0.0]);
                let mut out = [0.0; 3];
                out[h1] = a;
                out[h2] = b;
                out
            })
            .collect();
        // Without a valid rate the window has no length in frames: one level.
        let half_frames = if rate.is_finite() && rate > 0.0 {
            (0.5 * cfg.floor_window_s * rate).round()
        } else {
            0.0
        };
        let (floor, floors) = floor_levels(
            pts,
            up_axis,
            up_sign,
            half_frames as usize,
            cfg.floor_min_change_m,
        );
        BodyFrame {
            up_axis,
            up_sign,
            forward,
            moving,
            floor,
            floors,
            motion,
        }
    }

    /// The floor level under frame `f` ([`BodyFrame::floors`]; the trial's level outside
    /// the trial).
    pub fn floor_at(&self, f: usize) -> f64 {
        self.floors.get(f).copied().unwrap_or(self.floor)
    }

    /// Whether frame `f` has no direction of motion (zero [`BodyFrame::motion`]; false
    /// outside the trial).
    pub fn is_still(&self, f: usize) -> bool {
        self.motion.get(f).is_some_and(|m| *m == [0.0; 3])
    }

    /// Gives every frame without a direction of motion ([`BodyFrame::is_still`]) the
    /// horizontal part of `dir`, normalised: where a still subject faces, from
    /// [`crate::facing::facing_from_labels`]. Returns how many frames were filled;
    /// nothing changes when `dir` has no horizontal part.
    pub fn fill_still(&mut self, dir: [f64; 3]) -> usize {
        let up = self.up();
        let u = dir[0] * up[0] + dir[1] * up[1] + dir[2] * up[2];
        let h = [dir[0] - u * up[0], dir[1] - u * up[1], dir[2] - u * up[2]];
        let n = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
        if !(n > 1e-9 && n.is_finite()) {
            return 0;
        }
        let mut filled = 0;
        for m in self.motion.iter_mut().filter(|m| **m == [0.0; 3]) {
            *m = [h[0] / n, h[1] / n, h[2] / n];
            filled += 1;
        }
        filled
    }

    /// The mean of [`BodyFrame::motion`] over frames `first..=last`: the direction the
    /// subject moves in, shorter than 1 by the share of frames without motion (and where
    /// the direction turns), zero when it does not move at all.
    pub fn mean_motion(&self, first: usize, last: usize) -> [f64; 3] {
        let mut m = [0.0f64; 3];
        let mut n = 0usize;
        for v in self.motion.iter().take(last + 1).skip(first) {
            for c in 0..3 {
                m[c] += v[c];
            }
            n += 1;
        }
        if n > 0 {
            for v in m.iter_mut() {
                *v /= n as f64;
            }
        }
        m
    }

    /// The (forward, left, up) unit axes averaged over frames `first..=last` (the
    /// forward direction is the normalised mean of the per-frame directions).
    pub fn axes(&self, first: usize, last: usize) -> [[f64; 3]; 3] {
        let up = self.up();
        let mut f = [0.0f64; 3];
        for v in self.forward.iter().take(last + 1).skip(first) {
            for c in 0..3 {
                f[c] += v[c];
            }
        }
        let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        if n > 1e-12 {
            for v in f.iter_mut() {
                *v /= n;
            }
        } else {
            f = [0.0; 3];
            f[(self.up_axis + 1) % 3] = 1.0;
        }
        let left = cross(up, f);
        [f, left, up]
    }
}

/// Most low heights a frame's floor is the median of: a longer window is sampled evenly,
/// so the cost per frame stays bounded at high rates.
const FLOOR_SAMPLES: usize = 64;

/// Floor levels (module docs): the median over frames of the 10 % quantile of the
/// visible points' heights along `up_sign` x axis `up_axis`, and per frame the median of
/// those heights over the frames within `half` of it where it differs from the trial's
/// level by at least `min_change` metres, else the trial's level (every frame gets the
/// trial's level when `half` is 0 or no frame within `half` has a visible point).
fn floor_levels(
    pts: &Array3<f64>,
    up_axis: usize,
    up_sign: f64,
    half: usize,
    min_change: f64,
) -> (f64, Vec<f64>) {
    let (nf, np) = (pts.shape()[0], pts.shape()[1]);
    let mut col: Vec<f64> = Vec::with_capacity(np);
    let mut lows: Vec<Option<f64>> = vec![None; nf];
    for (f, low) in lows.iter_mut().enumerate() {
        col.clear();
        col.extend(
            (0..np)
                .filter(|&p| pts[[f, p, 0]].is_finite())
                .map(|p| up_sign * pts[[f, p, up_axis]]),
        );
        if col.is_empty() {
            continue;
        }
        let k = col.len() / 10;
        let (_, l, _) = col.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
        *low = Some(*l);
    }
    let mut all: Vec<f64> = lows.iter().flatten().copied().collect();
    let floor = if all.is_empty() {
        0.0
    } else {
        median(&mut all)
    };
    if half == 0 {
        return (floor, vec![floor; nf]);
    }
    let stride = ((2 * half + 1) / FLOOR_SAMPLES).max(1);
    let mut window: Vec<f64> = Vec::with_capacity(FLOOR_SAMPLES + 2);
    let floors = (0..nf)
        .map(|f| {
            window.clear();
            let (a, b) = (f.saturating_sub(half), (f + half).min(nf.saturating_sub(1)));
            window.extend((a..=b).step_by(stride).filter_map(|g| lows[g]));
            if window.is_empty() {
                return floor;
            }
            let level = median(&mut window);
            if (level - floor).abs() >= min_change {
                level
            } else {
                floor
            }
        })
        .collect();
    (floor, floors)
}

/// The median of `v` (mean of the middle two for an even length); reorders `v`.
fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    let (_, m, _) = v.select_nth_unstable_by(n / 2, |a, b| a.total_cmp(b));
    let hi = *m;
    if n % 2 == 1 {
        return hi;
    }
    let lo = v[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lo + hi)
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3-point "body" 1.6 m tall walking at 1.2 m/s along `dir` in a lab with
    /// `up` as the vertical axis.
    fn walker(up: usize, dir: [f64; 2]) -> Array3<f64> {
        let nf = 200;
        let mut a = Array3::from_elem((nf, 3, 3), f64::NAN);
        let (h1, h2) = ((up + 1) % 3, (up + 2) % 3);
        for f in 0..nf {
            let t = f as f64 / 100.0;
            for (p, (dh, dl)) in [(0.1, 0.0), (1.0, 0.15), (1.6, -0.1)].iter().enumerate() {
                a[[f, p, up]] = *dh;
                a[[f, p, h1]] = 1.2 * t * dir[0] + dl * -dir[1];
                a[[f, p, h2]] = 1.2 * t * dir[1] + dl * dir[0];
            }
        }
        a
    }

    /// The default settings with the body variant (the one whose heading follows motion).
    fn body_cfg() -> FeatureConfig {
        FeatureConfig {
            variant: crate::config::Variant::Body,
            ..FeatureConfig::default()
        }
    }

    #[test]
    fn detects_z_up_and_y_up() {
        let cfg = body_cfg();
        for up in [1usize, 2] {
            let d = [0.6f64, 0.8];
            let b = BodyFrame::detect(&walker(up, d), 100.0, &cfg);
            assert_eq!(b.up_axis, up);
            assert_eq!(b.up_sign, 1.0);
            assert!(b.moving);
            let [f, l, u] = b.axes(10, 19);
            let (h1, h2) = ((up + 1) % 3, (up + 2) % 3);
            assert!((f[h1] - 0.6).abs() < 1e-9 && (f[h2] - 0.8).abs() < 1e-9);
            assert_eq!(u[up], 1.0);
            // left is perpendicular to both.
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            assert!(dot(l, f).abs() < 1e-12 && dot(l, u).abs() < 1e-12);
        }
    }

    /// Ten body points from 0 to 1.8 m on a Z-up body walking along X, with three far
    /// extraneous points 4-6 m away along Y (a second person's markers, objects): the
    /// standard deviation across points would call Y up; the median deviation does not.
    #[test]
    fn far_extraneous_points_do_not_tilt_the_vertical() {
        let nf = 100;
        let mut a = Array3::from_elem((nf, 13, 3), f64::NAN);
        for f in 0..nf {
            for p in 0..10 {
                a[[f, p, 0]] = 0.012 * f as f64 + 0.02 * (p % 3) as f64;
                a[[f, p, 1]] = 0.1 * ((p % 2) as f64 - 0.5);
                a[[f, p, 2]] = 0.2 * p as f64;
            }
            for (k, p) in (10..13).enumerate() {
                a[[f, p, 0]] = 1.0;
                a[[f, p, 1]] = 4.0 + k as f64;
                a[[f, p, 2]] = 1.0;
            }
        }
        let b = BodyFrame::detect(&a, 100.0, &body_cfg());
        assert_eq!((b.up_axis, b.up_sign), (2, 1.0));
    }

    /// A 12-point body standing on a floor that steps down 0.17 m every 0.5 s (stairs),
    /// its feet at the floor and the rest 0.3-1.7 m above them.
    fn on_stairs(rate: f64, frames: usize) -> Array3<f64> {
        let mut a = Array3::from_elem((frames, 12, 3), f64::NAN);
        for f in 0..frames {
            let t = f as f64 / rate;
            let floor = 1.0 - 0.17 * (t / 0.5).floor().min(5.0);
            for p in 0..12 {
                a[[f, p, 0]] = 0.6 * t + 0.01 * p as f64;
                a[[f, p, 1]] = 0.05 * (p % 3) as f64;
                a[[f, p, 2]] = floor + if p < 2 { 0.0 } else { 0.3 + 0.14 * p as f64 };
            }
        }
        a
    }

    #[test]
    fn floor_follows_stairs_within_its_window() {
        let cfg = body_cfg();
        let a = on_stairs(100.0, 600);
        let b = BodyFrame::detect(&a, 100.0, &cfg);
        assert_eq!(b.floors.len(), 600);
        // Well inside the flight the window's median lies within two risers of the feet;
        // after it (from 3 s, window of 4 s reaching back to 1 s) the floor has come down.
        for f in [150usize, 250] {
            let feet = a[[f, 0, 2]];
            assert!((b.floor_at(f) - feet).abs() <= 0.34 + 1e-9, "frame {f}");
        }
        assert!((b.floor_at(599) - 0.15).abs() < 0.2);
        assert!(b.floor_at(0) > b.floor_at(599) + 0.5);
        // One level for the trial with a window of 0.
        let flat = BodyFrame::detect(
            &a,
            100.0,
            &FeatureConfig {
                floor_window_s: 0.0,
                ..body_cfg()
            },
        );
        assert!(flat.floors.iter().all(|&f| f == flat.floor));
        // Without a rate the window has no length: one level too.
        let norate = BodyFrame::detect(&a, f64::NAN, &cfg);
        assert!(norate.floors.iter().all(|&f| f == norate.floor));
    }

    /// On a level floor the floor under every frame is the trial's, even through flight
    /// phases shorter than half the window (a run, a jump).
    #[test]
    fn flight_phases_do_not_lift_the_floor() {
        let mut a = walker(2, [1.0, 0.0]);
        for f in 0..a.shape()[0] {
            // 0.3 s flights every second, 0.2 m up.
            if (f % 100) < 30 {
                for p in 0..3 {
                    a[[f, p, 2]] += 0.2;
                }
            }
        }
        let b = BodyFrame::detect(&a, 100.0, &body_cfg());
        assert!(
            b.floors.iter().all(|&f| (f - 0.1).abs() < 1e-12),
            "{:?}",
            &b.floors[..5]
        );
    }

    /// Low heights 5 cm up for 3 s (hands on the floor, a roll: the body's own motion,
    /// under `floor_min_change_m`) leave the trial's level on every frame.
    #[test]
    fn small_changes_of_the_low_height_keep_the_trial_level() {
        let mut a = walker(2, [1.0, 0.0]);
        let mut long = Array3::from_elem((600, 3, 3), f64::NAN);
        for f in 0..600 {
            for p in 0..3 {
                for c in 0..3 {
                    long[[f, p, c]] = a[[f % 200, p, c]];
                }
                if (150..450).contains(&f) {
                    long[[f, p, 2]] += 0.05;
                }
            }
        }
        a = long;
        let b = BodyFrame::detect(&a, 100.0, &body_cfg());
        assert!(
            b.floors.iter().all(|&f| f == b.floor),
            "{:?}",
            &b.floors[290..300]
        );
        // With no dead band the window's median follows them.
        let cfg = FeatureConfig {
            floor_min_change_m: 0.0,
            ..body_cfg()
        };
        let b = BodyFrame::detect(&a, 100.0, &cfg);
        assert!((b.floor_at(300) - 0.15).abs() < 1e-12);
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }

    #[test]
    fn still_trial_falls_back() {
        let mut a = walker(2, [1.0, 0.0]);
        for f in 0..a.shape()[0] {
            for p in 0..3 {
                a[[f, p, 0]] = 0.0;
            }
        }
        let b = BodyFrame::detect(&a, 100.0, &body_cfg());
        assert!(!b.moving);
        assert_eq!(b.axes(0, 9)[0], [1.0, 0.0, 0.0]);
        assert_eq!(b.mean_motion(0, 199), [0.0; 3]);
    }

    /// The motion direction is recorded whatever the heading threshold (the "upright"
    /// and "local" variants never take a heading from it).
    #[test]
    fn motion_is_recorded_without_a_heading() {
        let cfg = FeatureConfig {
            variant: crate::config::Variant::Upright,
            ..FeatureConfig::default()
        };
        let b = BodyFrame::detect(&walker(2, [0.6, 0.8]), 100.0, &cfg);
        assert!(!b.moving);
        let m = b.mean_motion(50, 59);
        assert!((m[0] - 0.6).abs() < 1e-9 && (m[1] - 0.8).abs() < 1e-9 && m[2] == 0.0);
    }
}
