//! `mocap-label train`: from a marker set to a usable model in one command.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

use mocap_io::markerset::MarkerSet;

use super::CmdResult;

/// Epochs of the fast preset when `--epochs` is not given: with the other defaults (3,000
/// synthetic trials, step 150, local features; then without the own height) ior-full
/// reached 0.984 held-out window accuracy in 24 minutes on 2 cores (training/README.md).
const FAST_EPOCHS: usize = 8;

/// Train a model for a marker set: generate synthetic trials, add your own labelled trials,
/// export feature windows, run the PyTorch trainer, and check the model loads.
#[derive(clap::Args)]
#[command(
    after_help = "Steps (each can be resumed): OUT/data/synth (synthetic trials), \
OUT/data/windows (training set), then `python -m mocap_train train` writes OUT/model.json and \
OUT/model.safetensors, with checkpoints and logs in OUT.\n\n\
The trainer is the Python package in the repository's training/ folder (or $MOCAP_TRAINING_DIR). \
Python is $MOCAP_PYTHON, else training/.venv, else .venv at the repository root; when none \
exists, training/.venv is created and training/requirements.txt installed into it (torch, \
about 3 GB).\n\nExamples:\n  mocap-label train --markerset plug-in-gait --out models/pig --synthetic 200\n  \
mocap-label train --markerset my-set.xml --out models/mine --trials labelled/ --synthetic 100 --epochs 6\n  \
mocap-label train --markerset ior-full --out models/ior --resume"
)]
pub struct Args {
    /// Marker set: a built-in name or a file (.xml, .osim, .json).
    #[arg(long)]
    markerset: String,
    /// Model folder to write.
    #[arg(long)]
    out: PathBuf,
    /// A folder of your own labelled trials to add to the synthetic ones.
    #[arg(long)]
    trials: Option<PathBuf>,
    /// Number of synthetic trials to generate.
    #[arg(long, default_value_t = 3000)]
    synthetic: usize,
    /// Task mix for the synthetic trials (see `mocap-label synth --help`).
    #[arg(
        long,
        default_value = "gait:3,static,hip-rotation,squat,drop,step,jump,axel,pirouette,run"
    )]
    tasks: String,
    /// Frames per synthetic trial (drawn up to twice this).
    #[arg(long, default_value_t = 250)]
    frames: usize,
    /// Training epochs (default: 8 with the fast preset, as measured in
    /// training/README.md; the preset's own otherwise).
    #[arg(long)]
    epochs: Option<usize>,
    /// Trainer preset: fast (default) or thesis.
    #[arg(long, default_value = "fast")]
    preset: String,
    /// Step between window starts for the training set (the default trades windows of one
    /// trial for more trials; labelling always covers every frame).
    #[arg(long, default_value_t = 150)]
    step: usize,
    /// Feature variant of the training windows (see `mocap-label windows --help`). The
    /// default, local, gives the highest accuracy on held-out synthetic trials and, with
    /// the own height, on the real Plug-in Gait trials (README, "Built-in models").
    #[arg(long, default_value = "local", value_parser = super::windows::VARIANT_NAMES)]
    variant: String,
    /// Leave the marker's height above the floor level out of the features (it is in by
    /// default with the body, upright and local variants: `mocap-label windows
    /// --own-height`; the relative and absolute variants never have it).
    #[arg(long)]
    no_own_height: bool,
    /// Leave the direction of the marker cloud's motion out of the features (it is in by
    /// default with the body, upright and local variants: `mocap-label windows
    /// --facing`).
    #[arg(long)]
    no_facing: bool,
    /// Seed of the synthetic data and of training.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Torch threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Continue: keep generated data and resume training from the last checkpoint.
    #[arg(long)]
    resume: bool,
    /// Print a JSON summary at the end.
    #[arg(long)]
    json: bool,
}

/// Finds the training package folder (holding `mocap_train/`).
fn training_dir() -> Option<PathBuf> {
    if let Ok(d) = std::env::var("MOCAP_TRAINING_DIR") {
        return Some(PathBuf::from(d));
    }
    let mut starts = Vec::new();
    if let Ok(cwd) = std::env::current_dir() {
        starts.push(cwd);
    }
    if let Ok(exe) = std::env::current_exe() {
        starts.push(exe);
    }
    for s in starts {
        for dir in s.ancestors() {
            let t = dir.join("training");
            if t.join("mocap_train").is_dir() {
                return Some(t);
            }
        }
    }
    None
}

fn python_for(training: &Path) -> Result<PathBuf, Box<dyn std::error::Error>> {
    if let Ok(p) = std::env::var("MOCAP_PYTHON") {
        return Ok(PathBuf::from(p));
    }
    let candidates = [
        training.join(".venv/bin/python"),
        training.join("../.venv/bin/python"),
    ];
    for c in &candidates {
        if c.exists() {
            return Ok(c.clone());
        }
    }
    let venv = training.join(".venv");
    eprintln!(
        "creating {} and installing training/requirements.txt (torch is large: a few minutes)",
        venv.display()
    );
    let ok = Command::new("python3")
        .arg("-m")
        .arg("venv")
        .arg(&venv)
        .status()?
        .success();
    if !ok {
        return Err("could not create a Python venv: is python3 (with venv) installed?".into());
    }
    let py = venv.join("bin/python");
    let ok = Command::new(&py)
        .args(["-m", "pip", "install", "-q", "-r"])
        .arg(training.join("requirements.txt"))
        .status()?
        .success();
    if !ok {
        return Err(format!(
            "pip could not install {}; install it by hand or set MOCAP_PYTHON to a Python with torch",
            training.join("requirements.txt").display()
        )
        .into());
    }
    Ok(py)
}

