//! Stage 4, the frames: one frame-major pass that interpolates the markers, adds the
//! extraneous points, noise, occlusion gaps and ghosts, and records residuals and every
//! column's visible runs on the way. The per-frame work does not allocate.

use crate::config::SynthConfig;
use crate::fastrng::{Fast, Lanes};

use super::extras::{Axes, ExtraPoints};
use super::ghosts::GhostEvent;
use super::interp::Interp;
use super::kinematics::KeyPostures;
use super::plan::{Columns, Corruption};
use super::scene::Scene;

/// The frames of a trial, all columns of the plan's layout.
pub(super) struct Rendered {
    /// Frames of the trial.
    pub frames: usize,
    /// The column layout.
    pub cols: Columns,
    /// Frame x column x 3 (mm; NaN where missing).
    pub points: Vec<f32>,
    /// Frame x column (the noise level where present, else -1).
    pub residuals: Vec<f32>,
    /// Per column, its visible runs `(first, last)` (inclusive), in time order.
    pub spans: Vec<Vec<(usize, usize)>>,
    /// Per ghost column, its events that were seen: `(first, last, source marker)`
    /// (a ghost of an occluded marker is not seen; a pool can end up empty).
    pub pools: Vec<Vec<(usize, usize, usize)>>,
}

/// Builds every frame of the trial: occlusion gaps are planned first (from `fast`), then
/// the noise lanes are seeded from it and the frames are built in order.
pub(super) fn render(
    cfg: &SynthConfig,
    scene: &Scene,
    keys: &KeyPostures,
    plan: &Corruption,
    fast: &mut Fast,
) -> Rendered {
    let cols = plan.columns(scene.markers());
    // Occlusion gaps, planned from the key postures alone.
    let mut gaps = match &plan.shadow {
        Some(sh) => sh.gaps(cfg, scene, keys, &plan.protocol.absent, fast),
        None => Vec::new(),
    };
    // Markers under a body on the floor are hidden whatever the occlusion settings.
    let buried = buried_gaps(keys);
    if !buried.is_empty() {
        gaps.extend(buried);
        gaps.sort_unstable();
    }
    let mut pass = FramePass::new(scene, keys, plan, cols, gaps, fast);
    for f in 0..scene.frames {
        pass.frame(f);
    }
    pass.finish()
}

