//! `mocap-label train`: from a marker set to a usable model in one command.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

use mocap_io::markerset::MarkerSet;

use serde::{Deserialize, Serialize};

use super::windows::{OwnBlockArgs, VariantArg};
use super::CmdResult;
use crate::settings_args::SettingsArgs;

/// Epochs of the fast preset when `--epochs` is not given: with the other defaults (3,000
/// synthetic trials, step 150, local features; then without the own height) ior-full
/// reached 0.984 held-out window accuracy in 24 minutes on 2 cores (training/README.md).
const FAST_EPOCHS: usize = 8;

/// Training windows per epoch by default (`epoch_windows`): on 2 cores an epoch of them
/// takes about 100 s, so the default 8 epochs fit the 20-minute budget of a 62-marker set
/// (docs/HISTORY.md, "Training in a time budget").
const EPOCH_WINDOWS: usize = 200_000;

/// Epochs of a fine-tuning run (`--init`) unless `--epochs` says otherwise.
const FINE_TUNE_EPOCHS: usize = 3;

/// Learning rate of a fine-tuning run (`--init`): a third of the fast preset's.
const FINE_TUNE_LR: f64 = 1e-3;

/// The model a fine-tuning run starts from (`--init`), written out as a model folder.
struct InitModel {
    /// Its name.
    name: String,
    /// The folder holding its model.json and model.safetensors.
    dir: PathBuf,
    /// The marker set to train: its built-in name when the model's set is that built-in,
    /// else the set written as JSON beside the model.
    markerset: String,
    /// Its marker set.
    set: MarkerSet,
    /// Its feature configuration, written as JSON (the windows export's `--config`).
    features: PathBuf,
    /// Its network.
    architecture: mocap_model::Architecture,
    /// Its label settings, kept in the fine-tuned model.
    settings: Option<serde_json::Value>,
}