fn run_step(what: &str, cmd: &mut Command) -> Result<(), Box<dyn std::error::Error>> {
    let t = Instant::now();
    eprintln!("==> {what}");
    // Children talk on our standard error, so that our standard output stays ours (--json).
    cmd.stdout(std::process::Stdio::from(std::io::stderr()));
    let status = cmd.status().map_err(|e| format!("{what}: {e}"))?;
    if !status.success() {
        return Err(format!("{what} failed ({status})").into());
    }
    eprintln!("    {what}: {:.1} s", t.elapsed().as_secs_f64());
    Ok(())
}

/// Runs `train`.
pub fn run(args: Args) -> CmdResult {
    let t0 = Instant::now();
    let set = MarkerSet::load(&args.markerset)?;
    let training = training_dir().ok_or(
        "the training package (training/mocap_train) was not found; run from the repository or set MOCAP_TRAINING_DIR",
    )?;
    let exe = std::env::current_exe()?;
    let work = args.out.join("data");
    let synth = work.join("synth");
    let windows = work.join("windows");
    std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let have_synth = synth.is_dir() && std::fs::read_dir(&synth)?.next().is_some();
    if args.synthetic > 0 && !(args.resume && have_synth) {
        run_step(
            &format!("synthetic trials ({} for {})", args.synthetic, set.name),
            Command::new(&exe)
                .args([
                    "synth",
                    "--markerset",
                    &args.markerset,
                    "--tasks",
                    &args.tasks,
                ])
                .args([
                    "--frames",
                    &args.frames.to_string(),
                    "--frames-max",
                    &(2 * args.frames).to_string(),
                ])
                .args(["--rates", "50,60,100,120,150,200,250"])
                .args([
                    "--count",
                    &args.synthetic.to_string(),
                    "--seed",
                    &args.seed.to_string(),
                ])
                .arg("--out-dir")
                .arg(&synth),
        )?;
    }
    if !(args.resume && windows.join("manifest.json").exists()) {
        let mut cmd = Command::new(&exe);
        cmd.args([
            "windows",
            "--markerset",
            &args.markerset,
            "--unlabelled-class",
            "--skip-unreadable",
        ])
        .args(["--step", &args.step.to_string()])
        .args(["--variant", &args.variant])
        .arg("--out")
        .arg(&windows);
        if !args.no_own_height && super::windows::is_body_variant(&args.variant) {
            cmd.arg("--own-height");
        }
        if !args.no_facing && super::windows::is_body_variant(&args.variant) {
            cmd.arg("--facing");
        }
        if args.synthetic > 0 {
            cmd.arg(&synth);
        }
        if let Some(t) = &args.trials {
            cmd.arg(t);
        }
        run_step("training windows", &mut cmd)?;
    }
    let py = python_for(&training)?;
    let mut cmd = Command::new(&py);
    cmd.current_dir(&training)
        .args(["-m", "mocap_train", "train", "--windows"])
        .arg(std::path::absolute(&windows)?)
        .arg("--out")
        .arg(std::path::absolute(&args.out)?)
        .args([
            "--preset",
            &args.preset,
            "--seed",
            &args.seed.to_string(),
            "--threads",
            &args.threads.to_string(),
        ]);
    let epochs = match (args.epochs, args.preset.as_str()) {
        (Some(e), _) => Some(e),
        (None, "fast") => Some(FAST_EPOCHS),
        (None, _) => None,
    };
    if let Some(e) = epochs {
        cmd.args(["--epochs", &e.to_string()]);
    }
    if args.resume {
        cmd.arg("--resume");
    }
    run_step("training (PyTorch)", &mut cmd)?;
    let model = mocap_model::Model::load(&args.out)?;
    eprintln!(
        "model {} for {} ({} markers) written to {} in {:.1} min",
        model.meta().name,
        model.meta().markerset.name,
        model.meta().markerset.len(),
        args.out.display(),
        t0.elapsed().as_secs_f64() / 60.0
    );
    if args.json {
        outln!(
            "{}",
            serde_json::json!({
                "model": model.meta().name,
                "out": args.out.display().to_string(),
                "markerset": model.meta().markerset.name,
                "markers": model.meta().markerset.len(),
                "epochs": model.meta().training.get("epochs").cloned().unwrap_or_default(),
                "test_accuracy": model.meta().training.pointer("/metrics/test/acc").cloned().unwrap_or_default(),
                "val_accuracy": model.meta().training.pointer("/metrics/final/val_acc").cloned().unwrap_or_default(),
                "minutes": t0.elapsed().as_secs_f64() / 60.0,
            })
        );
    }
    Ok(ExitCode::SUCCESS)
}
