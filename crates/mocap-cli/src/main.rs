//! `mocap-label`: label the markers of motion-capture trials.
//!
//! This binary only parses arguments and prints; all work is done by the library crates.
//! Exit codes: 0 success, 1 runtime error, 2 usage error.

/// `println!` that ends the process quietly (exit 0) when standard output is closed, as
/// when the output is piped into `head`, instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if let Err(e) = writeln!(out, $($t)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

/// `print!` with the same broken-pipe behaviour as `outln!`.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if let Err(e) = write!(out, $($t)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

mod commands;
mod html;
mod peak_memory;
mod settings_args;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Automatic labelling of optical motion-capture markers.
#[derive(Parser)]
#[command(
    name = "mocap-label",
    version,
    about = "Automatic labelling of optical motion-capture markers (C3D, BTS TDF, TRC)",
    long_about = None
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Label(commands::label::Args),
    Batch(commands::batch::Args),
    Eval(commands::eval::Args),
    Calibrate(commands::calibrate::Args),
    Models(commands::models::Args),
    Train(commands::train::Args),
    Info(commands::info::Args),
    Analyze(commands::analyze::Args),
    Report(commands::report::Args),
    Relabel(commands::relabel::Args),
    Convert(commands::convert::Args),
    Markerset(commands::markerset::Args),
    Windows(commands::windows::Args),
    Synth(Box<commands::synth::Args>),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Label(a) => commands::label::run(a),
        Command::Batch(a) => commands::batch::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Calibrate(a) => commands::calibrate::run(a),
        Command::Models(a) => commands::models::run(a),
        Command::Train(a) => commands::train::run(a),
        Command::Info(a) => commands::info::run(a),
        Command::Analyze(a) => commands::analyze::run(a),
        Command::Report(a) => commands::report::run(a),
        Command::Relabel(a) => commands::relabel::run(a),
        Command::Convert(a) => commands::convert::run(a),
        Command::Markerset(a) => commands::markerset::run(a),
        Command::Windows(a) => commands::windows::run(a),
        Command::Synth(a) => commands::synth::run(*a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", message(&*e));
            ExitCode::from(1)
        }
    }
}

/// The one-line message of an error: its own text, then each cause in its chain that the
/// text does not already hold (this project's errors hold their causes' text and return no
/// source; some foreign errors return their cause instead, or as well).
fn message(e: &dyn std::error::Error) -> String {
    let mut line = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line
}
