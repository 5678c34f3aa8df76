//! Ground truth of a synthetic trial (the JSON sidecar).
//!
//! # Encoding in the written C3D
//!
//! **Labelled layout** (`Synthetic::trial`, the default): points `0..n` are the marker
//! set's markers in set order, labelled with their true labels, description = the set's
//! description; missing samples (occlusions) are NaN / residual -1. After them come
//! `GHOST_1..GHOST_g` (each point a pool of non-overlapping ghost events; POINT:DESCRIPTIONS
//! `"ghost of LASI"`, or `"ghosts of LASI, RKNE"` when the pool holds several sources) and
//! `EXTRA_1..EXTRA_e` (descriptions `"extraneous: static object"`,
//! `"extraneous: reflection"`, `"extraneous: second person (LASI)"`). Every label that is
//! not in the marker set is therefore extraneous to a labeller, as `windows` expects.
//!
//! **Tracker layout** (`Synthetic::tracker`): what an unlabelled tracker outputs. One point
//! per track, labelled `*0`, `*1`, ... (generic labels); a track is a sequence of
//! fragments, and fragments break at every gap, at extra random breaks, and at swaps
//! between close markers (where two tracks exchange their continuations). Its
//! POINT:DESCRIPTIONS give the truth in the form `"LASI 0-119; RASI 120-300"` (0-based
//! inclusive frame ranges; `"ghost of X a-b"`, `"extra:static a-b"` ...), cut to 120
//! characters; the sidecar has it complete.
//!
//! **Sidecar** (`<name>.truth.json`): a [`Truth`]: format tag `mocap-label-synth/1`,
//! seed, task, side, frames, rate, vertical axis, units, subject and motion parameters,
//! the full [`crate::SynthConfig`], `points` (one [`PointTruth`] per labelled-layout
//! point, with its spans) and `tracks` (one [`TrackTruth`] per tracker-layout point).

use serde::{Deserialize, Serialize};

use crate::config::{Side, SynthConfig, Task};
use crate::motion::MotionParams;
use crate::subject::Subject;

/// Sidecar format tag.
pub const FORMAT: &str = "mocap-label-synth/1";

/// What a point (or a span of it) is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A marker of the set.
    Marker,
    /// A ghost (short-lived duplicate near a real marker).
    Ghost,
    /// An extraneous marker.
    Extraneous,
}

/// Kinds of extraneous points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExtraKind {
    /// A marker left on the floor, a wall or equipment.
    Static,
    /// A flickering reflection.
    Reflection,
    /// A marker of a second person in the volume.
    SecondPerson,
    /// A marker on the subject that the marker set does not name (Plug-in Gait's SACR,
    /// worn in place of the two PSIS markers; a fifth metatarsal; cluster markers).
    BodyMarker,
}

/// A frame range with one identity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Span {
    /// First frame (0-based, inclusive).
    pub first: usize,
    /// Last frame (inclusive).
    pub last: usize,
    /// Identity.
    pub kind: Kind,
    /// The true marker label (markers only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// For ghosts, the marker ghosted; for a second person, the marker copied.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// For extraneous points, what they are.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extra: Option<ExtraKind>,
}

impl Span {
    /// Short text: `LASI 0-119`, `ghost of LASI 3-9`, `extra:static 0-999`.
    pub fn short(&self) -> String {
        let who = match self.kind {
            Kind::Marker => self.label.clone().unwrap_or_default(),
            Kind::Ghost => format!("ghost of {}", self.source.clone().unwrap_or_default()),
            Kind::Extraneous => match self.extra {
                Some(ExtraKind::Static) => "extra:static".into(),
                Some(ExtraKind::Reflection) => "extra:reflection".into(),
                Some(ExtraKind::SecondPerson) => "extra:person".into(),
                Some(ExtraKind::BodyMarker) => "extra:body".into(),
                None => "extra".into(),
            },
        };
        format!("{who} {}-{}", self.first, self.last)
    }
}

/// Truth of one point of the labelled layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointTruth {
    /// Point index in the labelled trial.
    pub index: usize,
    /// Label written.
    pub label: String,
    /// What the point is.
    pub kind: Kind,
    /// Visible spans and their identities (ghost pools: one span per ghost event).
    pub spans: Vec<Span>,
}

/// Truth of one point (track) of the tracker layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackTruth {
    /// Point index in the tracker trial.
    pub index: usize,
    /// Label written (`*<index>`).
    pub label: String,
    /// Fragments in frame order.
    pub spans: Vec<Span>,
}

/// The sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// `mocap-label-synth/1`.
    pub format: String,
    /// Seed.
    pub seed: u64,
    /// Task.
    pub task: Task,
    /// Side.
    pub side: Side,
    /// Frames.
    pub frames: usize,
    /// Rate, Hz.
    pub rate: f64,
    /// `"z"` or `"y"`.
    pub vertical: String,
    /// `"mm"`.
    pub units: String,
    /// Marker-set name.
    pub markerset: String,
    /// Subject.
    pub subject: Subject,
    /// Task parameters.
    pub motion: MotionParams,
    /// Noise standard deviation drawn for this trial (0 when off), mm.
    pub noise_sd_mm: f64,
    /// Labelled-layout points.
    pub points: Vec<PointTruth>,
    /// Tracker-layout tracks.
    pub tracks: Vec<TrackTruth>,
    /// The configuration.
    pub config: SynthConfig,
}
