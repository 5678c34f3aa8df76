//! The data section: point samples (coordinates and residual word) and analog samples.

use ndarray::{Array2, Array3};

use super::floats::Codec;
use super::Storage;

/// One past the largest 16-bit residual word. A float residual word from 32,768 to 65,535
/// is a 16-bit word with its sign bit set, stored unsigned (Vicon's gap: -1 as 65535.0):
/// it is kept as stored (camera mask bit 7 set) and [`crate::Trial::hide_coded_gaps`]
/// treats it as a gap. Larger values are not 16-bit words at all (some writers put an
/// integer word's bytes there).
const WORD_END: f32 = 65536.0;

/// How the data section is laid out.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    /// Byte offset of the first frame.
    pub offset: usize,
    /// Frames to decode (already clipped to the bytes present).
    pub frames: usize,
    /// Points per frame (header word 2).
    pub points: usize,
    /// Analog values per frame (header word 3).
    pub analog_per_frame: usize,
    /// Integer or float.
    pub storage: Storage,
}

impl Layout {
    /// Bytes per stored value.
    pub fn value_size(storage: Storage) -> usize {
        match storage {
            Storage::Integer => 2,
            Storage::Float => 4,
        }
    }

    /// Bytes of one frame, or `None` on overflow.
    pub fn frame_bytes(points: usize, analog_per_frame: usize, storage: Storage) -> Option<usize> {
        points
            .checked_mul(4)?
            .checked_add(analog_per_frame)?
            .checked_mul(Self::value_size(storage))
    }
}

/// How to turn stored analog values into physical values:
/// `(raw - offset[c]) * scale[c]` (scale includes GEN_SCALE).
#[derive(Debug, Clone, Default)]
pub struct AnalogScaling {
    /// Channels decoded (the first `channels` of each sample).
    pub channels: usize,
    /// Samples per channel per point frame.
    pub samples_per_frame: usize,
    /// Per-channel offsets.
    pub offsets: Vec<f64>,
    /// Per-channel scales times GEN_SCALE.
    pub scales: Vec<f64>,
    /// Integer samples are unsigned.
    pub unsigned: bool,
}

/// Decoded samples.
pub struct Decoded {
    /// frames x points x 3, NaN = missing.
    pub points: Array3<f32>,
    /// frames x points, -1 = missing.
    pub residuals: Array2<f32>,
    /// frames x points.
    pub masks: Array2<u8>,
    /// (frames x samples per frame) x channels.
    pub analog: Array2<f32>,
    /// Samples kept as stored that code a gap by value: at (0,0,0), or with a float
    /// residual word whose sign bit is set (see [`crate::Trial::is_coded_gap`]).
    pub coded_gaps: usize,
}

/// Decodes `layout.frames` frames. The caller guarantees that
/// `layout.offset + layout.frames * frame_bytes <= bytes.len()`; should it not hold, the
/// frames past the end are left missing (no panic).
pub fn decode(
    bytes: &[u8],
    layout: &Layout,
    codec: Codec,
    point_scale: f32,
    analog: &AnalogScaling,
) -> Decoded {
    let (nf, np) = (layout.frames, layout.points);
    let mut points = Array3::from_elem((nf, np, 3), f32::NAN);
    let mut residuals = Array2::from_elem((nf, np), -1.0f32);
    let mut masks = Array2::zeros((nf, np));
    let nc = analog.channels;
    let spf = if nc == 0 { 0 } else { analog.samples_per_frame };
    let mut an = Array2::zeros((nf * spf, nc));
    let mut coded_gaps = 0usize;
    let vs = Layout::value_size(layout.storage);
    let fb = Layout::frame_bytes(np, layout.analog_per_frame, layout.storage).unwrap_or(0);
    let res_scale = point_scale.abs();
    for f in 0..nf {
        let Some(frame) = f
            .checked_mul(fb)
            .and_then(|o| o.checked_add(layout.offset))
            .and_then(|o| bytes.get(o..o.checked_add(fb)?))
        else {
            break;
        };
        let (pbytes, abytes) = frame.split_at(np * 4 * vs);
        match layout.storage {
            Storage::Integer => {
                for (p, c) in pbytes.chunks_exact(8).enumerate() {
                    let x = codec.u16_from([c[0], c[1]]) as i16;
                    let y = codec.u16_from([c[2], c[3]]) as i16;
                    let z = codec.u16_from([c[4], c[5]]) as i16;
                    let w = codec.u16_from([c[6], c[7]]) as i16;
                    if w < 0 {
                        continue;
                    }
                    if x == 0 && y == 0 && z == 0 {
                        coded_gaps += 1;
                    }
                    points[[f, p, 0]] = x as f32 * point_scale;
                    points[[f, p, 1]] = y as f32 * point_scale;
                    points[[f, p, 2]] = z as f32 * point_scale;
                    residuals[[f, p]] = (w & 0xff) as f32 * res_scale;
                    masks[[f, p]] = (w >> 8) as u8;
                }
            }
            Storage::Float => {
                for (p, c) in pbytes.chunks_exact(16).enumerate() {
                    let x = codec.f32_from([c[0], c[1], c[2], c[3]]);
                    let y = codec.f32_from([c[4], c[5], c[6], c[7]]);
                    let z = codec.f32_from([c[8], c[9], c[10], c[11]]);
                    let w = codec.f32_from([c[12], c[13], c[14], c[15]]);
                    // The float holds the 16-bit residual word: negative is a gap (the
                    // specification's, and the peers'). A word stored unsigned with its
                    // sign bit set (65535.0) and a sample at the origin are kept as
                    // stored, so that a conversion writes them back unchanged.
                    if w.is_nan() || w < 0.0 || !(x.is_finite() && y.is_finite() && z.is_finite()) {
                        continue;
                    }
                    // Beyond 16 bits the float is not a word at all: some writers put the
                    // integer word's bytes in the slot (00 7F 00 7F: word 0x7F00). Take
                    // the low 16 bits of its bit pattern, without the sign bit.
                    let word = if w < WORD_END {
                        w as u32
                    } else {
                        w.to_bits() & 0x7fff
                    };
                    if word >= 0x8000 || (x == 0.0 && y == 0.0 && z == 0.0) {
                        coded_gaps += 1;
                    }
                    points[[f, p, 0]] = x;
                    points[[f, p, 1]] = y;
                    points[[f, p, 2]] = z;
                    residuals[[f, p]] = (word & 0xff) as f32 * res_scale;
                    masks[[f, p]] = ((word >> 8) & 0xff) as u8;
                }
            }
        }
        if nc == 0 {
            continue;
        }
        for s in 0..spf {
            let row = f * spf + s;
            for c in 0..nc {
                let i = (s * nc + c) * vs;
                let Some(b) = abytes.get(i..i + vs) else {
                    break;
                };
                let raw = match layout.storage {
                    Storage::Integer => {
                        let u = codec.u16_from([b[0], b[1]]);
                        if analog.unsigned {
                            u as f64
                        } else {
                            u as i16 as f64
                        }
                    }
                    Storage::Float => codec.f32_from([b[0], b[1], b[2], b[3]]) as f64,
                };
                let off = analog.offsets.get(c).copied().unwrap_or(0.0);
                let sc = analog.scales.get(c).copied().unwrap_or(1.0);
                an[[row, c]] = ((raw - off) * sc) as f32;
            }
        }
    }
    Decoded {
        points,
        residuals,
        masks,
        analog: an,
        coded_gaps,
    }
}

