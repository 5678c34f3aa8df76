//! [`LabelSettings`]: every setting of a label run, as one tree of data in physical units
//! (millimetres, seconds, probabilities), with one sub-struct per step of the pipeline.
//!
//! The tree is what a user tunes (`mocap-label label --settings FILE`, `--set
//! rigid.spread_mm=10`), what a model may carry in its `model.json` (`settings`, a partial
//! tree), and what `eval --json` reports. It is checked once ([`LabelSettings::check`],
//! typed [`SettingsError`]s naming the key) and resolved once against a trial's rate and
//! length unit ([`LabelSettings::resolve`]) into the frame and trial-unit thresholds the
//! pure steps of [`crate::assign`] take. Every default is the value the shipped models
//! were measured with; docs/ALGORITHM.md says what each step does with them.

use serde::{Deserialize, Serialize};

use crate::assign::links::MAX_NEIGHBOURS;
use crate::assign::{AssignSettings, GhostPolicy, LinkThresholds, RigidThresholds, Sides};
use crate::model::Backend;

/// Why a setting was refused: the dotted key, the value and the range it must be in.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("setting {key} = {value} is out of range: it must be {expected}")]
pub struct SettingsError {
    /// The setting's dotted key in the tree, e.g. `rigid.spread_mm`.
    pub key: &'static str,
    /// The value given.
    pub value: f64,
    /// The range, in words (e.g. `in (0, 0.5)`, `>= 0`).
    pub expected: &'static str,
}

/// Every setting of a label run (see the module docs). `Default` gives the settings the
/// shipped models were measured with. Missing keys of a serialised tree take their
/// defaults; unknown keys are an error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LabelSettings {
    /// Pieces whose label has a confidence below this are left unlabelled, in the pieces,
    /// the assignment and the labelled trial alike (0, the default, keeps every label).
    pub min_confidence: f32,
    /// Report calibrated confidences ([`crate::calibration`]) when the model carries a
    /// calibration (default on); off, a piece's confidence is its label's vote share.
    pub calibrated: bool,
    /// How the network runs.
    pub network: NetworkSettings,
    /// Where the labelling windows start.
    pub windows: WindowSettings,
    /// Adaptive inference ([`crate::adaptive`]).
    pub adaptive: AdaptiveSettings,
    /// The two passes over still frames of a model with the facing feature.
    pub still: StillSettings,
    /// Assignment: Hungarian per key-frame segment, vote, duplicates and ghosts.
    pub assign: AssignStepSettings,
    /// The bilateral (left/right) check ([`crate::assign::sides`]).
    pub sides: SideSettings,
    /// Links across gaps ([`crate::assign::links`]).
    pub links: LinkSettings,
    /// The rigid check ([`crate::assign::rigid`]).
    pub rigid: RigidSettings,
    /// The labels again among the labelled markers (docs/ALGORITHM.md, 10.9).
    pub extras: ExtrasSettings,
    /// Long trials labelled block by block (memory bounded by a block).
    pub blocks: BlockSettings,
    /// The body regions a trial wears (docs/ALGORITHM.md, stage 17).
    pub regions: RegionSettings,
    /// Several subjects in one capture (docs/ALGORITHM.md, stage 15).
    pub subjects: SubjectSettings,
}

/// Subjects of a capture of several, after each is labelled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SubjectSettings {
    /// A subject given fewer distinct labels than this share of the best-labelled
    /// subject's is a bystander: its labels are dropped and its points left unlabelled
    /// (default 0.5).
    pub min_label_share: f64,
}

impl Default for SubjectSettings {
    fn default() -> Self {
        SubjectSettings {
            min_label_share: 0.5,
        }
    }
}

/// Labels of body regions the trial does not wear are taken away: after the assignment, a
/// region (head, trunk, an arm, the pelvis, a leg; at least two labels of the model) whose
/// labels were given to fewer than `min_share` of them is absent, and the assignment runs
/// again without its labels (a lower-body protocol is never given head or arm labels).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegionSettings {
    /// On by default.
    pub enabled: bool,
    /// Least share of a region's labels the first assignment gives for the region to be
    /// worn (default 0.5).
    pub min_share: f64,
}

