//! Dataset analysis (thesis 5.2.2): per-trial statistics that tell whether a file is usable
//! for training or labelling.

use crate::markerset::{MarkerSet, BUILTIN_SETS};
use crate::trial::is_generic_label;
use crate::Trial;

/// Statistics of one trial, as the thesis's dataset analysis reports them.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrialStats {
    /// Total number of frames.
    pub frames: usize,
    /// Frames with at least one visible marker.
    pub frames_with_markers: usize,
    /// Mean number of visible markers per frame, over all frames.
    pub mean_markers: f64,
    /// Maximum number of visible markers in one frame.
    pub max_markers: usize,
    /// Number of points (trajectories) in the file.
    pub points: usize,
    /// Number of points whose label is generic or empty.
    pub generic_labels: usize,
    /// First frame with data (file frame numbering: `first_frame + index`).
    pub first_data_frame: Option<u64>,
    /// Last frame with data (file frame numbering).
    pub last_data_frame: Option<u64>,
    /// The built-in marker set whose labels the trial matches best, if any label matches.
    pub markerset: Option<String>,
    /// How many of that set's markers the trial's labels provide (directly, by an alias
    /// or through a substitute such as SACR).
    pub markerset_matched: usize,
    /// Size of that set.
    pub markerset_size: usize,
}

/// Computes [`TrialStats`] for a trial, matching its labels against the built-in sets.
/// Gaps coded by value ([`Trial::is_coded_gap`]) count as gaps, as in labelling.
pub fn analyze(trial: &Trial) -> TrialStats {
    let hidden;
    let trial = if trial.coded_gaps() > 0 {
        let mut t = trial.clone();
        t.hide_coded_gaps();
        hidden = t;
        &hidden
    } else {
        trial
    };
    let counts = trial.visible_per_frame();
    let frames = trial.frames();
    let frames_with_markers = counts.iter().filter(|c| **c > 0).count();
    let max_markers = counts.iter().copied().max().unwrap_or(0);
    let mean_markers = if frames == 0 {
        0.0
    } else {
        counts.iter().sum::<usize>() as f64 / frames as f64
    };
    let range = trial.data_range();
    let ff = trial.first_frame as u64;
    let generic_labels = trial.labels.iter().filter(|l| is_generic_label(l)).count();
    // The set with the best Jaccard score of named labels; ties go to the earlier set.
    let mut best: Option<(String, usize, usize, f64)> = None;
    for name in BUILTIN_SETS {
        let Ok(set) = MarkerSet::builtin(name) else {
            continue;
        };
        let m = set.match_labels(&trial.labels);
        let score = m.score();
        if m.covered() > 0 && best.as_ref().is_none_or(|b| score > b.3) {
            best = Some((set.name.clone(), m.covered(), set.len(), score));
        }
    }
    let best = best.map(|(n, m, s, _)| (n, m, s));
    let (markerset, markerset_matched, markerset_size) = match best {
        Some((n, m, s)) => (Some(n), m, s),
        None => (None, 0, 0),
    };
    TrialStats {
        frames,
        frames_with_markers,
        mean_markers,
        max_markers,
        points: trial.n_points(),
        generic_labels,
        first_data_frame: range.map(|(a, _)| ff + a as u64),
        last_data_frame: range.map(|(_, b)| ff + b as u64),
        markerset,
        markerset_matched,
        markerset_size,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_small_trial() {
        let mut t = Trial::new(4, 0, 100.0);
        t.first_frame = 10;
        let mut a = ndarray::Array2::from_elem((4, 3), f32::NAN);
        a.row_mut(1).fill(1.0);
        a.row_mut(2).fill(1.0);
        t.push_point("Sub:LKNE", a.view()).unwrap();
        let mut b = ndarray::Array2::from_elem((4, 3), f32::NAN);
        b.row_mut(2).fill(2.0);
        t.push_point("*3", b.view()).unwrap();
        let s = analyze(&t);
        assert_eq!(s.frames, 4);
        assert_eq!(s.frames_with_markers, 2);
        assert_eq!(s.max_markers, 2);
        assert!((s.mean_markers - 0.75).abs() < 1e-12);
        assert_eq!(s.generic_labels, 1);
        assert_eq!(s.first_data_frame, Some(11));
        assert_eq!(s.last_data_frame, Some(12));
        assert_eq!(s.markerset.as_deref(), Some("plug-in-gait"));
        assert_eq!(s.markerset_matched, 1);
    }
}
