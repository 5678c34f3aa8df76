//! The generator: kinematics at key frames, spline interpolation to the trial rate, then
//! corruption (noise, occlusion, ghosts, extraneous markers) and the two layouts.

use ndarray::{Array2, Array3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};

use mocap_io::params::Parameter;
use mocap_io::Trial;

use crate::body::{self, q, seg, Frame, Pose, N_SEG};
use crate::config::{Layout, Side, SynthConfig, Task, Vertical, TASKS};
use crate::fastrng::Fast;
use crate::landmarks::Region;
use crate::markers::{self, Placed};
use crate::math::{self, V3};
use crate::mot::MotData;
use crate::motion::Motion;
use crate::subject::{uniform, Subject};
use crate::truth::{self, ExtraKind, Kind, PointTruth, Span, TrackTruth, Truth};
use crate::{Error, Result};

/// A generated trial with its ground truth.
#[derive(Debug, Clone)]
pub struct Synthetic {
    /// The labelled layout (see [`crate::truth`]).
    pub trial: Trial,
    /// The tracker layout, when the configuration asks for it.
    pub tracker: Option<Trial>,
    /// Ground truth (the sidecar).
    pub truth: Truth,
}

/// Generates one trial from `cfg` and `seed`. Deterministic: the same configuration and
/// seed give the same trial, bit for bit. [`Task::Replay`] needs [`generate_with_motion`].
pub fn generate(cfg: &SynthConfig, seed: u64) -> Result<Synthetic> {
    generate_with_motion(cfg, seed, None)
}

/// Contact points of a foot in the calcaneus (heel, ball) and toes frames.
const HEEL: V3 = [0.005, -0.01, 0.0];
const BALL: V3 = [0.17, -0.01, 0.0];
const TIP: V3 = [0.055, -0.005, 0.0];

