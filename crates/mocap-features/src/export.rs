//! Training-set export (docs/FORMATS.md): windows of labelled trials as safetensors
//! shards plus `manifest.json`.
//!
//! Two passes over the trials, each trial read, reordered and prepared one at a time:
//! 1. Scales (only when `cfg.scales` is `None`): features without scaling for at most
//!    `ExportOptions::scale_sample` windows per trial (evenly spread over its windows),
//!    accumulated by [`ScaleAccumulator`] (thesis 5.3.4: means of absolute relative
//!    coordinates, speeds and accelerations).
//! 2. Features with those scales, written into a shard buffer of
//!    `ExportOptions::shard_size` windows that is flushed to
//!    `windows-NNNNN.safetensors` whenever it fills.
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

use std::io::Write;
use std::path::{Path, PathBuf};

use mocap_io::markerset::MarkerSet;
use mocap_io::Trial;
use serde::Serialize;

use crate::config::{FeatureConfig, Scales};
use crate::features::{FeatureExtractor, ScaleAccumulator};
use crate::preprocess::{prepare, Prepared};
use crate::reorder::{model_output_points, reorder, without_points};
use crate::windows::{windows_of_point, Window};
use crate::Error;

/// The manifest's `format` value.
pub const FORMAT: &str = "mocap-label-windows/1";

/// Where an export reads its labelled trials from.
pub trait TrialSource {
    /// Number of trials.
    fn count(&self) -> usize;
    /// The path (or name) recorded for trial `i` in the manifest.
    fn path(&self, i: usize) -> String;
    /// Loads trial `i` (called once per pass).
    fn load(&mut self, i: usize) -> Result<Trial, mocap_io::Error>;
}

/// Trials read from files with [`mocap_io::read_trial`].
#[derive(Debug, Clone)]
pub struct FileSource {
    /// The trial files.
    pub paths: Vec<PathBuf>,
}

impl TrialSource for FileSource {
    fn count(&self) -> usize {
        self.paths.len()
    }
    fn path(&self, i: usize) -> String {
        self.paths
            .get(i)
            .map(|p| p.display().to_string())
            .unwrap_or_default()
    }
    fn load(&mut self, i: usize) -> Result<Trial, mocap_io::Error> {
        match self.paths.get(i) {
            Some(p) => mocap_io::read_trial(p),
            None => Err(mocap_io::Error::invalid("trial", format!("no trial {i}"))),
        }
    }
}

/// Trials already in memory, with the names recorded in the manifest.
#[derive(Debug, Clone, Default)]
pub struct MemorySource {
    /// (name, trial) pairs.
    pub trials: Vec<(String, Trial)>,
}

impl TrialSource for MemorySource {
    fn count(&self) -> usize {
        self.trials.len()
    }
    fn path(&self, i: usize) -> String {
        self.trials.get(i).map(|t| t.0.clone()).unwrap_or_default()
    }
    fn load(&mut self, i: usize) -> Result<Trial, mocap_io::Error> {
        self.trials
            .get(i)
            .map(|t| t.1.clone())
            .ok_or_else(|| mocap_io::Error::invalid("trial", format!("no trial {i}")))
    }
}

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

#[derive(Serialize)]
struct TrialEntry {
    index: usize,
    path: String,
    frames: usize,
    rate: f64,
    windows: u64,
}

#[derive(Serialize)]
struct ShardEntry {
    file: String,
    windows: usize,
}

#[derive(Serialize)]
struct Skipped {
    path: String,
    error: String,
}

#[derive(Serialize)]
struct Manifest<'a> {
    format: &'static str,
    config: &'a FeatureConfig,
    classes: &'a [String],
    markerset: &'a MarkerSet,
    trials: Vec<TrialEntry>,
    shards: Vec<ShardEntry>,
    windows: u64,
    window: usize,
    features: usize,
    class_counts: &'a [u64],
    skipped: Vec<Skipped>,
}

/// One loaded, prepared trial with its windows and their classes.
struct Loaded {
    prepared: Prepared,
    windows: Vec<Window>,
    classes: Vec<i64>,
    frames: usize,
    rate: f64,
}

