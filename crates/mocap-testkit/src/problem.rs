//! A synthetic labelling problem with known answers, for the assignment benches.

use mocap_model::assign::{Span, WindowRef};
use ndarray::Array3;

use crate::Rng;

/// A synthetic labelling problem with known answers.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Frames x pieces x 3 positions (mm), NaN outside each piece.
    pub points: Array3<f32>,
    /// Piece spans.
    pub spans: Vec<Span>,
    /// True marker of each piece (`None` for extraneous pieces).
    pub truth: Vec<Option<usize>>,
    /// Windows (T=10, step 5 over each piece).
    pub windows: Vec<WindowRef>,
    /// Probabilities, windows x (markers + 1); the last class is "unlabelled".
    pub probs: Vec<f32>,
}

/// `markers` trajectories over `frames` frames with realistic gaps (a gap starts with
/// probability 1/200 per frame and lasts 1-40 frames), plus one extraneous short piece per
/// 100 frames; window probabilities put 0.45-0.95 on the true class, with the rest spread
/// at random.
pub fn problem(markers: usize, frames: usize, seed: u64) -> Problem {
    let mut rng = Rng::new(seed);
    let mut spans = Vec::new();
    let mut truth = Vec::new();
    for m in 0..markers {
        let mut f = 0;
        while f < frames {
            let mut end = f;
            while end + 1 < frames && rng.uniform() > 1.0 / 200.0 {
                end += 1;
            }
            spans.push(Span {
                first: f,
                last: end,
            });
            truth.push(Some(m));
            f = end + 1 + 1 + rng.below(40);
        }
    }
    for _ in 0..frames / 100 {
        let first = rng.below(frames);
        let last = (first + 5 + rng.below(60)).min(frames - 1);
        spans.push(Span { first, last });
        truth.push(None);
    }
    let n = spans.len();
    let mut points = Array3::from_elem((frames, n, 3), f32::NAN);
    for (p, s) in spans.iter().enumerate() {
        let base = match truth[p] {
            Some(m) => m as f32 * 80.0,
            None => rng.range(0.0, 80.0 * markers as f64) as f32,
        };
        for f in s.first..=s.last {
            let ph = f as f32 * 0.01;
            points[[f, p, 0]] = base + 20.0 * ph.sin();
            points[[f, p, 1]] = 100.0 + 10.0 * ph.cos();
            points[[f, p, 2]] = 900.0 + f as f32 * 1.2;
        }
    }
    let classes = markers + 1;
    let mut windows = Vec::new();
    let mut probs = Vec::new();
    for (p, s) in spans.iter().enumerate() {
        let mut f = s.first;
        loop {
            let last = (f + 9).min(s.last);
            windows.push(WindowRef {
                piece: p,
                first: f,
                last,
            });
            let true_class = truth[p].unwrap_or(markers);
            let peak = rng.range(0.45, 0.95);
            let start = probs.len();
            let mut rest = 0.0;
            for _ in 0..classes {
                let v = rng.uniform().powi(3);
                probs.push(v as f32);
                rest += v;
            }
            let row = &mut probs[start..];
            for v in row.iter_mut() {
                *v = (*v as f64 / rest * (1.0 - peak)) as f32;
            }
            row[true_class] += peak as f32;
            if last == s.last {
                break;
            }
            f += 5;
        }
    }
    Problem {
        points,
        spans,
        truth,
        windows,
        probs,
    }
}