/// Whether any float analog value of the first `values_per_frame` of each frame lies
/// beyond the signed 16-bit range (above 32,767), the mark of unsigned (offset-binary)
/// samples stored as floats. Stops at the first such value.
pub fn analog_exceeds_i16(
    bytes: &[u8],
    layout: &Layout,
    codec: Codec,
    values_per_frame: usize,
) -> bool {
    let Some(fb) = Layout::frame_bytes(layout.points, layout.analog_per_frame, layout.storage)
    else {
        return false;
    };
    let point_bytes = layout.points * 4 * Layout::value_size(layout.storage);
    (0..layout.frames).any(|f| {
        let start = layout.offset + f * fb + point_bytes;
        bytes
            .get(start..start + values_per_frame.min(layout.analog_per_frame) * 4)
            .is_some_and(|a| {
                a.chunks_exact(4)
                    .any(|c| codec.f32_from([c[0], c[1], c[2], c[3]]) > 32767.0)
            })
    })
}

/// What the encoder writes.
pub struct EncodeSpec<'a> {
    /// Storage.
    pub storage: Storage,
    /// |POINT:SCALE|: integer coordinates are value / scale, residual bytes residual / scale.
    pub point_scale: f32,
    /// Analog samples per point frame (0 when there are no channels).
    pub samples_per_frame: usize,
    /// Per-channel divisor of integer analog values (ignored for float storage).
    pub analog_scales: &'a [f32],
}

/// Appends one frame of the data section: its point samples (see [`FrameSamples`]) and
/// `analog`, its `samples_per_frame` x channels analog values (sample-major; empty
/// without channels).
pub fn encode_frame(
    out: &mut Vec<u8>,
    samples: &crate::FrameSamples<'_>,
    analog: &[f32],
    spec: &EncodeSpec<'_>,
    codec: Codec,
) {
    let s = spec.point_scale;
    let inv_s = 1.0 / s;
    let (fp, fr, fc) = (samples.points, samples.residuals, samples.camera_masks);
    for ((xyz, &r), &mask) in fp.chunks_exact(3).zip(fr).zip(fc) {
        let (x, y, z) = (xyz[0], xyz[1], xyz[2]);
        let valid = x.is_finite() && y.is_finite() && z.is_finite() && r >= 0.0;
        let byte = if valid {
            (r / s).round().clamp(0.0, 255.0) as u32
        } else {
            0
        };
        let mask = mask as u32;
        match spec.storage {
            Storage::Float => {
                let w = if valid {
                    [x, y, z, ((mask << 8) | byte) as f32]
                } else {
                    [0.0, 0.0, 0.0, -1.0]
                };
                for v in w {
                    out.extend_from_slice(&codec.f32_bytes(v));
                }
            }
            Storage::Integer => {
                let w = if valid {
                    [
                        quantise(x * inv_s),
                        quantise(y * inv_s),
                        quantise(z * inv_s),
                        (((mask & 0x7f) << 8) | byte) as i16,
                    ]
                } else {
                    [0, 0, 0, -1]
                };
                for v in w {
                    out.extend_from_slice(&codec.u16_bytes(v as u16));
                }
            }
        }
    }
    match spec.storage {
        Storage::Float => {
            for v in analog {
                out.extend_from_slice(&codec.f32_bytes(*v));
            }
        }
        Storage::Integer => {
            let nc = analog
                .len()
                .checked_div(spec.samples_per_frame)
                .unwrap_or(0);
            for (i, v) in analog.iter().enumerate() {
                let d = spec
                    .analog_scales
                    .get(i % nc.max(1))
                    .copied()
                    .unwrap_or(1.0);
                let q = if v.is_finite() { quantise(v / d) } else { 0 };
                out.extend_from_slice(&codec.u16_bytes(q as u16));
            }
        }
    }
}

/// Rounds to the nearest 16-bit integer, saturating.
#[inline]
fn quantise(v: f32) -> i16 {
    v.round().clamp(-32768.0, 32767.0) as i16
}
