//! `mocap-label relabel IN.labelled.c3d fixes.json -o OUT.c3d`: apply corrections made by
//! hand (in the report page) to a labelled trial.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mocap_io::corrections::{self, Applied, Corrections};
use mocap_io::{is_generic_label, read_trial, write_trial_checked, Trial};

use super::CmdResult;
use mocap_model::sidecar::{self, PieceRecord, PointRecord, Sidecar};

/// Apply label corrections (a fixes JSON downloaded from the report page) to a labelled
/// trial, and write the corrected trial with its sidecar.
#[derive(clap::Args)]
#[command(
    after_help = "Each correction moves the samples of one piece (point, first..last frame) to \
the point labelled `to` (or to a new unlabelled point for null); where that point already has \
samples, the two are exchanged, so one correction fixes a swapped pair. `from` must be the \
point's label in IN. The output's sidecar (<stem>.json) marks the corrected pieces `manual` and \
lists the corrections; the output is a labelled trial that `train --trials` can learn from.\n\n\
Examples:\n  mocap-label report walk.labelled.c3d -o walk.html    # fix labels in the page, download\n  \
mocap-label relabel walk.labelled.c3d walk.labelled.fixes.json -o walk.fixed.c3d"
)]
pub struct Args {
    /// The labelled trial the corrections were made on (.c3d, .tdf, .trc).
    input: PathBuf,
    /// The corrections (JSON, format mocap-label-fixes/1).
    fixes: PathBuf,
    /// The corrected trial to write; never the input.
    #[arg(short, long)]
    output: PathBuf,
    /// Print a JSON summary.
    #[arg(long)]
    json: bool,
}

/// The sidecar of the corrected trial: per point its runs, those that corrections
/// touched marked manual (confidence 1), the others with the confidence the input's
/// sidecar gave that frame of that point.
fn corrected_sidecar(
    out: &Trial,
    before: Option<&Sidecar>,
    fixes: &Corrections,
    applied: &[Applied],
    input: &Path,
) -> Sidecar {
    let touched = |p: usize, a: usize, b: usize| {
        applied.iter().any(|ap| {
            let c = &fixes.corrections[ap.index];
            (ap.target == p || c.point == p) && c.first <= b && a <= c.last && ap.moved > 0
        })
    };
    let was_manual = |p: usize, a: usize| {
        before
            .and_then(|s| s.points.iter().find(|r| r.index == p))
            .and_then(|r| r.pieces.iter().find(|q| q.first <= a && a <= q.last))
            .map(|q| (q.confidence, q.manual))
    };
    let points = (0..out.n_points())
        .map(|p| {
            let pieces: Vec<PieceRecord> = out
                .visible_runs(p)
                .into_iter()
                .map(|(first, last)| {
                    let prior = was_manual(p, first);
                    let manual = touched(p, first, last) || prior.is_some_and(|q| q.1);
                    PieceRecord {
                        first,
                        last,
                        confidence: if manual {
                            1.0
                        } else {
                            prior.map_or(0.0, |q| q.0)
                        },
                        manual,
                    }
                })
                .collect();
            let label = out.labels[p].trim();
            PointRecord {
                index: p,
                label: (!is_generic_label(label)).then(|| label.to_string()),
                confidence: sidecar::weighted_confidence(&pieces),
                pieces,
            }
        })
        .collect();
    let mut all = before.map(|s| s.corrections.clone()).unwrap_or_default();
    all.extend(fixes.corrections.iter().cloned());
    Sidecar {
        format: sidecar::FORMAT.to_string(),
        input: input.display().to_string(),
        model: before.map_or_else(|| "unknown".to_string(), |s| s.model.clone()),
        rate: out.rate,
        frames: out.frames(),
        points,
        corrections: all,
    }
}

/// Runs `relabel`.
pub fn run(args: Args) -> CmdResult {
    let trial = read_trial(&args.input)?;
    let text = std::fs::read_to_string(&args.fixes)
        .map_err(|e| format!("{}: {e}", args.fixes.display()))?;
    let fixes =
        Corrections::from_json(&text).map_err(|e| format!("{}: {e}", args.fixes.display()))?;
    let (out, applied) = corrections::apply(&trial, &fixes).map_err(|e| {
        format!(
            "{} applied to {}: {e}",
            args.fixes.display(),
            args.input.display()
        )
    })?;
    write_trial_checked(&out, &args.output, &args.input)?;
    let before = sidecar::read(&sidecar::path_for(&args.input));
    let side = corrected_sidecar(&out, before.as_ref(), &fixes, &applied, &args.input);
    let side_path = sidecar::path_for(&args.output);
    mocap_io::atomic_write(&side_path, serde_json::to_string_pretty(&side)?.as_bytes())
        .map_err(|e| e.in_file(&side_path))?;
    let moved: usize = applied.iter().map(|a| a.moved).sum();
    if args.json {
        outln!(
            "{}",
            serde_json::json!({
                "input": args.input.display().to_string(),
                "output": args.output.display().to_string(),
                "sidecar": side_path.display().to_string(),
                "corrections": applied,
                "samples_moved": moved,
            })
        );
    }
    eprintln!(
        "wrote {} ({} corrections, {moved} samples moved) and {}",
        args.output.display(),
        applied.len(),
        side_path.display()
    );
    Ok(ExitCode::SUCCESS)
}
