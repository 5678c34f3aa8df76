//! `mocap-label synth`: synthetic labelled trials with ground truth.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mocap_io::markerset::MarkerSet;
use mocap_synth::{mot, Side, SynthConfig, Task, TaskWeight};

use super::CmdResult;
use crate::settings_args::SettingsArgs;

/// Generate synthetic labelled trials (C3D) with a ground-truth JSON sidecar.
///
/// Each trial is written as OUT.c3d (labelled: set markers, then GHOST_n / EXTRA_n points),
/// OUT.truth.json (the ground truth) and, with `--set layout=tracker` or `both`,
/// OUT.tracker.c3d (unlabelled tracks `*n`, truth in POINT:DESCRIPTIONS).
#[derive(clap::Args)]
#[command(
    after_help = "Every other setting (side, vertical, frames_max, rate_choices, layout, \
subject, noise, occlusion, ghosts, extraneous, fragmentation, ...) is a key of the \
configuration: `--print-config` shows them all, `--set KEY=VALUE` or `--settings FILE` change \
them.\n\nExamples:\n  \
    mocap-label synth --markerset plug-in-gait --task gait --frames 2000 --rate 100 --seed 1 -o walk.c3d\n  \
    mocap-label synth --markerset ior-full --tasks gait:3,squat,jump --count 100 --out-dir data/synth\n  \
    mocap-label synth --task gait --set layout=both --set side=left --set occlusion.enabled=false -o w.c3d\n  \
    mocap-label synth --markerset model.osim --task replay --mot normal.mot -o replay.c3d\n\
    Tasks: static, gait, hip-rotation, squat, drop, step, jump, axel, pirouette, run (the default mix); \
arms, stairs (down a flight, turn, back up), and the floor and transition tasks kneel, floor (down to lying prone, a roll to supine, sitting \
up, getting up), lunge, sit-stand, rom (every joint through its range, the body in any orientation), \
only when named; replay (needs --mot)."
)]
pub struct Args {
    /// Also print a JSON summary (trials, frames, files) on standard output.
    #[arg(long)]
    json: bool,
    /// Marker set: a built-in name (ior-full, ior-lower, plug-in-gait) or a file (.xml, .osim,
    /// .json) [default: the --config's, else plug-in-gait].
    #[arg(long)]
    markerset: Option<String>,
    /// One task.
    #[arg(long, conflicts_with = "tasks")]
    task: Option<String>,
    /// A task mix, comma-separated, each optionally weighted: `gait:3,squat,jump:0.5`.
    #[arg(long)]
    tasks: Option<String>,
    /// Frames per trial.
    #[arg(long)]
    frames: Option<usize>,
    /// Point rate in Hz.
    #[arg(long)]
    rate: Option<f64>,
    /// Seed (trial i of a data set uses SEED + i).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output file (one trial).
    #[arg(short = 'o', long, conflicts_with = "out_dir")]
    output: Option<PathBuf>,
    /// Number of trials (with --out-dir).
    #[arg(long, default_value_t = 1)]
    count: usize,
    /// Output folder for a data set: synth-00000.c3d, synth-00001.c3d, ...
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// Base configuration (SynthConfig JSON, whole or partial); --settings, --set and the
    /// other options override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// OpenSim .mot motion for the `replay` task (joint angles, gait2392 names).
    #[arg(long)]
    mot: Option<PathBuf>,
    /// Subjects in each capture: more than 1 merges that many subjects (seeds SEED + 1000 k),
    /// apart along the horizontal axis, labels prefixed `Subject1:`...; the truth JSON then
    /// holds each subject's truth (format `mocap-label-synth-crowd/1`).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=8))]
    subjects: u64,
    /// Least horizontal gap between two subjects' markers, metres (with --subjects).
    #[arg(long, default_value_t = 1.0)]
    subject_spacing: f64,
    /// Switch every corruption off (noise, occlusion, ghosts, extraneous, fragmentation).
    #[arg(long)]
    clean: bool,
    /// Print the effective configuration as JSON and exit.
    #[arg(long)]
    print_config: bool,
    #[command(flatten)]
    settings: SettingsArgs,
}

/// The marker set without `--markerset` and `--config`.
const DEFAULT_MARKERSET: &str = "plug-in-gait";

fn parse_tasks(s: &str) -> Result<Vec<TaskWeight>, String> {
    s.split(',')
        .filter(|x| !x.trim().is_empty())
        .map(|item| {
            let (name, w) = match item.split_once(':') {
                Some((n, w)) => (
                    n,
                    w.trim()
                        .parse::<f64>()
                        .map_err(|_| format!("bad weight in {item:?}"))?,
                ),
                None => (item, 1.0),
            };
            let task = Task::from_name(name).ok_or_else(|| format!("unknown task {name:?}"))?;
            Ok(TaskWeight { task, weight: w })
        })
        .collect()
}