/// Like [`generate`], with an OpenSim motion to replay (used when the task drawn is
/// [`Task::Replay`]; a configuration whose task mix is empty replays it always).
pub fn generate_with_motion(
    cfg: &SynthConfig,
    seed: u64,
    mot: Option<&MotData>,
) -> Result<Synthetic> {
    cfg.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // --- trial-level draws
    let task = pick_task(cfg, mot.is_some(), &mut rng);
    if task == Task::Replay && mot.is_none() {
        return Err(Error::Config("task 'replay' needs a .mot motion".into()));
    }
    let side = match (task, cfg.side) {
        (Task::Gait | Task::Run | Task::Static | Task::Replay, _) => Side::Both,
        (_, Some(s)) => s,
        (_, None) => [Side::Left, Side::Right, Side::Both][rng.random_range(0..3)],
    };
    let frames = match cfg.frames_max {
        Some(m) => rng.random_range(cfg.frames..=m),
        None => cfg.frames,
    };
    let rate = if cfg.rate_choices.is_empty() {
        cfg.rate
    } else {
        cfg.rate_choices[rng.random_range(0..cfg.rate_choices.len())]
    };
    let z_up = match cfg.vertical {
        Vertical::Z => true,
        Vertical::Y => false,
        Vertical::Random => rng.random_bool(0.5),
    };
    let subject = Subject::random(&cfg.subject, &mut rng);
    let body = subject.body();
    let placed = markers::place(
        &cfg.markerset,
        &subject,
        cfg.subject.marker_diameter_mm,
        &mut rng,
    )?;
    let motion = Motion::new(task, side, mot.cloned(), &mut rng);
    let start = [
        uniform(&mut rng, [-cfg.volume[0], cfg.volume[0]]) * 0.5,
        uniform(&mut rng, [-cfg.volume[1], cfg.volume[1]]) * 0.5,
    ];
    let m = placed.len();
    // --- kinematics at key frames
    let duration = (frames - 1) as f64 / rate;
    let exact = cfg.kinematic_rate >= rate;
    let kr = if exact { rate } else { cfg.kinematic_rate };
    let nkeys = if exact {
        frames
    } else {
        (duration * kr).floor() as usize + 4
    };
    let t_first = if exact { 0.0 } else { -1.0 / kr };
    let mut keys = vec![0f32; nkeys * m * 3];
    let mut low = vec![false; nkeys * m];
    kinematics(
        &body, &motion, &placed, start, z_up, t_first, kr, &mut keys, &mut low,
    );
    // --- interpolation to the trial rate
    let mut trial = Trial::new(frames, m, rate);
    {
        let pts = trial
            .points
            .as_slice_mut()
            .ok_or_else(|| Error::Config("internal: non-contiguous points".into()))?;
        if exact {
            pts.copy_from_slice(&keys);
        } else {
            let row = m * 3;
            for f in 0..frames {
                let kf = (f as f64 / rate - t_first) * kr;
                let i = (kf.floor() as usize).clamp(1, nkeys - 3);
                let a = (kf - i as f64) as f32;
                let (a2, a3) = (a * a, a * a * a);
                let w = [
                    0.5 * (-a3 + 2.0 * a2 - a),
                    0.5 * (3.0 * a3 - 5.0 * a2 + 2.0),
                    0.5 * (-3.0 * a3 + 4.0 * a2 + a),
                    0.5 * (a3 - a2),
                ];
                let out = &mut pts[f * row..(f + 1) * row];
                let k0 = &keys[(i - 1) * row..i * row];
                let k1 = &keys[i * row..(i + 1) * row];
                let k2 = &keys[(i + 1) * row..(i + 2) * row];
                let k3 = &keys[(i + 2) * row..(i + 3) * row];
                for ((((o, a), b), c), d) in out.iter_mut().zip(k0).zip(k1).zip(k2).zip(k3) {
                    *o = w[0] * a + w[1] * b + w[2] * c + w[3] * d;
                }
            }
        }
    }
    let key_of = |f: usize| -> usize {
        let k = ((f as f64 / rate - t_first) * kr).round() as usize;
        k.min(nkeys - 1)
    };
    let mut fast = Fast::new(rng.random());
    // --- second person (copied before corruption)
    let mut extras: Vec<(ExtraKind, Option<String>, Vec<f32>)> = Vec::new();
    if cfg.extraneous.enabled {
        second_person(cfg, &trial, &placed, z_up, &mut rng, &mut extras);
        static_and_reflections(cfg, frames, rate, z_up, &mut rng, &mut fast, &mut extras);
    }
    // --- noise and occlusion on the markers
    let noise_sd = if cfg.noise.enabled {
        uniform(&mut rng, cfg.noise.sigma_mm)
    } else {
        0.0
    };
    {
        let pts = trial.points.as_slice_mut().unwrap_or(&mut []);
        let res = trial.residuals.as_slice_mut().unwrap_or(&mut []);
        let nsd = noise_sd as f32;
        let resid = (noise_sd as f32).max(0.1);
        if nsd > 0.0 {
            for v in pts.iter_mut() {
                *v += nsd * fast.normal() as f32;
            }
        }
        res.fill(resid);
        if cfg.occlusion.enabled {
            occlude(
                cfg, &placed, frames, rate, &low, m, &key_of, &mut rng, &mut fast, pts, res,
            );
        }
    }
    // Noise and occlusion of extraneous points (low occlusion: they are in the open).
    for (_, _, data) in extras.iter_mut() {
        for v in data.iter_mut() {
            if v.is_finite() {
                *v += noise_sd as f32 * fast.normal() as f32;
            }
        }
    }
    // --- ghosts
    let ghosts = if cfg.ghosts.enabled {
        make_ghosts(cfg, &trial, &placed, &mut rng, &mut fast)
    } else {
        Vec::new()
    };
    // --- assemble the labelled layout
    let mut points_truth = Vec::with_capacity(m + ghosts.len() + extras.len());
    for (j, p) in placed.iter().enumerate() {
        trial.labels[j] = p.label.clone();
        trial.descriptions[j] = p.description.clone();
        let spans = runs(&trial, j)
            .into_iter()
            .map(|(a, b)| Span {
                first: a,
                last: b,
                kind: Kind::Marker,
                label: Some(p.label.clone()),
                source: None,
                extra: None,
            })
            .collect();
        points_truth.push(PointTruth {
            index: j,
            label: p.label.clone(),
            kind: Kind::Marker,
            spans,
        });
    }
    let n_total = m + ghosts.len() + extras.len();
    if n_total > m {
        let mut pts = Array3::from_elem((frames, n_total, 3), f32::NAN);
        let mut res = Array2::from_elem((frames, n_total), -1.0f32);
        let resid = (noise_sd as f32).max(0.1);
        {
            let dst = pts.as_slice_mut().unwrap_or(&mut []);
            let dres = res.as_slice_mut().unwrap_or(&mut []);
            let src = trial.points.as_slice().unwrap_or(&[]);
            let sres = trial.residuals.as_slice().unwrap_or(&[]);
            let put = |dst: &mut [f32], dres: &mut [f32], j: usize, data: &[f32]| {
                for (f, v) in data.chunks_exact(3).enumerate() {
                    if v[0].is_finite() {
                        let o = (f * n_total + j) * 3;
                        dst[o..o + 3].copy_from_slice(v);
                        dres[f * n_total + j] = resid;
                    }
                }
            };
            for f in 0..frames {
                dst[f * n_total * 3..f * n_total * 3 + m * 3]
                    .copy_from_slice(&src[f * m * 3..(f + 1) * m * 3]);
                dres[f * n_total..f * n_total + m].copy_from_slice(&sres[f * m..(f + 1) * m]);
            }
            for (gi, g) in ghosts.iter().enumerate() {
                put(dst, dres, m + gi, &g.data);
            }
            for (ei, (_, _, data)) in extras.iter().enumerate() {
                put(dst, dres, m + ghosts.len() + ei, data);
            }
        }
        for (gi, g) in ghosts.iter().enumerate() {
            let j = m + gi;
            let label = format!("GHOST_{}", gi + 1);
            let mut sources: Vec<&str> = g.events.iter().map(|e| e.2.as_str()).collect();
            sources.sort_unstable();
            sources.dedup();
            let desc = if sources.len() == 1 {
                format!("ghost of {}", sources[0])
            } else {
                cut(&format!("ghosts of {}", sources.join(", ")), 120)
            };
            trial.labels.push(label.clone());
            trial.descriptions.push(desc);
            points_truth.push(PointTruth {
                index: j,
                label,
                kind: Kind::Ghost,
                spans: g
                    .events
                    .iter()
                    .map(|(a, b, s)| Span {
                        first: *a,
                        last: *b,
                        kind: Kind::Ghost,
                        label: None,
                        source: Some(s.clone()),
                        extra: None,
                    })
                    .collect(),
            });
        }
        for (ei, (kind, source, _)) in extras.iter().enumerate() {
            let j = m + ghosts.len() + ei;
            let label = format!("EXTRA_{}", ei + 1);
            let desc = match kind {
                ExtraKind::Static => "extraneous: static object".to_string(),
                ExtraKind::Reflection => "extraneous: reflection".to_string(),
                ExtraKind::SecondPerson => format!(
                    "extraneous: second person ({})",
                    source.clone().unwrap_or_default()
                ),
            };
            trial.labels.push(label.clone());
            trial.descriptions.push(desc);
            points_truth.push(PointTruth {
                index: j,
                label,
                kind: Kind::Extraneous,
                spans: Vec::new(),
            });
        }
        trial.points = pts;
        trial.residuals = res;
        trial.camera_masks = Array2::zeros((frames, n_total));
        for (j, pt) in points_truth.iter_mut().enumerate().skip(m + ghosts.len()) {
            let (kind, source, _) = &extras[j - m - ghosts.len()];
            pt.spans = runs(&trial, j)
                .into_iter()
                .map(|(a, b)| Span {
                    first: a,
                    last: b,
                    kind: Kind::Extraneous,
                    label: None,
                    source: source.clone(),
                    extra: Some(*kind),
                })
                .collect();
        }
    }
    // --- tracker view
    let pieces = fragment(cfg, &trial, &points_truth, m, rate, &mut rng);
    let tracker = if matches!(cfg.layout, Layout::Tracker | Layout::Both) {
        Some(tracker_trial(&trial, &pieces))
    } else {
        None
    };
    let tracks = pieces
        .iter()
        .enumerate()
        .map(|(i, spans)| TrackTruth {
            index: i,
            label: format!("*{i}"),
            spans: spans.iter().map(|(_, s)| s.clone()).collect(),
        })
        .collect();
    set_parameters(&mut trial, z_up, seed, task, side);
    let mut tracker = tracker;
    if let Some(t) = tracker.as_mut() {
        set_parameters(t, z_up, seed, task, side);
    }
    let truth = Truth {
        format: truth::FORMAT.into(),
        seed,
        task,
        side,
        frames,
        rate,
        vertical: if z_up { "z" } else { "y" }.into(),
        units: "mm".into(),
        markerset: cfg.markerset.name.clone(),
        subject,
        motion: motion.params(),
        noise_sd_mm: noise_sd,
        points: points_truth,
        tracks,
        config: cfg.clone(),
    };
    Ok(Synthetic {
        trial,
        tracker,
        truth,
    })
}

