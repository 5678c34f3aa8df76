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
    // Spins change marker directions fastest: twice the key rate.
    let key_rate = if matches!(task, Task::Axel | Task::Pirouette) {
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
    let mut keys = vec![0f32; nkeys * m * 3];
    let mut low = vec![false; nkeys * m];
    kinematics(
        &body, &motion, &placed, start, z_up, t_first, kr, &mut keys, &mut low,
    );
    // --- plan every extra column before anything is allocated (all their random draws
    // of shape happen here), so that the trial's arrays are allocated once
    let mut fast = Fast::new(rng.random());
    let mut extras: Vec<ExtraSpec> = Vec::new();
    let protocol = if cfg.occlusion.enabled {
        Protocol::draw(cfg, &placed, &mut rng)
    } else {
        Protocol::full(&placed)
    };
    if cfg.extraneous.enabled {
        plan_second_person(cfg, &placed, &mut rng, &mut extras);
        plan_static_and_reflections(cfg, rate, z_up, &mut rng, &mut extras);
        if let Some((a, b)) = protocol.sacrum {
            extras.push(ExtraSpec {
                kind: ExtraKind::BodyMarker,
                fill: ExtraFill::Between {
                    a,
                    b,
                    t: 0.5,
                    out: 0.0,
                    side: 0.0,
                    sacrum: true,
                },
            });
        }
        plan_body_markers(cfg, &placed, &mut rng, &mut extras);
    }
    let noise_sd = if cfg.noise.enabled {
        uniform(&mut rng, cfg.noise.sigma_mm)
    } else {
        0.0
    };
    let shadow = if cfg.occlusion.enabled {
        Some(Shadow::draw(&mut rng))
    } else {
        None
    };
    let ghost_events = if cfg.ghosts.enabled {
        draw_ghosts(cfg, frames, rate, m, &mut rng)
    } else {
        Vec::new()
    };
    let n_pools = ghost_events.iter().map(|e| e.pool + 1).max().unwrap_or(0);
    let (g0, e0) = (m, m + n_pools);
    let n_total = e0 + extras.len();
    // --- the output arrays, built row by row in one frame-major pass
    let row = n_total * 3;
    let mut pools: Vec<Vec<(usize, usize, usize)>> = vec![Vec::new(); n_pools];
    let mut data: Vec<f32> = Vec::with_capacity(frames * row);
    let mut resid_data: Vec<f32> = Vec::with_capacity(frames * n_total);
    // Visible runs (inclusive) of every column.
    let mut spans_of: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n_total];
    {
        // Occlusion gaps, planned from the key postures alone: (first, end, marker).
        let key_of = |f: usize| -> usize {
            let k = ((f as f64 / rate - t_first) * kr).round() as usize;
            k.min(nkeys.saturating_sub(1))
        };
        let gaps = match &shadow {
            Some(sh) => plan_occlusion(
                cfg,
                &placed,
                &protocol.absent,
                frames,
                rate,
                &low,
                sh,
                &key_of,
                &mut fast,
            ),
            None => Vec::new(),
        };
        let interp = Interp {
            keys: &keys,
            kw: m * 3,
            exact,
            t_first,
            kr,
            rate,
        };
        let nsd = noise_sd as f32;
        let resid = nsd.max(0.1);
        let mut lanes = fast.lanes();
        let mut on: Vec<bool> = extras
            .iter()
            .map(|x| {
                !matches!(
                    x.fill,
                    ExtraFill::Fixed {
                        reflection: true,
                        ..
                    }
                )
            })
            .collect();
        let (mut next_gap, mut next_ghost) = (0, 0);
        let mut open: Vec<(usize, usize)> = Vec::new(); // (end, marker)
        let mut ghosts_open: Vec<usize> = Vec::new(); // indices into ghost_events
        let mut seen: Vec<(usize, usize)> = vec![(usize::MAX, 0); ghost_events.len()];
        let (h1, h2, v) = if z_up { (0, 1, 2) } else { (2, 0, 1) };
        let mut r = vec![f32::NAN; row];
        let words = n_total.div_ceil(64);
        let (mut vis_now, mut vis_prev) = (vec![0u64; words], vec![0u64; words]);
        let mut run_start = vec![0usize; n_total];
        for f in 0..frames {
            // Markers interpolated from the keys; ghost columns empty.
            interp.row(f, &mut r[..m * 3]);
            r[g0 * 3..e0 * 3].fill(f32::NAN);
            // Extraneous points (the second person is a clean copy).
            for ((x, o), on) in extras
                .iter()
                .zip(r[e0 * 3..].chunks_exact_mut(3))
                .zip(on.iter_mut())
            {
                match x.fill {
                    ExtraFill::Person {
                        src,
                        sin,
                        cos,
                        shift,
                    } => {
                        let p = interp.point(frames - 1 - f, src);
                        let (a, b) = (p[h1] as f64, p[h2] as f64);
                        o[h1] = (cos * a - sin * b + shift[0]) as f32;
                        o[h2] = (sin * a + cos * b + shift[1]) as f32;
                        o[v] = p[v];
                    }
                    ExtraFill::Between {
                        a, b, t, out, side, ..
                    } => {
                        let (pa, pb) = (interp.point(f, a), interp.point(f, b));
                        for c in 0..3 {
                            o[c] = pa[c] + t * (pb[c] - pa[c]);
                        }
                        if out != 0.0 {
                            // up x (b - a), horizontal: the right of a backward line.
                            // With (h1, h2, v) right-handed, up x d = (-d_h2, d_h1).
                            let (d1, d2) = (pb[h1] - pa[h1], pb[h2] - pa[h2]);
                            let n = (d1 * d1 + d2 * d2).sqrt();
                            if n > 1.0 {
                                let k = side * out / n;
                                o[h1] -= k * d2;
                                o[h2] += k * d1;
                            }
                        }
                    }
                    ExtraFill::Fixed {
                        pos, p_on, p_off, ..
                    } => {
                        o.fill(f32::NAN);
                        if *on {
                            o.copy_from_slice(&[pos[0] as f32, pos[1] as f32, pos[2] as f32]);
                            if fast.unit() < p_off {
                                *on = false;
                            }
                        } else if fast.unit() < p_on.min(1.0) {
                            *on = true;
                        }
                    }
                }
            }
            // Noise: markers everywhere, extraneous points where present.
            if nsd > 0.0 {
                lanes.add_noise(&mut r[..m * 3], nsd);
                for x in r[e0 * 3..].iter_mut() {
                    if x.is_finite() {
                        *x += nsd * fast.normal() as f32;
                    }
                }
            }
            // Occlusion.
            while next_gap < gaps.len() && gaps[next_gap].0 == f {
                open.push((gaps[next_gap].1, gaps[next_gap].2));
                next_gap += 1;
            }
            open.retain(|&(end, _)| end > f);
            for &(_, j) in &open {
                r[j * 3..j * 3 + 3].fill(f32::NAN);
            }
            // Ghosts of the (noisy, occluded) markers.
            while next_ghost < ghost_events.len() && ghost_events[next_ghost].first == f {
                ghosts_open.push(next_ghost);
                next_ghost += 1;
            }
            ghosts_open.retain(|&i| ghost_events[i].last >= f);
            for &i in &ghosts_open {
                let e = &ghost_events[i];
                let (si, gi) = (e.src * 3, (g0 + e.pool) * 3);
                if r[si].is_finite() {
                    for c in 0..3 {
                        r[gi + c] = r[si + c] + e.off[c] + 0.3 * fast.normal() as f32;
                    }
                    seen[i] = (seen[i].0.min(f), f);
                }
            }
            // Residuals follow presence; visible runs are tracked on the way (presence
            // packed in 64-bit words, only the points that changed are visited).
            resid_data.extend(
                r.chunks_exact(3)
                    .map(|p| if p[0].is_finite() { resid } else { -1.0 }),
            );
            for (w, (now, before)) in vis_now.iter_mut().zip(vis_prev.iter_mut()).enumerate() {
                let mut bits = 0u64;
                for (i, p) in r[w * 192..row.min((w + 1) * 192)]
                    .chunks_exact(3)
                    .enumerate()
                {
                    bits |= (p[0].is_finite() as u64) << i;
                }
                *now = bits;
                let mut changed = bits ^ *before;
                while changed != 0 {
                    let i = changed.trailing_zeros() as usize;
                    changed &= changed - 1;
                    let j = w * 64 + i;
                    if bits >> i & 1 == 1 {
                        run_start[j] = f;
                    } else {
                        spans_of[j].push((run_start[j], f - 1));
                    }
                }
                *before = bits;
            }
            data.extend_from_slice(&r);
        }
        for (w, &bits) in vis_prev.iter().enumerate() {
            let mut open = bits;
            while open != 0 {
                let i = open.trailing_zeros() as usize;
                open &= open - 1;
                let j = w * 64 + i;
                spans_of[j].push((run_start[j], frames - 1));
            }
        }
        for (e, &(a, b)) in ghost_events.iter().zip(&seen) {
            if a != usize::MAX {
                pools[e.pool].push((a, b, e.src));
            }
        }
    }
    let mut trial = Trial::new(0, n_total, rate);
    trial.points = Array3::from_shape_vec((frames, n_total, 3), data)
        .map_err(|e| Error::Config(format!("internal: {e}")))?;
    trial.residuals = Array2::from_shape_vec((frames, n_total), resid_data)
        .map_err(|e| Error::Config(format!("internal: {e}")))?;
    trial.camera_masks = Array2::zeros((frames, n_total));
    // A pool whose events all fell in occlusions is empty: drop its column (rare).
    if pools.iter().any(|p| p.is_empty()) {
        let keep: Vec<bool> = (0..n_total)
            .map(|j| j < g0 || j >= e0 || !pools[j - g0].is_empty())
            .collect();
        trial = keep_columns(&trial, &keep);
        pools.retain(|p| !p.is_empty());
        let mut k = keep.iter();
        spans_of.retain(|_| *k.next().unwrap_or(&true));
    }
    let e0 = g0 + pools.len();
    // --- labels and truth
    let mut points_truth = Vec::with_capacity(trial.n_points());
    for (j, p) in placed.iter().enumerate() {
        trial.labels[j] = p.label.clone();
        trial.descriptions[j] = p.description.clone();
        points_truth.push(PointTruth {
            index: j,
            label: p.label.clone(),
            kind: Kind::Marker,
            spans: spans_of[j]
                .iter()
                .map(|&(a, b)| Span {
                    first: a,
                    last: b,
                    kind: Kind::Marker,
                    label: Some(p.label.clone()),
                    source: None,
                    extra: None,
                })
                .collect(),
        });
    }
    for (gi, events) in pools.iter().enumerate() {
        let j = g0 + gi;
        let label = format!("GHOST_{}", gi + 1);
        let mut sources: Vec<&str> = events.iter().map(|e| placed[e.2].label.as_str()).collect();
        sources.sort_unstable();
        sources.dedup();
        trial.descriptions[j] = if sources.len() == 1 {
            format!("ghost of {}", sources[0])
        } else {
            cut(&format!("ghosts of {}", sources.join(", ")), 120)
        };
        trial.labels[j] = label.clone();
        points_truth.push(PointTruth {
            index: j,
            label,
            kind: Kind::Ghost,
            spans: events
                .iter()
                .map(|&(a, b, s)| Span {
                    first: a,
                    last: b,
                    kind: Kind::Ghost,
                    label: None,
                    source: Some(placed[s].label.clone()),
                    extra: None,
                })
                .collect(),
        });
    }
    for (ei, x) in extras.iter().enumerate() {
        let j = e0 + ei;
        let label = match x.fill {
            ExtraFill::Between { sacrum: true, .. } => "SACR".to_string(),
            _ => format!("EXTRA_{}", ei + 1),
        };
        let source = x.source().map(|s| placed[s].label.clone());
        trial.descriptions[j] = match x.kind {
            ExtraKind::Static => "extraneous: static object".to_string(),
            ExtraKind::Reflection => "extraneous: reflection".to_string(),
            ExtraKind::BodyMarker => match x.fill {
                ExtraFill::Between { sacrum: true, .. } => {
                    "extraneous: sacrum marker (SACR)".to_string()
                }
                ExtraFill::Between { a, b, .. } => format!(
                    "extraneous: body marker (between {} and {})",
                    placed[a].label, placed[b].label
                ),
                _ => "extraneous: body marker".to_string(),
            },
            ExtraKind::SecondPerson => format!(
                "extraneous: second person ({})",
                source.clone().unwrap_or_default()
            ),
        };
        trial.labels[j] = label.clone();
        points_truth.push(PointTruth {
            index: j,
            label,
            kind: Kind::Extraneous,
            spans: spans_of[j]
                .iter()
                .map(|&(a, b)| Span {
                    first: a,
                    last: b,
                    kind: Kind::Extraneous,
                    label: None,
                    source: source.clone(),
                    extra: Some(x.kind),
                })
                .collect(),
        });
    }
    // --- tracker view
    let key_frame = |k: usize| -> usize {
        let t = t_first + k as f64 / kr;
        ((t * rate).round().max(0.0) as usize).min(frames.saturating_sub(1))
    };
    let pieces = fragment(cfg, &keys, kr, &key_frame, &points_truth, m, rate, &mut rng);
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

