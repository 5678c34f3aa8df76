//! Generator settings ([`SynthConfig`], serde JSON). Every corruption has its own block
//! with an `enabled` switch; `Default` gives the documented defaults.

use mocap_io::markerset::MarkerSet;
use serde::{Deserialize, Serialize};

/// A motor task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Task {
    /// Quiet standing with postural sway and breathing.
    Static,
    /// Walking back and forth with 180-degree turns.
    Gait,
    /// Functional hip movement: circumduction with internal/external rotation.
    HipRotation,
    /// Squats (both legs, or single-leg on `side`).
    Squat,
    /// Drop jump from a box (landing on both legs or one).
    Drop,
    /// Step up onto a box and down again.
    Step,
    /// Counter-movement vertical jump.
    Jump,
    /// Skating axel jump (off ice): 1.5 turns about the vertical in flight, arms in.
    Axel,
    /// Skating pirouette: spin on one foot about the vertical, arms in.
    Pirouette,
    /// Running back and forth.
    Run,
    /// Walking down a flight of stairs, turning on the landing and walking back up (or
    /// up first): 3-6 risers of 14-19 cm, so the floor under the feet changes by up to a
    /// metre. Not in [`TASKS`]: named in a mix (`--tasks gait,stairs`).
    Stairs,
    /// Standing with the arms moving through their range: punching, reaching, waving,
    /// overhead, with the trunk turning (`side`: which arm leads; `both` moves both).
    /// Not in [`TASKS`]: named in a mix (`--tasks gait,arms`).
    Arms,
    /// Kneeling: stand, half-kneel, kneel on both knees (upright or on the heels),
    /// half-kneel, stand ([`FLOOR_TASKS`]).
    Kneel,
    /// Down to the floor and up: half-kneel, kneel, hands and knees, lie prone, roll to
    /// supine, sit up, deep squat, stand ([`FLOOR_TASKS`]).
    Floor,
    /// Split-stance lunges, the back knee lowered towards the floor ([`FLOOR_TASKS`]).
    Lunge,
    /// Sit-to-stand from a knee-high seat and back ([`FLOOR_TASKS`]).
    SitStand,
    /// Whole-body range of motion in any orientation: every joint and the pelvis's three
    /// angles sweeping through their range, the lowest marker on the floor
    /// ([`FLOOR_TASKS`]).
    Rom,
    /// Replay of joint angles from an OpenSim .mot file.
    Replay,
}

/// The floor, transition and range-of-motion tasks: like [`Task::Arms`], drawn only
/// when a mix names them (`--tasks gait,floor,kneel`).
pub const FLOOR_TASKS: [Task; 5] = [
    Task::Kneel,
    Task::Floor,
    Task::Lunge,
    Task::SitStand,
    Task::Rom,
];

/// The parametric tasks a trial is drawn from when no mix is given, in command-line
/// order ([`Task::Arms`], [`Task::Stairs`], [`FLOOR_TASKS`] and [`Task::Replay`] only by
/// name).
pub const TASKS: [Task; 10] = [
    Task::Static,
    Task::Gait,
    Task::HipRotation,
    Task::Squat,
    Task::Drop,
    Task::Step,
    Task::Jump,
    Task::Axel,
    Task::Pirouette,
    Task::Run,
];

impl Task {
    /// The command-line name (`hip-rotation`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Task::Static => "static",
            Task::Gait => "gait",
            Task::HipRotation => "hip-rotation",
            Task::Squat => "squat",
            Task::Drop => "drop",
            Task::Step => "step",
            Task::Jump => "jump",
            Task::Axel => "axel",
            Task::Pirouette => "pirouette",
            Task::Run => "run",
            Task::Stairs => "stairs",
            Task::Arms => "arms",
            Task::Kneel => "kneel",
            Task::Floor => "floor",
            Task::Lunge => "lunge",
            Task::SitStand => "sit-stand",
            Task::Rom => "rom",
            Task::Replay => "replay",
        }
    }

    /// The task of a command-line name.
    pub fn from_name(s: &str) -> Option<Task> {
        let s = s.trim().to_ascii_lowercase();
        TASKS
            .iter()
            .copied()
            .chain([Task::Arms, Task::Stairs])
            .chain(FLOOR_TASKS)
            .chain([Task::Replay])
            .find(|t| t.name() == s || (s == "hip_rotation" && *t == Task::HipRotation))
    }
}

