//! The C3D writer.

use super::data::{self, EncodeSpec, Layout};
use super::floats::Codec;
use super::header::Header;
use super::params::strings_param;
use super::{events, params, C3dInfo, Storage, WriteOptions};
use crate::frames::{check_frame, FrameSamples, Frames};
use crate::params::{Parameter, Parameters};
use crate::trial::FormatExtra;
use crate::{Error, Result, Trial};

const F: &str = "C3D";

/// Serialises a trial as C3D (see the [module docs](super) for what is updated and what
/// is kept).
///
/// Fails with [`Error::Invalid`] when the trial breaks its shape invariants, its analog
/// sample count is not a whole number of samples per frame, or a kept parameter cannot be
/// encoded; with [`Error::Unsupported`] when a count exceeds what C3D can store (more
/// than 65,535 points or analog values per frame, a parameter section of more than 255
/// blocks).
pub fn to_bytes(trial: &Trial, opts: &WriteOptions) -> Result<Vec<u8>> {
    trial.validate()?;
    let fb = Layout::frame_bytes(
        trial.n_points(),
        trial.analog.channels() * trial.analog.samples() / trial.frames().max(1),
        opts.storage,
    )
    .unwrap_or(0);
    let mut out = Vec::with_capacity(trial.frames().saturating_mul(fb).saturating_add(32 * 1024));
    write(trial, opts, &mut out)?;
    Ok(out)
}

