//! `mocap-label windows --markerset SET --out DIR [options] TRIALS...`

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mocap_features::{
    export, ExportOptions, FeatureConfig, FileSource, Variant, UPRIGHT_HEADING_SPEED,
};
use mocap_io::markerset::MarkerSet;

use super::CmdResult;

/// Export a training set: feature windows of labelled trials as safetensors shards
/// plus manifest.json (see the mocap-features crate docs for the feature layout).
#[derive(clap::Args)]
#[command(
    after_help = "Examples:\n  mocap-label windows --markerset ior-full --out train/ data/*.c3d\n  mocap-label windows --markerset set.json --out val/ --config train/manifest.json val/*.c3d\n  mocap-label windows --markerset plug-in-gait --out w/ --variant body --neighbours 12 --unlabelled-class t.c3d"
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
    /// config, scales included, is reused). Options below override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Window length T in frames.
    #[arg(long)]
    window: Option<usize>,
    /// Step between window starts in frames.
    #[arg(long)]
    step: Option<usize>,
    /// Number of neighbours K.
    #[arg(long)]
    neighbours: Option<usize>,
    /// Feature variant. `upright` is `body` without the heading: the detected vertical
    /// becomes the third coordinate, the horizontal axes stay the lab's (stored as
    /// `body` with a heading speed threshold of 1e9 m/s). `local` is `upright` with each
    /// window turned about the vertical so that its neighbours' centroid lies ahead
    /// (`local_heading`): the features no longer depend on where the subject faces.
    #[arg(long, value_parser = VARIANT_NAMES)]
    variant: Option<String>,
    /// Add the marker's height above the trial's floor level to its own block
    /// (`own_height`; body, upright and local variants only): it tells a leg from an arm.
    #[arg(long)]
    own_height: bool,
    /// Add where the marker cloud moves, along the window's forward and left axes, to
    /// its own block (`facing`; body, upright and local variants only; zero while the
    /// subject stands still): it tells the front of the trunk from the back.
    #[arg(long)]
    facing: bool,
    /// Give extraneous trajectories (labels not in the set) the class "unlabelled".
    #[arg(long)]
    unlabelled_class: bool,
    /// Longest interior gap (frames) filled by linear interpolation.
    #[arg(long)]
    max_gap: Option<usize>,
    /// Low-pass cut-off in Hz.
    #[arg(long)]
    cutoff: Option<f64>,
    /// Butterworth order.
    #[arg(long)]
    order: Option<usize>,
    /// Do not low-pass filter.
    #[arg(long)]
    no_filter: bool,
    /// Recompute the scales even when the configuration has some.
    #[arg(long)]
    rescale: bool,
    /// Windows per shard.
    #[arg(long, default_value_t = 20_000)]
    shard_size: usize,
    /// Skip unreadable trials (listed in the manifest) instead of failing.
    #[arg(long)]
    skip_unreadable: bool,
    /// Labelled trials (.c3d, .tdf, .trc) or folders (searched recursively).
    #[arg(required = true)]
    trials: Vec<PathBuf>,
}

/// The `--variant` names (`FeatureConfig::variant_name`'s).
pub(super) const VARIANT_NAMES: [&str; 5] = ["relative", "absolute", "body", "upright", "local"];

/// Whether the `--variant` name is one of [`Variant::Body`]'s (the only ones that take
/// `--own-height` and `--facing`).
pub(super) fn is_body_variant(name: &str) -> bool {
    matches!(name, "body" | "upright" | "local")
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
    let mut cfg = match &args.config {
        Some(p) => load_config(p)?,
        None => FeatureConfig::default(),
    };
    if let Some(v) = args.window {
        cfg.window = v;
    }
    if let Some(v) = args.step {
        cfg.step = v;
    }
    if let Some(v) = args.neighbours {
        cfg.neighbours = v;
    }
    if let Some(v) = &args.variant {
        cfg.variant = if is_body_variant(v) {
            Variant::Body
        } else if v == "absolute" {
            Variant::Absolute
        } else {
            Variant::Relative
        };
        if v == "upright" || v == "local" {
            cfg.heading_min_speed = UPRIGHT_HEADING_SPEED;
        }
        cfg.local_heading = v == "local";
    }
    if args.own_height {
        cfg.own_height = true;
    }
    if args.facing {
        cfg.facing = true;
    }
    if args.unlabelled_class {
        cfg.unlabelled_class = true;
    }
    if let Some(v) = args.max_gap {
        cfg.max_gap = v;
    }
    if let Some(v) = args.cutoff {
        cfg.filter.cutoff_hz = v;
    }
    if let Some(v) = args.order {
        cfg.filter.order = v;
    }
    if args.no_filter {
        cfg.filter.enabled = false;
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