impl InitModel {
    /// Loads `model` (a built-in name or a model folder) and writes into `dir` what the
    /// run needs: the model folder (for a built-in), its marker set (when not a built-in
    /// one) and its features.
    fn prepare(model: &str, dir: &Path) -> Result<InitModel, Box<dyn std::error::Error>> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let path = Path::new(model);
        let (folder, json) = if path.exists() {
            let folder = if path.is_dir() {
                path.to_path_buf()
            } else {
                path.parent().map(Path::to_path_buf).unwrap_or_default()
            };
            let json = std::fs::read_to_string(folder.join("model.json"))
                .map_err(|e| format!("{}: {e}", folder.join("model.json").display()))?;
            (folder, json)
        } else {
            let (_, json, weights) = mocap_model::builtin::REGISTRY
                .iter()
                .find(|e| e.0 == model)
                .ok_or_else(|| {
                    format!(
                        "--init {model}: neither a model folder nor a built-in model ({})",
                        mocap_model::builtin::names().join(", ")
                    )
                })?;
            mocap_io::atomic_write(&dir.join("model.json"), json.as_bytes())?;
            mocap_io::atomic_write(&dir.join("model.safetensors"), weights)?;
            (dir.to_path_buf(), json.to_string())
        };
        let loaded = mocap_model::Model::load(&folder)?;
        let meta = loaded.meta();
        let set = meta.markerset.clone();
        let markerset = match MarkerSet::load(&set.name) {
            Ok(b) if b == set => set.name.clone(),
            _ => {
                let p = dir.join("markerset.json");
                mocap_io::atomic_write(&p, serde_json::to_string_pretty(&set)?.as_bytes())?;
                p.display().to_string()
            }
        };
        let features = dir.join("features.json");
        mocap_io::atomic_write(
            &features,
            serde_json::to_string_pretty(&meta.features)?.as_bytes(),
        )?;
        let value: serde_json::Value = serde_json::from_str(&json)?;
        Ok(InitModel {
            name: meta.name.clone(),
            dir: folder,
            markerset,
            set,
            features,
            architecture: meta.architecture,
            settings: value.get("settings").cloned(),
        })
    }

    /// Writes the initial model's label settings into the fine-tuned model's model.json
    /// when it has none of its own.
    fn keep_settings(&self, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
        let Some(settings) = &self.settings else {
            return Ok(());
        };
        let path = out.join("model.json");
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut v: serde_json::Value = serde_json::from_str(&text)?;
        if let Some(o) = v.as_object_mut() {
            o.entry("settings").or_insert_with(|| settings.clone());
        }
        mocap_io::atomic_write(&path, serde_json::to_string_pretty(&v)?.as_bytes())?;
        Ok(())
    }
}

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
mocap-label train --markerset ior-full --out models/ior --set step=80 --set preset=thesis\n  \
mocap-label train --markerset ior-full --out models/ior --resume\n  \
mocap-label train --init plug-in-gait --trials my-lab/ --synthetic 200 --out models/my-lab\n\n\
The own height and the direction of motion are in the features by default with the body, \
upright and local variants (--no-own-height, --no-facing leave them out); the relative and \
absolute variants never have them.\n\n\
Settings (--set KEY=VALUE, --settings FILE): tasks (the synthetic task mix), frames, rates, \
step (of the training windows), own_step (of your --trials when fine-tuning), preset (fast, thesis), hidden (LSTM units per layer, 0: the preset's), seed, threads (torch), epoch_windows (training windows per epoch, 0: all), calibration_trials.\n\nLast, the confidence calibration (OUT/data/calibration): calibration_trials held-out synthetic \
trials (seeds far from the training ones) are scored clean and with --occlude 5 --ghosts 3 \
(`eval --pieces`) and `calibrate --into OUT` fits it, so that the model's confidences are \
probabilities (README, \"Confidence\")."
)]
pub struct Args {
    /// Marker set: a built-in name, a file (.xml, .osim, .json), or a labelled static trial
    /// (.c3d, .tdf, .trc) to fit one to (`mocap-label markerset`) [default with --init: the
    /// initial model's].
    #[arg(long, required_unless_present = "init")]
    markerset: Option<String>,
    /// Fine-tune: start from this model (a built-in name or a model folder) instead of
    /// fresh weights. Its marker set, features and network are kept; the default epochs
    /// become 3 and the learning rate 1e-3. Give your lab's labelled trials with --trials
    /// and a few synthetic ones (--synthetic 200) so that it keeps what it knew.
    #[arg(long, value_name = "MODEL")]
    init: Option<String>,
    /// Model folder to write.
    #[arg(long)]
    out: PathBuf,
    /// A folder of your own labelled trials to add to the synthetic ones (they always
    /// train: the validation and test trials are drawn from the others).
    #[arg(long)]
    trials: Option<PathBuf>,
    /// Number of synthetic trials to generate.
    #[arg(long, default_value_t = 3000)]
    synthetic: usize,
    /// Training epochs (default: 8 with the fast preset, as measured in
    /// training/README.md; the preset's own otherwise).
    #[arg(long)]
    epochs: Option<usize>,
    /// Feature variant of the training windows (see `mocap-label windows --help`). The
    /// default, local, gives the highest accuracy on held-out synthetic trials and, with
    /// the own height, on the real Plug-in Gait trials (README, "Built-in models").
    #[arg(long, value_enum, default_value = "local")]
    variant: VariantArg,
    #[command(flatten)]
    own_block: OwnBlockArgs,
    /// Continue: keep generated data and resume training from the last checkpoint.
    #[arg(long)]
    resume: bool,
    /// Where the network trains: cpu (the tested default), cuda, or auto (CUDA when
    /// torch finds a device, else the CPU).
    #[arg(long, value_enum, default_value = "cpu")]
    device: Device,
    /// Print a JSON summary at the end.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    settings: SettingsArgs,
}

/// Where the trainer runs (`python -m mocap_train train --device`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Device {
    /// CUDA when torch finds a device, else the CPU.
    Auto,
    /// The CPU.
    Cpu,
    /// A CUDA device (an error when there is none).
    Cuda,
}

