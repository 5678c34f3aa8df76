//! Feature vectors (thesis 5.3.3-5.3.5): for the window of marker m, its K nearest
//! neighbours by trajectory similarity and, per frame, their positions, speeds and
//! accelerations. The exact layout is documented in the crate docs ([`crate`]).

use ndarray::Array3;

use crate::config::{FeatureConfig, Scales, Variant, PER_NEIGHBOUR};
use crate::preprocess::Prepared;
use crate::windows::Window;
use crate::Error;

/// One neighbour candidate of the current window (scratch, reused).
#[derive(Debug, Clone, Copy)]
struct Cand {
    /// 0 when visible together with m in at least half the window's frames, else 1.
    tier: u8,
    /// Mean distance to m over the co-visible frames (metres).
    mean: f64,
    /// Number of co-visible frames.
    n: u32,
    /// Tie-break on values (not on the point index, which would break invariance to
    /// point order): sum of the coordinates over the co-visible frames.
    tb: f64,
    /// Point index.
    q: u32,
    /// The window frames (0-based, inclusive) the candidate is taken from: all of them,
    /// or with [`FeatureExtractor::split_runs`] one continuous run of the point's samples.
    t0: u32,
    t1: u32,
}

fn cand_order(a: &Cand, b: &Cand) -> std::cmp::Ordering {
    a.tier
        .cmp(&b.tier)
        .then(a.mean.total_cmp(&b.mean))
        .then(b.n.cmp(&a.n))
        .then(a.tb.total_cmp(&b.tb))
}

/// Computes feature windows into caller-provided buffers, reusing its scratch space:
/// after the first call on a trial of a given size, computing does not allocate.
#[derive(Debug, Clone)]
pub struct FeatureExtractor {
    cfg: FeatureConfig,
    scales: Scales,
    t: usize,
    f: usize,
    k: usize,
    cands: Vec<Cand>,
    /// Per frame of the window: value vector of the current series.
    c: Vec<[f64; 3]>,
    vis: Vec<bool>,
    speed: Vec<f64>,
    acc: Vec<f64>,
    /// Floor level under the current window (body frame, at its middle frame), metres.
    floor: f64,
    /// Mean motion direction of the current window (body frame), when it has one.
    motion: Option<[f64; 3]>,
    /// Each continuous run of a point's samples in a window is its own candidate.
    split_runs: bool,
}

/// The samples a window's features read, frames x points x 3 each: the window's own
/// marker from `own`, its neighbours from `others` (the same, or a copy with some hidden).
#[derive(Clone, Copy)]
struct Samples<'a> {
    own: &'a [f64],
    others: &'a [f64],
}

impl FeatureExtractor {
    /// An extractor for `cfg` (T = `cfg.window`, F = `cfg.n_features()`, scales from
    /// `cfg.scales`, all 1 when none).
    pub fn new(cfg: &FeatureConfig) -> FeatureExtractor {
        let t = cfg.window.max(1);
        FeatureExtractor {
            cfg: cfg.clone(),
            scales: cfg.scales_or_one(),
            t,
            f: cfg.n_features(),
            k: cfg.neighbours,
            cands: Vec::new(),
            c: vec![[0.0; 3]; t],
            vis: vec![false; t],
            speed: vec![0.0; t],
            acc: vec![0.0; t],
            floor: 0.0,
            motion: None,
            split_runs: false,
        }
    }

    /// With `on`, every continuous run of a point's samples within a window is its own
    /// neighbour candidate, as if each run were a point of its own (off by default: a
    /// point is one candidate, its missing frames flagged). Labelling turns it on: a
    /// point of the prepared trial then holds several pieces (runs separated by gaps
    /// longer than `max_gap`, [`crate::pieces::find_pieces`]), and the features equal
    /// those of the trial split into one point per piece
    /// ([`crate::pieces::split_pieces_with_gap`]) exactly, candidates in the same order,
    /// without its frames x pieces samples.
    pub fn split_runs(mut self, on: bool) -> FeatureExtractor {
        self.split_runs = on;
        self
    }

