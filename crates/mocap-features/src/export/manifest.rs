//! The export's `manifest.json`: what was exported from which trials, with the feature
//! configuration (scales included) and the marker set.

use std::path::Path;

use mocap_io::markerset::MarkerSet;
use serde::Serialize;

use crate::config::FeatureConfig;
use crate::Error;

/// The manifest's `format` value.
pub const FORMAT: &str = "mocap-label-windows/1";

/// One exported trial.
#[derive(Serialize)]
pub(super) struct TrialEntry {
    /// Its index in the source.
    pub index: usize,
    /// Its path (or name).
    pub path: String,
    /// Frames.
    pub frames: usize,
    /// Rate (Hz).
    pub rate: f64,
    /// Windows exported.
    pub windows: u64,
}

/// One shard file written.
#[derive(Serialize)]
pub(super) struct ShardEntry {
    /// File name (in the export folder).
    pub file: String,
    /// Windows in it.
    pub windows: usize,
}

#[derive(Serialize)]
struct Skipped<'a> {
    path: &'a str,
    error: &'a str,
}

/// The manifest of an export.
#[derive(Serialize)]
pub(super) struct Manifest<'a> {
    /// [`FORMAT`].
    pub format: &'static str,
    /// The feature configuration (scales included).
    pub config: &'a FeatureConfig,
    /// The class list.
    pub classes: &'a [String],
    /// The marker set.
    pub markerset: &'a MarkerSet,
    /// The trials exported, in order.
    pub trials: &'a [TrialEntry],
    /// The shards written, in order.
    pub shards: &'a [ShardEntry],
    /// Total windows.
    pub windows: u64,
    /// Frames per window, T.
    pub window: usize,
    /// Values per frame, F.
    pub features: usize,
    /// Windows per class.
    pub class_counts: &'a [u64],
    /// Trials skipped: (path, error).
    #[serde(serialize_with = "skipped")]
    pub skipped: &'a [(String, String)],
}

/// `skipped` as a list of `{path, error}` objects.
fn skipped<S: serde::Serializer>(v: &&[(String, String)], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().map(|(path, error)| Skipped { path, error }))
}

impl Manifest<'_> {
    /// Writes the manifest to `dir/manifest.json` (pretty JSON), atomically.
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        let json = serde_json::to_vec_pretty(self)?;
        mocap_io::atomic_write(&dir.join("manifest.json"), &json)?;
        Ok(())
    }
}

/// Reads the `config` of an export's `manifest.json` (e.g. to reuse its scales for a
/// validation set, or to build a model's metadata).
pub fn read_manifest_config(dir: &Path) -> Result<FeatureConfig, Error> {
    let p = dir.join("manifest.json");
    let bytes = std::fs::read(&p).map_err(|source| Error::Io {
        path: p.clone(),
        source,
    })?;
    let v: serde_json::Value = serde_json::from_slice(&bytes)?;
    let c = v
        .get("config")
        .cloned()
        .ok_or_else(|| Error::Config(format!("{}: no config", p.display())))?;
    Ok(serde_json::from_value(c)?)
}
