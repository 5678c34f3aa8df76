//! The assignment's settings as its steps take them: lengths in the trial's unit, times
//! in frames. [`crate::LabelSettings`] holds the same settings in millimetres and seconds
//! and resolves them against a trial ([`crate::LabelSettings::resolve`]); a direct caller
//! of [`crate::assign::assign`] gives them here. The defaults are those of
//! [`crate::LabelSettings`] for a millimetre trial, except [`LinkThresholds::max_gap`]:
//! 0.5 frames, so that by default a direct caller links nothing.

use serde::{Deserialize, Serialize};

use crate::settings::{LinkSettings, RigidSettings, SideSettings};

/// What to do with two overlapping pieces that got the same label and follow nearly the
/// same path (a ghost: the tracker reconstructed one marker twice).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GhostPolicy {
    /// Keep both pieces labelled, as the thesis does; in the joined trajectory the more
    /// confident piece wins in the frames where both exist.
    #[default]
    KeepBoth,
    /// Keep both labelled and average their positions where both exist.
    Merge,
    /// Label only the piece with more evidence (confidence x frames); the other is left
    /// unlabelled, as a tracker's duplicate is deleted.
    Drop,
}

/// Settings of the assignment (thesis 5.3.11-5.3.12 made robust); each field means what
/// the same field of [`crate::LabelSettings`] means, in the units given here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssignSettings {
    /// See [`crate::settings::AssignStepSettings::clip`].
    pub clip: f64,
    /// See [`crate::settings::AssignStepSettings::min_prob`].
    pub min_prob: f64,
    /// See [`crate::settings::AssignStepSettings::weight_scale`].
    pub weight_scale: f64,
    /// See [`crate::settings::AssignStepSettings::max_rounds`].
    pub max_rounds: usize,
    /// Ghost pairs are closer than this, trial units (default 10).
    pub ghost_distance: f64,
    /// What to do with ghost pairs.
    pub ghost_policy: GhostPolicy,
    /// Step 6, the bilateral check (its half window and margin are resolved into
    /// [`crate::assign::Sides`]).
    pub sides: SideSettings,
    /// Step 7, links across gaps.
    pub links: LinkThresholds,
    /// Step 8, the rigid check.
    pub rigid: RigidThresholds,
}

/// Step 7 ([`crate::assign::links`]): the settings, with their lengths and times in
/// the trial's unit and frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkThresholds {
    /// The step's settings; its counts and ratios are used as they are, its
    /// `max_gap_s` and `distance_mm` as the two fields below.
    pub settings: LinkSettings,
    /// The longest gap bridged, frames (below 1: no linking; default 0.5).
    pub max_gap: f64,
    /// How far a piece's end may be from the prediction, trial units (default 25).
    pub distance: f64,
}

/// Step 8 ([`crate::assign::rigid`]): the settings, with their lengths in the trial's
/// unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidThresholds {
    /// The step's settings; its counts, shares and probabilities are used as they are,
    /// its millimetre lengths as the four fields below.
    pub settings: RigidSettings,
    /// A pair of labels is rigid when its distance's spread is at most this (default 12).
    pub spread: f64,
    /// A check passes when the distance is within `max(tolerance, 3 x spread)` of the
    /// median (default 15).
    pub tolerance: f64,
    /// A piece within this mean distance of an overlapping piece that is labelled, or
    /// longer, is taken for its ghost and not relabelled (default 30).
    pub near: f64,
    /// Pairs farther apart than this (median) are not checked (default 450).
    pub max_distance: f64,
    /// Added to a check's tolerance when a static trial gives the pair's distance
    /// (default 10).
    pub static_tolerance: f64,
}

impl Default for AssignSettings {
    /// [`crate::LabelSettings::default`] resolved for a millimetre trial, with a
    /// [`LinkThresholds::max_gap`] of 0.5 frames (no linking).
    fn default() -> Self {
        let mut s = crate::LabelSettings::default()
            .resolve(1.0, 0.001, &[] as &[&str])
            .assign;
        s.links.max_gap = 0.5;
        s
    }
}