/// The frames `(first, end, marker)` where a marker other than a foot's lies under the
/// body on the floor ([`KeyPostures::buried`]), by marker and frame.
fn buried_gaps(keys: &KeyPostures) -> Vec<(usize, usize, usize)> {
    let m = keys.m;
    let mut gaps = Vec::new();
    if !keys.buried.iter().any(|&b| b) {
        return gaps;
    }
    for j in 0..m {
        let mut start = None;
        for f in 0..keys.frames {
            let b = keys.buried[keys.key_of(f) * m + j];
            match (b, start) {
                (true, None) => start = Some(f),
                (false, Some(a)) => {
                    gaps.push((a, f, j));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(a) = start {
            gaps.push((a, keys.frames, j));
        }
    }
    gaps
}

/// The state of the frame pass.
struct FramePass<'a> {
    cols: Columns,
    frames: usize,
    interp: Interp<'a>,
    extras: ExtraPoints<'a>,
    /// Noise standard deviation (mm) and the residual of a present point.
    noise: f32,
    resid: f32,
    fast: &'a mut Fast,
    lanes: Lanes,
    /// Occlusion gaps `(first, end, marker)` sorted by first frame, the next to open,
    /// and the open ones `(end, marker)`.
    gaps: Vec<(usize, usize, usize)>,
    next_gap: usize,
    open: Vec<(usize, usize)>,
    /// Ghost events, the next to start, the ones running, and per event the first and
    /// last frame it was seen (`usize::MAX` when never).
    ghosts: &'a [GhostEvent],
    next_ghost: usize,
    ghosts_open: Vec<usize>,
    seen: Vec<(usize, usize)>,
    /// The frame being built (column x 3).
    row: Vec<f32>,
    runs: VisibleRuns,
    points: Vec<f32>,
    residuals: Vec<f32>,
}

impl<'a> FramePass<'a> {
    fn new(
        scene: &Scene,
        keys: &'a KeyPostures,
        plan: &'a Corruption,
        cols: Columns,
        gaps: Vec<(usize, usize, usize)>,
        fast: &'a mut Fast,
    ) -> FramePass<'a> {
        let frames = scene.frames;
        let noise = plan.noise_sd as f32;
        let lanes = fast.lanes();
        FramePass {
            cols,
            frames,
            interp: keys.interp(),
            extras: ExtraPoints::new(&plan.extras, Axes::of(scene.z_up), frames),
            noise,
            resid: noise.max(0.1),
            fast,
            lanes,
            gaps,
            next_gap: 0,
            open: Vec::new(),
            ghosts: &plan.ghosts,
            next_ghost: 0,
            ghosts_open: Vec::new(),
            seen: vec![(usize::MAX, 0); plan.ghosts.len()],
            row: vec![f32::NAN; cols.total * 3],
            runs: VisibleRuns::new(cols.total),
            points: Vec::with_capacity(frames * cols.total * 3),
            residuals: Vec::with_capacity(frames * cols.total),
        }
    }

    /// Builds frame `f` (frames come in order) and appends it.
    #[inline]
    fn frame(&mut self, f: usize) {
        self.clean(f);
        self.add_noise();
        self.occlude(f);
        self.add_ghosts(f);
        // Residuals follow presence.
        let resid = self.resid;
        self.residuals.extend(self.row.chunks_exact(3).map(|p| {
            if p[0].is_finite() {
                resid
            } else {
                -1.0
            }
        }));
        self.runs.update(f, &self.row);
        self.points.extend_from_slice(&self.row);
    }

    /// Markers interpolated from the keys, ghost columns empty, extraneous points.
    fn clean(&mut self, f: usize) {
        let Columns { m, g0, e0, .. } = self.cols;
        self.interp.row(f, &mut self.row[..m * 3]);
        self.row[g0 * 3..e0 * 3].fill(f32::NAN);
        self.extras
            .frame(f, &self.interp, self.fast, &mut self.row[e0 * 3..]);
    }

    /// Noise: markers everywhere, extraneous points where present.
    fn add_noise(&mut self) {
        let Columns { m, e0, .. } = self.cols;
        let nsd = self.noise;
        if nsd > 0.0 {
            self.lanes.add_noise(&mut self.row[..m * 3], nsd);
            for x in self.row[e0 * 3..].iter_mut() {
                if x.is_finite() {
                    *x += nsd * self.fast.normal() as f32;
                }
            }
        }
    }

    /// Hides the markers in a gap at frame `f`.
    fn occlude(&mut self, f: usize) {
        while self.next_gap < self.gaps.len() && self.gaps[self.next_gap].0 == f {
            let (_, end, j) = self.gaps[self.next_gap];
            self.open.push((end, j));
            self.next_gap += 1;
        }
        self.open.retain(|&(end, _)| end > f);
        for &(_, j) in &self.open {
            self.row[j * 3..j * 3 + 3].fill(f32::NAN);
        }
    }

    /// Ghosts of the (noisy, occluded) markers running at frame `f`; a ghost of a
    /// hidden marker is not there.
    fn add_ghosts(&mut self, f: usize) {
        let ghosts = self.ghosts;
        while self.next_ghost < ghosts.len() && ghosts[self.next_ghost].first == f {
            self.ghosts_open.push(self.next_ghost);
            self.next_ghost += 1;
        }
        self.ghosts_open.retain(|&i| ghosts[i].last >= f);
        let r = &mut self.row;
        for &i in &self.ghosts_open {
            let e = &ghosts[i];
            let (si, gi) = (e.src * 3, (self.cols.g0 + e.pool) * 3);
            if r[si].is_finite() {
                for c in 0..3 {
                    r[gi + c] = r[si + c] + e.off[c] + 0.3 * self.fast.normal() as f32;
                }
                self.seen[i] = (self.seen[i].0.min(f), f);
            }
        }
    }

    /// The frames, visible runs and seen ghost events.
    fn finish(self) -> Rendered {
        let n_pools = self.cols.e0 - self.cols.g0;
        let mut pools: Vec<Vec<(usize, usize, usize)>> = vec![Vec::new(); n_pools];
        for (e, &(a, b)) in self.ghosts.iter().zip(&self.seen) {
            if a != usize::MAX {
                pools[e.pool].push((a, b, e.src));
            }
        }
        Rendered {
            frames: self.frames,
            cols: self.cols,
            points: self.points,
            residuals: self.residuals,
            spans: self.runs.finish(self.frames),
            pools,
        }
    }
}

/// The visible runs of every column, tracked frame by frame: presence is packed in
/// 64-bit words and only the points that changed are visited.
struct VisibleRuns {
    /// Presence at the last frame, one bit per column.
    before: Vec<u64>,
    /// Per column, the first frame of its current run.
    run_start: Vec<usize>,
    /// Per column, its finished runs `(first, last)`.
    spans: Vec<Vec<(usize, usize)>>,
}

impl VisibleRuns {
    fn new(columns: usize) -> VisibleRuns {
        let words = columns.div_ceil(64);
        VisibleRuns {
            before: vec![0u64; words],
            run_start: vec![0usize; columns],
            spans: vec![Vec::new(); columns],
        }
    }

    /// Frame `f`'s presence (`row`: column x 3, present where finite).
    #[inline]
    fn update(&mut self, f: usize, row: &[f32]) {
        for (w, before) in self.before.iter_mut().enumerate() {
            let mut bits = 0u64;
            for (i, p) in row[w * 192..row.len().min((w + 1) * 192)]
                .chunks_exact(3)
                .enumerate()
            {
                bits |= (p[0].is_finite() as u64) << i;
            }
            let mut changed = bits ^ *before;
            while changed != 0 {
                let i = changed.trailing_zeros() as usize;
                changed &= changed - 1;
                let j = w * 64 + i;
                if bits >> i & 1 == 1 {
                    self.run_start[j] = f;
                } else {
                    self.spans[j].push((self.run_start[j], f - 1));
                }
            }
            *before = bits;
        }
    }

    /// Closes the runs still open at the end of a trial of `frames` frames.
    fn finish(mut self, frames: usize) -> Vec<Vec<(usize, usize)>> {
        for (w, &bits) in self.before.iter().enumerate() {
            let mut open = bits;
            while open != 0 {
                let i = open.trailing_zeros() as usize;
                open &= open - 1;
                let j = w * 64 + i;
                self.spans[j].push((self.run_start[j], frames - 1));
            }
        }
        self.spans
    }
}