fn load_one(
    src: &mut dyn TrialSource,
    i: usize,
    set: &MarkerSet,
    cfg: &FeatureConfig,
) -> Result<Loaded, mocap_io::Error> {
    let mut trial = src.load(i)?;
    trial.hide_coded_gaps();
    if cfg.exclude_model_outputs {
        let drop = model_output_points(&trial);
        if !drop.is_empty() {
            trial = without_points(&trial, &drop).0;
        }
    }
    let r = reorder(&trial, set);
    let mut prepared = prepare(&r.trial, cfg);
    if cfg.facing && still_facing_from_truth(i) {
        let class: Vec<Option<usize>> = (0..prepared.n_points()).map(|p| r.class_of(p)).collect();
        let labels: Vec<&str> = set.markers.iter().map(|m| m.label.as_str()).collect();
        let pairs = crate::facing::bilateral_pairs(&labels);
        if let Some(dir) = crate::facing::facing_from_labels(&prepared, &class, &pairs) {
            if let Some(body) = prepared.body.as_mut() {
                body.fill_still(dir);
            }
        }
    }
    let mut windows = Vec::new();
    let mut classes = Vec::new();
    for p in 0..prepared.n_points() {
        let class = match r.class_of(p) {
            Some(c) => c as i64,
            None if cfg.unlabelled_class => r.n_set as i64,
            None => continue,
        };
        let before = windows.len();
        windows_of_point(&prepared, i as u32, p, cfg, &mut windows);
        classes.resize(windows.len().max(before), class);
    }
    Ok(Loaded {
        prepared,
        windows,
        classes,
        frames: trial.frames(),
        rate: trial.rate,
    })
}

/// Whether trial `i` of an export with [`FeatureConfig::facing`] gets the direction its
/// labels give for its still frames ([`crate::facing::facing_from_labels`]): half the
/// trials, chosen by a hash of the index (not its parity, which a caller's ordering of
/// trials could correlate with anything), so that the network learns still frames both
/// with the direction (the labelling pass that has one) and without (the first pass).
pub fn still_facing_from_truth(i: usize) -> bool {
    let mut z = (i as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) & 1 == 1
}

/// Shard buffers (allocated once per export).
struct Shard {
    x: Vec<f32>,
    lengths: Vec<i64>,
    y: Vec<i64>,
    trial: Vec<i64>,
    marker: Vec<i64>,
    start: Vec<i64>,
}

