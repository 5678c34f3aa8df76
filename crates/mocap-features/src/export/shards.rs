//! The shard files of an export: windows buffered and written as
//! `windows-NNNNN.safetensors` whenever a shard fills.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::features::FeatureExtractor;
use crate::Error;

use super::load::Loaded;
use super::manifest::{ShardEntry, FORMAT};

/// The file name of shard `i`.
pub fn shard_name(i: usize) -> String {
    format!("windows-{i:05}.safetensors")
}

/// Windows buffered for the next shard (allocated once per export) and the shards
/// written so far.
pub(super) struct ShardWriter {
    out: PathBuf,
    /// Windows per shard.
    cap: usize,
    /// Frames per window, T, and values per frame, F.
    t: usize,
    f: usize,
    /// The buffered windows' features (`cap` x T x F) and integer tensors.
    x: Vec<f32>,
    lengths: Vec<i64>,
    y: Vec<i64>,
    trial: Vec<i64>,
    marker: Vec<i64>,
    start: Vec<i64>,
    /// The shards written, in order.
    written: Vec<ShardEntry>,
}

impl ShardWriter {
    /// Shards of `cap` windows (at least 1) of T x F values, in folder `out`.
    pub fn new(out: &Path, cap: usize, t: usize, f: usize) -> ShardWriter {
        let cap = cap.max(1);
        ShardWriter {
            out: out.to_path_buf(),
            cap,
            t,
            f,
            x: vec![0.0f32; cap * t * f],
            lengths: Vec::with_capacity(cap),
            y: Vec::with_capacity(cap),
            trial: Vec::with_capacity(cap),
            marker: Vec::with_capacity(cap),
            start: Vec::with_capacity(cap),
            written: Vec::new(),
        }
    }

    /// Windows buffered.
    fn len(&self) -> usize {
        self.lengths.len()
    }

    /// Adds every window of `l` (features from `fx`), writing each shard that fills;
    /// counts the windows per class in `class_counts` (classes outside it uncounted).
    pub fn add(
        &mut self,
        fx: &mut FeatureExtractor,
        l: &Loaded,
        class_counts: &mut [u64],
    ) -> Result<(), Error> {
        let ws = self.t * self.f;
        let mut j = 0;
        while j < l.windows.len() {
            let room = self.cap - self.len();
            let k = room.min(l.windows.len() - j);
            let at = self.len() * ws;
            let windows = &l.windows[j..j + k];
            fx.compute(&l.prepared, windows, &mut self.x[at..at + k * ws])?;
            for (w, c) in windows.iter().zip(&l.classes[j..j + k]) {
                self.lengths.push(w.len() as i64);
                self.y.push(*c);
                self.trial.push(w.trial as i64);
                self.marker.push(w.marker as i64);
                self.start.push(w.first as i64);
                if let Some(cc) = class_counts.get_mut(*c as usize) {
                    *cc += 1;
                }
            }
            j += k;
            if self.len() == self.cap {
                self.flush()?;
            }
        }
        Ok(())
    }

    /// Writes what is buffered as the last shard and returns the shards written.
    pub fn finish(mut self) -> Result<Vec<ShardEntry>, Error> {
        if self.len() > 0 {
            self.flush()?;
        }
        Ok(self.written)
    }

    /// Writes the buffered windows as the next shard and empties the buffer.
    fn flush(&mut self) -> Result<(), Error> {
        let n = self.len();
        let name = shard_name(self.written.len());
        let path = self.out.join(&name);
        let (t, f) = (self.t, self.f);
        let x = &self.x[..n * t * f];
        let ints: [(&str, &[i64]); 5] = [
            ("lengths", &self.lengths),
            ("y", &self.y),
            ("trial", &self.trial),
            ("marker", &self.marker),
            ("start", &self.start),
        ];
        write_safetensors(&path, x, &[n, t, f], &ints)
            .map_err(|source| Error::Io { path, source })?;
        self.lengths.clear();
        self.y.clear();
        self.trial.clear();
        self.marker.clear();
        self.start.clear();
        self.written.push(ShardEntry {
            file: name,
            windows: n,
        });
        Ok(())
    }
}

/// Removes shards `n`, `n + 1`, ... of `out` up to the first missing one (those of an
/// earlier export with more shards).
pub(super) fn remove_stale(out: &Path, n: usize) {
    let mut i = n;
    loop {
        let p = out.join(shard_name(i));
        if !p.exists() || std::fs::remove_file(&p).is_err() {
            break;
        }
        i += 1;
    }
}

/// Writes a safetensors file with one f32 tensor `x` of `shape` followed by 1-D i64
/// tensors, atomically ([`mocap_io::atomic_write_with`]). The header lists the tensors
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
    mocap_io::atomic_write_with(path, |w| {
        w.write_all(&(h.len() as u64).to_le_bytes())?;
        w.write_all(&h)?;
        write_le(w, x, |v| v.to_le_bytes())?;
        for (_, v) in ints {
            write_le(w, v, |i| i.to_le_bytes())?;
        }
        Ok(())
    })
    .map_err(|e| match e {
        mocap_io::Error::Io(e) => e,
        e => std::io::Error::other(e),
    })
}

/// Writes `values` as little-endian bytes (`bytes` of each), a block at a time.
fn write_le<T: Copy, const N: usize>(
    w: &mut dyn Write,
    values: &[T],
    bytes: impl Fn(T) -> [u8; N],
) -> std::io::Result<()> {
    const BLOCK: usize = 8192;
    let mut buf = [0u8; BLOCK];
    for chunk in values.chunks(BLOCK / N) {
        for (b, &v) in buf.chunks_exact_mut(N).zip(chunk) {
            b.copy_from_slice(&bytes(v));
        }
        w.write_all(&buf[..chunk.len() * N])?;
    }
    Ok(())
}
