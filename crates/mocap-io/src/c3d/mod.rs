//! C3D reading and writing (c3d.org), after the specification and the behaviour of ezc3d
//! and BTK.
//!
//! # Reading
//! [`read`] accepts the three processor types ([`Processor`]), integer and float storage
//! (sign of POINT:SCALE), analog data with per-channel OFFSET/SCALE and GEN_SCALE
//! (ANALOG:FORMAT signed or unsigned), header and EVENT-group events,
//! POINT:LABELS2/DESCRIPTIONS2 (and further numbered continuations) for more than 255
//! points, and trials of more than 65,535 frames (TRIAL:ACTUAL_START_FIELD /
//! ACTUAL_END_FIELD, POINT:FRAMES stored as a float).
//!
//! It is lenient where files in the wild are broken, and records what it did in
//! [`C3dInfo::warnings`]:
//! - the parameter section is walked record by record up to the end of the file, whatever
//!   its block count says; a "next" offset of zero or pointing backwards, a zero name
//!   length or group id, an unknown type code or a record running past the end of the
//!   file ends it cleanly;
//! - repeated groups and parameters are kept (in file order) so that a round trip
//!   rewrites them; parameters whose group never appears go into a group named
//!   `UNNAMED<id>`;
//! - missing "mandatory" parameters are derived from the header or treated as empty;
//! - counts may be stored as any numeric type;
//! - the frame count is the parameter section's (TRIAL:ACTUAL_*, a POINT:FRAMES beyond
//!   the header's 16-bit range) or the header's, clipped to the frames the data block
//!   actually holds, so that no allocation exceeds what the file's bytes can fill.
//!
//! Missing samples: a sample is missing when its residual word is negative or a
//! coordinate is not finite (the specification's rule, and the one ezc3d and py-c3d
//! follow); it is NaN in [`Trial::points`](crate::Trial::points) with residual -1. Two kinds of samples that
//! files store as data but that mean a gap are kept exactly as stored, so that a
//! conversion writes them back unchanged: samples at (0, 0, 0) (some writers mark gaps
//! that way), and float residual words from 32,768 to 65,535 (the word -1 stored
//! unsigned, 65535.0, as Vicon exports do; camera mask bit 7 set). Labelling, evaluation,
//! training export and the dataset analysis treat both as gaps
//! ([`Trial::hide_coded_gaps`](crate::Trial::hide_coded_gaps)); their count is [`C3dInfo::coded_gaps`].
//!
//! # Writing
//! [`to_bytes`] writes Intel float files by default ([`WriteOptions`] selects DEC or MIPS
//! and integer storage). It starts from [`Trial::parameters`](crate::Trial::parameters) and updates only what the
//! trial's data determine: POINT:USED, LABELS(2...), DESCRIPTIONS(2...), UNITS, RATE,
//! FRAMES, SCALE, DATA_START; ANALOG:USED, LABELS, DESCRIPTIONS, SCALE, OFFSET, UNITS,
//! GEN_SCALE, RATE, FORMAT (always written, even with no channels; float files store the
//! scaled values with SCALE 1, OFFSET 0, GEN_SCALE 1 so that values survive exactly);
//! TRIAL:ACTUAL_START_FIELD/END_FIELD when the last frame exceeds 65,535 (or when present);
//! and the EVENT group only when [`Trial::events`](crate::Trial::events) differ from what the parameters
//! already say. Every other group and parameter is written back unchanged, in order. The
//! parameter section starts with the bytes 0x01 0x50 that strict readers demand.

mod data;
mod events;
pub mod floats;
mod header;
mod params;
mod read;
mod write;

pub use read::read;
pub use write::{to_bytes, write};

/// Processor type of a C3D file (parameter section byte 4: 84 Intel, 85 DEC, 86 MIPS).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Processor {
    /// Intel: little-endian, IEEE floats.
    #[default]
    Intel,
    /// DEC: little-endian integers, VAX F floats.
    Dec,
    /// MIPS/SGI: big-endian, IEEE floats.
    Mips,
}

impl Processor {
    /// The code stored in byte 4 of the parameter section.
    pub fn code(self) -> u8 {
        match self {
            Processor::Intel => 84,
            Processor::Dec => 85,
            Processor::Mips => 86,
        }
    }

    /// The processor of a parameter-section code, if known.
    pub fn from_code(code: u8) -> Option<Processor> {
        match code {
            84 => Some(Processor::Intel),
            85 => Some(Processor::Dec),
            86 => Some(Processor::Mips),
            _ => None,
        }
    }

    /// Display name: "Intel", "DEC" or "MIPS".
    pub fn name(self) -> &'static str {
        match self {
            Processor::Intel => "Intel",
            Processor::Dec => "DEC",
            Processor::Mips => "MIPS",
        }
    }
}

/// How points (and analog samples) are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Storage {
    /// 32-bit floats (POINT:SCALE negative).
    #[default]
    Float,
    /// 16-bit integers scaled by POINT:SCALE.
    Integer,
}

/// Whether integer analog samples are signed or unsigned (ANALOG:FORMAT).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AnalogFormat {
    /// Two's complement 16-bit samples ("SIGNED", the default).
    #[default]
    Signed,
    /// Unsigned 16-bit samples ("UNSIGNED").
    Unsigned,
}

/// One event of the header's event section (at most 18).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HeaderEvent {
    /// Time in seconds.
    pub time: f32,
    /// Display flag.
    pub display: bool,
    /// Label (up to 4 characters).
    pub label: String,
}

/// Facts about the C3D file a trial was read from, and what a writer needs to write it
/// back the same way.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct C3dInfo {
    /// Processor type.
    pub processor: Processor,
    /// Point storage.
    pub storage: Storage,
    /// POINT:SCALE (absolute value; 1 when the file's is zero or not finite). Residuals
    /// are the residual word's low byte times this.
    pub point_scale: f32,
    /// Header word 6: maximum interpolation gap.
    pub max_gap: u16,
    /// Analog samples per point frame.
    pub analog_samples_per_frame: usize,
    /// ANALOG:FORMAT of the source file.
    pub analog_format: AnalogFormat,
    /// The header's event section.
    pub header_events: Vec<HeaderEvent>,
    /// Number of parameter blocks the file claimed.
    pub param_blocks: u8,
    /// First block of the data section used by the reader (1-based).
    pub data_start: usize,
    /// Frame count the file's header/parameters claimed (before clipping to the data).
    pub frames_claimed: usize,
    /// Number of samples kept as stored that code a gap by value (at (0,0,0), or a float
    /// residual word with its sign bit set); see [`Trial::is_coded_gap`](crate::Trial::is_coded_gap).
    pub coded_gaps: usize,
    /// What the reader derived, clipped or ignored (missing parameters, lying counts).
    pub warnings: Vec<String>,
}

/// Options of the C3D writer.
#[derive(Debug, Clone, Default)]
pub struct WriteOptions {
    /// Processor type of the written file (default Intel).
    pub processor: Processor,
    /// Storage of points and analog samples (default float). Integer storage quantises:
    /// points to POINT:SCALE (the source's when the data fit, else derived from the
    /// largest coordinate), analog channels to a per-channel ANALOG:SCALE.
    pub storage: Storage,
}

#[cfg(test)]
mod tests;
