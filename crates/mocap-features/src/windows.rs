//! Windows (thesis 5.3.2): which frames of which marker one network input covers.
//!
//! Cutting rule: for every point, every continuous run of samples of the prepared trial
//! (after gap filling) is cut into windows starting at the run's first frame and every
//! `step` frames after it; a window is `min(T, frames left in the run)` long, and cutting
//! stops at the first window that reaches the run's last frame (so the last, possibly
//! partial, window is kept and no window lies wholly inside another's tail). A window
//! therefore never contains a missing frame of its own marker, and a point without data
//! gets no window.

use crate::config::FeatureConfig;
use crate::preprocess::Prepared;

/// One window: point `marker` of trial `trial` over frames `first..=last` (inclusive).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Window {
    /// Index of the trial (caller-defined, e.g. its position in an export's trial list).
    pub trial: u32,
    /// Index of the point in the prepared trial.
    pub marker: u32,
    /// First frame.
    pub first: u32,
    /// Last frame (inclusive).
    pub last: u32,
}

impl Window {
    /// True length in frames (`last - first + 1`, at most the configured T).
    pub fn len(&self) -> usize {
        (self.last - self.first) as usize + 1
    }

    /// Always false (a window has at least one frame).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// Cuts the windows of one point over `first..=last`, a continuous run, appending them to
/// `out` (see the module docs for the rule). `window` and `step` of 0 are taken as 1.
pub fn cut_run(
    trial: u32,
    marker: u32,
    first: usize,
    last: usize,
    window: usize,
    step: usize,
    out: &mut Vec<Window>,
) {
    let (t, s) = (window.max(1), step.max(1));
    let mut a = first;
    loop {
        let b = (a + t - 1).min(last);
        out.push(Window {
            trial,
            marker,
            first: a as u32,
            last: b as u32,
        });
        if b >= last {
            break;
        }
        a += s;
        if a > last {
            break;
        }
    }
}

/// Cuts `first..=last`, a continuous run, into windows of `window` frames spread evenly
/// over it, at most `max_step` frames apart, appending them to `out`: the first starts at
/// the run's first frame and the last ends at its last frame, so both ends are seen and
/// no window is partial. A run shorter than `window` gets one window over all of it.
/// With `max_step` at least `window`, frames between windows go unseen; with
/// `max_step == window` and a run of `k * window` frames this is [`cut_run`]'s cutting.
/// `window` and `max_step` of 0 are taken as 1.
pub fn cut_run_even(
    trial: u32,
    marker: u32,
    first: usize,
    last: usize,
    window: usize,
    max_step: usize,
    out: &mut Vec<Window>,
) {
    if last < first {
        return;
    }
    let (t, s) = (window.max(1), max_step.max(1));
    let len = last - first + 1;
    if len <= t {
        out.push(Window {
            trial,
            marker,
            first: first as u32,
            last: last as u32,
        });
        return;
    }
    let room = len - t;
    let gaps = room.div_ceil(s);
    for i in 0..=gaps {
        // Integer rounding of i * room / gaps: starts ascend, the last is `first + room`.
        let a = first + (i * room + gaps / 2) / gaps;
        out.push(Window {
            trial,
            marker,
            first: a as u32,
            last: (a + t - 1) as u32,
        });
    }
}

/// The windows a labelling run sees: every continuous run of every point cut by
/// [`cut_run_even`] with `cfg.window` frames at most `max_step` apart, ordered by point
/// then frame. Training exports use [`windows`]; labelling spreads its windows evenly so
/// that a coarser step still sees the ends of every run.
pub fn labelling_windows(prepared: &Prepared, cfg: &FeatureConfig, max_step: usize) -> Vec<Window> {
    let mut out = Vec::new();
    for p in 0..prepared.n_points() {
        for (a, b) in runs_of_point(prepared, p) {
            cut_run_even(0, p as u32, a, b, cfg.window, max_step, &mut out);
        }
    }
    out
}

/// The continuous runs `(first, last)` of point `p`'s samples in the prepared trial.
fn runs_of_point(prepared: &Prepared, p: usize) -> Vec<(usize, usize)> {
    crate::preprocess::runs((0..prepared.frames()).map(|f| prepared.points[[f, p, 0]].is_finite()))
}

/// All windows of every point of a prepared trial, ordered by point then frame.
pub fn windows(prepared: &Prepared, trial_index: u32, cfg: &FeatureConfig) -> Vec<Window> {
    let mut out = Vec::new();
    for p in 0..prepared.n_points() {
        windows_of_point(prepared, trial_index, p, cfg, &mut out);
    }
    out
}

/// The windows of point `p` only, appended to `out`.
pub fn windows_of_point(
    prepared: &Prepared,
    trial_index: u32,
    p: usize,
    cfg: &FeatureConfig,
    out: &mut Vec<Window>,
) {
    if p >= prepared.n_points() {
        return;
    }
    for (a, b) in runs_of_point(prepared, p) {
        cut_run(trial_index, p as u32, a, b, cfg.window, cfg.step, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Cutter = fn(u32, u32, usize, usize, usize, usize, &mut Vec<Window>);

    /// The (first, last) frames of the windows `cutter` cuts over `first..=last`.
    fn spans(cutter: Cutter, first: usize, last: usize, t: usize, s: usize) -> Vec<(u32, u32)> {
        let mut v = Vec::new();
        cutter(0, 0, first, last, t, s, &mut v);
        v.iter().map(|w| (w.first, w.last)).collect()
    }

    fn cut(first: usize, last: usize, t: usize, s: usize) -> Vec<(u32, u32)> {
        spans(cut_run, first, last, t, s)
    }

    #[test]
    fn cutting() {
        assert_eq!(cut(0, 22, 10, 5), vec![(0, 9), (5, 14), (10, 19), (15, 22)]);
        assert_eq!(cut(0, 22, 10, 10), vec![(0, 9), (10, 19), (20, 22)]);
        assert_eq!(cut(3, 5, 10, 5), vec![(3, 5)]);
        assert_eq!(cut(7, 7, 10, 5), vec![(7, 7)]);
        assert_eq!(cut(0, 19, 10, 10), vec![(0, 9), (10, 19)]);
        assert_eq!(cut(0, 9, 10, 5), vec![(0, 9)]);
        assert_eq!(cut(0, 30, 10, 15), vec![(0, 9), (15, 24), (30, 30)]);
    }

    fn even(first: usize, last: usize, t: usize, s: usize) -> Vec<(u32, u32)> {
        spans(cut_run_even, first, last, t, s)
    }

    #[test]
    fn even_cutting_sees_both_ends_with_whole_windows() {
        assert_eq!(even(0, 19, 10, 10), vec![(0, 9), (10, 19)]);
        assert_eq!(even(0, 22, 10, 10), vec![(0, 9), (7, 16), (13, 22)]);
        assert_eq!(even(0, 30, 10, 15), vec![(0, 9), (11, 20), (21, 30)]);
        assert_eq!(even(0, 999, 10, 15).len(), 67);
        assert_eq!(even(3, 5, 10, 15), vec![(3, 5)]);
        assert_eq!(even(7, 7, 10, 5), vec![(7, 7)]);
        assert!(even(5, 4, 10, 5).is_empty());
        for (len, s) in [(11, 10), (57, 15), (1000, 20), (333, 7)] {
            let v = even(100, 100 + len - 1, 10, s);
            assert_eq!(v[0].0, 100);
            assert_eq!(v.last().unwrap().1 as usize, 100 + len - 1);
            for w in v.windows(2) {
                let step = (w[1].0 - w[0].0) as usize;
                assert!(step >= 1 && step <= s, "step {step} for len {len} s {s}");
            }
            assert!(v.iter().all(|w| w.1 - w.0 == 9));
        }
    }
}
