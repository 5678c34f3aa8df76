//! Parsing a TDF file: signature, block table and the Data3D block.

use ndarray::{Array2, Array3};

use super::{
    decode_label, Cursor, Link, TdfBlock, TdfInfo, DATA3D, DATA3D_HEADER_SIZE, ENTRY_SIZE,
    HEADER_SIZE, LABEL_SIZE, SIGNATURE,
};
use crate::{Error, FormatExtra, Result, Trial};

/// Samples (frames x tracks) a Data3D block may announce beyond its own size in bytes.
const SAMPLE_SLACK: usize = 1 << 16;

/// The decoded content of a Data3D block.
#[derive(Debug)]
pub(crate) struct Data3d {
    pub(crate) rate: i32,
    pub(crate) start_time: f32,
    pub(crate) labels: Vec<String>,
    pub(crate) links: Vec<Link>,
    /// frames x tracks x 3, metres, NaN = missing.
    pub(crate) points: Array3<f32>,
}

/// Parses the signature and block table.
pub(crate) fn parse_table(bytes: &[u8]) -> Result<Vec<TdfBlock>> {
    let mut c = Cursor::new(bytes, "file header");
    let mut sig = [0u32; 4];
    for s in sig.iter_mut() {
        *s = c.u32().map_err(|_| bad_signature(bytes.len()))?;
    }
    if sig != SIGNATURE {
        return Err(bad_signature(bytes.len()));
    }
    let version = c.u32()?;
    if version != 1 {
        return Err(Error::Unsupported {
            format: "TDF",
            reason: format!("version {version} (only version 1 is known)"),
        });
    }
    let n = c.i32()?;
    if n < 0 {
        return Err(Error::invalid("TDF", format!("negative block count {n}")));
    }
    let n = n as usize;
    let table_end = n
        .checked_mul(ENTRY_SIZE)
        .and_then(|t| t.checked_add(HEADER_SIZE))
        .unwrap_or(usize::MAX);
    if table_end > bytes.len() {
        return Err(Error::Truncated(format!(
            "TDF block table of {n} entries needs {table_end} bytes, the file has {}",
            bytes.len()
        )));
    }
    let mut blocks = Vec::with_capacity(n);
    for i in 0..n {
        let at = HEADER_SIZE + i * ENTRY_SIZE;
        let mut e = Cursor::new(&bytes[at..at + 16], "block entry");
        let kind = e.u32()?;
        let format = e.u32()?;
        let offset = e.i32()?;
        let size = e.i32()?;
        if offset < 0 || size < 0 {
            return Err(Error::invalid(
                "TDF",
                format!("block entry {i} has offset {offset} and size {size}"),
            ));
        }
        blocks.push(TdfBlock {
            kind,
            format,
            offset: offset as u32,
            size: size as u32,
        });
    }
    Ok(blocks)
}

fn bad_signature(len: usize) -> Error {
    Error::invalid(
        "TDF",
        format!("bad or missing TDF signature (file of {len} bytes)"),
    )
}

/// The index of the Data3D entry (the first used entry of type 5, as BTK does).
pub(crate) fn find_data3d(blocks: &[TdfBlock]) -> Option<usize> {
    blocks.iter().position(|b| b.kind == DATA3D && b.is_used())
}

/// The bytes of a used block, checked to lie inside the file.
pub(crate) fn block_slice<'a>(bytes: &'a [u8], b: &TdfBlock, i: usize) -> Result<&'a [u8]> {
    let (o, s) = (b.offset as usize, b.size as usize);
    match o.checked_add(s) {
        Some(end) if end <= bytes.len() => Ok(&bytes[o..end]),
        _ => Err(Error::Truncated(format!(
            "TDF block {i} ({}) spans bytes {o}..{} but the file has {}",
            b.kind_name(),
            o as u64 + s as u64,
            bytes.len()
        ))),
    }
}