impl Shard {
    fn len(&self) -> usize {
        self.lengths.len()
    }
    fn clear(&mut self) {
        self.lengths.clear();
        self.y.clear();
        self.trial.clear();
        self.marker.clear();
        self.start.clear();
    }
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
    let io_err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| Error::Io { path, source }
    };
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let mut cfg = cfg.clone();
    if cfg.markerset.is_empty() {
        cfg.markerset = set.name.clone();
    }
    let n = src.count();
    let mut skipped: Vec<(String, String)> = Vec::new();
    let mut failed = vec![false; n];
    // Pass 1: scales.
    if cfg.scales.is_none() {
        let mut raw = cfg.clone();
        raw.scales = None;
        let mut fx = FeatureExtractor::new(&raw);
        let ws = fx.window_size();
        let chunk = 1024usize;
        let mut buf = vec![0.0f32; chunk * ws];
        let mut acc = ScaleAccumulator::default();
        let mut pick = Vec::with_capacity(chunk);
        for (i, fail) in failed.iter_mut().enumerate() {
            let l = match load_one(src, i, set, &raw) {
                Ok(l) => l,
                Err(e) if opts.skip_unreadable => {
                    *fail = true;
                    skipped.push((src.path(i), e.to_string()));
                    continue;
                }
                Err(e) => return Err(Error::Trial(e.in_file(src.path(i)))),
            };
            let total = l.windows.len();
            let take = total.min(opts.scale_sample.max(1));
            let mut j = 0;
            while j < take {
                pick.clear();
                while pick.len() < chunk && j < take {
                    pick.push(l.windows[j * total / take]);
                    j += 1;
                }
                let b = &mut buf[..pick.len() * ws];
                fx.compute(&l.prepared, &pick, b)?;
                for (w, x) in pick.iter().zip(b.chunks_exact(ws)) {
                    acc.add(&raw, x, w.len());
                }
            }
        }
        cfg.scales = Some(acc.finish());
    }
    // Pass 2: features and shards.
    let mut classes: Vec<String> = set.markers.iter().map(|m| m.label.clone()).collect();
    if cfg.unlabelled_class {
        classes.push("unlabelled".into());
    }
    let mut fx = FeatureExtractor::new(&cfg);
    let ws = fx.window_size();
    let (t, f) = (cfg.window.max(1), cfg.n_features());
    let cap = opts.shard_size.max(1);
    let mut shard = Shard {
        x: vec![0.0f32; cap * ws],
        lengths: Vec::with_capacity(cap),
        y: Vec::with_capacity(cap),
        trial: Vec::with_capacity(cap),
        marker: Vec::with_capacity(cap),
        start: Vec::with_capacity(cap),
    };
    let mut shards: Vec<ShardEntry> = Vec::new();
    let mut trials: Vec<TrialEntry> = Vec::new();
    let mut class_counts = vec![0u64; classes.len()];
    let mut total = 0u64;
    for (i, &fail) in failed.iter().enumerate() {
        if fail {
            continue;
        }
        let l = match load_one(src, i, set, &cfg) {
            Ok(l) => l,
            Err(e) if opts.skip_unreadable => {
                skipped.push((src.path(i), e.to_string()));
                continue;
            }
            Err(e) => return Err(Error::Trial(e.in_file(src.path(i)))),
        };
        let mut j = 0;
        while j < l.windows.len() {
            let room = cap - shard.len();
            let k = room.min(l.windows.len() - j);
            let at = shard.len() * ws;
            let ws_slice = &l.windows[j..j + k];
            fx.compute(&l.prepared, ws_slice, &mut shard.x[at..at + k * ws])?;
            for (w, c) in ws_slice.iter().zip(&l.classes[j..j + k]) {
                shard.lengths.push(w.len() as i64);
                shard.y.push(*c);
                shard.trial.push(w.trial as i64);
                shard.marker.push(w.marker as i64);
                shard.start.push(w.first as i64);
                if let Some(cc) = class_counts.get_mut(*c as usize) {
                    *cc += 1;
                }
            }
            j += k;
            if shard.len() == cap {
                shards.push(flush(&mut shard, out, shards.len(), t, f)?);
            }
        }
        total += l.windows.len() as u64;
        trials.push(TrialEntry {
            index: i,
            path: src.path(i),
            frames: l.frames,
            rate: l.rate,
            windows: l.windows.len() as u64,
        });
    }
    if shard.len() > 0 {
        shards.push(flush(&mut shard, out, shards.len(), t, f)?);
    }
    if total == 0 {
        return Err(Error::Empty(format!(
            "no windows: none of the {n} trials has data for a marker of set {:?}",
            set.name
        )));
    }
    remove_stale(out, shards.len());
    let manifest = Manifest {
        format: FORMAT,
        config: &cfg,
        classes: &classes,
        markerset: set,
        trials,
        shards: shards
            .iter()
            .map(|s| ShardEntry {
                file: s.file.clone(),
                windows: s.windows,
            })
            .collect(),
        windows: total,
        window: t,
        features: f,
        class_counts: &class_counts,
        skipped: skipped
            .iter()
            .map(|(p, e)| Skipped {
                path: p.clone(),
                error: e.clone(),
            })
            .collect(),
    };
    let json = serde_json::to_vec_pretty(&manifest)?;
    mocap_io::atomic_write(&out.join("manifest.json"), &json)?;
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

/// The file name of shard `i`.
pub fn shard_name(i: usize) -> String {
    format!("windows-{i:05}.safetensors")
}

fn remove_stale(out: &Path, n: usize) {
    let mut i = n;
    loop {
        let p = out.join(shard_name(i));
        if !p.exists() || std::fs::remove_file(&p).is_err() {
            break;
        }
        i += 1;
    }
}

