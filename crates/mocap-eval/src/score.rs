//! Scoring predicted labels against the truth on every marker-frame.

use std::collections::BTreeMap;

use crate::corrupt::PieceTruth;

/// A labeller's answer for one piece: the class it assigned (`None` = left unlabelled)
/// and its confidence in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Assigned class (position in the marker set), or `None`.
    pub class: Option<usize>,
    /// Confidence of the assignment.
    pub confidence: f32,
}

/// Figures for one label.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct LabelScore {
    /// True marker-frames of this label.
    pub support: u64,
    /// Of those, labelled correctly.
    pub correct: u64,
    /// Marker-frames predicted as this label.
    pub predicted: u64,
    /// correct / predicted (1 when nothing was predicted).
    pub precision: f64,
    /// correct / support (1 when there is no support).
    pub recall: f64,
    /// Harmonic mean of precision and recall.
    pub f1: f64,
}

/// One confused pair: truth label (or "extraneous") predicted as another label.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Confusion {
    /// The true label, or "extraneous" for ghosts and unknown markers.
    pub truth: String,
    /// The predicted label.
    pub predicted: String,
    /// Marker-frames.
    pub frames: u64,
}

/// One bin of the reliability diagram: the marker-frames given a label whose confidence
/// falls in `[lower, upper)` (the last bin includes 1).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReliabilityBin {
    /// Lower edge of the confidence bin.
    pub lower: f64,
    /// Upper edge of the confidence bin.
    pub upper: f64,
    /// Marker-frames given a label with a confidence in this bin.
    pub frames: u64,
    /// Their mean confidence (`None` when the bin is empty).
    pub mean_confidence: Option<f64>,
    /// The fraction of them labelled correctly (`None` when the bin is empty).
    pub accuracy: Option<f64>,
}

/// All figures of an evaluation.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Scores {
    /// Correct marker-frames / all true marker-frames of labels in the set.
    pub accuracy: f64,
    /// Correct marker-frames / all marker-frames given a label.
    pub precision: f64,
    /// Same as `accuracy` (micro recall), kept for clarity in reports.
    pub recall: f64,
    /// Mean F1 over labels that have support or predictions.
    pub f1_macro: f64,
    /// Ghost and extraneous marker-frames left unlabelled / all such frames (1 when none).
    pub ghost_rejection: f64,
    /// Expected calibration error of the confidences (10 equal-width bins) over the
    /// marker-frames given a label.
    pub ece: f64,
    /// The 10 equal-width confidence bins behind `ece` (0-0.1, ..., 0.9-1), lowest first.
    pub reliability: Vec<ReliabilityBin>,
    /// Per-label figures, by label.
    pub per_label: BTreeMap<String, LabelScore>,
    /// The most confused pairs, most frames first (at most 30).
    pub confused: Vec<Confusion>,
    /// Counts behind the figures.
    pub counts: Counts,
}

/// Counts behind [`Scores`].
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Counts {
    /// True marker-frames of labels in the set.
    pub true_marker_frames: u64,
    /// Of those, labelled correctly.
    pub correct: u64,
    /// Of those, left unlabelled.
    pub missed: u64,
    /// Marker-frames given a label (of any truth).
    pub predicted: u64,
    /// Ghost and extraneous marker-frames.
    pub extraneous_frames: u64,
    /// Of those, left unlabelled.
    pub extraneous_rejected: u64,
    /// Pieces scored.
    pub pieces: u64,
    /// Trials scored (1 for one call of [`score`]; sums when merged).
    pub trials: u64,
}

/// Scores predictions (one per piece, in the order of `truth`) for a marker set with the
/// given class labels.
///
/// Pieces beyond the shorter of the two slices are ignored.
pub fn score(classes: &[String], truth: &[PieceTruth], pred: &[Prediction]) -> Scores {
    let mut acc = Accumulator::new(classes);
    acc.add(truth, pred);
    acc.finish()
}

/// Accumulates marker-frame counts over several trials.
#[derive(Debug, Clone)]
pub struct Accumulator {
    classes: Vec<String>,
    support: Vec<u64>,
    correct: Vec<u64>,
    predicted: Vec<u64>,
    confusion: BTreeMap<(usize, usize), u64>,
    bins: [(f64, f64, u64); 10],
    counts: Counts,
}

impl Accumulator {
    /// A new accumulator for these class labels.
    pub fn new(classes: &[String]) -> Accumulator {
        let n = classes.len();
        Accumulator {
            classes: classes.to_vec(),
            support: vec![0; n],
            correct: vec![0; n],
            predicted: vec![0; n],
            confusion: BTreeMap::new(),
            bins: [(0.0, 0.0, 0); 10],
            counts: Counts::default(),
        }
    }