/// Parses a Data3D block of the given format.
pub(crate) fn parse_data3d(block: &[u8], format: u32) -> Result<Data3d> {
    if !(1..=4).contains(&format) {
        return Err(Error::Unsupported {
            format: "TDF",
            reason: format!("Data3D block format {format} (known: 1 to 4)"),
        });
    }
    let mut c = Cursor::new(block, "Data3D block");
    let frames = c.i32()?;
    let rate = c.i32()?;
    let start_time = c.f32()?;
    let tracks = c.i32()?;
    if frames < 0 || tracks < 0 || rate < 0 {
        return Err(Error::invalid(
            "TDF",
            format!("Data3D announces {frames} frames and {tracks} tracks at {rate} Hz"),
        ));
    }
    let (frames, tracks) = (frames as usize, tracks as usize);
    c.take(DATA3D_HEADER_SIZE - 16)?;
    // Every track costs at least its label; the samples are bounded by the block size.
    let samples = frames.saturating_mul(tracks);
    if tracks.saturating_mul(LABEL_SIZE) > c.remaining() || samples > block.len() + SAMPLE_SLACK {
        return Err(Error::invalid(
            "TDF",
            format!(
                "Data3D announces {frames} frames x {tracks} tracks but the block holds only {} bytes",
                block.len()
            ),
        ));
    }
    let mut links = Vec::new();
    if format == 1 || format == 3 {
        let n = c.i32()?;
        c.take(4)?;
        if n < 0 || (n as usize).saturating_mul(8) > c.remaining() {
            return Err(Error::invalid(
                "TDF",
                format!("Data3D announces {n} links, more than the block holds"),
            ));
        }
        links.reserve(n as usize);
        for _ in 0..n {
            links.push([c.i32()?, c.i32()?]);
        }
    }
    let mut points = Array3::from_elem((frames, tracks, 3), f32::NAN);
    let mut labels = Vec::with_capacity(tracks);
    // Freshly made, so in standard layout: sample (f, t) is at 3 * (f * tracks + t).
    let Some(flat) = points.as_slice_mut() else {
        return Err(Error::invalid(
            "TDF",
            "internal: non-contiguous point array",
        ));
    };
    if format <= 2 {
        for t in 0..tracks {
            labels.push(decode_label(c.take(LABEL_SIZE)?));
            let n = c.i32()?;
            c.take(4)?;
            if n < 0 || (n as usize).saturating_mul(8) > c.remaining() {
                return Err(Error::invalid(
                    "TDF",
                    format!("Data3D track {t} announces {n} segments, more than the block holds"),
                ));
            }
            let mut segs = Vec::with_capacity(n as usize);
            for _ in 0..n {
                segs.push((c.i32()?, c.i32()?));
            }
            for (start, count) in segs {
                let ok = start >= 0
                    && count >= 0
                    && (start as usize).saturating_add(count as usize) <= frames;
                if !ok {
                    return Err(Error::invalid(
                        "TDF",
                        format!(
                            "Data3D track {t} has a segment of {count} frames from frame {start}, outside 0..{frames}"
                        ),
                    ));
                }
                let raw = c.take((count as usize) * 12)?;
                for (k, xyz) in raw.chunks_exact(12).enumerate() {
                    let f = start as usize + k;
                    let v = decode_xyz(xyz);
                    if v.iter().all(|x| x.is_finite()) {
                        let at = 3 * (f * tracks + t);
                        flat[at..at + 3].copy_from_slice(&v);
                    }
                }
            }
        }
    } else {
        for _ in 0..tracks {
            labels.push(decode_label(c.take(LABEL_SIZE)?));
        }
        let need = samples.saturating_mul(12);
        let raw = c.take(need)?;
        for (s, xyz) in raw.chunks_exact(12).enumerate() {
            let v = decode_xyz(xyz);
            let missing = v.iter().any(|x| !x.is_finite()) || v == [0.0, 0.0, 0.0];
            if !missing {
                flat[3 * s..3 * s + 3].copy_from_slice(&v);
            }
        }
    }
    Ok(Data3d {
        rate,
        start_time,
        labels,
        links,
        points,
    })
}

fn decode_xyz(b: &[u8]) -> [f32; 3] {
    let f = |i: usize| f32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    [f(0), f(4), f(8)]
}

/// The first frame number (1-based) of a block starting at `start_time` seconds.
pub(crate) fn first_frame_of(start_time: f32, rate: i32) -> u32 {
    let f = (start_time as f64 * rate as f64).round();
    if f.is_finite() && f >= 0.0 && f < u32::MAX as f64 {
        f as u32 + 1
    } else {
        1
    }
}

/// Reads a TDF file from memory: the Data3D block's tracks become the trial's points
/// (in metres, NaN for missing samples), and the whole file is kept in
/// [`FormatExtra::Tdf`] for write-back.
///
/// A TDF without a Data3D block reads as a trial of 0 frames and 0 points.
pub fn read(bytes: &[u8]) -> Result<Trial> {
    let blocks = parse_table(bytes)?;
    let d3 = find_data3d(&blocks);
    let mut info = TdfInfo {
        source: Vec::new(),
        blocks,
        data3d: d3,
        data3d_format: 0,
        start_time: 0.0,
        links: Vec::new(),
        track_labels: Vec::new(),
        analog_error: None,
    };
    let mut trial = match d3 {
        None => Trial::new(0, 0, 0.0),
        Some(i) => {
            let b = info.blocks[i];
            let d = parse_data3d(block_slice(bytes, &b, i)?, b.format)?;
            info.data3d_format = b.format;
            info.start_time = d.start_time;
            info.links = d.links;
            info.track_labels = d.labels.clone();
            trial_from_data3d(d.points, d.labels, d.rate, d.start_time)
        }
    };
    trial.units = "m".into();
    if let Some(i) = info
        .blocks
        .iter()
        .position(|b| b.kind == super::EMG && b.is_used())
    {
        let b = info.blocks[i];
        let span = d3.map(|_| (info.start_time, trial.frames(), trial.rate));
        match block_slice(bytes, &b, i).and_then(|blk| super::emg::parse_emg(blk, b.format, span)) {
            Ok(a) => trial.analog = a,
            Err(e) => info.analog_error = Some(e.to_string()),
        }
    }
    info.source = bytes.to_vec();
    trial.extra = FormatExtra::Tdf(info);
    Ok(trial)
}

fn trial_from_data3d(points: Array3<f32>, labels: Vec<String>, rate: i32, start: f32) -> Trial {
    let (nf, np) = (points.shape()[0], points.shape()[1]);
    let residuals = Array2::from_shape_fn((nf, np), |(f, p)| {
        if points[[f, p, 0]].is_nan() {
            -1.0
        } else {
            0.0
        }
    });
    let mut t = Trial::new(0, 0, rate as f64);
    t.points = points;
    t.residuals = residuals;
    t.camera_masks = Array2::zeros((nf, np));
    t.descriptions = vec![String::new(); np];
    t.labels = labels;
    t.first_frame = first_frame_of(start, rate);
    t
}
