//! One module per sub-command.

pub mod analyze;
pub mod convert;
pub mod info;
pub mod report;
pub mod synth;
pub mod windows;

/// Error type of a command: anything displayable.
pub type CmdResult = Result<std::process::ExitCode, Box<dyn std::error::Error>>;