/// What the anchoring pass needs of one key posture evaluated at the origin.
#[derive(Clone, Copy, Default)]
struct KeyContact {
    /// Foot contact points (heel, ball, toe tip; right then left), pelvis at the origin.
    cp: [V3; 6],
    floor: [f64; 2],
    lift: f64,
    anchor: f64,
    vel: [f64; 2],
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

/// Runs the body model at every key frame: contact, no-slip anchoring, markers with skin
/// motion, lab axes. Writes `keys` (key x marker x 3, mm) and `low` (foot marker near the
/// floor, for occlusion).
///
/// The postures are independent of each other once the pelvis is put at the origin, so
/// they are evaluated in parallel (rayon); the anchoring that places the body on the
/// floor is a translation per key, found in a sequential pass and then added. The result
/// does not depend on the number of threads.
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
    use rayon::prelude::*;
    let m = placed.len();
    let nkeys = if m == 0 { 0 } else { keys.len() / (3 * m) };
    let dt = 1.0 / kr;
    let feet = [
        (seg::CALCN_R, HEEL),
        (seg::CALCN_R, BALL),
        (seg::TOES_R, TIP),
        (seg::CALCN_L, HEEL),
        (seg::CALCN_L, mirror(BALL)),
        (seg::TOES_L, TIP),
    ];
    // Phase 1 (parallel): postures with the pelvis at the origin.
    let mut contact = vec![KeyContact::default(); nkeys];
    keys.par_chunks_mut(3 * m.max(1))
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
            for (mk, o) in placed.iter().zip(out.chunks_exact_mut(3)) {
                let qv = p[mk.sta_coord];
                let mut l = mk.local;
                for (c, lc) in l.iter_mut().enumerate() {
                    *lc += mk.sta_lin[c] * qv + mk.sta_quad[c] * qv * qv + mk.breath[c] * breath;
                }
                o.copy_from_slice(&to_lab(fr[mk.segment].apply(l), z_up));
            }
        });
    // Phase 2 (sequential): contact, no-slip anchoring and rate limits give each key's
    // translation; markers are moved by it.
    let mut pos = start; // pelvis x, z (OpenSim ground)
    let mut prev: Option<[V3; 6]> = None;
    let mut vel = [0.0f64; 2];
    let mut prev_dy: Option<f64> = None;
    let up = if z_up { 2 } else { 1 };
    // Per key: right heel, right ball, left heel, left ball on the floor.
    let mut flat = vec![[false; 4]; nkeys];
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
        let dy = kc.lift - best.0;
        let mut dxz = [0.0, 0.0];
        let anchored = kc.anchor > 0.5 && kc.lift <= 1e-4;
        if let Some(pr) = prev {
            if anchored {
                // The supporting point: low, and still on the ground (small displacement
                // when the body moves on at the current velocity), so that a swinging
                // foot brushing the floor does not become the anchor.
                let mut a = best.1;
                let mut score = f64::INFINITY;
                for (i, c) in cp.iter().enumerate() {
                    let gx = c[0] + vel[0] * dt - pr[i][0];
                    let gz = c[2] + vel[1] * dt - pr[i][2];
                    let sc = (c[1] - kc.floor[i / 3] - best.0) + 0.5 * (gx * gx + gz * gz).sqrt();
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
            *fl = anchored && cp[side * 3 + point][1] - kc.floor[side] < FLAT_MM * 1e-3;
        }
        let t = to_lab([pos[0], dy, pos[1]], z_up);
        let out = &mut keys[k * m * 3..(k + 1) * m * 3];
        for ((o, mk), lw) in out
            .chunks_exact_mut(3)
            .zip(placed)
            .zip(&mut low[k * m..(k + 1) * m])
        {
            o[0] += t[0];
            o[1] += t[1];
            o[2] += t[2];
            *lw = mk.region == Region::Foot && o[up] < 80.0;
        }
    }
    lock_flat_feet(placed, &flat, keys);
}