/// The side a task is done with (`both` for bilateral tasks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Left leg / left side.
    Left,
    /// Right leg / right side.
    Right,
    /// Both legs.
    Both,
}

/// The lab's vertical axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Vertical {
    /// Z up (X forward-ish, Y left): Vicon, Qualisys default.
    Z,
    /// Y up (OpenSim, some Motion Analysis setups).
    Y,
    /// Drawn per trial (half and half).
    Random,
}

/// A task and its weight in a mix.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TaskWeight {
    /// The task.
    pub task: Task,
    /// Relative weight (> 0).
    pub weight: f64,
}

/// Subject variation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SubjectConfig {
    /// Body height range, metres (uniform).
    pub height: [f64; 2],
    /// Standard deviation of per-segment proportion factors (relative, e.g. 0.04 = 4 %).
    pub proportion_sd: f64,
    /// Soft-tissue factor range (multiplies each landmark's nominal tissue thickness).
    pub tissue: [f64; 2],
    /// Standard deviation of left/right length asymmetry (relative).
    pub asymmetry_sd: f64,
    /// Per-subject marker placement error range, millimetres: each subject draws a
    /// standard deviation in this range; each marker's error is clamped to 20 mm.
    pub placement_error_mm: [f64; 2],
    /// Skin-motion artefact scale (0 = rigid markers, 1 = literature amplitudes).
    pub skin_motion: f64,
    /// Marker diameter, millimetres.
    pub marker_diameter_mm: f64,
}

impl Default for SubjectConfig {
    fn default() -> Self {
        SubjectConfig {
            height: [1.40, 2.00],
            proportion_sd: 0.04,
            tissue: [0.6, 1.8],
            asymmetry_sd: 0.01,
            placement_error_mm: [2.0, 10.0],
            skin_motion: 1.0,
            marker_diameter_mm: 14.0,
        }
    }
}

/// Measurement noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NoiseConfig {
    /// On/off.
    pub enabled: bool,
    /// Per-trial standard deviation range per coordinate, millimetres.
    pub sigma_mm: [f64; 2],
}

impl Default for NoiseConfig {
    fn default() -> Self {
        NoiseConfig {
            enabled: true,
            sigma_mm: [0.2, 2.0],
        }
    }
}

/// Occlusions (gaps).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OcclusionConfig {
    /// On/off.
    pub enabled: bool,
    /// Gap onsets per marker per second for an exposed marker.
    pub rate_per_s: f64,
    /// Median gap length, seconds (gap lengths are log-normal).
    pub median_s: f64,
    /// Log-normal shape (sigma of ln length).
    pub log_sigma: f64,
    /// Longest gap, seconds.
    pub max_s: f64,
    /// Hazard factor for foot markers near the floor.
    pub foot_factor: f64,
    /// Hazard factor for medial markers.
    pub medial_factor: f64,
    /// Weight of the shared per-side shadow process (0 = independent markers).
    pub side_correlation: f64,
    /// Probability that a trial follows a reduced protocol, as labs often do with a full
    /// marker set: lower body only, lower body and trunk, or no arms (one of the three at
    /// random). The markers left out are absent for the whole trial. 0 = never; off with
    /// the rest of the occlusion (`enabled = false`, `--no-occlusion`).
    pub reduced_protocol_prob: f64,
    /// Probability that a trial with LPSI and RPSI in its set wears one sacrum marker
    /// (SACR, midway between them) instead, as Plug-in Gait allows: the two PSIS are
    /// absent for the whole trial and the SACR is an extraneous point (when extraneous
    /// points are on). 0 = never.
    pub sacrum_prob: f64,
    /// Probability that a trial has no heel markers (labels ending in HEE) at all, as
    /// dynamic Plug-in Gait trials often do (the heels serve the static calibration).
    pub no_heels_prob: f64,
    /// Probability that a trial has no upper-arm and forearm wand markers (labels ending
    /// in UPA and FRM) at all, as some Plug-in Gait trials do (FlatFoot: elbows, wrists
    /// and fingers without them). Default 0; the plug-in-gait training recipe
    /// (`training/configs/plug-in-gait-synth.json`) uses 0.15.
    pub no_arm_wands_prob: f64,
    /// Probability that a trial has no RBAK (Plug-in Gait's optional asymmetry marker on
    /// the right scapula) at all, as test1 and Vicon_analysis do. Default 0; the
    /// plug-in-gait training recipe uses 0.3.
    pub no_rbak_prob: f64,
}

