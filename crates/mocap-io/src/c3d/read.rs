//! The C3D reader.

use super::data::{self, AnalogScaling, Layout};
use super::floats::Codec;
use super::header::Header;
use super::{events, params, AnalogFormat, C3dInfo, Processor, Storage};
use crate::params::{ParamValue, Parameters};
use crate::trial::{AnalogData, FormatExtra};
use crate::{Error, Result, Trial};

const F: &str = "C3D";

/// Reads a C3D file from memory.
///
/// Returns [`Error::Truncated`] when the file is too short for its header or parameter
/// section, [`Error::Invalid`] when it is not a C3D file (key byte not 0x50, no parameter
/// section, no usable data start), and [`Error::Unsupported`] for an unknown processor
/// code. Everything else that is inconsistent is repaired or clipped and noted in
/// [`C3dInfo::warnings`] (see the [module docs](super)). Never panics, and never
/// allocates more than a small multiple of `bytes.len()`.
pub fn read(bytes: &[u8]) -> Result<Trial> {
    if bytes.len() < 512 {
        return Err(Error::Truncated(format!(
            "a C3D header needs 512 bytes, the file has {}",
            bytes.len()
        )));
    }
    if bytes[1] != 0x50 {
        return Err(Error::invalid(
            F,
            format!("header key byte is 0x{:02x}, not 0x50", bytes[1]),
        ));
    }
    let pblock = bytes[0] as usize;
    if pblock == 0 {
        return Err(Error::invalid(F, "parameter section pointer is 0"));
    }
    let pstart = (pblock - 1) * 512;
    let Some(pre) = bytes.get(pstart..pstart + 4) else {
        return Err(Error::Truncated(format!(
            "parameter section at block {pblock} is past the end of the file ({} bytes)",
            bytes.len()
        )));
    };
    let processor = Processor::from_code(pre[3]).ok_or_else(|| Error::Unsupported {
        format: F,
        reason: format!("processor type code {}", pre[3]),
    })?;
    let param_blocks = pre[2];
    let codec = Codec::new(processor);
    let header = Header::parse(bytes, codec).ok_or_else(|| Error::Truncated("header".into()))?;
    // The parameter walk stops at the data section when the header says where it is
    // (the block count may lie; the data start rarely does), else at the end of the file.
    let hds = header.data_start as usize;
    let param_end = if hds > pblock && (hds - 1) * 512 <= bytes.len() {
        (hds - 1) * 512
    } else {
        bytes.len()
    };
    let (parameters, mut warnings) = params::parse(&bytes[..param_end], pstart + 4, codec);
    let ps = &parameters;

    // Storage and scale: POINT:SCALE, else the header's.
    let scale_param = ps
        .get("POINT", "SCALE")
        .and_then(|p| p.as_f64())
        .filter(|s| s.is_finite())
        .map(|s| s as f32);
    if scale_param.is_none() {
        warnings.push("POINT:SCALE missing; header scale used".into());
    }
    let raw_scale = scale_param.unwrap_or(header.scale);
    let storage = if raw_scale <= 0.0 || raw_scale.is_nan() {
        Storage::Float
    } else {
        Storage::Integer
    };
    let point_scale = if raw_scale.is_finite() && raw_scale != 0.0 {
        raw_scale.abs()
    } else {
        warnings.push(format!("POINT:SCALE {raw_scale} unusable; 1 used"));
        1.0
    };

    // Data start: the header's when it lies after the parameter section, else POINT:DATA_START.
    let valid_start = |b: usize| b > pblock && (b - 1) * 512 <= bytes.len();
    let ds_param = ps.get("POINT", "DATA_START").and_then(|p| p.as_count());
    let data_start = if valid_start(header.data_start as usize) {
        if let Some(d) = ds_param.filter(|d| *d != header.data_start as usize) {
            warnings.push(format!(
                "POINT:DATA_START {d} differs from the header's {}; header used",
                header.data_start
            ));
        }
        header.data_start as usize
    } else if let Some(d) = ds_param.filter(|d| valid_start(*d)) {
        warnings.push(format!(
            "header data start {} invalid; POINT:DATA_START {d} used",
            header.data_start
        ));
        d
    } else {
        return Err(Error::invalid(
            F,
            format!(
                "no usable data start (header {}, POINT:DATA_START {:?}, file of {} blocks)",
                header.data_start,
                ds_param,
                bytes.len().div_ceil(512)
            ),
        ));
    };
    let offset = (data_start - 1) * 512;

    // Points per frame: the header's (it defines the layout).
    let mut n_points = header.points as usize;
    if let Some(u) = ps.get("POINT", "USED").and_then(|p| p.as_count()) {
        if u != n_points {
            warnings.push(format!(
                "POINT:USED {u} differs from the header's {n_points}; header used"
            ));
        }
    }

    // Analog layout.
    let mut apf = header.analog_per_frame as usize;
    let used = ps.get("ANALOG", "USED").and_then(|p| p.as_count());
    let header_frames = (header.last_frame as i64 - header.first_frame as i64 + 1).max(0) as usize;
    if let Some(fixed) = channel_count_in_word_3(
        &header,
        used,
        n_points,
        storage,
        header_frames,
        bytes.len() - offset,
    ) {
        warnings.push(format!(
            "header word 3 holds the analog channel count {apf}, not the values per frame; {fixed} used ({} samples per frame, as word 10 says and the data section's size confirms)",
            header.analog_spf
        ));
        apf = fixed;
    }
    let (mut channels, spf) = match used {
        _ if apf == 0 => (0, 0),
        Some(u) if u > 0 && u <= apf => {
            if !apf.is_multiple_of(u) {
                warnings.push(format!(
                    "{apf} analog values per frame is not a multiple of ANALOG:USED {u}"
                ));
            }
            (u, apf / u)
        }
        _ => {
            let h = header.analog_spf as usize;
            let spf = if h > 0 && apf.is_multiple_of(h) { h } else { 1 };
            warnings.push(format!(
                "ANALOG:USED {used:?} unusable with {apf} analog values per frame; {} channels derived",
                apf / spf
            ));
            (apf / spf, spf)
        }
    };

    // Frames: TRIAL:ACTUAL_*, else a POINT:FRAMES beyond 16 bits, else the header; clipped
    // to the frames present.
    let mut first_frame = header.first_frame as u32;
    let actual = actual_field(ps, "ACTUAL_START_FIELD").zip(actual_field(ps, "ACTUAL_END_FIELD"));
    let point_frames = ps.get("POINT", "FRAMES").and_then(|p| p.as_count());
    let claimed = match (actual, point_frames) {
        (Some((s, e)), _) if e >= s && s > 0 => {
            first_frame = s;
            (e - s) as usize + 1
        }
        (_, Some(pf)) if pf > 65535 && pf > header_frames => pf,
        _ => header_frames,
    };
    let fb = Layout::frame_bytes(n_points, apf, storage)
        .ok_or_else(|| Error::invalid(F, "frame size overflows"))?;
    let available = bytes
        .len()
        .saturating_sub(offset)
        .checked_div(fb)
        .unwrap_or(claimed);
    let frames = claimed.min(available);
    if frames < claimed {
        warnings.push(format!(
            "{claimed} frames claimed, the data section holds {available}; clipped"
        ));
    }

    // Labels and counts a lying header cannot inflate: with no frame of data, keep only
    // the points/channels that the parameters describe.
    let labels = numbered_strings(ps, "POINT", "LABELS");
    let descriptions = numbered_strings(ps, "POINT", "DESCRIPTIONS");
    if frames == 0 && fb > 0 {
        n_points = n_points.min(labels.len());
        let an = numbered_strings(ps, "ANALOG", "LABELS").len();
        channels = channels.min(an);
    }
    // Per-point and per-channel metadata (labels, descriptions, units) must stay within
    // a small multiple of the file, whatever the counts claim.
    let meta = n_points
        .saturating_mul(48)
        .saturating_add(channels.saturating_mul(72));
    if meta > bytes.len().saturating_mul(4) + 65536 {
        return Err(Error::invalid(
            F,
            format!(
                "{n_points} points and {channels} analog channels claimed, far more than a file of {} bytes can describe",
                bytes.len()
            ),
        ));
    }
    if labels.is_empty() && n_points > 0 {
        warnings.push("POINT:LABELS missing; labels left empty".into());
    }

    // Analog scaling. Without ANALOG:FORMAT the samples are signed, unless a float file
    // stores 16-bit values beyond the signed range: then they come from an offset-binary
    // converter and are unsigned (the c3d.org guide's exception), and so is OFFSET.
    let format = ps.strings("ANALOG", "FORMAT");
    let unsigned = match format.first() {
        Some(f) => f.trim().eq_ignore_ascii_case("UNSIGNED"),
        None => {
            let wide = storage == Storage::Float
                && channels > 0
                && data::analog_exceeds_i16(
                    bytes,
                    &Layout {
                        offset,
                        frames,
                        points: n_points,
                        analog_per_frame: apf,
                        storage,
                    },
                    codec,
                    channels * spf,
                );
            if wide {
                warnings.push(
                    "ANALOG:FORMAT missing and analog samples beyond 32,767: read as UNSIGNED"
                        .into(),
                );
            }
            wide
        }
    };
    let gen_scale = ps
        .get("ANALOG", "GEN_SCALE")
        .and_then(|p| p.as_f64())
        .filter(|g| g.is_finite())
        .unwrap_or(1.0);
    let scales = numbered_numbers(ps, "ANALOG", "SCALE", false);
    let offsets = numbered_numbers(ps, "ANALOG", "OFFSET", unsigned);
    let scaling = AnalogScaling {
        channels,
        samples_per_frame: spf,
        offsets: (0..channels)
            .map(|c| offsets.get(c).copied().unwrap_or(0.0))
            .collect(),
        scales: (0..channels)
            .map(|c| scales.get(c).copied().unwrap_or(1.0) * gen_scale)
            .collect(),
        unsigned,
    };
    let layout = Layout {
        offset,
        frames,
        points: n_points,
        analog_per_frame: apf,
        storage,
    };
    let mut dec = data::decode(bytes, &layout, codec, point_scale, &scaling);
    if n_points < header.points as usize {
        // Only possible with no frames: shapes follow n_points.
        dec.points = ndarray::Array3::from_elem((frames, n_points, 3), f32::NAN);
        dec.residuals = ndarray::Array2::from_elem((frames, n_points), -1.0);
        dec.masks = ndarray::Array2::zeros((frames, n_points));
    }

    let rate = ps
        .get("POINT", "RATE")
        .and_then(|p| p.as_f64())
        .filter(|r| r.is_finite() && *r > 0.0)
        .unwrap_or_else(|| {
            warnings.push("POINT:RATE missing; header rate used".into());
            let h = header.rate as f64;
            if h.is_finite() && h > 0.0 {
                h
            } else {
                0.0
            }
        });
    // ANALOG:RATE must be POINT:RATE x the samples per frame the layout has; a file that
    // says otherwise (1,000 Hz beside 60 Hz x 17) is read by its layout.
    let layout_rate = rate * spf as f64;
    let analog_rate = match ps
        .get("ANALOG", "RATE")
        .and_then(|p| p.as_f64())
        .filter(|r| r.is_finite() && *r > 0.0)
    {
        Some(r) if channels == 0 || (r - layout_rate).abs() <= 1e-6 * layout_rate => r,
        Some(r) => {
            warnings.push(format!(
                "ANALOG:RATE {r} is not POINT:RATE {rate} x {spf} samples per frame; {layout_rate} used"
            ));
            layout_rate
        }
        None => layout_rate,
    };
    let units = ps
        .strings("POINT", "UNITS")
        .into_iter()
        .next()
        .unwrap_or_else(|| "mm".to_string());
    let fit = |mut v: Vec<String>, n: usize| {
        v.truncate(n);
        v.resize(n, String::new());
        v
    };
    let analog = if channels == 0 {
        AnalogData {
            rate: analog_rate,
            ..AnalogData::default()
        }
    } else {
        AnalogData {
            labels: fit(numbered_strings(ps, "ANALOG", "LABELS"), channels),
            descriptions: fit(numbered_strings(ps, "ANALOG", "DESCRIPTIONS"), channels),
            units: fit(numbered_strings(ps, "ANALOG", "UNITS"), channels),
            rate: analog_rate,
            data: dec.analog,
        }
    };
    let events = events::decode(ps, &header.events);
    let info = C3dInfo {
        processor,
        storage,
        point_scale,
        max_gap: header.max_gap,
        analog_samples_per_frame: spf,
        analog_format: if unsigned {
            AnalogFormat::Unsigned
        } else {
            AnalogFormat::Signed
        },
        header_events: header.events.clone(),
        param_blocks,
        data_start,
        frames_claimed: claimed,
        coded_gaps: dec.coded_gaps,
        warnings,
    };
    Ok(Trial {
        points: dec.points,
        residuals: dec.residuals,
        camera_masks: dec.masks,
        labels: fit(labels, n_points),
        descriptions: fit(descriptions, n_points),
        units,
        rate,
        first_frame,
        analog,
        events,
        parameters,
        extra: FormatExtra::C3d(info),
    })
}