/// Height (mm) under which a foot contact point counts as on the floor.
const FLAT_MM: f64 = 30.0;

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

fn mirror(p: V3) -> V3 {
    body::mirror_point(p)
}

/// Catmull-Rom interpolation of the key postures (`keys`, key x marker x 3, `kw` values
/// per key) at the trial's frames, or a straight copy when the key rate is the trial rate.
struct Interp<'a> {
    keys: &'a [f32],
    kw: usize,
    exact: bool,
    t_first: f64,
    kr: f64,
    rate: f64,
}

impl Interp<'_> {
    /// The first of the four keys around frame `f` and their weights.
    #[inline]
    fn weights(&self, f: usize) -> (usize, [f32; 4]) {
        let nkeys = self.keys.len() / self.kw.max(1);
        let kf = (f as f64 / self.rate - self.t_first) * self.kr;
        let i = (kf.floor() as usize).clamp(1, nkeys.saturating_sub(3).max(1));
        let a = (kf - i as f64) as f32;
        let (a2, a3) = (a * a, a * a * a);
        (
            i - 1,
            [
                0.5 * (-a3 + 2.0 * a2 - a),
                0.5 * (3.0 * a3 - 5.0 * a2 + 2.0),
                0.5 * (-3.0 * a3 + 4.0 * a2 + a),
                0.5 * (a3 - a2),
            ],
        )
    }

    /// Every marker at frame `f` into `out` (`kw` values).
    #[inline]
    fn row(&self, f: usize, out: &mut [f32]) {
        let kw = self.kw;
        if self.exact {
            out.copy_from_slice(&self.keys[f * kw..(f + 1) * kw]);
            return;
        }
        let (i, w) = self.weights(f);
        let k = &self.keys[i * kw..(i + 4) * kw];
        let (k0, k1, k2, k3) = (&k[..kw], &k[kw..2 * kw], &k[2 * kw..3 * kw], &k[3 * kw..]);
        for ((((o, a), b), c), d) in out.iter_mut().zip(k0).zip(k1).zip(k2).zip(k3) {
            *o = w[0] * a + w[1] * b + w[2] * c + w[3] * d;
        }
    }

    /// Marker `j` at frame `f`.
    #[inline]
    fn point(&self, f: usize, j: usize) -> [f32; 3] {
        let kw = self.kw;
        if self.exact {
            let o = f * kw + j * 3;
            return [self.keys[o], self.keys[o + 1], self.keys[o + 2]];
        }
        let (i, w) = self.weights(f);
        let mut p = [0f32; 3];
        for (c, pc) in p.iter_mut().enumerate() {
            let at = |n: usize| self.keys[(i + n) * kw + j * 3 + c];
            *pc = w[0] * at(0) + w[1] * at(1) + w[2] * at(2) + w[3] * at(3);
        }
        p
    }
}

