//! `mocap-label`: automatic labelling of optical motion-capture markers.
//!
//! This facade re-exports the workspace crates so that an embedding tool can depend on one
//! package:
//!
//! - [`io`]: C3D, BTS TDF and TRC reading and writing, the [`io::Trial`] type, marker sets;
//! - [`features`]: gap filling, Butterworth filtering, windows and network input features;
//! - [`synth`]: the synthetic labelled-trial generator;
//! - [`model`]: the LSTM network, assignment and the `Labeler`;
//! - [`eval`]: the evaluation protocol (corrupt, shuffle, score).
#![forbid(unsafe_code)]

pub use mocap_eval as eval;
pub use mocap_features as features;
pub use mocap_io as io;
pub use mocap_model as model;
pub use mocap_synth as synth;

/// The README's Rust examples, compiled and run by `cargo test --doc -p mocap-label`.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