    /// The configuration in use.
    pub fn config(&self) -> &FeatureConfig {
        &self.cfg
    }

    /// Values per window, T x F.
    pub fn window_size(&self) -> usize {
        self.t * self.f
    }

    /// Fills `out` (`windows.len() * T * F` values, window-major, then frame, then
    /// feature) with the features of `windows` of `prepared`; frames after a window's
    /// length are zero. Every value is finite.
    ///
    /// Errors (nothing written past the failing window): `out` of the wrong length, a
    /// window naming a point or frame outside the trial, `first > last`, or a window
    /// longer than T.
    pub fn compute(
        &mut self,
        prepared: &Prepared,
        windows: &[Window],
        out: &mut [f32],
    ) -> Result<(), Error> {
        self.compute_among(prepared, prepared, windows, out)
    }

    /// As [`FeatureExtractor::compute`], but the neighbours are read from `among`, a copy of
    /// `prepared` (same frames and points) in which some samples are hidden (NaN): each
    /// window's own marker is read from `prepared`, so a piece hidden from the others'
    /// neighbourhoods still has its own features, among the points left in `among`.
    ///
    /// Errors as [`FeatureExtractor::compute`], and when `among` differs in shape.
    pub fn compute_among(
        &mut self,
        prepared: &Prepared,
        among: &Prepared,
        windows: &[Window],
        out: &mut [f32],
    ) -> Result<(), Error> {
        let ws = self.window_size();
        if out.len() != windows.len() * ws {
            return Err(Error::Shape(format!(
                "output of {} values for {} windows of {} x {}",
                out.len(),
                windows.len(),
                self.t,
                self.f
            )));
        }
        let (std, std_among) = (
            prepared.points.as_standard_layout(),
            among.points.as_standard_layout(),
        );
        let (data, others) = samples(prepared, &std, among, &std_among)?;
        let (nf, np) = (prepared.frames(), prepared.n_points());
        let body = match (self.cfg.variant, &prepared.body) {
            (v, None) if v.uses_body_frame() => {
                return Err(Error::Shape(format!(
                    "the {v} variant needs a trial prepared with a variant of the body frame"
                )))
            }
            (_, b) => b.as_ref(),
        };
        let rate = if self.cfg.rate_scaled && prepared.rate.is_finite() && prepared.rate > 0.0 {
            prepared.rate
        } else {
            1.0
        };
        if self.cands.capacity() < np {
            self.cands.reserve(np);
        }
        for (w, o) in windows.iter().zip(out.chunks_exact_mut(ws)) {
            let (m, a, b) = window_bounds(w, nf, np, self.t)?;
            let axes = body.map(|bf| bf.axes(a, b));
            self.floor = body.map_or(0.0, |bf| bf.floor_at(a + (b - a) / 2));
            self.motion = body
                .filter(|_| self.cfg.facing)
                .map(|bf| bf.mean_motion(a, b));
            self.one(Samples { own: data, others }, np, m, a, b, rate, axes, o);
        }
        Ok(())
    }

    /// Writes into `out` the neighbours the features of `window` of `prepared` are read
    /// from ([`FeatureExtractor::compute`]), nearest first: per neighbour, its point and
    /// the trial frames (inclusive) it is taken from (with [`FeatureExtractor::split_runs`],
    /// one run of the point). A window whose neighbours are all kept computes the same
    /// features when other points are hidden ([`FeatureExtractor::compute_among`]).
    ///
    /// Errors: a window naming a point or frame outside the trial, or longer than T.
    pub fn neighbours(
        &mut self,
        prepared: &Prepared,
        window: &Window,
        out: &mut Vec<(usize, usize, usize)>,
    ) -> Result<(), Error> {
        self.neighbours_among(prepared, prepared, window, out)
    }