fn flush(
    shard: &mut Shard,
    out: &Path,
    index: usize,
    t: usize,
    f: usize,
) -> Result<ShardEntry, Error> {
    let n = shard.len();
    let name = shard_name(index);
    let path = out.join(&name);
    let x = &shard.x[..n * t * f];
    let ints: [(&str, &[i64]); 5] = [
        ("lengths", &shard.lengths),
        ("y", &shard.y),
        ("trial", &shard.trial),
        ("marker", &shard.marker),
        ("start", &shard.start),
    ];
    write_safetensors(&path, x, &[n, t, f], &ints).map_err(|source| Error::Io {
        path: path.clone(),
        source,
    })?;
    shard.clear();
    Ok(ShardEntry {
        file: name,
        windows: n,
    })
}

/// Writes a safetensors file with one f32 tensor `x` of `shape` followed by 1-D i64
/// tensors, through a temporary file renamed into place. The header lists the tensors
/// with contiguous `data_offsets` in this order and is padded with spaces to a multiple
/// of 8 bytes, as the format requires.
pub fn write_safetensors(
    path: &Path,
    x: &[f32],
    shape: &[usize],
    ints: &[(&str, &[i64])],
) -> std::io::Result<()> {
    let mut header = serde_json::Map::new();
    let mut meta = serde_json::Map::new();
    meta.insert("format".into(), FORMAT.into());
    header.insert("__metadata__".into(), meta.into());
    let mut off = 0usize;
    let xe = off + x.len() * 4;
    header.insert(
        "x".into(),
        serde_json::json!({"dtype": "F32", "shape": shape, "data_offsets": [off, xe]}),
    );
    off = xe;
    for (name, v) in ints {
        let e = off + v.len() * 8;
        header.insert(
            (*name).into(),
            serde_json::json!({"dtype": "I64", "shape": [v.len()], "data_offsets": [off, e]}),
        );
        off = e;
    }
    let mut h =
        serde_json::to_vec(&serde_json::Value::Object(header)).map_err(std::io::Error::other)?;
    while h.len() % 8 != 0 {
        h.push(b' ');
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let fname = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "shard".into());
    let tmp = dir.join(format!(".{fname}.{}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
        w.write_all(&(h.len() as u64).to_le_bytes())?;
        w.write_all(&h)?;
        for v in x {
            w.write_all(&v.to_le_bytes())?;
        }
        for (_, v) in ints {
            for i in v.iter() {
                w.write_all(&i.to_le_bytes())?;
            }
        }
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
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

/// The scales an export would compute for `src` (pass 1 only), without writing anything.
pub fn compute_scales(
    src: &mut dyn TrialSource,
    set: &MarkerSet,
    cfg: &FeatureConfig,
    sample: usize,
) -> Result<Scales, Error> {
    let mut raw = cfg.clone();
    raw.scales = None;
    let mut fx = FeatureExtractor::new(&raw);
    let ws = fx.window_size();
    let mut acc = ScaleAccumulator::default();
    let mut buf = Vec::new();
    for i in 0..src.count() {
        let l = load_one(src, i, set, &raw).map_err(|e| Error::Trial(e.in_file(src.path(i))))?;
        let total = l.windows.len();
        let take = total.min(sample.max(1));
        let pick: Vec<Window> = (0..take).map(|j| l.windows[j * total / take]).collect();
        buf.resize(pick.len() * ws, 0.0);
        fx.compute(&l.prepared, &pick, &mut buf)?;
        for (w, x) in pick.iter().zip(buf.chunks_exact(ws)) {
            acc.add(&raw, x, w.len());
        }
    }
    Ok(acc.finish())
}

#[cfg(test)]
mod tests {
    use super::still_facing_from_truth;

    /// Half the trials (within a few per cent over 10,000), not in runs of parity.
    #[test]
    fn still_facing_goes_to_half_the_trials() {
        let n = (0..10_000).filter(|&i| still_facing_from_truth(i)).count();
        assert!((4_800..5_200).contains(&n), "{n}");
        let even = (0..10_000)
            .step_by(2)
            .filter(|&i| still_facing_from_truth(i))
            .count();
        assert!((2_350..2_650).contains(&even), "{even}");
    }
}
