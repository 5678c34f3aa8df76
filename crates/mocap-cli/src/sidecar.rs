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
