//! `mocap-label windows --markerset SET --out DIR [options] TRIALS...`

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mocap_features::{export, ExportOptions, FeatureConfig, FileSource, Variant};
use mocap_io::markerset::MarkerSet;

use super::CmdResult;
use crate::settings_args::SettingsArgs;

/// Export a training set: feature windows of labelled trials as safetensors shards
/// plus manifest.json (see the mocap-features crate docs for the feature layout).
#[derive(clap::Args)]
#[command(
    after_help = "Every other feature setting (window, step, neighbours, max_gap, filter.cutoff_hz, \
filter.order, filter.enabled, unlabelled_class, ...) is a key of the FeatureConfig that the \
manifest's `config` shows: `--set KEY=VALUE` or `--settings FILE` change it.\n\nExamples:\n  \
mocap-label windows --markerset ior-full --out train/ data/*.c3d\n  \
mocap-label windows --markerset set.json --out val/ --config train/manifest.json val/*.c3d\n  \
mocap-label windows --markerset plug-in-gait --out w/ --variant body --set neighbours=12 --set unlabelled_class=true t.c3d"
)]
pub struct Args {
    /// Print a JSON summary instead of the text one.
    #[arg(long)]
    json: bool,
    /// Marker set: a built-in name (ior-full, ior-lower, plug-in-gait) or a file
    /// (project XML, OpenSim MarkerSet XML, .osim, JSON).
    #[arg(long)]
    markerset: String,
    /// Output folder (created when missing).
    #[arg(long)]
    out: PathBuf,
    /// Feature configuration JSON (a FeatureConfig, or an export's manifest.json whose
    /// config, scales included, is reused). --settings, --set and the options below
    /// override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Feature variant. `body` expresses neighbours in a frame of the detected vertical
    /// and the heading of the marker cloud's motion; `upright` is `body` without the
    /// heading: the detected vertical becomes the third coordinate, the horizontal axes
    /// stay the lab's. `local` is `upright` with each window turned about the vertical so
    /// that its neighbours' centroid lies ahead: the features no longer depend on where
    /// the subject faces.
    #[arg(long, value_enum)]
    variant: Option<VariantArg>,
    #[command(flatten)]
    own_block: OwnBlockArgs,
    /// Recompute the scales even when the configuration has some.
    #[arg(long)]
    rescale: bool,
    /// Windows per shard.
    #[arg(long, default_value_t = 20_000)]
    shard_size: usize,
    /// Skip unreadable trials (listed in the manifest) instead of failing.
    #[arg(long)]
    skip_unreadable: bool,
    #[command(flatten)]
    settings: SettingsArgs,
    /// Labelled trials (.c3d, .tdf, .trc) or folders (searched recursively).
    #[arg(required = true)]
    trials: Vec<PathBuf>,
}

/// `--own-height`/`--no-own-height` and `--facing`/`--no-facing`, the same in `windows`
/// and `train`: the last one given wins, neither keeps the command's default.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub(super) struct OwnBlockArgs {
    /// Add the marker's height above the trial's floor level to its own block
    /// (`own_height`; body, upright and local variants only): it tells a leg from an arm.
    #[arg(long, overrides_with = "no_own_height")]
    own_height: bool,
    /// Leave the marker's height out of its own block.
    #[arg(long, overrides_with = "own_height")]
    no_own_height: bool,
    /// Add where the marker cloud moves, along the window's forward and left axes, to
    /// its own block (`facing`; body, upright and local variants only; zero while the
    /// subject stands still): it tells the front of the trunk from the back.
    #[arg(long, overrides_with = "no_facing")]
    facing: bool,
    /// Leave the direction of motion out of the own block.
    #[arg(long, overrides_with = "facing")]
    no_facing: bool,
}

impl OwnBlockArgs {
    /// `Some(true)` for `--own-height`, `Some(false)` for `--no-own-height`, else `None`.
    pub(super) fn own_height(&self) -> Option<bool> {
        toggle(self.own_height, self.no_own_height)
    }