    /// Adds one trial's pieces.
    pub fn add(&mut self, truth: &[PieceTruth], pred: &[Prediction]) {
        let n = self.classes.len();
        self.counts.trials += 1;
        for (t, p) in truth.iter().zip(pred) {
            self.counts.pieces += 1;
            let frames = (t.last + 1).saturating_sub(t.first) as u64;
            let class = p.class.filter(|c| *c < n);
            let truth_class = t.class.filter(|c| *c < n);
            if let Some(c) = class {
                self.predicted[c] += frames;
                self.counts.predicted += frames;
                let conf = p.confidence.clamp(0.0, 1.0) as f64;
                let b = ((conf * 10.0) as usize).min(9);
                self.bins[b].0 += conf * frames as f64;
                self.bins[b].1 += if truth_class == Some(c) {
                    frames as f64
                } else {
                    0.0
                };
                self.bins[b].2 += frames;
            }
            match truth_class {
                Some(tc) => {
                    self.support[tc] += frames;
                    self.counts.true_marker_frames += frames;
                    match class {
                        Some(c) if c == tc => {
                            self.correct[tc] += frames;
                            self.counts.correct += frames;
                        }
                        Some(c) => *self.confusion.entry((tc, c)).or_default() += frames,
                        None => self.counts.missed += frames,
                    }
                }
                None => {
                    self.counts.extraneous_frames += frames;
                    match class {
                        None => self.counts.extraneous_rejected += frames,
                        Some(c) => *self.confusion.entry((n, c)).or_default() += frames,
                    }
                }
            }
        }
    }