    /// As [`FeatureExtractor::neighbours`], among the points of `among` (a copy of
    /// `prepared` with some samples hidden, as [`FeatureExtractor::compute_among`] reads
    /// it): two windows' features among two such copies are the same exactly when their
    /// neighbours are.
    ///
    /// Errors as [`FeatureExtractor::neighbours`], and when `among` differs in shape.
    pub fn neighbours_among(
        &mut self,
        prepared: &Prepared,
        among: &Prepared,
        window: &Window,
        out: &mut Vec<(usize, usize, usize)>,
    ) -> Result<(), Error> {
        out.clear();
        let (std, std_among) = (
            prepared.points.as_standard_layout(),
            among.points.as_standard_layout(),
        );
        let (data, others) = samples(prepared, &std, among, &std_among)?;
        let np = prepared.n_points();
        let (m, a, b) = window_bounds(window, prepared.frames(), np, self.t)?;
        let len = b - a + 1;
        self.load_own(data, np, m, a, len);
        let k = self.choose_neighbours(Samples { own: data, others }, np, a, len, m);
        out.extend(
            self.cands[..k]
                .iter()
                .map(|c| (c.q as usize, a + c.t0 as usize, a + c.t1 as usize)),
        );
        Ok(())
    }

    /// The window's axes for [`Variant::Local`]: forward is the horizontal
    /// part of the mean over the first `k` candidates (the chosen neighbours) of their mean
    /// offset from `m` over the frames both are visible; when that is shorter than
    /// [`LOCAL_HEADING_MIN`], the first neighbour whose horizontal mean offset is not;
    /// when none is, the body frame's `axes` unchanged.
    #[allow(clippy::too_many_arguments)]
    fn local_axes(
        &self,
        data: Samples<'_>,
        np: usize,
        m: usize,
        a: usize,
        len: usize,
        k: usize,
        axes: [[f64; 3]; 3],
    ) -> [[f64; 3]; 3] {
        let up = axes[2];
        let horizontal = |d: [f64; 3]| {
            let u = dot(d, up);
            [d[0] - u * up[0], d[1] - u * up[1], d[2] - u * up[2]]
        };
        let norm = |d: [f64; 3]| dot(d, d).sqrt();
        let mut centroid = [0.0f64; 3];
        let mut first_long: Option<[f64; 3]> = None;
        for cand in &self.cands[..k] {
            let q = cand.q as usize;
            let (mut s, mut n) = ([0.0f64; 3], 0usize);
            for t in cand.t0 as usize..=(cand.t1 as usize).min(len - 1) {
                let i = ((a + t) * np + m) * 3;
                let j = ((a + t) * np + q) * 3;
                if data.own[i].is_finite() && data.others[j].is_finite() {
                    for (c, sc) in s.iter_mut().enumerate() {
                        *sc += data.others[j + c] - data.own[i + c];
                    }
                    n += 1;
                }
            }
            if n == 0 {
                continue;
            }
            let h = horizontal([s[0] / n as f64, s[1] / n as f64, s[2] / n as f64]);
            for c in 0..3 {
                centroid[c] += h[c] / k as f64;
            }
            if first_long.is_none() && norm(h) >= LOCAL_HEADING_MIN {
                first_long = Some(h);
            }
        }
        let fwd = if norm(centroid) >= LOCAL_HEADING_MIN {
            centroid
        } else if let Some(h) = first_long {
            h
        } else {
            return axes;
        };
        let n = norm(fwd);
        let f = [fwd[0] / n, fwd[1] / n, fwd[2] / n];
        [f, crate::body::cross(up, f), up]
    }