impl Default for RegionSettings {
    fn default() -> Self {
        RegionSettings {
            enabled: true,
            min_share: 0.5,
        }
    }
}

/// A trial longer than a block and its two margins is labelled in blocks of frames, each
/// with its own features, network passes and assignment, and each piece takes the label
/// its blocks vote for (docs/ALGORITHM.md, stage 16). Memory then grows with the block,
/// not the trial, beyond the trial's own samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlockSettings {
    /// Frames in a block's core (default 6,000; 0 = never in blocks). The cores cut the
    /// trial into equal parts; a piece's frames vote in the block whose core holds them.
    pub frames: usize,
    /// Context labelled on each side of a core and not voted with, s (default 2): the
    /// filter, the windows and the assignment see past the core's ends.
    pub margin_s: f64,
}

/// A second pass over a trial crowded with markers outside the set (or with ghosts): the
/// pieces the first assignment left unlabelled are taken out of every other piece's
/// neighbours, and the windows run again (docs/ALGORITHM.md, 10.9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExtrasSettings {
    /// Whether the pass runs (default true; it needs a model with the unlabelled class).
    /// Measured in docs/HISTORY.md ("The labels again among the labelled markers"): over
    /// 12 eval seeds it raises every real lab's `--occlude 5 --ghosts 3` figure (sample04
    /// 0.71 -> 0.79, pycgm 0.73 -> 0.76) and pycgm's clean one (0.71 -> 0.76), and leaves
    /// the other clean figures as they were.
    pub enabled: bool,
    /// A piece left unlabelled is set aside when the network's mean probability of the
    /// unlabelled class over its windows is at least this (default 0.5): a marker of the
    /// set that lost its label, whose windows want a label, stays among the neighbours.
    pub min_prob: f64,
    /// The pass runs when the pieces set aside hold at least this share of the frames
    /// of the labelled pieces (default 0.05: a trial with a few ghosts is left as it is;
    /// five markers added on a trial of 39 hold about 0.1).
    pub min_share: f64,
    /// With `aside = "sure-extras"`: pieces shorter than this are not counted nor set
    /// aside, s (default 0.5).
    pub min_duration_s: f64,
    /// Most passes: each sets aside the pieces the last one left unlabelled (and, with
    /// `sure-extras`, sure), and runs only when it sets aside others than the last
    /// (default 2).
    pub passes: usize,
    /// Keep a pass only when its labels carry more evidence (vote share x frames,
    /// summed over the labelled pieces) than the labels before it; else undo it
    /// (default true).
    pub keep_if_surer: bool,
    /// Which pieces the pass takes out of the neighbours (default `unlabelled`).
    pub aside: ExtrasAside,
}

/// Which pieces the pass without the markers outside the set takes out of the others'
/// neighbourhoods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExtrasAside {
    /// The unlabelled pieces the network is sure are not markers of the set
    /// (`min_prob`, `min_duration_s`); the other pieces' windows run again.
    SureExtras,
    /// The pieces the assignment left unlabelled (at least `min_prob`): the windows run
    /// again with them out of the neighbours, the set-aside pieces' own windows too (each
    /// piece's own samples are kept), so a marker of the set that lost its label to a
    /// crowd of others is seen among the markers of the set. The default.
    #[default]
    Unlabelled,
}

/// How the network runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkSettings {
    /// Worker threads for the network (0 = rayon's default, all cores).
    pub threads: usize,
    /// Network implementation: `fused` (the default) or `candle` (the reference).
    pub backend: Backend,
    /// Windows per network batch: bounds the feature buffer to `batch x T x F` floats
    /// (default 4,096 = 3 MB for T = 10, F = 62).
    pub batch: usize,
}

