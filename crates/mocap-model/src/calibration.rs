//! Calibrated confidence: the probability that a piece's label is right.
//!
//! The assignment's confidence of a piece is its label's vote share: the mean, over the
//! piece's frames, of the network's probability of the label it was given. On real
//! trials that share is far from a probability: pieces labelled right with a vote share
//! of 0.3 are common (the network spreads its probability over neighbouring markers of
//! one segment), and on occluded real trials the expected calibration error was 0.14-0.37 per lab.
//!
//! A [`Calibration`] maps what the labeller knows of a labelled piece when it is done
//! ([`Evidence`]: vote share, the network's mean probability of the label and of its best
//! rival, the piece's duration) to a probability, with a logistic regression on fixed
//! features ([`Evidence::features`]). It is fitted ([`Calibration::fit`]) on labelled
//! pieces whose truth is known, weighted by their frames as the calibration error is,
//! and stored in `model.json` (`calibration`). A model without one reports the vote
//! share, as before.

use serde::{Deserialize, Serialize};

/// Smallest and largest probability the features take the logit of.
const P_FLOOR: f64 = 1e-4;

/// What the labeller knows of one labelled piece after the assignment.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Evidence {
    /// The label's vote share ([`crate::assign::Assignment::confidence`]).
    pub vote: f32,
    /// The network's mean probability of the label over the piece's frames.
    pub mean_prob: f32,
    /// The highest mean probability of any other class (the unlabelled class included).
    pub rival_prob: f32,
    /// The highest mean probability of the label among the other pieces visible where
    /// this one is, over the key-frame segments it shares with them: how contested the label is.
    pub contest: f32,
    /// The piece's duration in seconds.
    pub duration_s: f32,
    /// The trial's crowding: the frames of all its pieces over those of its labelled
    /// pieces (1 when every trajectory took a label; about 2 when as many extra markers
    /// as labelled ones are in view).
    pub crowding: f32,
}

/// Names of [`Evidence::features`], in order (the intercept first).
pub const FEATURE_NAMES: [&str; 7] = [
    "intercept",
    "logit(vote)",
    "logit(mean_prob)",
    "logit(rival_prob)",
    "logit(contest)",
    "ln(duration_s)",
    "ln(crowding)",
];

fn logit(p: f32) -> f64 {
    let p = (p as f64).clamp(P_FLOOR, 1.0 - P_FLOOR);
    (p / (1.0 - p)).ln()
}

impl Evidence {
    /// The calibration's inputs, [`FEATURE_NAMES`]: 1, logit(vote), logit(mean_prob),
    /// logit(rival_prob), logit(contest), ln(duration_s), ln(crowding) (probabilities
    /// clamped to [1e-4, 1 - 1e-4], durations to at least 10 ms, crowding to at least 1).
    pub fn features(&self) -> [f64; 7] {
        [
            1.0,
            logit(self.vote),
            logit(self.mean_prob),
            logit(self.rival_prob),
            logit(self.contest),
            (self.duration_s.max(0.01) as f64).ln(),
            (self.crowding.max(1.0) as f64).ln(),
        ]
    }
}

/// A logistic calibration of piece confidences (`calibration` in `model.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Always `"logistic"`.
    pub method: String,
    /// The features' names ([`FEATURE_NAMES`]); a file naming others is refused.
    pub features: Vec<String>,
    /// One weight per feature.
    pub weights: Vec<f64>,
    /// What it was fitted on (free form: pieces, frames, sources).
    #[serde(default)]
    pub fitted_on: serde_json::Value,
}

/// Why a calibration cannot be used or fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// The method or the feature list is not the one this version computes.
    #[error("calibration: unknown method or features (expected logistic on {expected})")]
    Unknown {
        /// The feature names expected.
        expected: String,
    },
    /// Weights missing, extra or not finite.
    #[error("calibration: {0}")]
    Weights(String),
    /// Too few pieces, or all of one outcome.
    #[error("calibration: cannot fit: {0}")]
    Fit(String),
}

/// One labelled piece whose truth is known: its evidence, whether its label was right, and
/// its weight (its frames).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// What the labeller knew.
    pub evidence: Evidence,
    /// Whether the label was the true one.
    pub correct: bool,
    /// Weight in the fit (marker-frames).
    pub weight: f64,
}

impl Calibration {
    /// Checks the method, the features and the weights.
    pub fn check(&self) -> Result<(), CalibrationError> {
        if self.method != "logistic"
            || self.features.len() != FEATURE_NAMES.len()
            || self.features.iter().zip(FEATURE_NAMES).any(|(a, b)| a != b)
        {
            return Err(CalibrationError::Unknown {
                expected: FEATURE_NAMES.join(", "),
            });
        }
        if self.weights.len() != FEATURE_NAMES.len() || self.weights.iter().any(|w| !w.is_finite())
        {
            return Err(CalibrationError::Weights(format!(
                "{} finite weights expected, found {:?}",
                FEATURE_NAMES.len(),
                self.weights
            )));
        }
        Ok(())
    }

    /// The probability that a piece with this evidence is labelled right.
    pub fn probability(&self, e: &Evidence) -> f32 {
        let z: f64 = e
            .features()
            .iter()
            .zip(&self.weights)
            .map(|(x, w)| x * w)
            .sum();
        (1.0 / (1.0 + (-z).exp())) as f32
    }

