//! What a label run gives: a label and a confidence per piece, the assignment, the
//! windows the network saw, stage timings, and the labelled trial.

use mocap_io::Trial;
use serde::Serialize;

use crate::assign::{Assignment, GhostPolicy};
use crate::input::Parts;
use crate::labelled_trial::LabelledTrial;

/// Wall-clock time of each stage of a label run, in milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Reading the file (0 when the trial was given in memory).
    pub read_ms: f64,
    /// Splitting into pieces and preprocessing (gap fill, filter).
    pub preprocess_ms: f64,
    /// Cutting windows and computing features.
    pub features_ms: f64,
    /// The network over all windows.
    pub network_ms: f64,
    /// Assignment (steps 1-6 of [`crate::assign`]).
    pub assignment_ms: f64,
}

/// The outcome for one piece.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PieceLabel {
    /// Point index in the input trial.
    pub source: usize,
    /// First frame (0-based).
    pub first: usize,
    /// Last frame (inclusive).
    pub last: usize,
    /// Marker class index, or `None` for unlabelled.
    pub label: Option<usize>,
    /// Marker label, or `None`.
    pub name: Option<String>,
    /// The probability that the label is right when the model carries a calibration
    /// ([`crate::calibration`]), else the label's vote share ([`Assignment::confidence`]).
    pub confidence: f32,
}

/// The result of [`crate::Labeler::label`].
#[derive(Debug, Clone)]
pub struct Labelled {
    /// One entry per piece, in the order of [`mocap_features::find_pieces`] (that of
    /// [`mocap_features::split_pieces_with_gap`]): by input point, then first frame.
    pub pieces: Vec<PieceLabel>,
    /// The full assignment (per-segment choices = the per-frame assignment, ghosts, ...).
    /// A trial labelled in blocks ([`Labelled::blocks`] > 1) has no per-frame choices
    /// (`assignment.frames` is empty): each block's went with the block.
    pub assignment: Assignment,
    /// Marker labels in class order.
    pub labels: Vec<String>,
    /// Number of windows the network saw (each once, however often it ran on it).
    pub windows: usize,
    /// Number of labelling windows of the trial: those the network would see without
    /// adaptive inference ([`crate::LabelSettings::adaptive`]).
    pub all_windows: usize,
    /// Number of those windows labelled again with the direction the first pass's labels
    /// face (models with `facing`, windows over still frames; 0 otherwise).
    pub refined_windows: usize,
    /// Number of windows run again among the labelled pieces alone, summed over the
    /// passes kept or undone ([`crate::settings::ExtrasSettings`]; 0 when no pass ran).
    pub pass_windows: usize,
    /// Stage timings.
    pub timings: Timings,
    /// Blocks the trial was labelled in ([`crate::settings::BlockSettings`]; 1 = at once).
    pub blocks: usize,
    /// The body regions the trial was found not to wear, whose labels were not given
    /// (`head`, `trunk`, `left arm`, ...; [`crate::settings::RegionSettings`]). In a trial
    /// labelled in blocks, those of any block.
    pub absent_regions: Vec<String>,
    /// The labels (classes, ascending) the trial was not given the chance to take: those
    /// [`crate::Labeler::with_labels`] leaves out and those of [`Labelled::absent_regions`].
    pub excluded: Vec<usize>,
    pub(crate) ghost_policy: GhostPolicy,
    /// The input's markers, where piece `i` is read in column `column[i]`; the input's
    /// model outputs (angles, forces, segment frames stored as points: not labelled,
    /// appended unchanged by [`Labelled::to_trial`]) and other fields in `rest`.
    pub(crate) parts: Parts,
    pub(crate) column: Vec<usize>,
}

impl Labelled {
    /// Per label (class), whether some piece was given it.
    pub fn labels_given(&self) -> Vec<bool> {
        let mut given = vec![false; self.labels.len()];
        for c in self.pieces.iter().filter_map(|p| p.label) {
            if let Some(g) = given.get_mut(c) {
                *g = true;
            }
        }
        given
    }

    /// The labelled trial: one point per label that received a piece (marker-set order,
    /// its pieces joined; samples, residuals and camera masks from the pieces; with the
    /// subject prefix the input's labels share, [`mocap_io::subject_prefix`]), then one
    /// point per unlabelled piece named `*1`, `*2`, ... Rate, units, first frame, analog
    /// data, events, parameters and format extras are those of the input trial.
    ///
    /// It is collected from [`Labelled::frames`]; writing that instead
    /// ([`mocap_io::write_frames`]) gives the same file without the labelled trial in
    /// memory.
    pub fn to_trial(&self) -> Trial {
        let frames = self.frames();
        // Unreachable failure: the source gives one sample per point.
        Trial::from_frames(&frames).unwrap_or_else(|_| Trial::new(0, 0, self.parts.rest.rate))
    }

    /// The labelled trial of [`Labelled::to_trial`], produced one frame at a time: a
    /// [`mocap_io::Frames`] source that [`mocap_io::write_frames`] streams to a file. It
    /// holds the point labels and the pieces' order; each frame is made as it is visited
    /// (the labels' pieces joined frame by frame, [`crate::assign::JoinFrames`]).
    pub fn frames(&self) -> LabelledTrial<'_> {
        LabelledTrial::new(self)
    }
}
