//! One module per sub-command.

pub mod analyze;
pub mod batch;
pub mod calibrate;
pub mod convert;
pub mod eval;
pub mod eval_html;
pub mod info;
pub mod label;
pub mod markerset;
pub mod models;
pub mod relabel;
pub mod report;
mod report_view;
pub mod synth;
pub mod train;
pub mod windows;

/// Error type of a command: anything displayable.
pub type CmdResult = Result<std::process::ExitCode, Box<dyn std::error::Error>>;
