//! `mocap-label convert IN OUT`

use std::path::PathBuf;
use std::process::ExitCode;

use mocap_io::{read_trial, write_trial_checked};

use super::CmdResult;

/// Convert a trial between C3D, TDF (3D block) and TRC, by extension.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  mocap-label convert walk.c3d walk.trc\n  mocap-label convert gait.tdf gait.c3d"
)]
pub struct Args {
    /// Input trial (.c3d, .tdf, .trc).
    input: PathBuf,
    /// Output trial (.c3d, .tdf, .trc); never the input itself.
    output: PathBuf,
    /// Print a JSON summary.
    #[arg(long)]
    json: bool,
}

/// Runs `convert`.
pub fn run(args: Args) -> CmdResult {
    let trial = read_trial(&args.input)?;
    write_trial_checked(&trial, &args.output, &args.input)?;
    if args.json {
        outln!(
            "{}",
            serde_json::json!({
                "input": args.input.display().to_string(),
                "output": args.output.display().to_string(),
                "frames": trial.frames(),
                "points": trial.n_points(),
            })
        );
    }
    eprintln!(
        "wrote {} ({} frames, {} points)",
        args.output.display(),
        trial.frames(),
        trial.n_points()
    );
    Ok(ExitCode::SUCCESS)
}
