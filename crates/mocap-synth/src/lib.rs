//! Synthetic labelled motion-capture trials.
//!
//! A kinematic full-body model ([`body`]: OpenSim gait2392/Rajagopal segment names and
//! joints) is scaled to a random subject ([`subject`]), a marker set is placed on it
//! ([`markers`], built-in landmarks in [`landmarks`] or OpenSim segment + offset), a motor
//! task moves it ([`motion`], or an OpenSim `.mot` replay from [`mot`]), and the markers are
//! corrupted as real trackers corrupt them (noise, occlusions, ghosts, extraneous markers,
//! fragmentation and swaps). [`generate`] returns the labelled [`mocap_io::Trial`], an
//! optional tracker-view trial, and the ground truth ([`truth`], documented there).
//!
//! Deterministic for a seed; the per-frame loops do not allocate.
#![deny(missing_docs)]

pub mod body;
pub mod config;
mod fastrng;
pub mod fit;
mod generate;
pub mod landmarks;
pub mod markers;
pub mod math;
pub mod mot;
pub mod motion;
pub mod subject;
pub mod truth;
pub mod worn;

pub use config::{Layout, Side, SynthConfig, Task, TaskWeight, Vertical, FLOOR_TASKS, TASKS};
pub use fit::{fit_static, FittedSet};
pub use generate::{generate, generate_crowd, generate_with_motion, Crowd, Synthetic};
pub use truth::Truth;

/// Result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Generator errors.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A setting is out of range.
    #[error("synth config: {0}")]
    Config(String),
    /// A marker cannot be placed on the body.
    #[error("marker {label:?} cannot be placed: {reason}")]
    Unplaceable {
        /// Marker label.
        label: String,
        /// Why.
        reason: String,
    },
    /// A motion file is unreadable.
    #[error("motion file: {0}")]
    Mot(String),
}