    /// `Some(true)` for `--facing`, `Some(false)` for `--no-facing`, else `None`.
    pub(super) fn facing(&self) -> Option<bool> {
        toggle(self.facing, self.no_facing)
    }
}

/// The value a `--X`/`--no-X` pair gives (clap keeps only the last of the two).
fn toggle(on: bool, off: bool) -> Option<bool> {
    match (on, off) {
        (true, _) => Some(true),
        (_, true) => Some(false),
        _ => None,
    }
}

/// The feature variants as `--variant` takes them (one per [`Variant`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum VariantArg {
    /// Neighbours relative to the marker, in lab axes.
    Relative,
    /// Neighbours and the marker in lab axes.
    Absolute,
    /// Relative, in the body frame (detected vertical, heading of the motion).
    Body,
    /// Relative, in the detected vertical and the lab's horizontal axes.
    Upright,
    /// Upright, turned so that the neighbours' centroid lies ahead.
    Local,
}

impl From<VariantArg> for Variant {
    fn from(v: VariantArg) -> Variant {
        match v {
            VariantArg::Relative => Variant::Relative,
            VariantArg::Absolute => Variant::Absolute,
            VariantArg::Body => Variant::Body,
            VariantArg::Upright => Variant::Upright,
            VariantArg::Local => Variant::Local,
        }
    }
}

fn load_config(path: &Path) -> Result<FeatureConfig, Box<dyn std::error::Error>> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_slice(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let cfg = match v.get("config") {
        Some(c) if v.get("format").is_some() => c.clone(),
        _ => v,
    };
    Ok(serde_json::from_value(cfg).map_err(|e| format!("{}: {e}", path.display()))?)
}

/// Runs `windows`.
pub fn run(args: Args) -> CmdResult {
    let set = MarkerSet::load(&args.markerset)?;
    let base = match &args.config {
        Some(p) => load_config(p)?,
        None => FeatureConfig::default(),
    };
    let mut cfg = args.settings.apply(base)?;
    if let Some(v) = args.variant {
        cfg.variant = v.into();
    }
    if let Some(on) = args.own_block.own_height() {
        cfg.own_height = on;
    }
    if let Some(on) = args.own_block.facing() {
        cfg.facing = on;
    }
    if args.rescale {
        cfg.scales = None;
    }
    cfg.markerset = set.name.clone();
    let opts = ExportOptions {
        shard_size: args.shard_size,
        skip_unreadable: args.skip_unreadable,
        ..ExportOptions::default()
    };
    let mut src = FileSource {
        paths: mocap_io::collect_trial_files(&args.trials),
    };
    let s = export::export(&mut src, &set, &cfg, &args.out, &opts)?;
    for (p, e) in &s.skipped {
        eprintln!("skipped {p}: {e}");
    }
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "out": args.out.display().to_string(),
                "windows": s.windows,
                "window": s.config.window,
                "features": s.features,
                "shards": s.shards,
                "classes": s.classes,
                "class_counts": s.class_counts,
                "skipped": s.skipped,
                "config": s.config,
            }))?
        );
        return Ok(ExitCode::SUCCESS);
    }
    outln!(
        "wrote {} windows ({} x {} features) in {} shard(s) to {}",
        s.windows,
        s.config.window,
        s.features,
        s.shards.len(),
        args.out.display()
    );
    for (c, n) in s.classes.iter().zip(&s.class_counts) {
        outln!("  {c:<12} {n}");
    }
    if let Some(sc) = &s.config.scales {
        outln!(
            "  scales: position {:.4} m, velocity {:.4}, acceleration {:.4}, own velocity {:.4}, own acceleration {:.4}",
            sc.position, sc.velocity, sc.acceleration, sc.own_velocity, sc.own_acceleration
        );
    }
    Ok(ExitCode::SUCCESS)
}
