//! Decoding the EMG block (type 11) into the trial's analog channels.
//!
//! Layout (after BTK): `i32` channels, `i32` rate in Hz, `f32` start time, `i32` samples,
//! a channel map of one `i16` per channel, then format 1 (*by channel*: per channel a
//! 256-byte label, `i32` segment count, 4 reserved bytes, (`i32` first, `i32` count)
//! pairs, then the segments' samples as `f32`) or format 2 (*by sample*: all labels, then
//! samples x channels `f32`).

use ndarray::Array2;

use super::{decode_label, Cursor, LABEL_SIZE};
use crate::{AnalogData, Error, Result};

/// Block type of the EMG block.
pub const EMG: u32 = 11;

/// Samples (x channels) an EMG block may announce beyond its size in bytes.
const SAMPLE_SLACK: usize = 1 << 16;

/// Decodes an EMG block. `span` is the Data3D time span (start time in seconds, frames,
/// rate in Hz), when there is one: the analog data then start at the first 3D frame
/// (earlier samples dropped, a later start padded with zeros) and end with the 3D data
/// (at most `frames * rate_emg / rate_3d` samples, rounded up; fewer when the EMG
/// recording ends first).
pub(super) fn parse_emg(
    block: &[u8],
    format: u32,
    span: Option<(f32, usize, f64)>,
) -> Result<AnalogData> {
    if format != 1 && format != 2 {
        return Err(Error::Unsupported {
            format: "TDF",
            reason: format!("EMG block format {format} (known: 1, 2)"),
        });
    }
    let mut c = Cursor::new(block, "EMG block");
    let channels = c.i32()?;
    let rate = c.i32()?;
    let start = c.f32()?;
    let samples = c.i32()?;
    if channels < 0 || samples < 0 || rate < 0 {
        return Err(Error::invalid(
            "TDF",
            format!("EMG block announces {channels} channels, {samples} samples at {rate} Hz"),
        ));
    }
    let (nc, ns) = (channels as usize, samples as usize);
    if nc.saturating_mul(LABEL_SIZE + 2) > c.remaining()
        || nc.saturating_mul(ns) > block.len() + SAMPLE_SLACK
    {
        return Err(Error::invalid(
            "TDF",
            format!(
                "EMG block announces {nc} channels x {ns} samples but holds only {} bytes",
                block.len()
            ),
        ));
    }
    c.take(2 * nc)?; // channel map
    let mut data = Array2::<f32>::zeros((ns, nc));
    let mut labels = Vec::with_capacity(nc);
    if format == 1 {
        for ch in 0..nc {
            labels.push(decode_label(c.take(LABEL_SIZE)?));
            let n = c.i32()?;
            c.take(4)?;
            if n < 0 || (n as usize).saturating_mul(8) > c.remaining() {
                return Err(Error::invalid(
                    "TDF",
                    format!("EMG channel {ch} announces {n} segments"),
                ));
            }
            let mut segs = Vec::with_capacity(n as usize);
            for _ in 0..n {
                segs.push((c.i32()?, c.i32()?));
            }
            for (first, count) in segs {
                if first < 0 || count < 0 || first as usize + count as usize > ns {
                    return Err(Error::invalid(
                        "TDF",
                        format!("EMG channel {ch} has a segment of {count} samples from {first}, outside 0..{ns}"),
                    ));
                }
                let raw = c.take(count as usize * 4)?;
                for (k, v) in raw.chunks_exact(4).enumerate() {
                    data[[first as usize + k, ch]] = f32::from_le_bytes([v[0], v[1], v[2], v[3]]);
                }
            }
        }
    } else {
        for _ in 0..nc {
            labels.push(decode_label(c.take(LABEL_SIZE)?));
        }
        let raw = c.take(ns.saturating_mul(nc).saturating_mul(4))?;
        for (k, v) in raw.chunks_exact(4).enumerate() {
            data[[k / nc, k % nc]] = f32::from_le_bytes([v[0], v[1], v[2], v[3]]);
        }
    }
    let data = match span {
        None => data,
        Some((t0, frames, rate3d)) => {
            let r = rate as f64;
            let want = if rate3d > 0.0 {
                (frames as f64 * r / rate3d).ceil() as usize
            } else {
                0
            };
            // Analog sample s is EMG sample s + shift.
            let shift = ((t0 as f64 - start as f64) * r).round();
            let shift = if shift.is_finite() { shift as i64 } else { 0 };
            let len = want.min((ns as i64 - shift).max(0) as usize);
            Array2::from_shape_fn((len, nc), |(s, ch)| {
                let e = s as i64 + shift;
                if e >= 0 && (e as usize) < ns {
                    data[[e as usize, ch]]
                } else {
                    0.0
                }
            })
        }
    };
    Ok(AnalogData {
        descriptions: vec![String::new(); nc],
        units: vec!["V".to_string(); nc],
        labels,
        rate: rate as f64,
        data,
    })
}