    /// The figures of everything added.
    pub fn finish(&self) -> Scores {
        let ratio = |a: u64, b: u64| if b == 0 { 1.0 } else { a as f64 / b as f64 };
        let mut per_label = BTreeMap::new();
        let mut f1s = Vec::new();
        for (i, name) in self.classes.iter().enumerate() {
            let precision = ratio(self.correct[i], self.predicted[i]);
            let recall = ratio(self.correct[i], self.support[i]);
            let f1 = if precision + recall > 0.0 {
                2.0 * precision * recall / (precision + recall)
            } else {
                0.0
            };
            if self.support[i] > 0 || self.predicted[i] > 0 {
                f1s.push(f1);
                per_label.insert(
                    name.clone(),
                    LabelScore {
                        support: self.support[i],
                        correct: self.correct[i],
                        predicted: self.predicted[i],
                        precision,
                        recall,
                        f1,
                    },
                );
            }
        }
        let mut confused: Vec<Confusion> = self
            .confusion
            .iter()
            .map(|((t, p), n)| Confusion {
                truth: self
                    .classes
                    .get(*t)
                    .cloned()
                    .unwrap_or_else(|| "extraneous".to_string()),
                predicted: self.classes[*p].clone(),
                frames: *n,
            })
            .collect();
        confused.sort_by(|a, b| b.frames.cmp(&a.frames).then(a.truth.cmp(&b.truth)));
        confused.truncate(30);
        let reliability: Vec<ReliabilityBin> = self
            .bins
            .iter()
            .enumerate()
            .map(|(i, (conf, correct, n))| ReliabilityBin {
                lower: i as f64 / 10.0,
                upper: (i + 1) as f64 / 10.0,
                frames: *n,
                mean_confidence: (*n > 0).then(|| conf / *n as f64),
                accuracy: (*n > 0).then(|| correct / *n as f64),
            })
            .collect();
        let total: u64 = reliability.iter().map(|b| b.frames).sum();
        let ece = reliability
            .iter()
            .filter_map(|b| {
                let (Some(conf), Some(acc)) = (b.mean_confidence, b.accuracy) else {
                    return None;
                };
                Some(b.frames as f64 / total as f64 * (acc - conf).abs())
            })
            .sum();
        let c = &self.counts;
        let accuracy = ratio(c.correct, c.true_marker_frames);
        Scores {
            accuracy,
            precision: ratio(c.correct, c.predicted),
            recall: accuracy,
            f1_macro: if f1s.is_empty() {
                0.0
            } else {
                f1s.iter().sum::<f64>() / f1s.len() as f64
            },
            ghost_rejection: ratio(c.extraneous_rejected, c.extraneous_frames),
            ece,
            reliability,
            per_label,
            confused,
            counts: c.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(class: Option<usize>, first: usize, last: usize) -> PieceTruth {
        PieceTruth {
            class,
            source: class,
            first,
            last,
        }
    }

    #[test]
    fn known_answers() {
        let classes: Vec<String> = ["A", "B", "C"].iter().map(|s| s.to_string()).collect();
        let truth = vec![
            pt(Some(0), 0, 9), // 10 frames of A, right
            pt(Some(1), 0, 9), // 10 frames of B, called C
            pt(Some(2), 0, 4), // 5 frames of C, left unlabelled
            pt(None, 0, 9),    // 10 ghost frames, rejected
            pt(None, 10, 14),  // 5 ghost frames, called A
        ];
        let p = |c: Option<usize>, conf: f32| Prediction {
            class: c,
            confidence: conf,
        };
        let pred = vec![
            p(Some(0), 0.95),
            p(Some(2), 0.55),
            p(None, 0.0),
            p(None, 0.0),
            p(Some(0), 0.35),
        ];
        let s = score(&classes, &truth, &pred);
        assert_eq!(s.counts.true_marker_frames, 25);
        assert_eq!(s.counts.correct, 10);
        assert!((s.accuracy - 10.0 / 25.0).abs() < 1e-12);
        assert!((s.precision - 10.0 / 25.0).abs() < 1e-12);
        assert!((s.ghost_rejection - 10.0 / 15.0).abs() < 1e-12);
        assert_eq!(s.confused[0].truth, "B");
        assert_eq!(s.confused[0].predicted, "C");
        assert_eq!(s.confused[1].truth, "extraneous");
        // A: precision 10/15, recall 1; B: 0/0 predicted... B has support 10, none right.
        let a = &s.per_label["A"];
        assert!((a.precision - 10.0 / 15.0).abs() < 1e-12);
        assert_eq!(a.recall, 1.0);
        assert_eq!(s.per_label["B"].recall, 0.0);
        // ECE: bin 9 (0.95, all right): |1-0.95|*10; bin 5 (0.55, wrong): 0.55*10;
        // bin 3 (0.35, wrong): 0.35*5; total 25 labelled frames.
        let ece = (0.05 * 10.0 + 0.55 * 10.0 + 0.35 * 5.0) / 25.0;
        assert!((s.ece - ece).abs() < 1e-6, "{} vs {}", s.ece, ece);
    }

    #[test]
    fn reliability_bins_known_answers() {
        let classes: Vec<String> = ["A", "B"].iter().map(|s| s.to_string()).collect();
        let truth = vec![
            pt(Some(0), 0, 9),  // 10 frames, called A at 0.95: right
            pt(Some(1), 0, 29), // 30 frames, called A at 0.91: wrong
            pt(Some(1), 0, 19), // 20 frames, called B at 0.15: right
            pt(None, 0, 9),     // 10 ghost frames, called B at 0.05: wrong
            pt(Some(0), 0, 99), // 100 frames left unlabelled: in no bin
            pt(Some(0), 0, 4),  // 5 frames, called A at 1.0: right, last bin
        ];
        let p = |c: Option<usize>, conf: f32| Prediction {
            class: c,
            confidence: conf,
        };
        let pred = vec![
            p(Some(0), 0.95),
            p(Some(0), 0.91),
            p(Some(1), 0.15),
            p(Some(1), 0.05),
            p(None, 0.99),
            p(Some(0), 1.0),
        ];
        let s = score(&classes, &truth, &pred);
        let r = &s.reliability;
        assert_eq!(r.len(), 10);
        for (i, b) in r.iter().enumerate() {
            assert!((b.lower - i as f64 * 0.1).abs() < 1e-12);
            assert!((b.upper - (i + 1) as f64 * 0.1).abs() < 1e-12);
        }
        let frames: Vec<u64> = r.iter().map(|b| b.frames).collect();
        assert_eq!(frames, [10, 20, 0, 0, 0, 0, 0, 0, 0, 45]);
        assert_eq!(frames.iter().sum::<u64>(), s.counts.predicted);
        // Bin 0: 10 ghost frames at 0.05, all wrong.
        assert!((r[0].mean_confidence.unwrap() - 0.05).abs() < 1e-6);
        assert_eq!(r[0].accuracy, Some(0.0));
        // Bin 1: 20 frames at 0.15, all right.
        assert!((r[1].mean_confidence.unwrap() - 0.15).abs() < 1e-6);
        assert_eq!(r[1].accuracy, Some(1.0));
        // Empty bins have no mean.
        assert_eq!(r[5].mean_confidence, None);
        assert_eq!(r[5].accuracy, None);
        // Bin 9: 10 at 0.95 (right), 30 at 0.91 (wrong), 5 at 1.0 (right).
        let conf9 = (10.0 * 0.95 + 30.0 * 0.91 + 5.0 * 1.0) / 45.0;
        assert!((r[9].mean_confidence.unwrap() - conf9).abs() < 1e-6);
        assert!((r[9].accuracy.unwrap() - 15.0 / 45.0).abs() < 1e-12);
        // The ECE is the frame-weighted gap of these bins.
        let ece = (10.0 * 0.05 + 20.0 * 0.85 + 45.0 * (conf9 - 15.0 / 45.0)) / 75.0;
        assert!((s.ece - ece).abs() < 1e-6, "{} vs {}", s.ece, ece);
        // Nothing labelled: ten empty bins and no calibration error.
        let s = score(&classes, &truth[4..5], &pred[4..5]);
        assert_eq!(s.reliability.len(), 10);
        assert!(s.reliability.iter().all(|b| b.frames == 0));
        assert_eq!(s.ece, 0.0);
    }

    #[test]
    fn perfect() {
        let classes: Vec<String> = ["A", "B"].iter().map(|s| s.to_string()).collect();
        let truth = vec![pt(Some(0), 0, 3), pt(Some(1), 2, 5)];
        let pred = vec![
            Prediction {
                class: Some(0),
                confidence: 1.0,
            },
            Prediction {
                class: Some(1),
                confidence: 1.0,
            },
        ];
        let s = score(&classes, &truth, &pred);
        assert_eq!(s.accuracy, 1.0);
        assert_eq!(s.f1_macro, 1.0);
        assert_eq!(s.ece, 0.0);
        assert!(s.confused.is_empty());
    }
}