impl Device {
    /// The name the trainer takes.
    fn name(self) -> &'static str {
        match self {
            Device::Auto => "auto",
            Device::Cpu => "cpu",
            Device::Cuda => "cuda",
        }
    }
}

/// The trainer's presets (`python -m mocap_train presets`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Preset {
    /// Few epochs, as measured in training/README.md.
    Fast,
    /// The thesis's settings.
    Thesis,
}

impl Preset {
    /// The name the trainer takes.
    fn name(self) -> &'static str {
        match self {
            Preset::Fast => "fast",
            Preset::Thesis => "thesis",
        }
    }
}

/// The tuning settings of `train` (`--settings FILE`, `--set KEY=VALUE`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct TrainSettings {
    /// Task mix of the synthetic trials (as `mocap-label synth --tasks`).
    tasks: String,
    /// Frames per synthetic trial (drawn up to twice this).
    frames: usize,
    /// Point rates (Hz) the synthetic trials draw from.
    rates: Vec<f64>,
    /// Step between window starts of the training set (the default trades windows of one
    /// trial for more trials; labelling always covers every frame).
    step: usize,
    /// Step between window starts in your own trials (`--trials`) when fine-tuning
    /// (`--init`): they are few, so they are cut densely.
    own_step: usize,
    /// Trainer preset.
    preset: Preset,
    /// LSTM units per layer (0: the preset's, 128 for `fast`). Fewer label faster: the
    /// network's cost grows with its square.
    hidden: usize,
    /// Seed of the synthetic data and of training.
    seed: u64,
    /// Torch threads (0 = all cores).
    threads: usize,
    /// Training windows one epoch visits (0: all). A larger marker set cuts more windows
    /// from the same trials; with this bound the epochs walk on through the shuffled set
    /// instead, so the training time stays the same whatever the set's size.
    epoch_windows: usize,
    /// Held-out synthetic trials the confidence calibration is fitted on (0: none, the
    /// model reports vote shares).
    calibration_trials: usize,
}