/// Where the labelling windows start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WindowSettings {
    /// Most frames between the starts of a piece's windows; the windows are spread evenly
    /// over each piece so that its first and last frames are seen
    /// ([`mocap_features::labelling_windows`]). 0 (the default) = the model's labelling
    /// step: its saved `features.step`, at most one and a half window lengths (15 frames
    /// for the built-in models' 10-frame windows). Frames, not seconds: a model's windows
    /// are a number of frames.
    pub step_frames: usize,
    /// The rate assumed for a trial that gives none (or a non-positive one), Hz.
    pub fallback_rate_hz: f64,
}

impl WindowSettings {
    /// `rate` when it is a positive number of Hz, else [`WindowSettings::fallback_rate_hz`].
    pub fn rate_or_fallback(&self, rate: f64) -> f64 {
        if rate.is_finite() && rate > 0.0 {
            rate
        } else {
            self.fallback_rate_hz
        }
    }
}

/// Adaptive inference: the network first sees a few windows of each piece and the rest
/// only of pieces it is not sure of ([`crate::adaptive`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptiveSettings {
    /// On by default; off runs the network on every labelling window.
    pub enabled: bool,
    /// Longest time between the starts of a piece's sparse windows, seconds.
    pub spacing_s: f64,
    /// Pieces shorter than this (seconds from their first window's start to their last
    /// one's) get all their windows at once: their windows are few, and a short piece's
    /// label is the one most often contested.
    pub min_duration_s: f64,
    /// Least mean probability of a piece's class over its windows run for the piece to be
    /// settled on it, and least probability of the class in a window for the window not
    /// to dissent.
    pub sure: f32,
    /// Least gap between that probability and the second most likely class's (of the
    /// means, and of a window's).
    pub margin: f32,
    /// Largest share of a piece's windows that may dissent from its class (not sure of
    /// it on their own) with the piece still settled on it; the windows around each
    /// dissenting sparse window run before the piece is judged again. 0: every window
    /// has to be sure.
    pub dissent: f64,
    /// Largest share of a block's windows the sparse first pass may hold for the block to
    /// be labelled adaptively; above it every window runs, as with `enabled` off. Where
    /// pieces are short (occlusions, ghosts) most pieces get all their windows in the
    /// sparse pass anyway, and the windows it ran over still frames run again once the
    /// direction faced is known: adaptive inference then costs more network time than
    /// every window and saves nothing. 1: always adaptive.
    pub max_sparse_share: f64,
}

/// The two passes over still frames (models whose features have `facing`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StillSettings {
    /// Label the windows of still frames a second time with the direction the first
    /// pass's labels face (see [`crate::Labeler::label`]). On by default; off labels once.
    pub refine: bool,
    /// The first pass labels one in this many of each piece's windows over still frames
    /// (it only has to tell which way the labels face; default 8).
    pub first_pass_stride: usize,
}

/// Assignment: Hungarian per key-frame segment, vote, duplicates and ghosts (steps 1-5
/// of [`crate::assign`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AssignStepSettings {
    /// Probabilities are clipped to `[clip, 1 - clip]` before taking logs (default 1e-6;
    /// keeps every weight finite, the Hungarian solver loops on infinities).
    pub clip: f64,
    /// A piece may stay unlabelled in a segment; doing so scores `ln(max(min_prob,
    /// p_unl))` where `p_unl` is the model's "unlabelled" class probability (0 without
    /// that class). So a piece is left unlabelled when every label it could take is less
    /// probable than this (default 0.1: with 30-60 classes chance is 0.02-0.03).
    pub min_prob: f64,
    /// Log-probabilities are multiplied by this and rounded to i64 for the solver
    /// (default 1e6: resolution 1e-6 in log-probability).
    pub weight_scale: f64,
    /// Rounds of "demote the weaker duplicate (less confidence x frames), re-solve its
    /// segments" before the remaining duplicates are simply made unlabelled (default 8).
    pub max_rounds: usize,
    /// Two overlapping pieces with the same label whose mean distance over their common
    /// frames is below this are one marker reconstructed twice (a ghost pair), mm
    /// (default 10: half a marker's diameter; distinct markers of a segment are >= 40 mm
    /// apart).
    pub ghost_distance_mm: f64,
    /// What to do with ghost pairs: `keep_both` (the default), `merge` or `drop` (only the
    /// piece with more evidence keeps the label).
    pub ghost_policy: GhostPolicy,
}

