//! Generated inputs for benchmarks, examples and tests: random models and synthetic
//! probability tables with realistic gaps. Deterministic for a given seed.

use std::collections::HashMap;

use candle_core::{Device, Tensor};
use ndarray::Array3;

use crate::assign::{Span, WindowRef};
use crate::error::Result;
use crate::meta::{Architecture, ModelMeta, MODEL_FORMAT};
use crate::model::Model;
use crate::weights::expected_shapes;

/// A small deterministic generator (SplitMix64).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.uniform() * n as f64) as usize % n.max(1)
    }
}

/// A model with random weights (uniform in ±1/sqrt(H), like torch's init; BatchNorm with
/// non-trivial statistics), `n_markers` marker classes named `M0..` plus "unlabelled",
/// and the given feature configuration (JSON as in `model.json`; `null` gives the default
/// configuration).
pub fn random_model(arch: Architecture, features: serde_json::Value, seed: u64) -> Result<Model> {
    let features = match features {
        serde_json::Value::Null => mocap_features::FeatureConfig::default(),
        v => serde_json::from_value(v)?,
    };
    let mut rng = Rng::new(seed);
    let n_markers = arch.classes.saturating_sub(1);
    let mut classes: Vec<String> = (0..n_markers).map(|i| format!("M{i}")).collect();
    classes.push("unlabelled".into());
    let markerset = mocap_io::markerset::MarkerSet::new(
        "generated",
        classes[..n_markers]
            .iter()
            .map(|l| mocap_io::markerset::MarkerDef::new(l, ""))
            .collect(),
    );
    let meta = ModelMeta {
        format: MODEL_FORMAT.into(),
        name: "random".into(),
        architecture: arch,
        classes,
        unlabelled_class: true,
        markerset,
        features,
        training: serde_json::Value::Null,
    };
    let k = 1.0 / (arch.hidden as f64).sqrt();
    let mut ts = HashMap::new();
    for (key, shape) in expected_shapes(&arch) {
        let n: usize = shape.iter().product();
        let vals: Vec<f32> = (0..n)
            .map(|_| match key.as_str() {
                "bn.running_var" => rng.range(0.5, 2.0) as f32,
                "bn.weight" => rng.range(0.5, 1.5) as f32,
                _ => rng.range(-k, k) as f32,
            })
            .collect();
        ts.insert(key, Tensor::from_vec(vals, shape, &Device::Cpu)?);
    }
    Model::from_tensors(meta, ts)
}

/// Random network input: `n` sequences of `t` frames x `f` features (standard normal-ish),
/// with lengths `t` except every 10th sequence, which is shorter (zero-padded).
pub fn random_input(n: usize, t: usize, f: usize, seed: u64) -> (Vec<f32>, Vec<usize>) {
    let mut rng = Rng::new(seed);
    let mut x = vec![0f32; n * t * f];
    let mut lengths = vec![t; n];
    for (i, len) in lengths.iter_mut().enumerate() {
        if i % 10 == 9 {
            *len = 1 + rng.below(t);
        }
        for v in &mut x[i * t * f..(i * t + *len) * f] {
            *v = rng.range(-1.7, 1.7) as f32;
        }
    }
    (x, lengths)
}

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

/// A generated trial: `markers` points at mm scale moving together (a walking-like drift
/// plus per-marker sway) at 100 Hz over `frames` frames, labelled `M0..`; every third
/// marker has a 15-frame gap in the middle.
pub fn trial(markers: usize, frames: usize, seed: u64) -> mocap_io::Trial {
    let mut rng = Rng::new(seed);
    let mut t = mocap_io::Trial::new(frames, markers, 100.0);
    let offsets: Vec<[f32; 3]> = (0..markers)
        .map(|_| {
            [
                rng.range(-300.0, 300.0) as f32,
                rng.range(-200.0, 200.0) as f32,
                rng.range(0.0, 1700.0) as f32,
            ]
        })
        .collect();
    for (m, off) in offsets.iter().enumerate() {
        t.labels[m] = format!("M{m}");
        for f in 0..frames {
            if m % 3 == 0 && f >= frames / 2 && f < frames / 2 + 15 {
                continue;
            }
            let s = f as f32 / 100.0;
            let sway = (s * 6.0 + m as f32).sin() * 15.0;
            t.set_point(
                f,
                m,
                Some([
                    off[0] + 1200.0 * s + sway,
                    off[1] + sway * 0.5,
                    off[2] + (s * 12.0).sin() * 20.0,
                ]),
            );
        }
    }
    t
}