    /// Fits the weights by weighted maximum likelihood (Newton's method with a small ridge
    /// penalty, `ridge` x total weight, on every weight but the intercept). Weights are
    /// normalised so that the penalty does not depend on the unit of the weights.
    pub fn fit(samples: &[Sample], ridge: f64) -> Result<Calibration, CalibrationError> {
        const K: usize = FEATURE_NAMES.len();
        let total: f64 = samples.iter().map(|s| s.weight.max(0.0)).sum();
        let right: f64 = samples
            .iter()
            .filter(|s| s.correct)
            .map(|s| s.weight.max(0.0))
            .sum();
        if samples.len() < 2 * K || total <= 0.0 {
            return Err(CalibrationError::Fit(format!(
                "{} pieces (at least {} needed)",
                samples.len(),
                2 * K
            )));
        }
        if right <= 0.0 || right >= total {
            return Err(CalibrationError::Fit(
                "every piece is right, or every piece is wrong".into(),
            ));
        }
        let rows: Vec<([f64; K], f64, f64)> = samples
            .iter()
            .map(|s| {
                (
                    s.evidence.features(),
                    if s.correct { 1.0 } else { 0.0 },
                    s.weight.max(0.0) / total * samples.len() as f64,
                )
            })
            .collect();
        let lambda = ridge * samples.len() as f64;
        let mut w = [0f64; K];
        // The intercept starts at the overall log-odds.
        w[0] = (right / (total - right)).ln();
        for _ in 0..100 {
            let mut grad = [0f64; K];
            let mut hess = [[0f64; K]; K];
            for (x, y, v) in &rows {
                let z: f64 = x.iter().zip(&w).map(|(a, b)| a * b).sum();
                let p = 1.0 / (1.0 + (-z).exp());
                let r = v * (y - p);
                let c = v * (p * (1.0 - p)).max(1e-9);
                for i in 0..K {
                    grad[i] += r * x[i];
                    for j in 0..K {
                        hess[i][j] += c * x[i] * x[j];
                    }
                }
            }
            for i in 1..K {
                grad[i] -= lambda * w[i];
                hess[i][i] += lambda;
            }
            let step =
                solve(hess, grad).ok_or_else(|| CalibrationError::Fit("singular system".into()))?;
            let mut biggest = 0f64;
            for i in 0..K {
                w[i] += step[i];
                biggest = biggest.max(step[i].abs());
            }
            if biggest < 1e-9 {
                break;
            }
        }
        let cal = Calibration {
            method: "logistic".into(),
            features: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
            weights: w.to_vec(),
            fitted_on: serde_json::json!({
                "pieces": samples.len(),
                "marker_frames": total,
                "right_share": right / total,
            }),
        };
        cal.check()?;
        Ok(cal)
    }
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting (`None` when singular).
fn solve<const K: usize>(mut a: [[f64; K]; K], mut b: [f64; K]) -> Option<[f64; K]> {
    for col in 0..K {
        let pivot = (col..K).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let pivot_row = a[col];
        for row in col + 1..K {
            let f = a[row][col] / pivot_row[col];
            for (x, p) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0f64; K];
    for row in (0..K).rev() {
        let s: f64 = (row + 1..K).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A generator of pieces whose truth follows a known logistic law.
    fn samples(n: usize, w: [f64; 7], seed: u64) -> Vec<Sample> {
        let mut rng = mocap_testkit::Rng::new(seed);
        (0..n)
            .map(|_| {
                let e = Evidence {
                    vote: rng.uniform() as f32 * 0.98 + 0.01,
                    mean_prob: rng.uniform() as f32 * 0.98 + 0.01,
                    rival_prob: rng.uniform() as f32 * 0.5 + 0.01,
                    contest: rng.uniform() as f32 * 0.9 + 0.01,
                    duration_s: (rng.uniform() * 10.0 + 0.05) as f32,
                    crowding: (1.0 + rng.uniform()) as f32,
                };
                let z: f64 = e.features().iter().zip(w).map(|(x, w)| x * w).sum();
                let p = 1.0 / (1.0 + (-z).exp());
                Sample {
                    evidence: e,
                    correct: rng.uniform() < p,
                    weight: 1.0,
                }
            })
            .collect()
    }

    #[test]
    fn fit_recovers_a_known_law() {
        let truth = [1.0, 0.8, 0.5, -0.7, -0.4, 0.3, -1.5];
        let cal = Calibration::fit(&samples(20_000, truth, 3), 1e-6).unwrap();
        for (got, want) in cal.weights.iter().zip(truth) {
            assert!((got - want).abs() < 0.12, "{:?} vs {truth:?}", cal.weights);
        }
        // The probability is the law's.
        let e = Evidence {
            vote: 0.5,
            mean_prob: 0.5,
            rival_prob: 0.5,
            contest: 0.5,
            duration_s: 1.0,
            crowding: 1.0,
        };
        assert!((cal.probability(&e) - 1.0 / (1.0 + (-1f64).exp()) as f32).abs() < 0.05);
    }

    #[test]
    fn fit_refuses_one_outcome_and_too_few() {
        let mut s = samples(100, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1);
        assert!(matches!(
            Calibration::fit(&s[..4], 1e-3),
            Err(CalibrationError::Fit(_))
        ));
        for x in &mut s {
            x.correct = true;
        }
        assert!(matches!(
            Calibration::fit(&s, 1e-3),
            Err(CalibrationError::Fit(_))
        ));
    }

    #[test]
    fn check_refuses_other_features() {
        let mut cal =
            Calibration::fit(&samples(500, [0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 2), 1e-3).unwrap();
        assert!(cal.check().is_ok());
        cal.features[2] = "margin".into();
        assert!(matches!(cal.check(), Err(CalibrationError::Unknown { .. })));
        cal.features[2] = FEATURE_NAMES[2].into();
        cal.weights.pop();
        assert!(matches!(cal.check(), Err(CalibrationError::Weights(_))));
    }
}