/// The bilateral (left/right) check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SideSettings {
    /// Whether the check runs (default true). It needs the marker set's left/right pairs.
    pub enabled: bool,
    /// Each pair's right-to-left direction is averaged over this many seconds either side
    /// of a frame (default 0.5: the feet's front/back alternation of gait cancels).
    pub half_window_s: f64,
    /// Where a piece's partner label is absent, its distance from the body's midline must
    /// exceed this for a frame to count, mm (default 30; 0 = such frames never count).
    pub margin_mm: f64,
    /// A piece on the wrong side is mirrored only when the network gave its mirrored
    /// label at least this mean probability (default 0.05).
    pub min_mirror_prob: f64,
    /// Frames of decisive evidence a piece needs before it is mirrored (default 10).
    pub min_frames: usize,
    /// Share of its decisive frames that must say "wrong side" (default 0.75).
    pub min_share: f64,
    /// A frame is decisive when the cosine between the pair's vector and the others'
    /// left direction is beyond this (default 0.25).
    pub min_cos: f64,
    /// The others' summed, averaged directions must be at least this long for a frame to
    /// count (default 0.5: about one pair clearly agreeing).
    pub min_support: f64,
    /// Passes of "mirror, re-solve, vote again" (default 2; a piece is mirrored once).
    pub passes: usize,
}

/// Links across gaps: an unlabelled piece that continues a labelled trajectory takes its
/// label.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkSettings {
    /// The longest gap bridged, seconds (default 0.5; 0 = no linking).
    pub max_gap_s: f64,
    /// How far the piece's end may be from where the marker was predicted to be, mm
    /// (default 25: below the 40 mm between distinct markers of one segment).
    pub distance_mm: f64,
    /// Only a piece labelled with at least this confidence (or linked to one) is
    /// continued (default 0.5).
    pub min_confidence: f64,
    /// Labelled markers whose displacement over the gap predicts the hidden marker's
    /// (default 3).
    pub neighbours: usize,
    /// A piece matching two labels takes the nearer only when the other is this many
    /// times farther (default 2).
    pub ambiguity: f64,
    /// Rounds of linking; each can extend the chains of the last by a piece (default 8).
    pub rounds: usize,
}

/// The rigid check: the distances the trial's labels keep between markers of one segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RigidSettings {
    /// Whether the check runs (default true).
    pub enabled: bool,
    /// A pair of labels is rigid when the spread of its distance over the trial is at
    /// most this, mm (default 12: markers of one segment move by a few mm over skin).
    pub spread_mm: f64,
    /// A piece's distance to a rigid partner passes within this (or 3 spreads, if more)
    /// of the pair's median, mm (default 15).
    pub tolerance_mm: f64,
    /// Pairs of labels farther apart than this (median) are not checked, mm (default 450:
    /// a segment's length).
    pub max_distance_mm: f64,
    /// A piece within this many tolerances (mean distance) of an overlapping labelled or
    /// longer piece is its ghost and is not relabelled (default 2).
    pub ghost_tolerances: f64,
    /// A rigid pair's third quartile of absolute deviation from the median is at most this
    /// many times `spread_mm` (default 1.5).
    pub quartile_spread: f64,
    /// Rounds of the check, each followed by linking (default 2).
    pub rounds: usize,
    /// Sampled frames with both labels a pair needs to have a distance (default 20).
    pub min_pair_samples: usize,
    /// At most this many frames of the trial are sampled for pair distances (default 300).
    pub pair_frames: usize,
    /// At most this many frames of a piece are sampled for its fit (default 40).
    pub samples: usize,
    /// A fit needs this many checks (sampled frames x partners present) (default 8).
    pub min_checks: usize,
    /// A labelled piece with a fit below this loses its label (default 0.5).
    pub reject_fit: f64,
    /// An unlabelled piece takes a free label with at least this fit (default 0.8).
    pub accept_fit: f64,
    /// Labels whose fits are within this of the best are told apart by the network
    /// (default 0.1).
    pub fit_margin: f64,
    /// The network's mean probability a relabelled piece's new label needs (default 0.001).
    pub min_prob: f64,
    /// Relabelling considers pieces of at least this many frames (default 3).
    pub min_frames: usize,
    /// With a static trial's distances (`label --static`), a check of a pair the static
    /// measured passes within this much more than `tolerance_mm` (or 3 spreads), mm
    /// (default 10: skin moves a marker by some millimetres between standing and moving).
    pub static_tolerance_mm: f64,
    /// A static trial's distances are used only when at least this share of the pairs
    /// rigid in the trial that the static measured keep its distance (default 0.8: a
    /// static of the same subject and session agreed on 95 % or more on generated and
    /// real trials, one of another subject on 30-60 %).
    pub static_min_agreement: f64,
}

