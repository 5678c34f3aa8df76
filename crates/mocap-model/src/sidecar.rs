//! The JSON sidecar that `label` writes next to a labelled trial and `report` reads.
//!
//! File name: the labelled trial's path with `.json` appended to its stem, e.g.
//! `walk.labelled.c3d` -> `walk.labelled.json`. Schema (`format` = "mocap-label-result/1"):
//! the summary of the run, and per output point its label (null when unlabelled), its
//! confidence, and the frame ranges of the pieces it was joined from, each with the
//! confidence of its assignment and whether a person fixed it (`manual`, set by
//! `relabel`, whose corrections are listed in `corrections`; absent in older sidecars).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::Labelled;

/// The format tag of the sidecar.
pub const FORMAT: &str = "mocap-label-result/1";

/// One piece of an output point.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PieceRecord {
    /// First frame (0-based index into the trial).
    pub first: usize,
    /// Last frame (inclusive).
    pub last: usize,
    /// Confidence of the piece's label (1 for a piece a person fixed).
    pub confidence: f32,
    /// The label was given by hand (`relabel`), not by the labeller.
    #[serde(default)]
    pub manual: bool,
}

/// The frame-weighted mean confidence of `pieces` (0 for none).
pub fn weighted_confidence(pieces: &[PieceRecord]) -> f32 {
    let frames = |q: &PieceRecord| (q.last + 1).saturating_sub(q.first) as f64;
    let w: f64 = pieces.iter().map(frames).sum();
    let sum: f64 = pieces.iter().map(|q| frames(q) * q.confidence as f64).sum();
    (sum / w.max(1.0)) as f32
}

/// One point of the labelled trial.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PointRecord {
    /// Index of the point in the labelled trial.
    pub index: usize,
    /// Assigned label, or `None` for an unlabelled piece.
    pub label: Option<String>,
    /// Confidence (frame-weighted over its pieces).
    pub confidence: f32,
    /// The pieces joined into this point.
    pub pieces: Vec<PieceRecord>,
}

/// The whole sidecar.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Sidecar {
    /// Always [`FORMAT`].
    pub format: String,
    /// Input trial path, as given.
    pub input: String,
    /// Model name.
    pub model: String,
    /// Point rate in Hz.
    pub rate: f64,
    /// Number of frames.
    pub frames: usize,
    /// Output points.
    pub points: Vec<PointRecord>,
    /// Corrections applied by hand (`relabel`), in order; empty for a labeller's output.
    #[serde(default)]
    pub corrections: Vec<mocap_io::corrections::Correction>,
}

/// The sidecar path of a labelled trial path.
pub fn path_for(trial: &Path) -> PathBuf {
    trial.with_extension("json")
}

/// Reads a sidecar, `None` when the file does not exist or is not a sidecar.
pub fn read(path: &Path) -> Option<Sidecar> {
    let text = std::fs::read_to_string(path).ok()?;
    let s: Sidecar = serde_json::from_str(&text).ok()?;
    (s.format == FORMAT).then_some(s)
}

impl Sidecar {
    /// A sidecar of `points` for `input` labelled by `model`, at `rate` Hz over `frames`
    /// frames, with no corrections yet.
    pub fn new(
        input: &Path,
        model: &str,
        rate: f64,
        frames: usize,
        points: Vec<PointRecord>,
    ) -> Sidecar {
        Sidecar {
            format: FORMAT.to_string(),
            input: input.display().to_string(),
            model: model.to_string(),
            rate,
            frames,
            points,
            corrections: Vec::new(),
        }
    }

    /// The sidecar of a label run: `input` as given, the model's name, the labelled trial's
    /// rate and frame count, and per output point, in the point order of
    /// [`Labelled::to_trial`] (the labels found in class order, then one point per
    /// unlabelled piece), its label, confidence and pieces.
    pub fn of_labelled(
        l: &Labelled,
        input: &Path,
        model: &str,
        rate: f64,
        frames: usize,
    ) -> Sidecar {
        let mut points = Vec::new();
        for (c, name) in l.labels.iter().enumerate() {
            let pieces: Vec<PieceRecord> = l
                .pieces
                .iter()
                .filter(|p| p.label == Some(c))
                .map(|p| PieceRecord {
                    first: p.first,
                    last: p.last,
                    confidence: p.confidence,
                    manual: false,
                })
                .collect();
            if pieces.is_empty() {
                continue;
            }
            points.push(PointRecord {
                index: points.len(),
                label: Some(name.clone()),
                confidence: weighted_confidence(&pieces),
                pieces,
            });
        }
        for p in l.pieces.iter().filter(|p| p.label.is_none()) {
            points.push(PointRecord {
                index: points.len(),
                label: None,
                confidence: p.confidence,
                pieces: vec![PieceRecord {
                    first: p.first,
                    last: p.last,
                    confidence: p.confidence,
                    manual: false,
                }],
            });
        }
        Sidecar::new(input, model, rate, frames, points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_sidecar_reads_back_and_other_json_does_not() {
        let side = Sidecar {
            format: FORMAT.to_string(),
            input: "walk.c3d".into(),
            model: "plug-in-gait".into(),
            rate: 100.0,
            frames: 50,
            points: vec![PointRecord {
                index: 0,
                label: Some("LASI".into()),
                confidence: 0.75,
                pieces: vec![
                    PieceRecord {
                        first: 0,
                        last: 9,
                        confidence: 0.5,
                        manual: false,
                    },
                    PieceRecord {
                        first: 10,
                        last: 39,
                        confidence: 1.0,
                        manual: true,
                    },
                ],
            }],
            corrections: Vec::new(),
        };
        assert_eq!(weighted_confidence(&side.points[0].pieces), 0.875);
        let dir = tempfile::tempdir().unwrap();
        let path = path_for(&dir.path().join("walk.labelled.c3d"));
        assert_eq!(path.file_name().unwrap(), "walk.labelled.json");
        std::fs::write(&path, serde_json::to_string_pretty(&side).unwrap()).unwrap();
        assert_eq!(read(&path), Some(side));
        std::fs::write(&path, r#"{"format": "something-else"}"#).unwrap();
        assert_eq!(read(&path), None);
        assert_eq!(read(&dir.path().join("missing.json")), None);
    }
}