fn pick_task<R: Rng>(cfg: &SynthConfig, have_mot: bool, rng: &mut R) -> Task {
    if cfg.tasks.is_empty() {
        if have_mot {
            return Task::Replay;
        }
        return TASKS[rng.random_range(0..TASKS.len())];
    }
    let total: f64 = cfg.tasks.iter().map(|t| t.weight).sum();
    let mut x = rng.random_range(0.0..total);
    for t in &cfg.tasks {
        if x < t.weight {
            return t.task;
        }
        x -= t.weight;
    }
    cfg.tasks[cfg.tasks.len() - 1].task
}

/// Runs the body model at every key frame: contact, no-slip anchoring, markers with skin
/// motion, lab axes. Writes `keys` (key x marker x 3, mm) and `low` (foot marker near the
/// floor, for occlusion). No allocation.
#[allow(clippy::too_many_arguments)]
fn kinematics(
    body: &body::Body,
    motion: &Motion,
    placed: &[Placed],
    start: [f64; 2],
    z_up: bool,
    t_first: f64,
    kr: f64,
    keys: &mut [f32],
    low: &mut [bool],
) {
    let m = placed.len();
    let nkeys = keys.len() / (3 * m).max(1);
    let dt = 1.0 / kr;
    let mut pose = Pose::default();
    let mut fr = [Frame::default(); N_SEG];
    let mut pos = start; // pelvis x, z (OpenSim ground)
    let mut prev: Option<[V3; 6]> = None;
    let mut vel = [0.0f64; 2];
    let mut prev_dy: Option<f64> = None;
    let feet = [
        (seg::CALCN_R, HEEL),
        (seg::CALCN_R, BALL),
        (seg::TOES_R, TIP),
        (seg::CALCN_L, HEEL),
        (seg::CALCN_L, mirror(BALL)),
        (seg::TOES_L, TIP),
    ];
    for k in 0..nkeys {
        let t = t_first + k as f64 * dt;
        motion.pose(t, &mut pose);
        let p = &mut pose.0;
        p[q::PELVIS_TX] = pos[0];
        p[q::PELVIS_TY] = 0.0;
        p[q::PELVIS_TZ] = pos[1];
        body.forward(&pose, &mut fr);
        let p = &pose.0;
        let mut cp = [[0.0; 3]; 6];
        for (c, (s, loc)) in cp.iter_mut().zip(feet.iter()) {
            *c = fr[*s].apply([
                loc[0] * body.scale[*s][0],
                loc[1] * body.scale[*s][1],
                loc[2],
            ]);
        }
        // Lowest point of each foot relative to its floor.
        let mut best = (f64::INFINITY, 0usize);
        for (i, c) in cp.iter().enumerate() {
            let floor = if i < 3 { p[q::FLOOR_R] } else { p[q::FLOOR_L] };
            let r = c[1] - floor;
            if r < best.0 {
                best = (r, i);
            }
        }
        let dy = p[q::LIFT] - best.0;
        let mut dxz = [0.0, 0.0];
        let anchored = p[q::ANCHOR] > 0.5 && p[q::LIFT] <= 1e-4;
        if let Some(pr) = prev {
            if anchored {
                // The supporting point: low, and still on the ground (small displacement
                // when the body moves on at the current velocity), so that a swinging
                // foot brushing the floor does not become the anchor.
                let mut a = best.1;
                let mut score = f64::INFINITY;
                for (i, c) in cp.iter().enumerate() {
                    let floor = if i < 3 { p[q::FLOOR_R] } else { p[q::FLOOR_L] };
                    let gx = c[0] + vel[0] * dt - pr[i][0];
                    let gz = c[2] + vel[1] * dt - pr[i][2];
                    let sc = (c[1] - floor - best.0) + 0.5 * (gx * gx + gz * gz).sqrt();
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
                let v = if p[q::VEL_X] != 0.0 || p[q::VEL_Z] != 0.0 {
                    [p[q::VEL_X], p[q::VEL_Z]]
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
        pos = [pos[0] + dxz[0], pos[1] + dxz[1]];
        let shift = [dxz[0], dy, dxz[1]];
        for f in fr.iter_mut() {
            f.pos = math::add(f.pos, shift);
        }
        for c in cp.iter_mut() {
            *c = math::add(*c, shift);
        }
        prev = Some(cp);
        let breath = p[q::BREATH];
        let out = &mut keys[k * m * 3..(k + 1) * m * 3];
        for (j, mk) in placed.iter().enumerate() {
            let qv = p[mk.sta_coord];
            let mut l = mk.local;
            for (c, lc) in l.iter_mut().enumerate() {
                *lc += mk.sta_lin[c] * qv + mk.sta_quad[c] * qv * qv + mk.breath[c] * breath;
            }
            let g = fr[mk.segment].apply(l);
            let lab = if z_up { [g[0], -g[2], g[1]] } else { g };
            out[j * 3] = (lab[0] * 1000.0) as f32;
            out[j * 3 + 1] = (lab[1] * 1000.0) as f32;
            out[j * 3 + 2] = (lab[2] * 1000.0) as f32;
            low[k * m + j] = mk.region == Region::Foot && g[1] < 0.08;
        }
    }
}

fn mirror(p: V3) -> V3 {
    body::mirror_point(p)
}

/// Visible runs of point `j`, inclusive.
fn runs(trial: &Trial, j: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    let np = trial.n_points();
    let pts = trial.points.as_slice().unwrap_or(&[]);
    for f in 0..trial.frames() {
        let vis = pts.get((f * np + j) * 3).is_some_and(|v| v.is_finite());
        match (vis, start) {
            (true, None) => start = Some(f),
            (false, Some(s)) => {
                out.push((s, f - 1));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, trial.frames() - 1));
    }
    out
}

fn cut(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut o: String = s.chars().take(n - 3).collect();
        o.push_str("...");
        o
    }
}

/// Occlusion: per marker a gap process. Gap onsets have a hazard `rate_per_s` times the
/// marker's exposure: foot markers near the floor (`foot_factor`), medial markers
/// (`medial_factor`), and a slowly varying shadow shared by the markers of each body
/// side (`side_correlation`); gap lengths are log-normal (many short, a few long).
#[allow(clippy::too_many_arguments)]
fn occlude(
    cfg: &SynthConfig,
    placed: &[Placed],
    frames: usize,
    rate: f64,
    low: &[bool],
    m: usize,
    key_of: &dyn Fn(usize) -> usize,
    rng: &mut ChaCha8Rng,
    fast: &mut Fast,
    pts: &mut [f32],
    res: &mut [f32],
) {
    let o = &cfg.occlusion;
    let base = o.rate_per_s / rate;
    let ln_med = o.median_s.max(1e-4).ln();
    let max_len = ((o.max_s * rate).round() as usize).max(1);
    let f_side = [rng.random_range(0.08..0.3), rng.random_range(0.08..0.3)];
    let ph = [
        rng.random_range(0.0..std::f64::consts::TAU),
        rng.random_range(0.0..std::f64::consts::TAU),
    ];
    let factors: Vec<f64> = placed
        .iter()
        .map(|p| if p.medial { o.medial_factor } else { 1.0 })
        .collect();
    let mut remaining = vec![0usize; m];
    for f in 0..frames {
        let t = f as f64 / rate;
        let shadow = [
            1.0 + 3.0
                * o.side_correlation
                * (std::f64::consts::TAU * f_side[0] * t + ph[0])
                    .sin()
                    .max(0.0),
            1.0 + 3.0
                * o.side_correlation
                * (std::f64::consts::TAU * f_side[1] * t + ph[1])
                    .sin()
                    .max(0.0),
        ];
        let k = key_of(f);
        for j in 0..m {
            if remaining[j] == 0 {
                let mut h = base * factors[j];
                if low[k * m + j] {
                    h *= o.foot_factor;
                }
                match placed[j].side {
                    1 => h *= shadow[0],
                    -1 => h *= shadow[1],
                    _ => {}
                }
                if fast.unit() < h {
                    let len = (ln_med + o.log_sigma * fast.normal()).exp() * rate;
                    remaining[j] = (len.round() as usize).clamp(1, max_len);
                }
            }
            if remaining[j] > 0 {
                remaining[j] -= 1;
                let i = (f * m + j) * 3;
                pts[i] = f32::NAN;
                pts[i + 1] = f32::NAN;
                pts[i + 2] = f32::NAN;
                res[f * m + j] = -1.0;
            }
        }
    }
}

/// A pool of non-overlapping ghost events: frames x 3 data and (first, last, source).
struct GhostPool {
    data: Vec<f32>,
    events: Vec<(usize, usize, String)>,
    end: usize,
}

fn make_ghosts(
    cfg: &SynthConfig,
    trial: &Trial,
    placed: &[Placed],
    rng: &mut ChaCha8Rng,
    fast: &mut Fast,
) -> Vec<GhostPool> {
    let frames = trial.frames();
    let rate = trial.rate;
    let g = &cfg.ghosts;
    let lambda = g.per_min * frames as f64 / rate / 60.0;
    let n = if lambda > 0.0 {
        Poisson::new(lambda)
            .map(|p| p.sample(rng) as usize)
            .unwrap_or(0)
            .min(100_000)
    } else {
        0
    };
    let max_len = ((g.max_s * rate).round() as usize).max(1);
    let mut events: Vec<(usize, usize, usize, [f32; 3])> = (0..n)
        .map(|_| {
            let src = rng.random_range(0..placed.len());
            let first = rng.random_range(0..frames);
            let mean = (max_len as f64 / 3.0).max(1.0);
            let len = ((-mean * (1.0 - rng.random_range(0.0..1.0f64)).ln()).ceil() as usize)
                .clamp(1, max_len);
            let dir: [f64; 3] = rand_distr::UnitSphere.sample(rng);
            let dist = uniform(rng, g.distance_mm);
            (
                src,
                first,
                (first + len - 1).min(frames - 1),
                [
                    (dir[0] * dist) as f32,
                    (dir[1] * dist) as f32,
                    (dir[2] * dist) as f32,
                ],
            )
        })
        .collect();
    events.sort_by_key(|e| e.1);
    let mut pools: Vec<GhostPool> = Vec::new();
    for (src, first, last, off) in events {
        let idx = match pools.iter().position(|p| p.end + 1 < first) {
            Some(i) => i,
            None => {
                pools.push(GhostPool {
                    data: vec![f32::NAN; frames * 3],
                    events: Vec::new(),
                    end: 0,
                });
                pools.len() - 1
            }
        };
        let pool = &mut pools[idx];
        let (mut a, mut b) = (usize::MAX, 0);
        for f in first..=last {
            if let Some(v) = trial.point(f, src) {
                for c in 0..3 {
                    pool.data[f * 3 + c] = v[c] + off[c] + 0.3 * fast.normal() as f32;
                }
                a = a.min(f);
                b = f;
            }
        }
        if a != usize::MAX {
            pool.events.push((a, b, placed[src].label.clone()));
            pool.end = b.max(pool.end);
        }
        if pool.events.is_empty() {
            pool.end = 0;
        }
    }
    pools.retain(|p| !p.events.is_empty());
    pools
}

/// A second person: a subset of this subject's marker trajectories played backwards in
/// time, turned about the vertical and moved 2-4 m away.
fn second_person(
    cfg: &SynthConfig,
    trial: &Trial,
    placed: &[Placed],
    z_up: bool,
    rng: &mut ChaCha8Rng,
    out: &mut Vec<(ExtraKind, Option<String>, Vec<f32>)>,
) {
    let e = &cfg.extraneous;
    if placed.is_empty() || !rng.random_bool(e.second_person_prob.clamp(0.0, 1.0)) {
        return;
    }
    let frames = trial.frames();
    let n = rng
        .random_range(e.second_person_markers[0]..=e.second_person_markers[1])
        .min(placed.len());
    let mut idx: Vec<usize> = (0..placed.len()).collect();
    for i in 0..n {
        let j = rng.random_range(i..idx.len());
        idx.swap(i, j);
    }
    let ang = rng.random_range(0.0..std::f64::consts::TAU);
    let dist = rng.random_range(2000.0..4000.0);
    let dir = rng.random_range(0.0..std::f64::consts::TAU);
    let (s, c) = ang.sin_cos();
    let (h1, h2, v) = if z_up { (0, 1, 2) } else { (2, 0, 1) };
    for &j in &idx[..n] {
        let mut d = vec![f32::NAN; frames * 3];
        for f in 0..frames {
            if let Some(p) = trial.point(frames - 1 - f, j) {
                let (x, y) = (p[h1] as f64, p[h2] as f64);
                d[f * 3 + h1] = (c * x - s * y + dist * dir.cos()) as f32;
                d[f * 3 + h2] = (s * x + c * y + dist * dir.sin()) as f32;
                d[f * 3 + v] = p[v];
            }
        }
        out.push((ExtraKind::SecondPerson, Some(placed[j].label.clone()), d));
    }
}

/// Static objects (always visible but for rare drop-outs) and reflections (bursts).
fn static_and_reflections(
    cfg: &SynthConfig,
    frames: usize,
    rate: f64,
    z_up: bool,
    rng: &mut ChaCha8Rng,
    fast: &mut Fast,
    out: &mut Vec<(ExtraKind, Option<String>, Vec<f32>)>,
) {
    let e = &cfg.extraneous;
    let ns = rng.random_range(0..=e.static_max);
    let nr = rng.random_range(0..=e.reflections_max);
    for i in 0..ns + nr {
        let reflection = i >= ns;
        let h = [
            rng.random_range(-3000.0..3000.0f64),
            rng.random_range(-2000.0..2000.0f64),
        ];
        let height = if reflection || rng.random_bool(0.5) {
            rng.random_range(0.0..60.0)
        } else {
            rng.random_range(200.0..2200.0)
        };
        let pos = if z_up {
            [h[0], h[1], height]
        } else {
            [h[0], height, h[1]]
        };
        let mut d = vec![f32::NAN; frames * 3];
        let (p_on, p_off) = if reflection {
            (
                1.0 / (rng.random_range(0.5..3.0) * rate),
                1.0 / (rng.random_range(0.05..0.5) * rate),
            )
        } else {
            (1.0, 1.0 / (rng.random_range(0.1..1.0) * rate))
        };
        let mut on = !reflection;
        for f in 0..frames {
            if on {
                for c in 0..3 {
                    d[f * 3 + c] = pos[c] as f32;
                }
                let p_drop = if reflection { p_off } else { 0.05 / rate };
                if fast.unit() < p_drop {
                    on = false;
                }
            } else if fast.unit() < p_on.min(1.0) {
                on = true;
            }
        }
        let kind = if reflection {
            ExtraKind::Reflection
        } else {
            ExtraKind::Static
        };
        out.push((kind, None, d));
    }
}

/// The tracker view: per track, its fragments as (source point, span). Fragments break
/// at gaps, at random extra breaks, and at swaps of close markers.
fn fragment(
    cfg: &SynthConfig,
    trial: &Trial,
    points: &[PointTruth],
    m: usize,
    rate: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<(usize, Span)>> {
    // Pieces: (point, span, track).
    let mut pieces: Vec<(usize, Span, usize)> = Vec::new();
    let fr = &cfg.fragmentation;
    for (j, pt) in points.iter().enumerate() {
        for s in &pt.spans {
            let mut a = s.first;
            if fr.enabled && j < m {
                let len_min = (s.last - s.first + 1) as f64 / rate / 60.0;
                let n = Poisson::new(fr.breaks_per_min * len_min + 1e-12)
                    .map(|p| p.sample(rng) as usize)
                    .unwrap_or(0)
                    .min(1000);
                let mut cuts: Vec<usize> =
                    (0..n).map(|_| rng.random_range(s.first..=s.last)).collect();
                cuts.sort_unstable();
                cuts.dedup();
                for c in cuts {
                    if c > a {
                        let t = pieces.len();
                        pieces.push((
                            j,
                            Span {
                                first: a,
                                last: c - 1,
                                ..s.clone()
                            },
                            t,
                        ));
                        a = c;
                    }
                }
            }
            let t = pieces.len();
            pieces.push((
                j,
                Span {
                    first: a,
                    ..s.clone()
                },
                t,
            ));
        }
    }
    if fr.enabled && fr.swap_prob > 0.0 && m > 1 {
        // Candidate pairs: closer than 150 mm at some 200 ms check; their encounters
        // (closer than `swap_distance_mm`) are then checked every ~20 ms.
        let pts = trial.points.as_slice().unwrap_or(&[]);
        let np = trial.n_points();
        let d2 = |f: usize, a: usize, b: usize| -> f32 {
            let (i, j) = ((f * np + a) * 3, (f * np + b) * 3);
            (pts[i] - pts[j]).powi(2)
                + (pts[i + 1] - pts[j + 1]).powi(2)
                + (pts[i + 2] - pts[j + 2]).powi(2)
        };
        let coarse = ((rate / 5.0).round() as usize).max(1);
        let mut cand = Vec::new();
        for a in 0..m {
            for b in a + 1..m {
                if (0..trial.frames())
                    .step_by(coarse)
                    .any(|f| d2(f, a, b) < 150.0 * 150.0)
                {
                    cand.push((a, b, false));
                }
            }
        }
        let stride = ((rate / 50.0).round() as usize).max(1);
        let lim = (fr.swap_distance_mm * fr.swap_distance_mm) as f32;
        let mut f = 1;
        while f < trial.frames() {
            for (a, b, was) in cand.iter_mut() {
                // NaN (either missing) compares false: not close.
                let now = d2(f, *a, *b) < lim;
                if now && !*was && rng.random_bool(fr.swap_prob.clamp(0.0, 1.0)) {
                    swap(&mut pieces, *a, *b, f);
                }
                *was = now;
            }
            f += stride;
        }
    }
    let ntr = pieces.iter().map(|p| p.2).max().map_or(0, |x| x + 1);
    let mut tracks: Vec<Vec<(usize, Span)>> = vec![Vec::new(); ntr];
    for (j, s, t) in pieces {
        tracks[t].push((j, s));
    }
    tracks.retain(|t| !t.is_empty());
    for t in tracks.iter_mut() {
        t.sort_by_key(|(_, s)| s.first);
    }
    tracks.sort_by_key(|t| (t[0].1.first, t[0].0));
    tracks
}

/// Two markers swap tracks at frame `f` (both visible there).
fn swap(pieces: &mut Vec<(usize, Span, usize)>, a: usize, b: usize, f: usize) {
    let find = |pieces: &Vec<(usize, Span, usize)>, j: usize| {
        pieces
            .iter()
            .position(|(p, s, _)| *p == j && s.first < f && s.last >= f)
    };
    let (Some(ia), Some(ib)) = (find(pieces, a), find(pieces, b)) else {
        return;
    };
    let (ta, tb) = (pieces[ia].2, pieces[ib].2);
    let mut tail_a = pieces[ia].1.clone();
    tail_a.first = f;
    pieces[ia].1.last = f - 1;
    let mut tail_b = pieces[ib].1.clone();
    tail_b.first = f;
    pieces[ib].1.last = f - 1;
    // Later pieces of the same tracks follow the swap too.
    for p in pieces.iter_mut() {
        if p.1.first > f {
            if p.2 == ta {
                p.2 = usize::MAX;
            } else if p.2 == tb {
                p.2 = ta;
            }
        }
    }
    for p in pieces.iter_mut() {
        if p.2 == usize::MAX {
            p.2 = tb;
        }
    }
    pieces.push((a, tail_a, tb));
    pieces.push((b, tail_b, ta));
}

fn tracker_trial(trial: &Trial, tracks: &[Vec<(usize, Span)>]) -> Trial {
    let frames = trial.frames();
    let mut t = Trial::new(frames, tracks.len(), trial.rate);
    for (i, tr) in tracks.iter().enumerate() {
        for (j, s) in tr {
            for f in s.first..=s.last {
                for c in 0..3 {
                    t.points[[f, i, c]] = trial.points[[f, *j, c]];
                }
                t.residuals[[f, i]] = trial.residuals[[f, *j]];
            }
        }
        t.labels[i] = format!("*{i}");
        let d: Vec<String> = tr.iter().map(|(_, s)| s.short()).collect();
        t.descriptions[i] = cut(&d.join("; "), 120);
    }
    t
}

fn set_parameters(trial: &mut Trial, z_up: bool, seed: u64, task: Task, side: Side) {
    let p = &mut trial.parameters;
    p.set("POINT", Parameter::strings("X_SCREEN", &["+X".into()]));
    p.set(
        "POINT",
        Parameter::strings("Y_SCREEN", &[if z_up { "+Z" } else { "+Y" }.into()]),
    );
    p.set(
        "MANUFACTURER",
        Parameter::strings("COMPANY", &["mocap-label".into()]),
    );
    p.set(
        "MANUFACTURER",
        Parameter::strings("SOFTWARE", &["mocap-label synth".into()]),
    );
    p.set("SYNTH", Parameter::strings("SEED", &[seed.to_string()]));
    p.set("SYNTH", Parameter::strings("TASK", &[task.name().into()]));
    p.set(
        "SYNTH",
        Parameter::strings(
            "SIDE",
            &[match side {
                Side::Left => "left",
                Side::Right => "right",
                Side::Both => "both",
            }
            .into()],
        ),
    );
}