impl Default for LabelSettings {
    fn default() -> Self {
        LabelSettings {
            min_confidence: 0.0,
            calibrated: true,
            network: NetworkSettings::default(),
            windows: WindowSettings::default(),
            adaptive: AdaptiveSettings::default(),
            still: StillSettings::default(),
            assign: AssignStepSettings::default(),
            sides: SideSettings::default(),
            links: LinkSettings::default(),
            rigid: RigidSettings::default(),
            extras: ExtrasSettings::default(),
            blocks: BlockSettings::default(),
            regions: RegionSettings::default(),
            subjects: SubjectSettings::default(),
        }
    }
}

impl Default for BlockSettings {
    fn default() -> Self {
        BlockSettings {
            frames: 6_000,
            margin_s: 2.0,
        }
    }
}

impl Default for ExtrasSettings {
    fn default() -> Self {
        ExtrasSettings {
            enabled: true,
            min_prob: 0.5,
            min_share: 0.05,
            min_duration_s: 0.5,
            passes: 2,
            keep_if_surer: true,
            aside: ExtrasAside::Unlabelled,
        }
    }
}

impl Default for NetworkSettings {
    fn default() -> Self {
        NetworkSettings {
            threads: 0,
            backend: Backend::Fused,
            batch: 4096,
        }
    }
}

impl Default for WindowSettings {
    fn default() -> Self {
        WindowSettings {
            step_frames: 0,
            fallback_rate_hz: 100.0,
        }
    }
}

impl Default for AdaptiveSettings {
    fn default() -> Self {
        AdaptiveSettings {
            enabled: true,
            spacing_s: 0.5,
            min_duration_s: 1.0,
            sure: 0.6,
            margin: 0.2,
            dissent: 0.15,
            max_sparse_share: 0.5,
        }
    }
}

impl Default for StillSettings {
    fn default() -> Self {
        StillSettings {
            refine: true,
            first_pass_stride: 8,
        }
    }
}

impl Default for AssignStepSettings {
    fn default() -> Self {
        AssignStepSettings {
            clip: 1e-6,
            min_prob: 0.1,
            weight_scale: 1e6,
            max_rounds: 8,
            ghost_distance_mm: 10.0,
            ghost_policy: GhostPolicy::KeepBoth,
        }
    }
}

impl Default for SideSettings {
    fn default() -> Self {
        SideSettings {
            enabled: true,
            half_window_s: 0.5,
            margin_mm: 30.0,
            min_mirror_prob: 0.05,
            min_frames: 10,
            min_share: 0.75,
            min_cos: 0.25,
            min_support: 0.5,
            passes: 2,
        }
    }
}

impl Default for LinkSettings {
    fn default() -> Self {
        LinkSettings {
            max_gap_s: 0.5,
            distance_mm: 25.0,
            min_confidence: 0.5,
            neighbours: 3,
            ambiguity: 2.0,
            rounds: 8,
        }
    }
}

impl Default for RigidSettings {
    fn default() -> Self {
        RigidSettings {
            enabled: true,
            spread_mm: 12.0,
            tolerance_mm: 15.0,
            max_distance_mm: 450.0,
            ghost_tolerances: 2.0,
            quartile_spread: 1.5,
            rounds: 2,
            min_pair_samples: 20,
            pair_frames: 300,
            samples: 40,
            min_checks: 8,
            reject_fit: 0.5,
            accept_fit: 0.8,
            fit_margin: 0.1,
            min_prob: 0.001,
            min_frames: 3,
            static_tolerance_mm: 10.0,
            static_min_agreement: 0.8,
        }
    }
}

