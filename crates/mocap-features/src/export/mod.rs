//! Training-set export (docs/FORMATS.md): windows of labelled trials as safetensors
//! shards plus `manifest.json`.
//!
//! Two passes over the trials (`source`), each trial read, reordered and prepared one
//! at a time (`load`):
//! 1. Scales (only when `cfg.scales` is `None`, `scales`): features without scaling
//!    for at most `ExportOptions::scale_sample` windows per trial (evenly spread over its
//!    windows), accumulated by [`ScaleAccumulator`](crate::ScaleAccumulator) (thesis
//!    5.3.4: means of absolute relative coordinates, speeds and accelerations).
//! 2. Features with those scales, written into a shard buffer of
//!    `ExportOptions::shard_size` windows that is flushed to
//!    `windows-NNNNN.safetensors` whenever it fills (`shards`); then the
//!    `manifest`.
//!
//! Memory is bounded by one prepared trial plus one shard buffer (20,000 windows x 10 x
//! 62 f32 = 50 MB by default), whatever the number of windows.
//!
//! Model outputs stored as points (angles, forces, Plug-in Gait segment frames) are
//! removed first when `cfg.exclude_model_outputs` (default).
//!
//! Windows: every set marker's windows (class = set index) and, when
//! `cfg.unlabelled_class`, every extraneous trajectory's windows (class = set length,
//! "unlabelled"); extraneous trajectories are always neighbours. Trajectories labelled
//! with one of the set's substitutes (e.g. SACR) are extraneous too: the network has no
//! class for them, and one that never saw them labels them as something else (a real
//! SACR as STRN or RPSI), so they are taught as "unlabelled" like the rest. `trial` is the trial's
//! index in the source list, `marker` the point index in the reordered trial (set index,
//! or set length + j for the j-th extraneous trajectory), `start` the window's first
//! frame (0-based).

mod load;
mod manifest;
mod scales;
mod shards;
mod source;

use std::path::Path;

use mocap_io::markerset::MarkerSet;
use serde::Serialize;

use crate::config::FeatureConfig;
use crate::features::FeatureExtractor;
use crate::Error;

pub use load::still_facing_from_truth;
pub use manifest::{read_manifest_config, FORMAT};
pub use scales::compute_scales;
pub use shards::{shard_name, write_safetensors};
pub use source::{FileSource, MemorySource, TrialSource};

use load::{load_one, Unreadable};
use manifest::{Manifest, TrialEntry};
use shards::ShardWriter;

/// Options of [`export`] that do not change the features.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// Windows per shard (at least 1).
    pub shard_size: usize,
    /// At most this many windows per trial feed the scale means.
    pub scale_sample: usize,
    /// Skip trials that fail to load (recorded in the manifest's `skipped`) instead of
    /// failing the export.
    pub skip_unreadable: bool,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            shard_size: 20_000,
            scale_sample: 5_000,
            skip_unreadable: false,
        }
    }
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExportSummary {
    /// Total windows.
    pub windows: u64,
    /// Shard files written, in order.
    pub shards: Vec<String>,
    /// Windows per class (class list order).
    pub class_counts: Vec<u64>,
    /// The class list.
    pub classes: Vec<String>,
    /// The configuration saved in the manifest (scales included).
    pub config: FeatureConfig,
    /// Trials skipped: (path, error).
    pub skipped: Vec<(String, String)>,
    /// Values per frame, F.
    pub features: usize,
}

/// Exports the windows of the labelled trials of `src` in marker set `set` to folder
/// `out` (created when missing): shards `windows-00000.safetensors`, ... and
/// `manifest.json` (written last, atomically). Stale shards of an earlier export with
/// more shards are removed. See the module docs for the passes and the memory bound.
///
/// Errors: invalid `cfg`, an unreadable trial (unless `skip_unreadable`), no window at
/// all, or a failed write.
pub fn export(
    src: &mut dyn TrialSource,
    set: &MarkerSet,
    cfg: &FeatureConfig,
    out: &Path,
    opts: &ExportOptions,
) -> Result<ExportSummary, Error> {
    cfg.validate()?;
    if set.is_empty() {
        return Err(Error::Config("the marker set is empty".into()));
    }
    std::fs::create_dir_all(out).map_err(|source| Error::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let mut cfg = cfg.clone();
    if cfg.markerset.is_empty() {
        cfg.markerset = set.name.clone();
    }
    let n = src.count();
    let mut unreadable = Unreadable::new(n, opts.skip_unreadable);
    // Pass 1: scales.
    if cfg.scales.is_none() {
        cfg.scales = Some(scales::scale_pass(
            src,
            set,
            &cfg,
            opts.scale_sample,
            &mut unreadable,
        )?);
    }
    // Pass 2: features and shards.
    let mut classes: Vec<String> = set.markers.iter().map(|m| m.label.clone()).collect();
    if cfg.unlabelled_class {
        classes.push("unlabelled".into());
    }
    let mut fx = FeatureExtractor::new(&cfg);
    let (t, f) = (cfg.window.max(1), cfg.n_features());
    let mut shards = ShardWriter::new(out, opts.shard_size, t, f);
    let mut trials: Vec<TrialEntry> = Vec::new();
    let mut class_counts = vec![0u64; classes.len()];
    let mut total = 0u64;
    for i in 0..n {
        if unreadable.failed[i] {
            continue;
        }
        let l = match load_one(src, i, set, &cfg) {
            Ok(l) => l,
            Err(e) => {
                unreadable.fail(src, i, e)?;
                continue;
            }
        };
        shards.add(&mut fx, &l, &mut class_counts)?;
        total += l.windows.len() as u64;
        trials.push(TrialEntry {
            index: i,
            path: src.path(i),
            frames: l.frames,
            rate: l.rate,
            windows: l.windows.len() as u64,
        });
    }
    let shards = shards.finish()?;
    if total == 0 {
        return Err(Error::Empty(format!(
            "no windows: none of the {n} trials has data for a marker of set {:?}",
            set.name
        )));
    }
    shards::remove_stale(out, shards.len());
    let skipped = unreadable.skipped;
    Manifest {
        format: FORMAT,
        config: &cfg,
        classes: &classes,
        markerset: set,
        trials: &trials,
        shards: &shards,
        windows: total,
        window: t,
        features: f,
        class_counts: &class_counts,
        skipped: &skipped,
    }
    .write(out)?;
    Ok(ExportSummary {
        windows: total,
        shards: shards.into_iter().map(|s| s.file).collect(),
        class_counts,
        classes,
        config: cfg,
        skipped,
        features: f,
    })
}
