//! Settings of the assignment stage. Every threshold is here, with its meaning and default.

use serde::{Deserialize, Serialize};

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
}

/// Thresholds of the assignment (thesis 5.3.11-5.3.12 made robust).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AssignSettings {
    /// Probabilities are clipped to `[clip, 1 - clip]` before taking logs (default 1e-6;
    /// keeps every weight finite, the Hungarian solver loops on infinities).
    pub clip: f64,
    /// A piece may stay unlabelled in a segment; doing so scores `ln(max(min_prob, p_unl))`
    /// where `p_unl` is the model's "unlabelled" class probability (0 without that class).
    /// So a piece is left unlabelled when every label it could take is less probable than
    /// `min_prob` (default 0.1: one tenth; with 30-60 classes a chance-level probability is
    /// 0.02-0.03, so a label below 0.1 is not better than a guess).
    pub min_prob: f64,
    /// Step 7 ([`crate::assign::links`]): the longest gap, in frames as given to
    /// [`crate::assign::assign`], that an unlabelled piece may bridge to take the label of
    /// the trajectory it continues. The Labeler takes **seconds** here and converts with
    /// the trial's rate (default 0.5 s); a direct caller of `assign` gives frames, and the
    /// default 0.5, below one frame, links nothing. 0 = no linking.
    pub link_gap: f64,
    /// Step 7: how far, in the trial's length unit as given to [`crate::assign::assign`]
    /// (the Labeler converts from mm; default 25 mm: below the 40 mm between distinct
    /// markers of one segment), the piece's end may be from where the marker was
    /// predicted to be.
    pub link_distance: f64,
    /// Step 7: only a piece the network labelled with at least this confidence (or one
    /// linked to such a piece) is continued (default 0.5).
    pub link_min_confidence: f64,
    /// Log-probabilities are multiplied by this and rounded to i64 for the solver
    /// (default 1e6: resolution 1e-6 in log-probability).
    pub weight_scale: f64,
    /// Two overlapping pieces with the same label are a ghost pair when their mean distance
    /// over the common frames is below this, in the trial's length unit as given to
    /// [`crate::assign::assign`] (the Labeler converts from mm; default 10 mm: half a
    /// marker's diameter, while distinct markers on one segment are >= 40 mm apart).
    pub ghost_distance: f64,
    /// What to do with ghost pairs.
    pub ghost_policy: GhostPolicy,
    /// Rounds of "demote the weaker duplicate (less confidence x frames), re-solve its segments" before the
    /// remaining duplicates are simply made unlabelled (default 8).
    pub max_rounds: usize,
    /// Whether the bilateral check runs (default true; see [`crate::assign::sides`]). It
    /// needs the marker set's left/right pairs ([`crate::assign::Sides`]) and does nothing
    /// without them.
    pub side_check: bool,
    /// Whether the rigid check runs (default true; see [`crate::assign::rigid`]).
    pub rigid_check: bool,
    /// Rigid check: a pair of labels is rigid when the spread of its distance over the
    /// trial is at most this, in the trial's length unit as given to
    /// [`crate::assign::assign`] (the Labeler converts from mm; default 12 mm: markers
    /// of one segment move by a few mm over skin, markers two segments apart by tens of
    /// mm).
    pub rigid_spread: f64,
    /// Rigid check: a piece's distance to a rigid partner passes when within this (or 3
    /// spreads, if more) of the pair's median, same unit (default 15 mm: below the 40 mm
    /// between distinct markers of one segment).
    pub rigid_tolerance: f64,
    /// Rigid check: pairs of labels farther apart than this (median over the trial), same
    /// unit, are not checked (default 450 mm: a segment's length).
    pub rigid_max_distance: f64,
}

impl Default for AssignSettings {
    fn default() -> Self {
        AssignSettings {
            clip: 1e-6,
            min_prob: 0.1,
            weight_scale: 1e6,
            ghost_distance: 10.0,
            link_gap: 0.5,
            link_distance: 25.0,
            link_min_confidence: 0.5,
            ghost_policy: GhostPolicy::KeepBoth,
            max_rounds: 8,
            side_check: true,
            rigid_check: true,
            rigid_spread: 12.0,
            rigid_tolerance: 15.0,
            rigid_max_distance: 450.0,
        }
    }
}

impl AssignSettings {
    /// Checks the ranges: `0 < clip < 0.5`, `clip <= min_prob < 1`, `weight_scale` in
    /// `[1, 1e9]`, `ghost_distance >= 0`, `link_gap >= 0`, `link_distance >= 0`,
    /// `0 <= link_min_confidence <= 1`.
    pub fn check(&self) -> Result<(), String> {
        if !(self.clip > 0.0 && self.clip < 0.5) {
            return Err(format!("clip {} not in (0, 0.5)", self.clip));
        }
        if !(self.min_prob >= self.clip && self.min_prob < 1.0) {
            return Err(format!("min_prob {} not in [clip, 1)", self.min_prob));
        }
        if !(self.weight_scale >= 1.0 && self.weight_scale <= 1e9) {
            return Err(format!(
                "weight_scale {} not in [1, 1e9]",
                self.weight_scale
            ));
        }
        if self.ghost_distance.is_nan() || self.ghost_distance < 0.0 {
            return Err(format!(
                "ghost_distance {} is negative",
                self.ghost_distance
            ));
        }
        if !(self.link_gap >= 0.0 && self.link_distance >= 0.0) {
            return Err(format!(
                "link_gap {} and link_distance {} must be >= 0",
                self.link_gap, self.link_distance
            ));
        }
        if !(self.rigid_spread >= 0.0
            && self.rigid_tolerance >= 0.0
            && self.rigid_max_distance >= 0.0)
        {
            return Err(format!(
                "rigid_spread {}, rigid_tolerance {} and rigid_max_distance {} must be >= 0",
                self.rigid_spread, self.rigid_tolerance, self.rigid_max_distance
            ));
        }
        if !(0.0..=1.0).contains(&self.link_min_confidence) {
            return Err(format!(
                "link_min_confidence {} not in [0, 1]",
                self.link_min_confidence
            ));
        }
        Ok(())
    }
}