/// Some writers (MotionMonitor) put the analog channel count in header word 3, which is
/// the analog values per frame (channels x samples per frame). Returns the values per
/// frame to use when word 3 equals ANALOG:USED, word 10 says more than one sample per
/// frame, and only that layout fills the data section: `header frames x frame size`
/// with `used x word 10` values per frame ends within the last 512-byte block.
fn channel_count_in_word_3(
    header: &Header,
    used: Option<usize>,
    points: usize,
    storage: Storage,
    frames: usize,
    data_bytes: usize,
) -> Option<usize> {
    let (apf, spf) = (header.analog_per_frame as usize, header.analog_spf as usize);
    if spf < 2 || apf == 0 || used != Some(apf) || frames == 0 {
        return None;
    }
    let wide = apf.checked_mul(spf).filter(|w| *w <= 65535)?;
    let need = Layout::frame_bytes(points, wide, storage)?.checked_mul(frames)?;
    (need <= data_bytes && data_bytes - need < 512).then_some(wide)
}

/// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD: two 16-bit words, low then high.
fn actual_field(ps: &Parameters, name: &str) -> Option<u32> {
    let p = ps.get("TRIAL", name)?;
    match &p.value {
        ParamValue::Int(v) if !v.is_empty() => {
            let lo = v[0] as u16 as u32;
            let hi = v.get(1).map(|h| *h as u16 as u32).unwrap_or(0);
            Some(lo | (hi << 16))
        }
        _ => {
            let v = p.as_f64s()?;
            let x = *v.first()?;
            (0.0..4.3e9).contains(&x).then_some(x as u32)
        }
    }
}

/// `NAME`, `NAME2`, `NAME3`, ... concatenated (the continuation convention for more than
/// 255 entries).
pub(crate) fn numbered_strings(ps: &Parameters, group: &str, name: &str) -> Vec<String> {
    let mut out = ps.strings(group, name);
    for k in 2.. {
        let Some(p) = ps.get(group, &format!("{name}{k}")) else {
            break;
        };
        out.extend(p.as_strings().unwrap_or_default());
    }
    out
}

/// Numeric `NAME`, `NAME2`, ... concatenated; 16-bit integers read as unsigned when
/// `unsigned`.
fn numbered_numbers(ps: &Parameters, group: &str, name: &str, unsigned: bool) -> Vec<f64> {
    let conv = |p: &crate::params::Parameter| -> Vec<f64> {
        match &p.value {
            ParamValue::Int(v) if unsigned => v.iter().map(|x| *x as u16 as f64).collect(),
            _ => p.as_f64s().unwrap_or_default(),
        }
    };
    let mut out = ps.get(group, name).map(conv).unwrap_or_default();
    for k in 2.. {
        let Some(p) = ps.get(group, &format!("{name}{k}")) else {
            break;
        };
        out.extend(conv(p));
    }
    out
}