    /// Writes the [`FeatureConfig::facing`] pair (the window's mean motion direction
    /// along the forward and left axes of `ax`) into frames `0..len` of `o`, after the
    /// height when there is one.
    fn write_facing(&self, ax: [[f64; 3]; 3], len: usize, o: &mut [f32]) {
        let Some(motion) = self.motion else {
            return;
        };
        let at = usize::from(self.cfg.own_height);
        let pair = [dot(motion, ax[0]) as f32, dot(motion, ax[1]) as f32];
        for t in 0..len {
            o[t * self.f + at..t * self.f + at + 2].copy_from_slice(&pair);
        }
    }

    /// Loads point `m`'s positions over frames `a..a+len` into `self.c`, and whether each
    /// is seen into `self.vis` (unseen positions are zero).
    fn load_own(&mut self, data: &[f64], np: usize, m: usize, a: usize, len: usize) {
        for t in 0..len {
            let i = ((a + t) * np + m) * 3;
            self.vis[t] = data[i].is_finite();
            self.c[t] = if self.vis[t] {
                [data[i], data[i + 1], data[i + 2]]
            } else {
                [0.0; 3]
            };
        }
    }

    /// Fills `self.cands[..k]` with window `a..a+len`'s neighbours of point `m`, in order,
    /// and returns k; `self.c` and `self.vis` must hold `m`'s own positions over the
    /// window (they are read, not changed).
    fn choose_neighbours(
        &mut self,
        data: Samples<'_>,
        np: usize,
        a: usize,
        len: usize,
        m: usize,
    ) -> usize {
        // Candidates (`c` still holds the own positions here): per point, over the
        // window's rows of the trial (a few kilobytes, in cache), distance sums over the
        // frames visible together with m; with `split_runs`, one candidate per run.
        self.cands.clear();
        let frame_row = |t: usize| &data.others[(a + t) * np * 3..(a + t + 1) * np * 3];
        for q in 0..np {
            if q == m {
                continue;
            }
            let (mut sum, mut tbs, mut cnt) = (0.0f64, 0.0f64, 0u32);
            let (mut t0, mut last) = (0usize, None::<usize>);
            for t in 0..len {
                let pq = &frame_row(t)[q * 3..q * 3 + 3];
                if !pq[0].is_finite() {
                    continue;
                }
                if self.split_runs && last.is_some_and(|l| l + 1 < t) {
                    // A new run of q: the last one is a candidate of its own.
                    push_cand(
                        &mut self.cands,
                        q,
                        t0,
                        last.unwrap_or(t0),
                        sum,
                        tbs,
                        cnt,
                        len,
                    );
                    (sum, tbs, cnt) = (0.0, 0.0, 0);
                    t0 = t;
                }
                if last.is_none() {
                    t0 = t;
                }
                last = Some(t);
                if !self.vis[t] {
                    continue;
                }
                let pm = self.c[t];
                let d = [pq[0] - pm[0], pq[1] - pm[1], pq[2] - pm[2]];
                sum += (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                tbs += pq[0] + pq[1] + pq[2];
                cnt += 1;
            }
            if let Some(l) = last {
                let t1 = if self.split_runs { l } else { len - 1 };
                let t0 = if self.split_runs { t0 } else { 0 };
                push_cand(&mut self.cands, q, t0, t1, sum, tbs, cnt, len);
            }
        }
        let k = self.k.min(self.cands.len());
        if k > 0 && self.cands.len() > k {
            self.cands.select_nth_unstable_by(k - 1, cand_order);
        }
        self.cands[..k].sort_unstable_by(cand_order);
        k
    }

    /// Computes one window into `o` (T x F).
    #[allow(clippy::too_many_arguments)]
    fn one(
        &mut self,
        data: Samples<'_>,
        np: usize,
        m: usize,
        a: usize,
        b: usize,
        rate: f64,
        axes: Option<[[f64; 3]; 3]>,
        o: &mut [f32],
    ) {
        o.fill(0.0);
        let len = b - a + 1;
        let f = self.f;
        let at = |fr: usize, p: usize| -> [f64; 3] {
            let i = (fr * np + p) * 3;
            [data.own[i], data.own[i + 1], data.own[i + 2]]
        };
        let other = |fr: usize, p: usize| -> [f64; 3] {
            let i = (fr * np + p) * 3;
            [data.others[i], data.others[i + 1], data.others[i + 2]]
        };
        let s = self.scales;
        // Own marker block.
        self.load_own(data.own, np, m, a, len);
        derivs(
            &self.c[..len],
            &self.vis[..len],
            rate,
            &mut self.speed,
            &mut self.acc,
        );
        let own = self.cfg.own_features();
        let height = match (self.cfg.own_height, axes) {
            (true, Some(ax)) => Some((ax[2], self.floor)),
            _ => None,
        };
        for t in 0..len {
            let row = &mut o[t * f..t * f + own];
            if self.cfg.variant == Variant::Absolute {
                for (r, c) in row.iter_mut().zip(self.c[t]) {
                    *r = (c / s.position) as f32;
                }
            }
            if let Some((up, floor)) = height {
                if self.vis[t] {
                    row[0] = (dot(up, self.c[t]) - floor) as f32;
                }
            }
            row[own - 2] = (self.speed[t] / s.own_velocity) as f32;
            row[own - 1] = (self.acc[t] / s.own_acceleration) as f32;
        }
        let k = self.choose_neighbours(data, np, a, len, m);
        if k == 0 {
            if let (true, Some(ax)) = (self.cfg.facing, axes) {
                self.write_facing(ax, len, o);
            }
            return;
        }
        let axes = match axes {
            Some(ax) if self.cfg.variant == Variant::Local => {
                Some(self.local_axes(data, np, m, a, len, k, ax))
            }
            other => other,
        };
        if let (true, Some(ax)) = (self.cfg.facing, axes) {
            self.write_facing(ax, len, o);
        }
        for slot in 0..k {
            let cand = self.cands[slot];
            let q = cand.q as usize;
            let (t0, t1) = (cand.t0 as usize, cand.t1 as usize);
            // The neighbour's series replaces `c` (own positions are re-read from data).
            for t in 0..len {
                let pm = at(a + t, m);
                let pq = other(a + t, q);
                let vis = pm[0].is_finite() && pq[0].is_finite() && t0 <= t && t <= t1;
                self.vis[t] = vis;
                self.c[t] = if !vis {
                    [0.0; 3]
                } else {
                    match self.cfg.variant {
                        Variant::Absolute => pq,
                        Variant::Relative => [pq[0] - pm[0], pq[1] - pm[1], pq[2] - pm[2]],
                        Variant::Body | Variant::Upright | Variant::Local => {
                            let d = [pq[0] - pm[0], pq[1] - pm[1], pq[2] - pm[2]];
                            match axes {
                                Some(ax) => [dot(ax[0], d), dot(ax[1], d), dot(ax[2], d)],
                                None => d,
                            }
                        }
                    }
                };
            }
            derivs(
                &self.c[..len],
                &self.vis[..len],
                rate,
                &mut self.speed,
                &mut self.acc,
            );
            let base = own + slot * PER_NEIGHBOUR;
            for t in 0..len {
                let row = &mut o[t * f + base..t * f + base + PER_NEIGHBOUR];
                if !self.vis[t] {
                    continue;
                }
                row[0] = (self.c[t][0] / s.position) as f32;
                row[1] = (self.c[t][1] / s.position) as f32;
                row[2] = (self.c[t][2] / s.position) as f32;
                row[3] = (self.speed[t] / s.velocity) as f32;
                row[4] = (self.acc[t] / s.acceleration) as f32;
                row[5] = 1.0;
            }
        }
        // Guard against overflow to inf in f32 (absurd coordinates): clamp.
        for v in o.iter_mut() {
            if !v.is_finite() {
                *v = if v.is_nan() {
                    0.0
                } else {
                    v.signum() * f32::MAX
                };
            }
        }
    }
}

/// Adds point `q`'s candidate over window frames `t0..=t1` (window of `len` frames), with
/// its distance sum, tie-break sum and count of frames visible together with m, when it
/// has any.
/// The flat samples of `prepared` and of `among` (their points in standard layout,
/// `std` and `std_among`), or an error when they are not frames x points x 3 of one shape.
fn samples<'a>(
    prepared: &Prepared,
    std: &'a ndarray::CowArray<'_, f64, ndarray::Ix3>,
    among: &Prepared,
    std_among: &'a ndarray::CowArray<'_, f64, ndarray::Ix3>,
) -> Result<(&'a [f64], &'a [f64]), Error> {
    let data = std.as_slice().unwrap_or(&[]);
    let others = std_among.as_slice().unwrap_or(&[]);
    if data.len() != prepared.frames() * prepared.n_points() * 3 {
        return Err(Error::Shape(
            "prepared points are not frames x points x 3".into(),
        ));
    }
    if others.len() != data.len() || among.points.dim() != prepared.points.dim() {
        return Err(Error::Shape(
            "the neighbours' points differ in shape from the prepared trial's".into(),
        ));
    }
    Ok((data, others))
}

