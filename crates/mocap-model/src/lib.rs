//! mocap-model: from a trial and a trained model to a label (or "unlabelled") and a
//! confidence for every trajectory piece.
//!
//! - [`Model`]: `model.json` + weights (safetensors f32/f16 or torch `.pt`), checked against
//!   the architecture; built-in models by name ([`builtin`]).
//! - The network: a fused CPU path ([`fused::FusedNet`], the default) and candle-nn's stock
//!   layers ([`candle_net::CandleNet`], the reference).
//! - [`assign`]: pure functions from per-window probabilities to per-piece labels (key-frame
//!   segments, rectangular Hungarian assignment, vote, duplicate check, joining).
//! - [`Labeler`]: split a trial into pieces, preprocess, windows, features, the network over
//!   all windows, assignment; [`Labelled::to_trial`] gives the labelled trial.
//!
//! ```
//! use mocap_model::{Architecture, LabelSettings, Labeler};
//! use mocap_features::FeatureConfig;
//! // Generated inputs from the workspace's (unpublished) test helpers.
//! use mocap_testkit::{moving_trial, random_model};
//!
//! // A generated 8-marker trial and a (random-weight) model with the default features.
//! let trial = moving_trial(8, 300, 1);
//! let cfg = FeatureConfig::default();
//! let arch = Architecture { input_size: cfg.n_features(), hidden: 16, layers: 2, fc: 16,
//!                           classes: 9, dropout: 0.0 };
//! let model = random_model(arch, serde_json::to_value(&cfg).unwrap(), 7).unwrap();
//! let labeler = Labeler::new(model, LabelSettings::default().with_threads(1)).unwrap();
//! let out = labeler.label(&trial).unwrap();
//! // Markers 0, 3, 6 have a 15-frame gap: 8 + 3 pieces.
//! assert_eq!(out.pieces.len(), 11);
//! assert!(out.pieces.iter().all(|p| p.label.map_or(true, |l| l < 8)));
//! let labelled = out.to_trial();
//! assert_eq!(labelled.frames(), 300);
//! assert_eq!(labelled.rate, trial.rate);
//! println!("{:?}", out.timings);
//! ```
#![deny(missing_docs)]

pub mod activations;
pub mod adaptive;
pub mod assign;
pub mod builtin;
pub mod calibration;
pub mod candle_net;
mod error;
pub mod fused;
mod input;
mod labeler;
mod labelled_trial;
pub mod meta;
mod model;
pub mod resolve;
pub mod select;
pub mod settings;
pub mod sidecar;
pub mod weights;

pub use adaptive::AdaptiveSettings;
pub use assign::{Template, TemplateError};
pub use error::{ModelError, Result};
pub use fused::Output;
pub use labeler::{Labeler, Labelled, MultiLabelled, PieceLabel, SubjectLabelled, Timings};
pub use labelled_trial::LabelledTrial;
pub use meta::{Architecture, ModelMeta};
pub use model::{Backend, Model};
pub use resolve::ModelChoice;
pub use settings::{LabelSettings, SettingsError};
