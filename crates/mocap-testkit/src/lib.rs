//! Helpers shared by the mocap-label workspace's integration tests, benches, examples and
//! doc examples. Not published and not part of any crate's API: the crates list it under
//! `[dev-dependencies]` only.
//!
//! - [`realdata`]: the folder of real trials (`$MOCAP_REALDATA`, else
//!   `<repo>/../shared/realdata`), with a printed `SKIP` line when it or a file in it is
//!   absent, so that tests needing it skip visibly rather than fail.
//! - [`Rng`]: a small deterministic generator (SplitMix64), so that generated inputs are
//!   the same on every run for a seed.
//! - [`moving_trial`]: a generated labelled trial of markers moving together, with gaps.
//! - With the `model` feature: `random_model` and `random_model_for` (random
//!   weights), `random_input`
//!   (network input), `problem` (a synthetic labelling problem with known answers) and
//!   `label_accuracy` (the share of a labelled trial's marker-frames a run named right).
//!
//! Everything here is deterministic for a given seed.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

#[cfg(feature = "model")]
mod model;
#[cfg(feature = "model")]
mod problem;
pub mod realdata;
mod rng;
#[cfg(feature = "model")]
mod score;
mod trial;

#[cfg(feature = "model")]
pub use model::{random_input, random_model, random_model_for};
#[cfg(feature = "model")]
pub use problem::{problem, Problem};
pub use rng::Rng;
#[cfg(feature = "model")]
pub use score::label_accuracy;
pub use trial::moving_trial;
