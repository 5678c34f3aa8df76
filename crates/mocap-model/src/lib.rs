//! mocap-model: from a trial and a trained model to a label (or "unlabelled") and a
//! confidence for every trajectory piece.
//!
//! - [`Model`]: `model.json` + weights (safetensors f32/f16 or torch `.pt`), checked against
//!   the architecture; built-in models by name ([`builtin`]).
//! - The network: a fused CPU path ([`fused::FusedNet`], the default) and candle-nn's stock
//!   layers ([`candle_net::CandleNet`], the reference).
//! - [`assign`]: pure functions from per-window probabilities to per-piece labels (key-frame
//!   segments, rectangular Hungarian assignment, vote, duplicate check, joining).
#![deny(missing_docs)]

pub mod activations;
pub mod assign;
pub mod builtin;
pub mod candle_net;
mod error;
pub mod fused;
pub mod meta;
mod model;
pub mod testdata;
pub mod weights;

pub use error::{ModelError, Result};
pub use fused::Output;
pub use meta::{Architecture, ModelMeta};
pub use model::{Backend, Model};