/// Window `w`'s point, first and last frame, or an error when it lies outside a trial of
/// `nf` frames x `np` points, has `first > last`, or is longer than `t` frames.
fn window_bounds(
    w: &Window,
    nf: usize,
    np: usize,
    t: usize,
) -> Result<(usize, usize, usize), Error> {
    let (m, a, b) = (w.marker as usize, w.first as usize, w.last as usize);
    if m >= np || b >= nf || a > b || b - a + 1 > t {
        return Err(Error::Window(format!(
            "window {w:?} outside a trial of {nf} frames x {np} points or longer than {t}"
        )));
    }
    Ok((m, a, b))
}

#[allow(clippy::too_many_arguments)]
fn push_cand(
    cands: &mut Vec<Cand>,
    q: usize,
    t0: usize,
    t1: usize,
    sum: f64,
    tb: f64,
    n: u32,
    len: usize,
) {
    if n == 0 {
        return;
    }
    cands.push(Cand {
        tier: if 2 * n as usize >= len { 0 } else { 1 },
        mean: sum / n as f64,
        n,
        tb,
        q: q as u32,
        t0: t0 as u32,
        t1: t1 as u32,
    });
}

/// Shortest horizontal offset (metres) that may define a window's forward axis with
/// [`Variant::Local`] (5 mm: shorter ones turn with marker noise).
pub const LOCAL_HEADING_MIN: f64 = 0.005;

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Speed and acceleration norms of a series by backward differences, scaled by `rate`
/// (see the crate docs): `v[t] = |c[t] - c[t-1]| r` when t and t-1 are visible, `v[0] =
/// v[1]`; `a[t] = |(c[t] - c[t-1]) - (c[t-1] - c[t-2])| r^2` when t, t-1, t-2 are
/// visible, `a[0] = a[1] = a[2]`; anything undefined is 0.
fn derivs(c: &[[f64; 3]], vis: &[bool], rate: f64, speed: &mut [f64], acc: &mut [f64]) {
    let len = c.len();
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let sub = |x: [f64; 3], y: [f64; 3]| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
    for t in 0..len {
        speed[t] = 0.0;
        acc[t] = 0.0;
    }
    for t in 1..len {
        if vis[t] && vis[t - 1] {
            speed[t] = norm(sub(c[t], c[t - 1])) * rate;
        }
        if t >= 2 && vis[t] && vis[t - 1] && vis[t - 2] {
            let d1 = sub(c[t], c[t - 1]);
            let d0 = sub(c[t - 1], c[t - 2]);
            acc[t] = norm(sub(d1, d0)) * rate * rate;
        }
    }
    if len >= 2 && vis[0] && vis[1] {
        speed[0] = speed[1];
    }
    if len >= 3 && vis[0] && vis[1] && vis[2] {
        acc[0] = acc[2];
        acc[1] = acc[2];
    }
}