/// The configuration of a run: `--config` (else the defaults), then `--settings` and
/// `--set`, then the options.
fn config(args: &Args) -> Result<SynthConfig, Box<dyn std::error::Error>> {
    let base = match &args.config {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            serde_json::from_str::<SynthConfig>(&text)
                .map_err(|e| format!("{}: {e}", p.display()))?
        }
        None => SynthConfig::default(),
    };
    let mut cfg = args.settings.apply(base)?;
    match (&args.markerset, &args.config) {
        (Some(m), _) => cfg.markerset = MarkerSet::load(m)?,
        (None, None) => cfg.markerset = MarkerSet::load(DEFAULT_MARKERSET)?,
        (None, Some(_)) => {}
    }
    if let Some(t) = &args.task {
        cfg.tasks = parse_tasks(t)?;
        if cfg.tasks.len() != 1 {
            return Err("--task takes one task (use --tasks for a mix)".into());
        }
    }
    if let Some(t) = &args.tasks {
        cfg.tasks = parse_tasks(t)?;
    }
    if let Some(f) = args.frames {
        cfg.frames = f;
    }
    if let Some(r) = args.rate {
        cfg.rate = r;
    }
    if args.clean {
        cfg = cfg.clean();
    }
    cfg.validate()?;
    Ok(cfg)
}

/// `walk.c3d` -> `walk.truth.json`, `walk.tracker.c3d`.
fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "synth".into());
    path.with_file_name(format!("{stem}{suffix}"))
}

/// Runs `synth`.
pub fn run(args: Args) -> CmdResult {
    let cfg = config(&args)?;
    if args.print_config {
        outln!("{}", serde_json::to_string_pretty(&cfg)?);
        return Ok(ExitCode::SUCCESS);
    }
    let motion = match &args.mot {
        Some(p) => Some(mot::read_mot(p)?),
        None => None,
    };
    let outputs: Vec<(PathBuf, u64)> = match (&args.output, &args.out_dir) {
        (Some(o), None) => {
            if args.count != 1 {
                return Err("--count needs --out-dir".into());
            }
            vec![(o.clone(), args.seed)]
        }
        (None, Some(d)) => {
            std::fs::create_dir_all(d)?;
            (0..args.count)
                .map(|i| {
                    (
                        d.join(format!("synth-{i:05}.c3d")),
                        args.seed.wrapping_add(i as u64),
                    )
                })
                .collect()
        }
        _ => return Err("give -o FILE or --out-dir DIR".into()),
    };
    let started = std::time::Instant::now();
    let mut total_frames = 0usize;
    for (path, seed) in &outputs {
        if args.subjects > 1 {
            let c = mocap_synth::generate_crowd(
                &cfg,
                *seed,
                motion.as_ref(),
                args.subjects as usize,
                args.subject_spacing,
            )?;
            mocap_io::write_trial(&c.trial, path)?;
            let truth = serde_json::json!({
                "format": "mocap-label-synth-crowd/1",
                "axis": c.axis,
                "offsets_mm": c.offsets_mm,
                "subjects": c.subjects.iter().map(|s| &s.truth).collect::<Vec<_>>(),
            });
            let text = serde_json::to_string_pretty(&truth)?;
            mocap_io::atomic_write(&with_suffix(path, ".truth.json"), text.as_bytes())?;
            total_frames += c.trial.frames();
            eprintln!(
                "wrote {} ({} subjects, {} frames at {} Hz, {} points, seed {})",
                path.display(),
                c.subjects.len(),
                c.trial.frames(),
                c.trial.rate,
                c.trial.n_points(),
                seed
            );
            continue;
        }
        let s = mocap_synth::generate_with_motion(&cfg, *seed, motion.as_ref())?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_else(|| "c3d".into());
        mocap_io::write_trial(&s.trial, path)?;
        if let Some(t) = &s.tracker {
            mocap_io::write_trial(t, with_suffix(path, &format!(".tracker.{ext}")))?;
        }
        let truth = serde_json::to_string_pretty(&s.truth)?;
        mocap_io::atomic_write(&with_suffix(path, ".truth.json"), truth.as_bytes())?;
        total_frames += s.trial.frames();
        let ghosts = s
            .trial
            .labels
            .iter()
            .filter(|l| l.starts_with("GHOST_"))
            .count();
        let extras = s
            .trial
            .labels
            .iter()
            .filter(|l| l.starts_with("EXTRA_") || l.starts_with("WORN_"))
            .count();
        eprintln!(
            "wrote {} ({} {}, {} frames at {} Hz, {} markers, {} ghost tracks, {} extraneous, {} tracker tracks, seed {})",
            path.display(),
            s.truth.task.name(),
            match s.truth.side {
                Side::Left => "left",
                Side::Right => "right",
                Side::Both => "both",
            },
            s.trial.frames(),
            s.trial.rate,
            cfg.markerset.len(),
            ghosts,
            extras,
            s.truth.tracks.len(),
            seed
        );
    }
    eprintln!(
        "{} trial(s), {} frames in {:.2} s",
        outputs.len(),
        total_frames,
        started.elapsed().as_secs_f64()
    );
    if args.json {
        let files: Vec<String> = outputs
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect();
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "trials": outputs.len(),
                "frames": total_frames,
                "files": files,
                "seconds": started.elapsed().as_secs_f64(),
            }))?
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_mix() {
        let t = parse_tasks("gait:3,squat, jump:0.5").unwrap();
        assert_eq!(t.len(), 3);
        assert_eq!(t[0].task, Task::Gait);
        assert_eq!(t[0].weight, 3.0);
        assert_eq!(t[2].weight, 0.5);
        assert!(parse_tasks("walk").is_err());
        assert!(parse_tasks("gait:x").is_err());
        assert_eq!(
            with_suffix(Path::new("a/b.c3d"), ".truth.json"),
            PathBuf::from("a/b.truth.json")
        );
    }
}
