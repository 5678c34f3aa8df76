//! Everything between a read [`mocap_io::Trial`] and the numbers the labelling network
//! sees, computed in Rust only (the Python trainer reads what [`export()`] writes, so the
//! features exist in exactly one place).
//!
//! Pipeline: [`reorder::reorder`] (labelled trial -> marker-set order + extraneous
//! trajectories) or [`pieces::split_pieces`] (unlabelled trial -> trajectory pieces),
//! then [`preprocess::prepare`] (metres, gap filling, Butterworth filtfilt, body frame),
//! [`windows::windows`], and [`features::FeatureExtractor::compute`]. Every setting is in
//! [`config::FeatureConfig`], which is saved with every export and every model.
//!
//! # Feature layout
//!
//! A window of marker m over frames `first..=last` (true length L <= T) becomes T x F
//! f32 values, frame-major; frames `L..T` are all zero. With K = `neighbours`, the F
//! values of frame t are:
//!
//! | index | value |
//! |---|---|
//! | own block (relative, body, upright, local: 2 values) | `[|v_m|, |a_m|]` |
//! | own block (body, upright, local with `own_height`: 3 values) | `[h_m, |v_m|, |a_m|]` |
//! | own block (the same with `own_height` and `facing`: 5 values) | `[h_m, g_f, g_l, |v_m|, |a_m|]` |
//! | own block (absolute: 5 values) | `[x_m, y_m, z_m, |v_m|, |a_m|]` (lab frame) |
//! | then for k = 0..K, 6 values each | `[c0, c1, c2, |v_k|, |a_k|, vis_k]` |
//!
//! so F = 2 + 6K (relative, body), 3 + 6K (body with `own_height`), 5 + 6K (absolute,
//! or body with both; upright and local count as body here); `facing` without `own_height` gives `[g_f, g_l, |v_m|, |a_m|]`.
//! The default (relative, K = 10) has F = 62. `h_m` is the marker's height above the
//! trial's floor level ([`body::BodyFrame::floor`]) in metres, unscaled, 0 where the
//! marker is missing. `(g_f, g_l)` is the window's mean direction faced
//! ([`body::BodyFrame::mean_motion`]: the marker cloud's motion, or in still frames the
//! direction labels give, [`facing`]) along the window's forward and left axes,
//! unscaled, the same on every true frame, `(0, 0)` in still frames without labels.
//! Neighbour k's `c` is:
//! - relative: `p_k - p_m` in lab axes;
//! - body: `p_k - p_m` in the window's body frame (forward, left, up; see [`body`]);
//! - upright: the same with the lab's horizontal axes (no heading from the motion);
//! - local: the same with forward the horizontal direction from m to its K neighbours'
//!   centroid over the window ([`Variant::Local`]), so the window does not depend on
//!   where the subject faces;
//! - absolute: `p_k` in lab axes.
//!
//! Units: positions in metres (converted from the trial's units), `|v|` and `|a|` are the
//! norms of backward differences of the same series (`c` for neighbours, the lab
//! position for m) times the rate (m/s, m/s^2) when `rate_scaled` (default), else per
//! frame. The first frame's speed copies the second's, the first two accelerations copy
//! the third's (as auto-marker-label); a difference that needs a missing sample is 0.
//! Every position is divided by `scales.position`, neighbour norms by
//! `scales.velocity` / `scales.acceleration`, own norms by `scales.own_velocity` /
//! `scales.own_acceleration` (all 1 when `scales` is `None`). `vis_k` is 1 when
//! neighbour k and m are both visible at that frame, else 0 and the neighbour's five
//! other values are 0. Slots beyond the available neighbours are all zero.
//!
//! Neighbour choice (per window, same for all its frames): every other point visible
//! together with m in at least one frame of the window is a candidate; candidates
//! visible together with m in at least half the window's frames come first, and within
//! each of those two tiers candidates are ordered by mean distance to m over the frames
//! where both are visible (nearest first), then by more shared frames. Unlike the
//! thesis (which ranks by visibility count alone as soon as any neighbour has a gap, and
//! fills missing samples with the mean of the other markers), a briefly hidden near
//! neighbour keeps its place and its missing frames are flagged, not invented.
//! Ties are broken by the neighbours' coordinates, never by point index, so the features
//! do not depend on the order of points in the trial (the network labels shuffled
//! unlabelled pieces).
//!
//! No value is ever NaN or infinite.
//!
//! # Labelled and unlabelled trials
//!
//! Training ([`export()`], `mocap-label windows`): drop model outputs stored as points
//! ([`reorder::model_output_points`], when `exclude_model_outputs`), [`reorder()`], then
//! prepare, windows and features; class = marker-set index, extraneous trajectories are
//! neighbours and, with `unlabelled_class`, the extra class "unlabelled".
//!
//! Inference: drop model outputs the same way, [`find_pieces()`] (every trajectory cut
//! at its gaps longer than `max_gap`, [`gaps`]: the network sees unidentified pieces),
//! then [`prepare()`] of the unsplit trial with the model's saved config (each piece is
//! one continuous run of its point's prepared samples), [`labelling_windows()`], and
//! [`FeatureExtractor::compute`] with [`FeatureExtractor::split_runs`]; a window's
//! `marker` is its piece's point. The features equal those of the trial split into one
//! point per piece ([`split_pieces_with_gap()`]), without its frames x pieces samples.
#![deny(missing_docs)]

pub mod body;
mod butter;
pub mod config;
pub mod export;
pub mod facing;
pub mod features;
pub mod gaps;
pub mod pieces;
pub mod preprocess;
pub mod reorder;
pub mod subjects;
pub mod windows;

pub use config::{FeatureConfig, FilterConfig, Scales, Variant, Vertical};
pub use export::{export, ExportOptions, ExportSummary, FileSource, MemorySource, TrialSource};
pub use features::{compute_array, FeatureExtractor, ScaleAccumulator};
pub use pieces::{find_pieces, split_pieces, split_pieces_with_gap, Piece};
pub use preprocess::{prepare, Prepared};
pub use reorder::{
    copied_points, marker_points, model_output_points, named_model_outputs, reorder,
    without_points, Reordered, COPY_TOLERANCE_M,
};
pub use subjects::{split_subjects, SplitSettings, SubjectPoints, SubjectSplit};
pub use windows::{labelling_windows, windows, Window};

/// Everything that can go wrong in this crate.
///
/// The message ([`std::fmt::Display`]) is whole: it includes the message of the cause a
/// variant carries, so [`std::error::Error::source`] returns `None` and a reporter that
/// walks the cause chain prints each cause once. The typed cause stays in the variant.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// An invalid setting.
    Config(String),
    /// A buffer or array of the wrong size.
    Shape(String),
    /// A window outside its trial.
    Window(String),
    /// Reading a trial failed (its message names the file).
    Trial(mocap_io::Error),
    /// Writing an export failed.
    Io {
        /// The file or folder concerned.
        path: std::path::PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A JSON (de)serialisation failed.
    Json(serde_json::Error),
    /// Nothing to export.
    Empty(String),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Config(what) => write!(f, "invalid feature configuration: {what}"),
            Error::Shape(what) => write!(f, "shape mismatch: {what}"),
            Error::Window(what) => write!(f, "bad window: {what}"),
            Error::Trial(e) => write!(f, "{e}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Json(e) => write!(f, "JSON: {e}"),
            Error::Empty(what) => write!(f, "{what}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<mocap_io::Error> for Error {
    fn from(e: mocap_io::Error) -> Self {
        Error::Trial(e)
    }
}

impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Self {
        Error::Json(e)
    }
}