impl Default for OcclusionConfig {
    fn default() -> Self {
        OcclusionConfig {
            enabled: true,
            rate_per_s: 0.15,
            median_s: 0.06,
            log_sigma: 1.1,
            max_s: 2.0,
            foot_factor: 2.5,
            medial_factor: 2.5,
            side_correlation: 0.6,
            reduced_protocol_prob: 0.25,
            sacrum_prob: 0.15,
            no_heels_prob: 0.15,
            no_arm_wands_prob: 0.0,
            no_rbak_prob: 0.0,
        }
    }
}

/// Ghost markers (short-lived duplicates near a real marker).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GhostConfig {
    /// On/off.
    pub enabled: bool,
    /// Ghost events per minute of trial.
    pub per_min: f64,
    /// Longest ghost, seconds (lengths are geometric, mean a third of this).
    pub max_s: f64,
    /// Distance from the real marker, millimetres (uniform range).
    pub distance_mm: [f64; 2],
}

impl Default for GhostConfig {
    fn default() -> Self {
        GhostConfig {
            enabled: true,
            per_min: 12.0,
            max_s: 0.3,
            distance_mm: [3.0, 30.0],
        }
    }
}

/// Extraneous markers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExtraneousConfig {
    /// On/off.
    pub enabled: bool,
    /// Most static objects (markers left on the floor, walls, equipment); uniform 0..=max.
    pub static_max: usize,
    /// Probability that a second person's markers are in view.
    pub second_person_prob: f64,
    /// Number of the second person's markers (uniform range).
    pub second_person_markers: [usize; 2],
    /// Most flickering reflections (shiny surfaces); uniform 0..=max.
    pub reflections_max: usize,
    /// Probability that the subject wears 1-3 markers that the set does not name, each
    /// on the line between two of the set's markers of one segment (a fifth metatarsal
    /// beside the toe, extra thigh, shank, upper-arm or forearm markers; the recipes use
    /// Plug-in Gait names, so other sets get none). They move with the body and are
    /// extraneous points, as real trials' MT5, KAD or cluster markers are.
    pub body_markers_prob: f64,
    /// Most recipes of such markers a trial wears (drawn uniformly from 1 to this; up
    /// to 7 they are different recipes, beyond each of the 7 may repeat up to three
    /// times, a cluster on one segment; at most 21; default 3).
    pub body_markers_max: usize,
    /// Probability that a recipe is worn on both sides rather than one (default 0; the
    /// fifth metatarsal is always on both).
    pub body_markers_both_sides: f64,
    /// Probability that the subject wears markers the set does not name, each fixed to
    /// the segment of one of the set's markers ([`crate::worn`]: across the limb from a
    /// lateral marker, beside a marker on the skin, out on a wand, or between two markers
    /// of a segment). Default 0.
    pub worn_prob: f64,
    /// Most such markers a trial wears (drawn uniformly from 1 to this; default 8).
    pub worn_max: usize,
}

