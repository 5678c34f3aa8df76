//! The evaluation protocol of mocap-label.
//!
//! Given a labelled ("truth") trial and a marker set, [`prepare`] builds what a tracker
//! would have produced: every trajectory split at its gaps into pieces, labels removed,
//! pieces shuffled, optionally with extra occlusions, ghost markers, markers outside the
//! set on the body ([`extras`]) and noise (all seeded).
//! The caller labels that unlabelled trial with any labeller and gives back one label
//! (or none) and a confidence per piece; [`score`] compares them with the truth on every
//! marker-frame and returns [`Scores`] (accuracy, precision, recall, macro F1, ghost
//! rejection, expected calibration error with its reliability bins, per-label figures
//! and the most confused pairs).
//!
//! The crate knows nothing of networks: it is the yardstick, so it depends only on
//! `mocap-io`.
#![deny(missing_docs)]

mod corrupt;
pub mod extras;
mod score;

pub use corrupt::{prepare, Corruption, EvalCase, PieceTruth};
pub use score::{
    score, Accumulator, Confusion, Counts, LabelScore, Prediction, ReliabilityBin, Scores,
};
