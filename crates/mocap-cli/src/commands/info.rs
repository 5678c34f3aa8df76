//! `mocap-label info FILE... [--json]`

use std::path::PathBuf;
use std::process::ExitCode;

use mocap_io::{c3d, is_generic_label, read_trial, Format, FormatExtra, Trial};
use serde::Serialize;

use super::CmdResult;

/// Describe trial files: format, processor, frames, rate, points, labels, analog, events.
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  mocap-label info trial.c3d\n  mocap-label info --json data/*.c3d"
)]
pub struct Args {
    /// Trial files (.c3d, .tdf, .trc).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print JSON (one object per file; an array when several files are given).
    #[arg(long)]
    json: bool,
}

/// What `info` reports about one file.
#[derive(Serialize, Default)]
struct Info {
    path: String,
    format: String,
    processor: Option<String>,
    storage: Option<String>,
    frames: usize,
    rate: f64,
    points: usize,
    labels: Vec<String>,
    labelled_points: usize,
    units: String,
    analog_channels: usize,
    analog_rate: f64,
    events: usize,
    first_frame: Option<u64>,
    last_frame: Option<u64>,
    /// Samples the file stores as data that code a gap by value (at (0,0,0), or Vicon's
    /// invalid residual word stored unsigned): kept by `convert`, gaps when labelling.
    coded_gaps: usize,
    /// The subjects the capture holds ([`mocap_features::split_subjects`] of its markers,
    /// the split `label` makes): each one's name (when the trial gives one) and points.
    subjects: Vec<SubjectInfo>,
    /// What the reader repaired, derived or ignored.
    warnings: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
}

/// One subject of a capture, in `info`.
#[derive(Serialize, Default)]
struct SubjectInfo {
    name: Option<String>,
    points: usize,
}

fn describe(path: &std::path::Path, trial: &Trial, format: Format) -> Info {
    let (processor, storage) = match &trial.extra {
        FormatExtra::C3d(i) => (
            Some(
                match i.processor {
                    c3d::Processor::Intel => "Intel",
                    c3d::Processor::Dec => "DEC",
                    c3d::Processor::Mips => "MIPS",
                }
                .to_string(),
            ),
            Some(
                match i.storage {
                    c3d::Storage::Float => "float",
                    c3d::Storage::Integer => "integer",
                }
                .to_string(),
            ),
        ),
        _ => (None, None),
    };
    let range = trial.data_range();
    let markers = mocap_features::marker_points(trial);
    let split =
        mocap_features::split_subjects(trial, &markers, &mocap_features::SplitSettings::default());
    let subjects = split
        .subjects
        .into_iter()
        .map(|s| SubjectInfo {
            name: s.name,
            points: s.points.len(),
        })
        .collect();
    let ff = trial.first_frame as u64;
    Info {
        path: path.display().to_string(),
        format: format.name().to_string(),
        processor,
        storage,
        frames: trial.frames(),
        rate: trial.rate,
        points: trial.n_points(),
        labelled_points: trial.labels.iter().filter(|l| !is_generic_label(l)).count(),
        labels: trial.labels.clone(),
        units: trial.units.clone(),
        analog_channels: trial.analog.channels(),
        analog_rate: trial.analog.rate,
        events: trial.events.len(),
        first_frame: range.map(|(a, _)| ff + a as u64),
        last_frame: range.map(|(_, b)| ff + b as u64),
        coded_gaps: trial.coded_gaps(),
        subjects,
        warnings: trial.reader_warnings().to_vec(),
        error: None,
    }
}

/// Runs `info`. Exit code 1 when any file failed (all files are still reported).
pub fn run(args: Args) -> CmdResult {
    let mut infos = Vec::new();
    let mut failed = false;
    for path in &args.files {
        match Format::from_path(path)
            .map_err(|e| e.in_file(path))
            .and_then(|f| read_trial(path).map(|t| (f, t)))
        {
            Ok((format, trial)) => infos.push(describe(path, &trial, format)),
            Err(e) => {
                failed = true;
                eprintln!("error: {e}");
                if args.json {
                    infos.push(Info {
                        path: path.display().to_string(),
                        format: Format::from_path(path)
                            .map(|f| f.name().to_string())
                            .unwrap_or_default(),
                        error: Some(e.to_string()),
                        ..Info::default()
                    });
                }
            }
        }
    }
    if args.json {
        let s = if args.files.len() == 1 && infos.len() == 1 {
            serde_json::to_string_pretty(&infos[0])?
        } else {
            serde_json::to_string_pretty(&infos)?
        };
        outln!("{s}");
    } else {
        for i in &infos {
            outln!("{}", i.path);
            outln!(
                "  format      {}{}",
                i.format,
                match (&i.processor, &i.storage) {
                    (Some(p), Some(s)) => format!(" ({p}, {s})"),
                    _ => String::new(),
                }
            );
            outln!("  frames      {} at {} Hz", i.frames, i.rate);
            outln!(
                "  points      {} ({} labelled), units {}",
                i.points,
                i.labelled_points,
                i.units
            );
            outln!(
                "  analog      {} channels at {} Hz",
                i.analog_channels,
                i.analog_rate
            );
            outln!("  events      {}", i.events);
            if i.subjects.len() > 1 {
                let list: Vec<String> = i
                    .subjects
                    .iter()
                    .enumerate()
                    .map(|(k, s)| {
                        let name = s
                            .name
                            .clone()
                            .unwrap_or_else(|| format!("Subject{}", k + 1));
                        format!("{name} ({} points)", s.points)
                    })
                    .collect();
                outln!("  subjects    {}: {}", list.len(), list.join(", "));
            }
            match (i.first_frame, i.last_frame) {
                (Some(a), Some(b)) => outln!("  data        frames {a}..={b}"),
                _ => outln!("  data        none"),
            }
            if i.coded_gaps > 0 {
                outln!(
                    "  coded gaps  {} samples stored at (0,0,0) or with an invalid residual word stored unsigned: kept by convert, gaps when labelling",
                    i.coded_gaps
                );
            }
            for w in &i.warnings {
                outln!("  warning     {w}");
            }
        }
    }
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
