//! `mocap-label`: automatic labelling of optical motion-capture markers.
//!
//! This facade re-exports the workspace crates so that an embedding tool can depend on one
//! package:
//!
//! - [`io`]: C3D, BTS TDF and TRC reading and writing, the [`io::Trial`] type, marker sets;
//! - [`features`]: gap filling, Butterworth filtering, windows and network input features;
//! - [`model`]: the LSTM network, assignment and the `Labeler`;
//! - `synth` (feature `synth`): the synthetic labelled-trial generator;
//! - `eval` (feature `eval`): the evaluation protocol (corrupt, shuffle, score).
//!
//! # Features
//!
//! Both are on by default. An embedder that only reads, labels and writes trials can turn
//! them off (`default-features = false`) and build neither crate:
//!
//! - `synth`: re-exports `mocap-synth` as `mocap_label::synth` (body model, marker sets,
//!   motor tasks, tracker corruption);
//! - `eval`: re-exports `mocap-eval` as `mocap_label::eval` (corrupt labelled trials,
//!   label, score).
#![forbid(unsafe_code)]

#[cfg(feature = "eval")]
pub use mocap_eval as eval;
pub use mocap_features as features;
pub use mocap_io as io;
pub use mocap_model as model;
#[cfg(feature = "synth")]
pub use mocap_synth as synth;

/// The README's Rust examples, compiled and run by `cargo test --doc -p mocap-label`.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