/// Writes the C3D file of `src` to `w`, frame by frame: the same bytes as [`to_bytes`] of
/// the trial `src` gives ([`Trial::from_frames`]), without that trial or the file in
/// memory (the data section goes out in blocks of about 64 KB; a source is visited twice
/// when the point scale must be derived from its samples). Fails as [`to_bytes`] does,
/// with [`Error::Invalid`] when a frame does not hold one sample per point, and with the
/// writer's I/O errors.
pub fn write(
    src: &(impl Frames + ?Sized),
    opts: &WriteOptions,
    w: &mut dyn std::io::Write,
) -> Result<()> {
    let trial = src.info();
    if trial.descriptions.len() != trial.labels.len() {
        return Err(Error::invalid(
            "trial",
            format!(
                "{} labels / {} descriptions",
                trial.labels.len(),
                trial.descriptions.len()
            ),
        ));
    }
    let a = trial.analog;
    if a.labels.len() != a.channels()
        || a.units.len() != a.channels()
        || a.descriptions.len() != a.channels()
    {
        return Err(Error::invalid(
            "trial",
            format!("analog metadata does not match {} channels", a.channels()),
        ));
    }
    let info: Option<&C3dInfo> = match trial.extra {
        FormatExtra::C3d(i) => Some(i),
        _ => None,
    };
    let codec = Codec::new(opts.processor);
    let (nf, np) = (src.frames(), trial.points());
    let too_many = |what: &str, n: usize| Error::Unsupported {
        format: F,
        reason: format!("{n} {what} (at most 65,535)"),
    };
    if np > 65535 {
        return Err(too_many("points", np));
    }

    // Point scale.
    let src_scale = info
        .map(|i| i.point_scale)
        .filter(|s| s.is_finite() && *s > 0.0);
    // The largest coordinate and residual, when the scale depends on them.
    let (max_abs, max_res) = match (opts.storage, src_scale) {
        (Storage::Float, Some(_)) => (0.0, 0.0),
        _ => {
            let (mut max_abs, mut max_res) = (0.0f32, 0.0f32);
            src.for_each_frame(&mut |f, s| {
                check_frame(f, nf, np, &s)?;
                max_abs = s
                    .points
                    .iter()
                    .filter(|v| v.is_finite())
                    .fold(max_abs, |m, v| m.max(v.abs()));
                max_res = s
                    .residuals
                    .iter()
                    .filter(|v| v.is_finite())
                    .fold(max_res, |m, v| m.max(*v));
                Ok(())
            })?;
            (max_abs, max_res)
        }
    };
    let scale = match opts.storage {
        Storage::Float => src_scale.unwrap_or(if max_res > 0.0 { max_res / 255.0 } else { 0.1 }),
        Storage::Integer => match src_scale {
            Some(s) if max_abs / s <= 32767.0 => s,
            _ if max_abs > 0.0 => max_abs / 32000.0,
            _ => 0.1,
        },
    };

    // Analog layout.
    let nc = trial.analog.channels();
    let ns = trial.analog.samples();
    let spf = if nc == 0 {
        no_analog_samples_per_frame(trial.rate, trial.analog.rate)
    } else if nf == 0 {
        if ns > 0 {
            return Err(Error::invalid(
                F,
                format!("{ns} analog samples in a trial of 0 frames"),
            ));
        }
        info.map(|i| i.analog_samples_per_frame).unwrap_or(1).max(1)
    } else {
        if !ns.is_multiple_of(nf) {
            return Err(Error::invalid(
                F,
                format!("{ns} analog samples is not a whole number per frame ({nf} frames)"),
            ));
        }
        ns / nf
    };
    let apf = nc * spf;
    if apf > 65535 {
        return Err(too_many("analog values per frame", apf));
    }
    let analog_scales: Vec<f32> = match opts.storage {
        Storage::Float => vec![1.0; nc],
        Storage::Integer => (0..nc)
            .map(|c| {
                let m = trial
                    .analog
                    .data
                    .column(c)
                    .iter()
                    .filter(|v| v.is_finite())
                    .fold(0.0f32, |m, v| m.max(v.abs()));
                if m > 0.0 {
                    m / 32000.0
                } else {
                    1.0
                }
            })
            .collect(),
    };

    let point_rate = point_rate_param(trial.rate, spf);

    // Parameters.
    let mut ps = trial.parameters.clone();
    let header_events = match info {
        Some(i) if events::decode(&ps, &i.header_events) == trial.events => i.header_events.clone(),
        None if trial.events.is_empty() && events::decode(&ps, &[]).is_empty() => Vec::new(),
        _ => events::encode(&mut ps, trial.events),
    };
    let signed_scale = match opts.storage {
        Storage::Float => -scale,
        Storage::Integer => scale,
    };
    ps.set("POINT", count_param("USED", np));
    ps.set("POINT", Parameter::floats("SCALE", &[signed_scale], true));
    ps.set("POINT", Parameter::floats("RATE", &[point_rate], true));
    ps.set(
        "POINT",
        // Beyond 16 bits: -1 (as ezc3d writes; strict readers demand an integer), the true
        // range being in TRIAL:ACTUAL_START_FIELD/END_FIELD.
        if nf <= 65535 {
            count_param("FRAMES", nf)
        } else {
            Parameter::ints("FRAMES", &[-1], true)
        },
    );
    ps.set("POINT", strings_param("UNITS", &[trial.units.to_string()]));
    set_numbered_strings(&mut ps, "POINT", "LABELS", trial.labels);
    set_numbered_strings(&mut ps, "POINT", "DESCRIPTIONS", trial.descriptions);

    // Header word 10 and ANALOG:RATE agree even with no channels (py-c3d checks word
    // 10 == ANALOG:RATE / POINT:RATE): both 0, or the rate a whole multiple. ANALOG:RATE
    // is what the layout says, POINT:RATE x samples per frame: readers
    // decode by it (a trial whose analog rate disagrees, as a file that said 1,000 Hz
    // beside 60 Hz x 17, is written with the rate its samples have).
    let analog_rate = analog_rate_param(point_rate, spf);
    ps.set("ANALOG", count_param("USED", nc));
    set_numbered_strings(&mut ps, "ANALOG", "LABELS", &a.labels);
    set_numbered_strings(&mut ps, "ANALOG", "DESCRIPTIONS", &a.descriptions);
    set_numbered_strings(&mut ps, "ANALOG", "UNITS", &a.units);
    set_numbered(&mut ps, "ANALOG", "SCALE", &analog_scales, |n, v| {
        Parameter::floats(n, v, false)
    });
    set_numbered(&mut ps, "ANALOG", "OFFSET", &vec![0i16; nc], |n, v| {
        Parameter::ints(n, v, false)
    });
    ps.set("ANALOG", Parameter::floats("GEN_SCALE", &[1.0], true));
    ps.set("ANALOG", Parameter::floats("RATE", &[analog_rate], true));
    ps.set("ANALOG", strings_param("FORMAT", &["SIGNED".to_string()]));

    let first = if nf == 0 {
        trial.first_frame.max(1)
    } else {
        trial.first_frame
    };
    let last = (first as u64 + nf as u64).saturating_sub(1);
    let has_actual = ps.get("TRIAL", "ACTUAL_START_FIELD").is_some()
        || ps.get("TRIAL", "ACTUAL_END_FIELD").is_some();
    if last > 65535 || first > 65535 || has_actual {
        let words = |v: u64| {
            let v = v.min(u32::MAX as u64) as u32;
            [(v & 0xffff) as u16 as i16, (v >> 16) as u16 as i16]
        };
        ps.set(
            "TRIAL",
            Parameter::ints("ACTUAL_START_FIELD", &words(first as u64), false),
        );
        ps.set(
            "TRIAL",
            Parameter::ints("ACTUAL_END_FIELD", &words(last), false),
        );
    }

    // Serialise twice: DATA_START depends on the section's size, not its value's.
    ps.set("POINT", count_param("DATA_START", 0));
    let blocks = params::serialise(&ps, codec)?.len() / 512;
    let data_start = 2 + blocks;
    if data_start > 65535 {
        return Err(too_many("blocks before the data", data_start));
    }
    ps.set("POINT", count_param("DATA_START", data_start));
    let psec = params::serialise(&ps, codec)?;

    let header = Header {
        param_block: 2,
        points: np as u16,
        analog_per_frame: apf as u16,
        first_frame: first.min(65535) as u16,
        last_frame: last.min(65535) as u16,
        max_gap: info.map(|i| i.max_gap).unwrap_or(0),
        scale: signed_scale,
        data_start: data_start as u16,
        analog_spf: spf as u16,
        rate: point_rate,
        events: header_events,
    };
    let fb = Layout::frame_bytes(np, apf, opts.storage).unwrap_or(0);
    let mut out = Vec::with_capacity(BLOCK.max(512 + psec.len()) + fb);
    out.extend_from_slice(&header.to_bytes(codec));
    out.extend_from_slice(&psec);
    let spec = EncodeSpec {
        storage: opts.storage,
        point_scale: scale,
        samples_per_frame: spf,
        analog_scales: &analog_scales,
    };
    let ana = a.data.as_standard_layout();
    let Some(ana) = ana.as_slice() else {
        return Err(Error::invalid(F, "analog samples not contiguous"));
    };
    let mut written = 0usize;
    src.for_each_frame(&mut |f, s: FrameSamples<'_>| {
        check_frame(f, nf, np, &s)?;
        let block = ana.get(f * spf * nc..(f + 1) * spf * nc).unwrap_or(&[]);
        data::encode_frame(&mut out, &s, block, &spec, codec);
        if out.len() >= BLOCK {
            w.write_all(&out)?;
            written += out.len();
            out.clear();
        }
        Ok(())
    })?;
    // Pad to whole blocks, except past 65,535 frames: readers that cannot use
    // TRIAL:ACTUAL_* (ezc3d) count frames from the file size there.
    if nf <= 65535 {
        let total = written + out.len();
        out.resize(out.len() + (total.div_ceil(512) * 512 - total), 0);
    }
    w.write_all(&out)?;
    Ok(())
}