/// The settings resolved against one trial: the assignment's thresholds in the trial's
/// length unit and frames, and the adaptive spacing in frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The trial's rate used (its own, or [`WindowSettings::fallback_rate_hz`]), Hz.
    pub rate: f64,
    /// The assignment's settings, in the trial's length unit and frames.
    pub assign: AssignSettings,
    /// The bilateral pairs of the model's labels, with the half window and margin.
    pub sides: Sides,
    /// [`AdaptiveSettings::spacing_s`] in frames.
    pub adaptive_spacing: usize,
    /// [`AdaptiveSettings::min_duration_s`] in frames.
    pub adaptive_min_duration: usize,
}

/// Fails with the key when `ok` is false.
fn need(
    ok: bool,
    key: &'static str,
    value: f64,
    expected: &'static str,
) -> Result<(), SettingsError> {
    if ok {
        Ok(())
    } else {
        Err(SettingsError {
            key,
            value,
            expected,
        })
    }
}

fn non_negative(key: &'static str, v: f64) -> Result<(), SettingsError> {
    need(v.is_finite() && v >= 0.0, key, v, "a finite number >= 0")
}

fn probability(key: &'static str, v: f64) -> Result<(), SettingsError> {
    need((0.0..=1.0).contains(&v), key, v, "in [0, 1]")
}

fn at_least_one(key: &'static str, v: usize) -> Result<(), SettingsError> {
    need(v >= 1, key, v as f64, "at least 1")
}

impl LabelSettings {
    /// These settings with [`NetworkSettings::threads`] set.
    pub fn with_threads(mut self, threads: usize) -> LabelSettings {
        self.network.threads = threads;
        self
    }