/// A copy of `trial` with only the columns where `keep` is true.
fn keep_columns(trial: &Trial, keep: &[bool]) -> Trial {
    let cols: Vec<usize> = (0..trial.n_points()).filter(|&j| keep[j]).collect();
    let mut t = Trial::new(trial.frames(), cols.len(), trial.rate);
    for (k, &j) in cols.iter().enumerate() {
        t.points
            .slice_mut(ndarray::s![.., k, ..])
            .assign(&trial.points.slice(ndarray::s![.., j, ..]));
        t.residuals.column_mut(k).assign(&trial.residuals.column(j));
        t.labels[k] = trial.labels[j].clone();
        t.descriptions[k] = trial.descriptions[j].clone();
    }
    t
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

/// The slowly varying occlusion shadow of each body side: frequency (Hz) and phase.
struct Shadow {
    freq: [f64; 2],
    phase: [f64; 2],
}

impl Shadow {
    fn draw(rng: &mut ChaCha8Rng) -> Shadow {
        Shadow {
            freq: [rng.random_range(0.08..0.3), rng.random_range(0.08..0.3)],
            phase: [
                rng.random_range(0.0..std::f64::consts::TAU),
                rng.random_range(0.0..std::f64::consts::TAU),
            ],
        }
    }
}

/// Which of the set's markers a trial's protocol leaves off (drawn when occlusion is on).
struct Protocol {
    /// Per placed marker: absent for the whole trial.
    absent: Vec<bool>,
    /// The two PSIS markers replaced by a sacrum marker midway between them.
    sacrum: Option<(usize, usize)>,
}

impl Protocol {
    /// Every marker worn.
    fn full(placed: &[Placed]) -> Protocol {
        Protocol {
            absent: vec![false; placed.len()],
            sacrum: None,
        }
    }

    /// A sacrum marker for the PSIS with probability `sacrum_prob` (when the set has
    /// LPSI and RPSI and no SACR), no heel markers with probability `no_heels_prob`, no
    /// upper-arm and forearm wands with probability `no_arm_wands_prob`, no RBAK with
    /// probability `no_rbak_prob`.
    fn draw(cfg: &SynthConfig, placed: &[Placed], rng: &mut ChaCha8Rng) -> Protocol {
        let o = &cfg.occlusion;
        let mut p = Protocol::full(placed);
        let find = |l: &str| placed.iter().position(|m| m.label == l);
        let (u_sacrum, u_heels) = (rng.random::<f64>(), rng.random::<f64>());
        if let (Some(a), Some(b), None) = (find("LPSI"), find("RPSI"), find("SACR")) {
            if u_sacrum < o.sacrum_prob {
                p.absent[a] = true;
                p.absent[b] = true;
                p.sacrum = Some((a, b));
            }
        }
        // The wand and RBAK draws are the heel and sacrum draws' low-order digits (uniform
        // and independent of their high-order ones), so that every other draw of a trial
        // stays what it was before these options existed.
        let low_digits = |u: f64| (u * 1_048_576.0).fract();
        let mut leave_off = |absent: bool, off: &dyn Fn(&str) -> bool| {
            if absent {
                for (m, a) in placed.iter().zip(p.absent.iter_mut()) {
                    if off(&m.label) {
                        *a = true;
                    }
                }
            }
        };
        leave_off(u_heels < o.no_heels_prob, &|l| l.ends_with("HEE"));
        leave_off(low_digits(u_heels) < o.no_arm_wands_prob, &|l| {
            l.ends_with("UPA") || l.ends_with("FRM")
        });
        leave_off(low_digits(u_sacrum) < o.no_rbak_prob, &|l| l == "RBAK");
        p
    }
}

/// Occlusion: per marker a gap process. Gap onsets have a hazard `rate_per_s` times the
/// marker's exposure: foot markers near the floor (`foot_factor`), medial markers
/// (`medial_factor`), and a slowly varying shadow shared by the markers of each body
/// side (`side_correlation`); gap lengths are log-normal (many short, a few long).
/// With probability `reduced_protocol_prob` whole regions are left out (one gap over the
/// trial). Returns the gaps as `(first, end, marker)` (end exclusive) sorted by first
/// frame; a marker's gaps never overlap.
#[allow(clippy::too_many_arguments)]
fn plan_occlusion(
    cfg: &SynthConfig,
    placed: &[Placed],
    absent: &[bool],
    frames: usize,
    rate: f64,
    low: &[bool],
    shadow: &Shadow,
    key_of: &dyn Fn(usize) -> usize,
    fast: &mut Fast,
) -> Vec<(usize, usize, usize)> {
    let o = &cfg.occlusion;
    let m = placed.len();
    let base = o.rate_per_s / rate;
    let ln_med = o.median_s.max(1e-4).ln();
    let max_len = ((o.max_s * rate).round() as usize).max(1);
    // Per marker: base hazard, and which shadow applies (0, 1, or none).
    let hazard: Vec<(f64, usize)> = placed
        .iter()
        .map(|p| {
            let h = base * if p.medial { o.medial_factor } else { 1.0 };
            let s = match p.side {
                1 => 0,
                -1 => 1,
                _ => 2,
            };
            (h, s)
        })
        .collect();
    // Thinning: candidate onsets at the largest hazard any frame can have (geometric
    // gaps between candidates), each kept with probability hazard / bound. The cost is
    // per candidate, not per frame.
    let shadow_max = 1.0 + 3.0 * o.side_correlation.max(0.0);
    let tau = std::f64::consts::TAU;
    let mut gaps = Vec::new();
    // A reduced protocol: whole regions absent (never all the markers).
    let dropped: Vec<bool> = if fast.unit() < o.reduced_protocol_prob {
        let kind = (fast.unit() * 3.0) as usize;
        let drop: Vec<bool> = placed
            .iter()
            .map(|p| match kind {
                0 => matches!(p.region, Region::Trunk | Region::Head | Region::Arm),
                1 => matches!(p.region, Region::Head | Region::Arm),
                _ => p.region == Region::Arm,
            })
            .collect();
        if drop.iter().all(|&d| d) {
            vec![false; placed.len()]
        } else {
            drop
        }
    } else {
        vec![false; placed.len()]
    };
    // The protocol's absent markers (a sacrum marker for the PSIS, no heels), unless
    // that would leave no marker at all.
    let dropped: Vec<bool> = if dropped.iter().zip(absent).all(|(&d, &a)| d || a) {
        dropped
    } else {
        dropped.iter().zip(absent).map(|(&d, &a)| d || a).collect()
    };
    for (j, &(h0, s)) in hazard.iter().enumerate() {
        if dropped[j] {
            gaps.push((0, frames, j));
            continue;
        }
        let foot = placed[j].region == Region::Foot;
        let bound = h0
            * if s < 2 { shadow_max } else { 1.0 }
            * if foot { o.foot_factor.max(1.0) } else { 1.0 };
        if bound.is_nan() || bound <= 0.0 {
            continue;
        }
        let ln_keep = (1.0 - bound.min(1.0)).ln(); // -inf when bound >= 1: every frame
        let mut f = 0usize;
        loop {
            if ln_keep.is_finite() {
                let u = 1.0 - fast.unit(); // (0, 1]
                let skip = (u.ln() / ln_keep).floor();
                if skip.is_nan() || skip >= frames as f64 {
                    break;
                }
                f += skip as usize;
            }
            if f >= frames {
                break;
            }
            let mut h = h0;
            if s < 2 {
                let t = f as f64 / rate;
                let (sin, _) = math::sin_cos(tau * shadow.freq[s] * t + shadow.phase[s]);
                h *= 1.0 + 3.0 * o.side_correlation * sin.max(0.0);
            }
            if foot && low[key_of(f) * m + j] {
                h *= o.foot_factor;
            }
            if fast.unit() * bound.max(h) < h {
                let len = (ln_med + o.log_sigma * fast.normal()).exp() * rate;
                let len = (len.round() as usize).clamp(1, max_len);
                let end = (f + len).min(frames);
                gaps.push((f, end, j));
                f = end;
            } else {
                f += 1;
            }
        }
    }
    gaps.sort_unstable();
    gaps
}

/// One ghost event: a short-lived duplicate of marker `src` at offset `off` (mm), in
/// frames `first..=last`, written to ghost column `pool` (events of one pool never
/// overlap in time).
struct GhostEvent {
    src: usize,
    first: usize,
    last: usize,
    off: [f32; 3],
    pool: usize,
}

/// Draws the ghost events of a trial (Poisson count, exponential lengths, random
/// direction and distance) and packs them into pools by time, sorted by first frame.
fn draw_ghosts(
    cfg: &SynthConfig,
    frames: usize,
    rate: f64,
    m: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<GhostEvent> {
    let g = &cfg.ghosts;
    if m == 0 || frames == 0 {
        return Vec::new();
    }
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
    let mut events: Vec<GhostEvent> = (0..n)
        .map(|_| {
            let src = rng.random_range(0..m);
            let first = rng.random_range(0..frames);
            let mean = (max_len as f64 / 3.0).max(1.0);
            let len = ((-mean * (1.0 - rng.random_range(0.0..1.0f64)).ln()).ceil() as usize)
                .clamp(1, max_len);
            let dir: [f64; 3] = rand_distr::UnitSphere.sample(rng);
            let dist = uniform(rng, g.distance_mm);
            GhostEvent {
                src,
                first,
                last: (first + len - 1).min(frames - 1),
                off: [
                    (dir[0] * dist) as f32,
                    (dir[1] * dist) as f32,
                    (dir[2] * dist) as f32,
                ],
                pool: 0,
            }
        })
        .collect();
    events.sort_by_key(|e| e.first);
    // First-fit packing: a pool is free once its last event ended a frame earlier.
    let mut ends: Vec<usize> = Vec::new();
    for e in events.iter_mut() {
        e.pool = match ends.iter().position(|&end| end + 1 < e.first) {
            Some(i) => i,
            None => {
                ends.push(0);
                ends.len() - 1
            }
        };
        ends[e.pool] = e.last;
    }
    events
}

/// What fills one extraneous column.
struct ExtraSpec {
    kind: ExtraKind,
    fill: ExtraFill,
}

impl ExtraSpec {
    /// For a second person, the marker copied.
    fn source(&self) -> Option<usize> {
        match self.fill {
            ExtraFill::Person { src, .. } => Some(src),
            ExtraFill::Fixed { .. } | ExtraFill::Between { .. } => None,
        }
    }
}

enum ExtraFill {
    /// Marker `src`'s trajectory played backwards in time, turned by the angle (sin, cos)
    /// about the vertical and moved by the horizontal shift (mm).
    Person {
        src: usize,
        sin: f64,
        cos: f64,
        shift: [f64; 2],
    },
    /// The point `t` of the way from marker `a` to marker `b` (before noise and
    /// occlusion), moved `out` mm horizontally at right angles to a -> b, to the side
    /// `side` (+1 right, -1 left) of a line a -> b that points backwards (TOE -> HEE): a
    /// marker on the subject near two of the set's; `sacrum` for the SACR that replaces
    /// the PSIS.
    Between {
        a: usize,
        b: usize,
        t: f32,
        out: f32,
        side: f32,
        sacrum: bool,
    },
    /// A fixed point (mm, lab axes) with on/off switching probabilities per frame.
    Fixed {
        pos: [f64; 3],
        reflection: bool,
        p_on: f64,
        p_off: f64,
    },
}

/// A second person: a subset of this subject's markers, each an [`ExtraFill::Person`].
fn plan_second_person(
    cfg: &SynthConfig,
    placed: &[Placed],
    rng: &mut ChaCha8Rng,
    out: &mut Vec<ExtraSpec>,
) {
    let e = &cfg.extraneous;
    if placed.is_empty() || !rng.random_bool(e.second_person_prob.clamp(0.0, 1.0)) {
        return;
    }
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
    let dir: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let (sin, cos) = ang.sin_cos();
    let shift = [dist * dir.cos(), dist * dir.sin()];
    for &j in &idx[..n] {
        out.push(ExtraSpec {
            kind: ExtraKind::SecondPerson,
            fill: ExtraFill::Person {
                src: j,
                sin,
                cos,
                shift,
            },
        });
    }
}

/// Markers on the body outside the set: (from, to, fraction of the way, outward offset
/// in mm) with the side prefix left off (Plug-in Gait names; recipes whose markers the
/// set lacks are skipped). The first, the fifth metatarsal head, is placed on both feet.
const BODY_MARKERS: &[(&str, &str, [f32; 2], [f32; 2])] = &[
    // Fifth metatarsal head: behind the toe marker and lateral to it (test1.c3d: 25 mm
    // behind, 59 mm lateral, at its height).
    ("TOE", "HEE", [0.08, 0.3], [35.0, 70.0]),
    ("ANK", "TOE", [0.3, 0.6], [0.0, 0.0]), // midfoot
    ("THI", "KNE", [0.3, 0.7], [0.0, 0.0]), // thigh cluster
    ("TIB", "ANK", [0.3, 0.7], [0.0, 0.0]), // shank cluster
    ("KNE", "TIB", [0.3, 0.7], [0.0, 0.0]), // tibial tuberosity
    ("UPA", "ELB", [0.3, 0.7], [0.0, 0.0]), // upper-arm cluster
    ("FRM", "WRA", [0.3, 0.7], [0.0, 0.0]), // forearm cluster
];

/// With probability `body_markers_prob`, 1-3 different recipes of [`BODY_MARKERS`], each
/// on a random side (the fifth metatarsal on both).
fn plan_body_markers(
    cfg: &SynthConfig,
    placed: &[Placed],
    rng: &mut ChaCha8Rng,
    out: &mut Vec<ExtraSpec>,
) {
    if !rng.random_bool(cfg.extraneous.body_markers_prob.clamp(0.0, 1.0)) {
        return;
    }
    let find = |l: String| placed.iter().position(|m| m.label == l);
    let n = rng.random_range(1..=3usize);
    let mut chosen = [usize::MAX; 3];
    for i in 0..n {
        let mut r = rng.random_range(0..BODY_MARKERS.len());
        while chosen[..i].contains(&r) {
            r = rng.random_range(0..BODY_MARKERS.len());
        }
        chosen[i] = r;
        let (from, to, t, o) = BODY_MARKERS[r];
        let sides: &[&str] = match (r, rng.random_bool(0.5)) {
            (0, _) => &["L", "R"],
            (_, true) => &["L"],
            (_, false) => &["R"],
        };
        let t = rng.random_range(t[0]..=t[1]);
        let o = if o[1] > o[0] {
            rng.random_range(o[0]..=o[1])
        } else {
            o[0]
        };
        for side in sides {
            if let (Some(a), Some(b)) = (find(format!("{side}{from}")), find(format!("{side}{to}")))
            {
                out.push(ExtraSpec {
                    kind: ExtraKind::BodyMarker,
                    fill: ExtraFill::Between {
                        a,
                        b,
                        t,
                        out: o,
                        side: if *side == "R" { 1.0 } else { -1.0 },
                        sacrum: false,
                    },
                });
            }
        }
    }
}

/// Static objects (always visible but for rare drop-outs) and reflections (bursts).
fn plan_static_and_reflections(
    cfg: &SynthConfig,
    rate: f64,
    z_up: bool,
    rng: &mut ChaCha8Rng,
    out: &mut Vec<ExtraSpec>,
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
        let (p_on, p_off) = if reflection {
            (
                1.0 / (rng.random_range(0.5..3.0) * rate),
                1.0 / (rng.random_range(0.05..0.5) * rate),
            )
        } else {
            (1.0, 0.05 / rate)
        };
        out.push(ExtraSpec {
            kind: if reflection {
                ExtraKind::Reflection
            } else {
                ExtraKind::Static
            },
            fill: ExtraFill::Fixed {
                pos,
                reflection,
                p_on,
                p_off,
            },
        });
    }
}

/// The tracker view: per track, its fragments as (source point, span). Fragments break
/// at gaps, at random extra breaks, and at swaps of close markers.
#[allow(clippy::too_many_arguments)]
fn fragment(
    cfg: &SynthConfig,
    keys: &[f32],
    kr: f64,
    key_frame: &dyn Fn(usize) -> usize,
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
    let mut pieces = Pieces::new(pieces, m);
    if fr.enabled && fr.swap_prob > 0.0 && m > 1 {
        // Encounters are looked for in the clean key postures (the motion model's own
        // resolution, 25 Hz and up; 4 times less data than the frames): a coarse scan
        // every ~200 ms finds the pairs closer than 150 mm, then every key of the
        // intervals next to such a sample is checked for distance < `swap_distance_mm`.
        // A swap at a frame where either marker is occluded does not happen.
        let kw = m * 3;
        let nk = keys.len() / kw.max(1);
        let coarse = ((kr / 5.0).round() as usize).max(1);
        let n_coarse = nk.div_ceil(coarse);
        // Per coarse sample, the pairs (a << 16 | b, ascending) closer than 150 mm, by a
        // sweep over the markers sorted along the first lab axis.
        let mut close: Vec<Vec<u32>> = vec![Vec::new(); n_coarse];
        let mut order: Vec<usize> = (0..m).collect();
        const NEAR: f32 = 150.0;
        for (ci, list) in close.iter_mut().enumerate() {
            let r = &keys[ci * coarse * kw..(ci * coarse + 1) * kw];
            // Nearly sorted from the previous sample: insertion sort is linear.
            for i in 1..m {
                let mut j = i;
                while j > 0 && r[order[j - 1] * 3] > r[order[j] * 3] {
                    order.swap(j - 1, j);
                    j -= 1;
                }
            }
            for (i, &a) in order.iter().enumerate() {
                let pa = &r[a * 3..a * 3 + 3];
                for &b in &order[i + 1..] {
                    let pb = &r[b * 3..b * 3 + 3];
                    if pb[0] - pa[0] >= NEAR {
                        break;
                    }
                    let d =
                        (pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2);
                    if d < NEAR * NEAR {
                        let (x, y) = (a.min(b), a.max(b));
                        list.push(((x as u32) << 16) | y as u32);
                    }
                }
            }
            list.sort_unstable();
        }
        let lim = (fr.swap_distance_mm * fr.swap_distance_mm) as f32;
        let p = fr.swap_prob.clamp(0.0, 1.0);
        // Onset = close at this key and not at the previous one.
        let mut last_close = vec![usize::MAX; m * m];
        let mut active: Vec<u32> = Vec::new();
        let mut k = 1;
        while k < nk {
            let ci = k / coarse;
            let (lo, hi) = (&close[ci], close.get(ci + 1).map_or(&[][..], |v| &v[..]));
            active.clear();
            active.extend_from_slice(lo);
            active.extend_from_slice(hi);
            active.sort_unstable();
            active.dedup();
            let interval_end = ((ci + 1) * coarse).min(nk);
            while k < interval_end {
                let r = &keys[k * kw..(k + 1) * kw];
                for &ab in &active {
                    let (a, b) = ((ab >> 16) as usize, (ab & 0xffff) as usize);
                    let pair = a * m + b;
                    let (pa, pb) = (&r[a * 3..a * 3 + 3], &r[b * 3..b * 3 + 3]);
                    let d =
                        (pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2) + (pa[2] - pb[2]).powi(2);
                    if d < lim {
                        let onset = last_close[pair] != k - 1;
                        last_close[pair] = k;
                        if onset && rng.random_bool(p) {
                            let f = key_frame(k);
                            if f > 0 {
                                pieces.swap(a, b, f);
                            }
                        }
                    }
                }
                k += 1;
            }
        }
    }
    let pieces = pieces.all;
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

/// The pieces of the tracker view being built: (source point, span, track), with each
/// marker's pieces in time order so that a swap finds its pieces in O(1) amortised.
struct Pieces {
    all: Vec<(usize, Span, usize)>,
    /// Per marker, indices into `all` in time order, and a cursor into that list.
    by_marker: Vec<Vec<usize>>,
    cursor: Vec<usize>,
}

impl Pieces {
    fn new(all: Vec<(usize, Span, usize)>, m: usize) -> Pieces {
        let mut by_marker = vec![Vec::new(); m];
        for (i, (j, _, _)) in all.iter().enumerate() {
            if *j < m {
                by_marker[*j].push(i);
            }
        }
        for l in by_marker.iter_mut() {
            l.sort_by_key(|&i| all[i].1.first);
        }
        Pieces {
            all,
            by_marker,
            cursor: vec![0; m],
        }
    }

    /// The position in `by_marker[j]` of the piece of marker `j` that contains `f` and
    /// starts before it. Calls must come in non-decreasing `f`.
    fn find(&mut self, j: usize, f: usize) -> Option<usize> {
        let l = &self.by_marker[j];
        let mut c = self.cursor[j];
        while c + 1 < l.len() && self.all[l[c + 1]].1.first <= f {
            c += 1;
        }
        self.cursor[j] = c;
        let s = &self.all[*l.get(c)?].1;
        (s.first < f && s.last >= f).then_some(c)
    }

    /// Markers `a` and `b` swap tracks at frame `f` (both visible there): each one's
    /// piece is cut at `f` and its tail continues the other's track. Swaps must come in
    /// non-decreasing `f` (then no later piece of either track exists yet).
    fn swap(&mut self, a: usize, b: usize, f: usize) {
        let (Some(ca), Some(cb)) = (self.find(a, f), self.find(b, f)) else {
            return;
        };
        let (ia, ib) = (self.by_marker[a][ca], self.by_marker[b][cb]);
        let (ta, tb) = (self.all[ia].2, self.all[ib].2);
        let mut tail_a = self.all[ia].1.clone();
        tail_a.first = f;
        self.all[ia].1.last = f - 1;
        let mut tail_b = self.all[ib].1.clone();
        tail_b.first = f;
        self.all[ib].1.last = f - 1;
        self.all.push((a, tail_a, tb));
        self.by_marker[a].insert(ca + 1, self.all.len() - 1);
        self.all.push((b, tail_b, ta));
        self.by_marker[b].insert(cb + 1, self.all.len() - 1);
    }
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