/// Bytes of the data section [`write`] encodes before handing them to the writer.
const BLOCK: usize = 64 * 1024;

/// Header word 10 of a trial without analog channels: the analog rate's whole multiple
/// of the point rate when it is one (Vicon's older exports write 1 with ANALOG:RATE =
/// POINT:RATE), else 0 with ANALOG:RATE 0 (Vicon Nexus, and every trial that never had
/// analog data: generated, TRC, TDF).
fn no_analog_samples_per_frame(rate: f64, analog_rate: f64) -> usize {
    if !(rate > 0.0 && analog_rate > 0.0 && rate.is_finite() && analog_rate.is_finite()) {
        return 0;
    }
    let ratio = analog_rate / rate;
    if (1.0..=65535.0).contains(&ratio) && (ratio - ratio.round()).abs() < 1e-6 {
        ratio.round() as usize
    } else {
        0
    }
}

/// POINT:RATE (and the header's rate) as stored: `rate` as an `f32`, or, when `spf`
/// times it is not an exact `f32`, the nearest `f32` (a few units in the last place
/// away, at most 128) whose product with `spf` is. py-c3d demands that ANALOG:RATE /
/// POINT:RATE equal header word 10 exactly, which no ANALOG:RATE can meet otherwise
/// (60.003288 Hz x 3).
fn point_rate_param(rate: f64, spf: usize) -> f32 {
    let r = rate as f32;
    let exact = |c: f32| {
        let product = c as f64 * spf as f64;
        (product as f32) as f64 == product
    };
    if spf <= 1 || !r.is_finite() || r <= 0.0 || exact(r) {
        return r;
    }
    for k in 1..=128u32 {
        for c in [r.to_bits() + k, r.to_bits() - k].map(f32::from_bits) {
            if exact(c) {
                return c;
            }
        }
    }
    r
}