impl Default for TrainSettings {
    fn default() -> Self {
        TrainSettings {
            tasks: "gait:3,static,hip-rotation,squat,drop,step,jump,axel,pirouette,run".into(),
            frames: 250,
            rates: vec![50.0, 60.0, 100.0, 120.0, 150.0, 200.0, 250.0],
            step: 150,
            own_step: 4,
            preset: Preset::Fast,
            hidden: 0,
            seed: 1,
            threads: 0,
            epoch_windows: EPOCH_WINDOWS,
            calibration_trials: 16,
        }
    }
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

/// The calibration step: held-out synthetic trials of the set, scored by the new model
/// (vote shares) clean and occluded, and the calibration fitted into its model.json. A
/// fit that cannot be made (every piece right) leaves the model as it is, with a warning.
fn calibrate(
    exe: &Path,
    markerset: &str,
    args: &Args,
    settings: &TrainSettings,
    dir: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let trials = dir.join("trials");
    // Seeds of the training trials are seed .. seed + synthetic; these are far from them.
    let seed = settings.seed.wrapping_add(1 << 40).to_string();
    run_step(
        &format!("calibration trials ({})", settings.calibration_trials),
        Command::new(exe)
            .args(["synth", "--markerset", markerset])
            .args(["--tasks", &settings.tasks])
            .args(["--frames", &(2 * settings.frames).to_string()])
            .args(["--count", &settings.calibration_trials.to_string()])
            .args(["--seed", &seed])
            .arg("--out-dir")
            .arg(&trials),
    )?;
    let mut pieces = Vec::new();
    for (name, corrupt) in [
        ("clean", &[][..]),
        ("occluded", &["--occlude", "5", "--ghosts", "3"][..]),
    ] {
        let out = dir.join(format!("{name}.jsonl"));
        run_step(
            &format!("calibration scoring ({name})"),
            Command::new(exe)
                .arg("eval")
                .arg("--truth")
                .arg(&trials)
                .arg("--model")
                .arg(&args.out)
                .args(["--seed", "1", "--set", "calibrated=false"])
                .args(corrupt)
                .arg("--pieces")
                .arg(&out),
        )?;
        pieces.push(out);
    }
    let mut cmd = Command::new(exe);
    cmd.arg("calibrate")
        .args(&pieces)
        .arg("--into")
        .arg(&args.out);
    if let Err(e) = run_step("calibration", &mut cmd) {
        eprintln!("warning: {e}: the model reports vote shares, not calibrated confidences");
    }
    Ok(())
}

/// Runs `train`.
pub fn run(args: Args) -> CmdResult {
    let t0 = Instant::now();
    let settings = args.settings.apply(TrainSettings::default())?;
    let init = match &args.init {
        Some(m) => Some(InitModel::prepare(m, &args.out.join("data").join("init"))?),
        None => None,
    };
    let markerset = match (&args.markerset, &init) {
        (Some(m), _) => m.clone(),
        (None, Some(i)) => i.markerset.clone(),
        (None, None) => return Err("give --markerset (or --init MODEL)".into()),
    };
    // A labelled static trial gives the set: fitted to the body model (`markerset`).
    let markerset = if mocap_io::Format::from_path(Path::new(&markerset)).is_ok() {
        // The markers your trials wear, when you give some (a dynamic protocol often
        // takes the static's anatomical markers off).
        let keep = match &args.trials {
            Some(t) => super::markerset::labels_worn(&mocap_io::collect_trial_files(
                std::slice::from_ref(t),
            ))?,
            None => Vec::new(),
        };
        let fitted = super::markerset::fit(Path::new(&markerset), None, &keep)?;
        let path = args.out.join("data").join("markerset.xml");
        std::fs::create_dir_all(args.out.join("data"))?;
        super::markerset::write(&fitted.set, &path)?;
        eprintln!(
            "marker set fitted to {}: {} markers, {:.1} mm from the body surface (rms), written to {}",
            markerset,
            fitted.set.len(),
            fitted.rms_m * 1e3,
            path.display()
        );
        path.display().to_string()
    } else {
        markerset
    };
    let set = MarkerSet::load(&markerset)?;
    if let Some(i) = &init {
        if set.labels() != i.set.labels() {
            return Err(format!(
                "--markerset {markerset} is not the marker set of --init {} ({}): fine-tuning keeps the model's classes",
                i.name, i.set.name
            )
            .into());
        }
        if settings.hidden > 0 && settings.hidden != i.architecture.hidden {
            return Err(format!(
                "hidden = {} is not the {} units of --init {}: fine-tuning keeps the model's network",
                settings.hidden, i.architecture.hidden, i.name
            )
            .into());
        }
    }
    let training = training_dir().ok_or(
        "the training package (training/mocap_train) was not found; run from the repository or set MOCAP_TRAINING_DIR",
    )?;
    let exe = std::env::current_exe()?;
    let work = args.out.join("data");
    let synth = work.join("synth");
    let windows = work.join("windows");
    std::fs::create_dir_all(&work).map_err(|e| format!("{}: {e}", work.display()))?;
    let have_synth = synth.is_dir() && std::fs::read_dir(&synth)?.next().is_some();
    let seed = settings.seed.to_string();
    if args.synthetic > 0 && !(args.resume && have_synth) {
        let rates = serde_json::to_string(&settings.rates)?;
        run_step(
            &format!("synthetic trials ({} for {})", args.synthetic, set.name),
            Command::new(&exe)
                .args([
                    "synth",
                    "--markerset",
                    &markerset,
                    "--tasks",
                    &settings.tasks,
                ])
                .args([
                    "--frames",
                    &settings.frames.to_string(),
                    "--set",
                    &format!("frames_max={}", 2 * settings.frames),
                ])
                .args(["--set", &format!("rate_choices={rates}")])
                .args(["--count", &args.synthetic.to_string(), "--seed", &seed])
                .arg("--out-dir")
                .arg(&synth),
        )?;
    }
    // A fine-tuning run cuts the lab's own trials apart, at the denser `own_step`: they
    // are few, and the initial model's fixed features let the two exports be merged.
    let own_windows = work.join("windows-own");
    let separate_own = init.is_some() && args.trials.is_some();
    let windows_cmd = |step: usize, out: &Path| {
        let variant = mocap_features::Variant::from(args.variant);
        let mut cmd = Command::new(&exe);
        cmd.args([
            "windows",
            "--markerset",
            &markerset,
            "--set",
            "unlabelled_class=true",
            "--skip-unreadable",
        ])
        .args(["--set", &format!("step={step}")])
        .arg("--out")
        .arg(out);
        match &init {
            // The initial model's features, scales included.
            Some(i) => {
                cmd.arg("--config").arg(&i.features);
            }
            None => {
                cmd.args(["--variant", variant.name()]);
                if variant.uses_body_frame() && args.own_block.own_height() != Some(false) {
                    cmd.arg("--own-height");
                }
                if variant.uses_body_frame() && args.own_block.facing() != Some(false) {
                    cmd.arg("--facing");
                }
            }
        }
        cmd
    };
    let synthetic_windows = args.synthetic > 0 || !separate_own;
    if synthetic_windows && !(args.resume && windows.join("manifest.json").exists()) {
        let mut cmd = windows_cmd(settings.step, &windows);
        if args.synthetic > 0 {
            cmd.arg(&synth);
        }
        if let (Some(t), false) = (&args.trials, separate_own) {
            cmd.arg(t);
        }
        run_step("training windows", &mut cmd)?;
    }
    if let (Some(t), true) = (&args.trials, separate_own) {
        if !(args.resume && own_windows.join("manifest.json").exists()) {
            let mut cmd = windows_cmd(settings.own_step, &own_windows);
            cmd.arg(t);
            run_step("training windows of your trials", &mut cmd)?;
        }
    }
    let py = python_for(&training)?;
    let mut cmd = Command::new(&py);
    cmd.current_dir(&training)
        .args(["-m", "mocap_train", "train", "--windows"])
        .arg(std::path::absolute(if synthetic_windows {
            &windows
        } else {
            &own_windows
        })?)
        .arg("--out")
        .arg(std::path::absolute(&args.out)?)
        .args([
            "--preset",
            settings.preset.name(),
            "--seed",
            &seed,
            "--threads",
            &settings.threads.to_string(),
            "--epoch-windows",
            &settings.epoch_windows.to_string(),
            "--device",
            args.device.name(),
        ]);
    if separate_own && synthetic_windows {
        cmd.arg("--more-windows")
            .arg(std::path::absolute(&own_windows)?);
    }
    // Your own trials are few: they always train (never only validate).
    if let Some(t) = &args.trials {
        cmd.arg("--keep-in-train").arg(t);
    }
    if settings.hidden > 0 && init.is_none() {
        cmd.args(["--hidden", &settings.hidden.to_string()]);
    }
    if let Some(i) = &init {
        let a = &i.architecture;
        cmd.arg("--init")
            .arg(std::path::absolute(&i.dir)?)
            .args(["--hidden", &a.hidden.to_string()])
            .args(["--layers", &a.layers.to_string()])
            .args(["--fc", &a.fc.to_string()])
            .args(["--dropout", &a.dropout.to_string()])
            .args(["--lr", &FINE_TUNE_LR.to_string()]);
    }
    let epochs = match (args.epochs, settings.preset, &init) {
        (Some(e), _, _) => Some(e),
        (None, _, Some(_)) => Some(FINE_TUNE_EPOCHS),
        (None, Preset::Fast, None) => Some(FAST_EPOCHS),
        (None, Preset::Thesis, None) => None,
    };
    if let Some(e) = epochs {
        cmd.args(["--epochs", &e.to_string()]);
    }
    if args.resume {
        cmd.arg("--resume");
    }
    run_step("training (PyTorch)", &mut cmd)?;
    if let Some(i) = &init {
        i.keep_settings(&args.out)?;
    }
    mocap_model::Model::load(&args.out)?;
    if settings.calibration_trials > 0 {
        calibrate(
            &exe,
            &markerset,
            &args,
            &settings,
            &work.join("calibration"),
        )?;
    }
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