/// Smallest scales [`ScaleAccumulator::finish`] returns: position 1 mm, speeds 1 mm/s,
/// accelerations 10 mm/s^2 (in metres; the same numbers per frame when not rate-scaled).
pub const SCALE_FLOORS: [f64; 5] = [1e-3, 1e-3, 1e-2, 1e-3, 1e-2];

/// Running means of the unscaled feature magnitudes over windows (thesis 5.3.4), from
/// which [`Scales`] are made.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScaleAccumulator {
    sums: [f64; 5],
    counts: [u64; 5],
    windows: u64,
}

impl ScaleAccumulator {
    /// Adds one window of features computed WITHOUT scales (`cfg.scales = None`), of
    /// true length `len`: neighbour coordinates (absolute values) and norms count where
    /// the neighbour's visibility flag is 1; own norms count on every true frame.
    pub fn add(&mut self, cfg: &FeatureConfig, window: &[f32], len: usize) {
        let f = cfg.n_features();
        let own = cfg.own_features();
        for t in 0..len.min(cfg.window) {
            let Some(row) = window.get(t * f..(t + 1) * f) else {
                return;
            };
            self.sums[3] += row[own - 2] as f64;
            self.sums[4] += row[own - 1] as f64;
            self.counts[3] += 1;
            self.counts[4] += 1;
            for k in 0..cfg.neighbours {
                let n = &row[own + k * PER_NEIGHBOUR..own + (k + 1) * PER_NEIGHBOUR];
                if n[5] != 1.0 {
                    continue;
                }
                self.sums[0] += (n[0].abs() + n[1].abs() + n[2].abs()) as f64;
                self.counts[0] += 3;
                self.sums[1] += n[3] as f64;
                self.counts[1] += 1;
                self.sums[2] += n[4] as f64;
                self.counts[2] += 1;
            }
        }
        self.windows += 1;
    }