/// ANALOG:RATE as stored: POINT:RATE x `spf` as an `f32`, raised by units in the last
/// place should it fall below: readers derive the samples per frame from ANALOG:RATE /
/// POINT:RATE, and ezc3d truncates the quotient (2.9999999 reads as 2 samples per frame).
/// With [`point_rate_param`]'s rate the product is exact and nothing is raised.
fn analog_rate_param(point_rate: f32, spf: usize) -> f32 {
    let mut r = (point_rate as f64 * spf as f64) as f32;
    if spf == 0 || !r.is_finite() || !point_rate.is_finite() || point_rate <= 0.0 {
        return r;
    }
    let spf = spf as f64;
    for _ in 0..4 {
        if r as f64 / point_rate as f64 >= spf && r / point_rate >= spf as f32 {
            break;
        }
        r = f32::from_bits(r.to_bits() + 1);
    }
    r
}

/// A count stored as a 16-bit integer (values above 32,767 keep their unsigned bits).
fn count_param(name: &str, n: usize) -> Parameter {
    Parameter::ints(name, &[n.min(65535) as u16 as i16], true)
}

/// Writes `values` as `NAME` (first 255), `NAME2` (next 255), ... and removes stale
/// continuations.
fn set_numbered_strings(ps: &mut Parameters, group: &str, name: &str, values: &[String]) {
    set_numbered(ps, group, name, values, strings_param);
}

fn set_numbered<T: Clone>(
    ps: &mut Parameters,
    group: &str,
    name: &str,
    values: &[T],
    make: impl Fn(&str, &[T]) -> Parameter,
) {
    let chunks: Vec<&[T]> = if values.is_empty() {
        vec![values]
    } else {
        values.chunks(255).collect()
    };
    for (k, c) in chunks.iter().enumerate() {
        let n = if k == 0 {
            name.to_string()
        } else {
            format!("{name}{}", k + 1)
        };
        ps.set(group, make(&n, c));
    }
    let mut k = chunks.len() + 1;
    while ps.remove(group, &format!("{name}{k}")) {
        k += 1;
    }
}