impl Default for ExtraneousConfig {
    fn default() -> Self {
        ExtraneousConfig {
            enabled: true,
            static_max: 2,
            second_person_prob: 0.15,
            second_person_markers: [3, 10],
            reflections_max: 2,
            body_markers_prob: 0.3,
            body_markers_max: 3,
            body_markers_both_sides: 0.0,
            worn_prob: 0.0,
            worn_max: 8,
        }
    }
}

/// Trajectory fragmentation (the tracker view).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FragmentConfig {
    /// On/off (off: one track per visible run of a marker, i.e. breaks only at gaps).
    pub enabled: bool,
    /// Extra breaks per marker per minute (without a gap).
    pub breaks_per_min: f64,
    /// Probability that two markers passing closer than `swap_distance_mm` swap tracks.
    pub swap_prob: f64,
    /// Distance under which a tracker may confuse two markers, millimetres.
    pub swap_distance_mm: f64,
}

impl Default for FragmentConfig {
    fn default() -> Self {
        FragmentConfig {
            enabled: true,
            breaks_per_min: 1.0,
            swap_prob: 0.3,
            swap_distance_mm: 40.0,
        }
    }
}

/// Which point layouts a generation produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// One point per marker of the set (true label), then `GHOST_n` and `EXTRA_n`.
    Labelled,
    /// Tracker output: one unlabelled point (`*n`) per track, truth in the descriptions.
    Tracker,
    /// Both (the tracker trial in [`crate::Synthetic::tracker`]).
    Both,
}

/// Everything the generator needs. Serialised into the sidecar of every trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SynthConfig {
    /// The marker set to place (markers need a built-in landmark or segment + offset).
    pub markerset: MarkerSet,
    /// Task mix (one entry = that task). Empty = all parametric tasks equally.
    pub tasks: Vec<TaskWeight>,
    /// Side; `None` = drawn per trial (left, right, both equally).
    pub side: Option<Side>,
    /// Frames per trial.
    pub frames: usize,
    /// When set, frames are drawn uniformly in `frames..=frames_max` per trial.
    pub frames_max: Option<usize>,
    /// Point rate, Hz (50-500 sensible).
    pub rate: f64,
    /// When non-empty, the rate is drawn from these per trial.
    pub rate_choices: Vec<f64>,
    /// Lab vertical axis.
    pub vertical: Vertical,
    /// Rate at which the body model is evaluated (markers between key frames are
    /// interpolated with Catmull-Rom splines); the trial rate when lower. Spins (axel,
    /// pirouette) use twice this rate. Measured against evaluating every frame of a
    /// 200 Hz trial, the marker shape (positions about the centroid) differs at the
    /// default 25 Hz by 0.07 mm RMS for gait and drop, 0.29 mm for jump and 0.38 mm for
    /// run, and by 0.51 mm for the axel at 50 Hz: below the measurement noise (0.2-2 mm).
    pub kinematic_rate: f64,
    /// Capture-volume half extents (x, horizontal y), metres: start positions are drawn in it.
    pub volume: [f64; 2],
    /// Subject variation.
    pub subject: SubjectConfig,
    /// Measurement noise.
    pub noise: NoiseConfig,
    /// Occlusions.
    pub occlusion: OcclusionConfig,
    /// Ghosts.
    pub ghosts: GhostConfig,
    /// Extraneous markers.
    pub extraneous: ExtraneousConfig,
    /// Fragmentation and swaps.
    pub fragmentation: FragmentConfig,
    /// Layouts to produce.
    pub layout: Layout,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            markerset: MarkerSet::builtin("plug-in-gait")
                .unwrap_or_else(|_| MarkerSet::new("plug-in-gait", Vec::new())),
            tasks: Vec::new(),
            side: None,
            frames: 1000,
            frames_max: None,
            rate: 100.0,
            rate_choices: Vec::new(),
            vertical: Vertical::Random,
            kinematic_rate: 25.0,
            volume: [2.0, 1.0],
            subject: SubjectConfig::default(),
            noise: NoiseConfig::default(),
            occlusion: OcclusionConfig::default(),
            ghosts: GhostConfig::default(),
            extraneous: ExtraneousConfig::default(),
            fragmentation: FragmentConfig::default(),
            layout: Layout::Labelled,
        }
    }
}