    /// Checks every range; the error names the first setting out of range.
    pub fn check(&self) -> Result<(), SettingsError> {
        probability("min_confidence", self.min_confidence as f64)?;
        at_least_one("network.batch", self.network.batch)?;
        let rate = self.windows.fallback_rate_hz;
        need(
            rate.is_finite() && rate > 0.0,
            "windows.fallback_rate_hz",
            rate,
            "a positive number of Hz",
        )?;
        let a = &self.adaptive;
        need(
            a.spacing_s.is_finite() && a.spacing_s > 0.0,
            "adaptive.spacing_s",
            a.spacing_s,
            "a positive number of seconds",
        )?;
        non_negative("adaptive.min_duration_s", a.min_duration_s)?;
        probability("adaptive.sure", a.sure as f64)?;
        probability("adaptive.margin", a.margin as f64)?;
        probability("adaptive.dissent", a.dissent)?;
        probability("adaptive.max_sparse_share", a.max_sparse_share)?;
        at_least_one("still.first_pass_stride", self.still.first_pass_stride)?;
        probability("regions.min_share", self.regions.min_share)?;
        probability("subjects.min_label_share", self.subjects.min_label_share)?;
        let b = &self.blocks;
        need(
            b.frames == 0 || b.frames >= 100,
            "blocks.frames",
            b.frames as f64,
            "0 (never in blocks) or at least 100 frames",
        )?;
        non_negative("blocks.margin_s", b.margin_s)?;
        let s = &self.assign;
        need(
            s.clip > 0.0 && s.clip < 0.5,
            "assign.clip",
            s.clip,
            "in (0, 0.5)",
        )?;
        need(
            s.min_prob >= s.clip && s.min_prob < 1.0,
            "assign.min_prob",
            s.min_prob,
            "in [assign.clip, 1)",
        )?;
        need(
            (1.0..=1e9).contains(&s.weight_scale),
            "assign.weight_scale",
            s.weight_scale,
            "in [1, 1e9]",
        )?;
        non_negative("assign.ghost_distance_mm", s.ghost_distance_mm)?;
        let d = &self.sides;
        non_negative("sides.half_window_s", d.half_window_s)?;
        non_negative("sides.margin_mm", d.margin_mm)?;
        probability("sides.min_mirror_prob", d.min_mirror_prob)?;
        probability("sides.min_share", d.min_share)?;
        need(
            (-1.0..=1.0).contains(&d.min_cos),
            "sides.min_cos",
            d.min_cos,
            "in [-1, 1]",
        )?;
        non_negative("sides.min_support", d.min_support)?;
        let l = &self.links;
        non_negative("links.max_gap_s", l.max_gap_s)?;
        non_negative("links.distance_mm", l.distance_mm)?;
        probability("links.min_confidence", l.min_confidence)?;
        need(
            (1..=MAX_NEIGHBOURS).contains(&l.neighbours),
            "links.neighbours",
            l.neighbours as f64,
            "in 1..=16",
        )?;
        need(
            l.ambiguity.is_finite() && l.ambiguity >= 1.0,
            "links.ambiguity",
            l.ambiguity,
            "a finite number >= 1",
        )?;
        let r = &self.rigid;
        non_negative("rigid.spread_mm", r.spread_mm)?;
        non_negative("rigid.tolerance_mm", r.tolerance_mm)?;
        non_negative("rigid.max_distance_mm", r.max_distance_mm)?;
        non_negative("rigid.static_tolerance_mm", r.static_tolerance_mm)?;
        probability("rigid.static_min_agreement", r.static_min_agreement)?;
        non_negative("rigid.ghost_tolerances", r.ghost_tolerances)?;
        non_negative("rigid.quartile_spread", r.quartile_spread)?;
        at_least_one("rigid.pair_frames", r.pair_frames)?;
        at_least_one("rigid.samples", r.samples)?;
        probability("rigid.reject_fit", r.reject_fit)?;
        probability("rigid.accept_fit", r.accept_fit)?;
        probability("rigid.fit_margin", r.fit_margin)?;
        probability("rigid.min_prob", r.min_prob)?;
        let x = &self.extras;
        probability("extras.min_prob", x.min_prob)?;
        non_negative("extras.min_share", x.min_share)?;
        non_negative("extras.min_duration_s", x.min_duration_s)?;
        Ok(())
    }