    /// Merges another accumulator into this one.
    pub fn merge(&mut self, other: &ScaleAccumulator) {
        for i in 0..5 {
            self.sums[i] += other.sums[i];
            self.counts[i] += other.counts[i];
        }
        self.windows += other.windows;
    }

    /// The means as scales. A mean without samples (or not finite) becomes 1 (no
    /// scaling); a mean below [`SCALE_FLOORS`] (e.g. a training set of rigid motion,
    /// whose relative speeds are all ~0) is raised to the floor, so that scaling never
    /// amplifies rounding noise.
    pub fn finish(&self) -> Scales {
        let m = |i: usize| {
            if self.counts[i] == 0 {
                return 1.0;
            }
            let v = self.sums[i] / self.counts[i] as f64;
            if v.is_finite() {
                v.max(SCALE_FLOORS[i])
            } else {
                1.0
            }
        };
        Scales {
            position: m(0),
            velocity: m(1),
            acceleration: m(2),
            own_velocity: m(3),
            own_acceleration: m(4),
            windows: self.windows,
        }
    }
}

/// Convenience: features of all `windows` as a new `N x T x F` array (allocates the
/// output; use [`FeatureExtractor::compute`] with a reused buffer in loops).
pub fn compute_array(
    prepared: &Prepared,
    windows: &[Window],
    cfg: &FeatureConfig,
) -> Result<Array3<f32>, Error> {
    let mut fx = FeatureExtractor::new(cfg);
    let (t, f) = (cfg.window.max(1), cfg.n_features());
    let mut out = Array3::<f32>::zeros((windows.len(), t, f));
    let slice = out
        .as_slice_mut()
        .ok_or_else(|| Error::Shape("output array not contiguous".into()))?;
    fx.compute(prepared, windows, slice)?;
    Ok(out)
}