impl SynthConfig {
    /// A configuration with every corruption switched off (clean, rigid-marker-free of
    /// noise; skin motion and placement error stay as configured in `subject`).
    pub fn clean(mut self) -> SynthConfig {
        self.noise.enabled = false;
        self.occlusion.enabled = false;
        self.ghosts.enabled = false;
        self.extraneous.enabled = false;
        self.fragmentation.enabled = false;
        self
    }

    /// Checks ranges, naming the first bad setting.
    pub fn validate(&self) -> crate::Result<()> {
        let bad = |s: String| Err(crate::Error::Config(s));
        if self.frames == 0 || self.frames > 100_000_000 {
            return bad(format!("frames = {} (1..=1e8)", self.frames));
        }
        if let Some(m) = self.frames_max {
            if m < self.frames || m > 100_000_000 {
                return bad(format!("frames_max = {m} below frames or above 1e8"));
            }
        }
        for r in std::iter::once(&self.rate).chain(&self.rate_choices) {
            if !(r.is_finite() && (1.0..=10_000.0).contains(r)) {
                return bad(format!("rate {r} Hz outside 1..=10000"));
            }
        }
        if !(self.kinematic_rate.is_finite() && self.kinematic_rate >= 10.0) {
            return bad(format!("kinematic_rate {} < 10 Hz", self.kinematic_rate));
        }
        let h = self.subject.height;
        if !(h[0] >= 0.5 && h[1] <= 3.0 && h[0] <= h[1]) {
            return bad(format!("subject.height {h:?}"));
        }
        if self
            .tasks
            .iter()
            .any(|t| !(t.weight.is_finite() && t.weight > 0.0))
        {
            return bad("task weights must be positive".into());
        }
        if self.markerset.is_empty() {
            return bad("empty marker set".into());
        }
        let pairs = [
            ("noise.sigma_mm", self.noise.sigma_mm),
            ("ghosts.distance_mm", self.ghosts.distance_mm),
            ("subject.tissue", self.subject.tissue),
            (
                "subject.placement_error_mm",
                self.subject.placement_error_mm,
            ),
        ];
        for (n, [a, b]) in pairs {
            if !(a.is_finite() && b.is_finite() && a >= 0.0 && a <= b) {
                return bad(format!("{n} = [{a}, {b}]"));
            }
        }
        let o = &self.occlusion;
        for (n, v) in [
            ("occlusion.rate_per_s", o.rate_per_s),
            ("occlusion.median_s", o.median_s),
            ("occlusion.max_s", o.max_s),
            ("ghosts.per_min", self.ghosts.per_min),
            ("ghosts.max_s", self.ghosts.max_s),
            (
                "fragmentation.breaks_per_min",
                self.fragmentation.breaks_per_min,
            ),
            ("subject.skin_motion", self.subject.skin_motion),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{n} = {v}"));
            }
        }
        if self.extraneous.second_person_markers[0] > self.extraneous.second_person_markers[1] {
            return bad("extraneous.second_person_markers range reversed".into());
        }
        for (n, v) in [
            (
                "extraneous.body_markers_prob",
                self.extraneous.body_markers_prob,
            ),
            (
                "extraneous.body_markers_both_sides",
                self.extraneous.body_markers_both_sides,
            ),
            ("extraneous.worn_prob", self.extraneous.worn_prob),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(format!("{n} = {v} (a probability, 0-1)"));
            }
        }
        Ok(())
    }
}