    /// The settings resolved against a trial of `rate` Hz (non-finite or non-positive:
    /// [`WindowSettings::fallback_rate_hz`]) whose length unit is `unit_m` metres
    /// (non-positive: millimetres), for a model whose marker labels are `labels` (the
    /// bilateral pairs are found among them by name).
    pub fn resolve<S: AsRef<str>>(&self, rate: f64, unit_m: f64, labels: &[S]) -> Resolved {
        let rate = self.windows.rate_or_fallback(rate);
        let unit_m = if unit_m > 0.0 { unit_m } else { 0.001 };
        // Millimetres -> the trial's unit.
        let mm = |v: f64| v * 0.001 / unit_m;
        let frames = |s: f64| (s * rate).round() as usize;
        let (a, d, l, r) = (&self.assign, &self.sides, &self.links, &self.rigid);
        let assign = AssignSettings {
            clip: a.clip,
            min_prob: a.min_prob,
            weight_scale: a.weight_scale,
            max_rounds: a.max_rounds,
            ghost_distance: mm(a.ghost_distance_mm),
            ghost_policy: a.ghost_policy,
            sides: *d,
            links: LinkThresholds {
                settings: *l,
                max_gap: l.max_gap_s * rate,
                distance: mm(l.distance_mm),
            },
            rigid: RigidThresholds {
                settings: *r,
                spread: mm(r.spread_mm),
                tolerance: mm(r.tolerance_mm),
                near: r.ghost_tolerances * mm(r.tolerance_mm),
                max_distance: mm(r.max_distance_mm),
                static_tolerance: mm(r.static_tolerance_mm),
            },
        };
        Resolved {
            rate,
            assign,
            sides: Sides::from_labels(labels, frames(d.half_window_s)).with_margin(mm(d.margin_mm)),
            adaptive_spacing: frames(self.adaptive.spacing_s),
            adaptive_min_duration: frames(self.adaptive.min_duration_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_check_and_round_trip_and_partial_trees_fill_in() {
        let s = LabelSettings::default();
        s.check().unwrap();
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<LabelSettings>(&text).unwrap(), s);
        let part: LabelSettings =
            serde_json::from_str(r#"{"rigid": {"spread_mm": 8}, "min_confidence": 0.5}"#).unwrap();
        assert_eq!(part.rigid.spread_mm, 8.0);
        assert_eq!(part.rigid.tolerance_mm, 15.0);
        assert_eq!(part.min_confidence, 0.5);
        assert!(serde_json::from_str::<LabelSettings>(r#"{"rigid": {"sprad_mm": 8}}"#).is_err());
    }

    #[test]
    fn out_of_range_settings_name_their_key() {
        let mut s = LabelSettings::default();
        s.rigid.spread_mm = -1.0;
        assert_eq!(s.check().unwrap_err().key, "rigid.spread_mm");
        let mut s = LabelSettings::default();
        s.assign.min_prob = 1e-9;
        assert_eq!(s.check().unwrap_err().key, "assign.min_prob");
        let mut s = LabelSettings::default();
        s.adaptive.spacing_s = 0.0;
        let e = s.check().unwrap_err();
        assert_eq!(e.key, "adaptive.spacing_s");
        assert!(e.to_string().contains("adaptive.spacing_s = 0"), "{e}");
        let mut s = LabelSettings::default();
        s.adaptive.sure = 1.5;
        assert_eq!(s.check().unwrap_err().key, "adaptive.sure");
    }

    /// docs/ALGORITHM.md shows the whole tree with its defaults: it must be this one.
    #[test]
    fn the_documented_tree_is_the_default_one() {
        let doc = include_str!("../../../docs/ALGORITHM.md");
        let at = doc
            .find("## The settings tree at a glance")
            .expect("the section exists");
        let block = &doc[at..];
        let start = block.find("```json").expect("a json block") + "```json".len();
        let end = start + block[start..].find("```").expect("its end");
        let text = &block[start..end];
        // The same values (f32 settings print as 0.6 there, 0.6000000238 from serde) ...
        let shown: LabelSettings = serde_json::from_str(text).unwrap();
        assert_eq!(shown, LabelSettings::default());
        // ... and every key of the tree shown.
        fn keys(v: &serde_json::Value, at: &str, out: &mut Vec<String>) {
            if let Some(map) = v.as_object() {
                for (k, x) in map {
                    let key = format!("{at}{k}");
                    keys(x, &format!("{key}."), out);
                    out.push(key);
                }
            }
        }
        let (mut a, mut b) = (Vec::new(), Vec::new());
        keys(&serde_json::from_str(text).unwrap(), "", &mut a);
        keys(
            &serde_json::to_value(LabelSettings::default()).unwrap(),
            "",
            &mut b,
        );
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }

    /// Millimetres become the trial's unit, seconds its frames.
    #[test]
    fn resolving_converts_units_and_rates() {
        let s = LabelSettings::default();
        let labels = ["LKNE", "RKNE", "LANK", "RANK", "CLAV"];
        let mm = s.resolve(200.0, 0.001, &labels);
        assert_eq!(mm.rate, 200.0);
        assert_eq!(mm.assign.ghost_distance, 10.0);
        assert_eq!(mm.assign.links.max_gap, 100.0);
        assert_eq!(mm.assign.rigid.near, 30.0);
        assert_eq!(mm.sides.half_window, 100);
        assert_eq!(mm.sides.pairs.len(), 2);
        assert_eq!(mm.adaptive_spacing, 100);
        let m = s.resolve(f64::NAN, 1.0, &labels);
        assert_eq!(m.rate, 100.0);
        assert!((m.assign.rigid.spread - 0.012).abs() < 1e-12);
        assert!((m.sides.margin - 0.03).abs() < 1e-12);
        assert_eq!(m.assign.links.max_gap, 50.0);
    }
}
