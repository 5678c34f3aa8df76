//! BTS TDF: reading the Data3D block, and writing it back into the original file.
//!
//! # The format (after BTK's `btkTDFFileIO.cpp`, and checked on real files)
//! All numbers little-endian.
//!
//! - **File header**, 64 bytes: the 16-byte signature (four `u32`: `0x41604B82`,
//!   `0xCA8411D3`, `0xACB60060`, `0x080C6816`), `u32` version (1), `i32` number of block
//!   entries, then reserved bytes and time stamps.
//! - **Block table**: one 288-byte entry per block from byte 64: `u32` type, `u32` format,
//!   `i32` offset (from the start of the file), `i32` size, then time stamps and a 256-byte
//!   comment. An entry with format 0 is unused.
//! - **Data3D block** (type 5), the only one this module interprets:
//!   an 80-byte header (`i32` frames, `i32` rate in Hz, `f32` start time in seconds,
//!   `i32` tracks, then the calibration volume, rotation and translation as 15 `f32`,
//!   and an `i32` of flags); for formats 1 and 3 the links (`i32` count, 4 reserved
//!   bytes, `count` pairs of `i32` track indices, drawn as sticks by BTS software); then
//!   - formats 1 and 2, *by track*: per track a 256-byte NUL-padded label, `i32` number of
//!     segments, 4 reserved bytes, the segments as (`i32` first frame, `i32` frame count),
//!     then each segment's frames as 3 `f32`. Frames outside every segment are missing.
//!   - formats 3 and 4, *by frame*: all labels (256 bytes each), then frames x tracks x 3
//!     `f32`; a sample of (0, 0, 0) (or any non-finite coordinate) is missing.
//!
//! Every other block (force platforms, EMG, calibration, 2D data, ...) is kept as raw
//! bytes in [`TdfInfo`] and written back unchanged.
//!
//! # EMG
//! The EMG block (type 11), when present, is also decoded into the trial's analog
//! channels (units `V`), whatever its rate (the force-platform data are not decoded).
//! The analog data start at the first 3D frame and stop at the end of the 3D data (EMG
//! samples outside that span stay in the file's EMG block only). An EMG block that
//! cannot be decoded does not fail the read: the analog channels stay empty and
//! [`TdfInfo::analog_error`] says why. The writer never changes the EMG block: edits of
//! `Trial::analog` are not written to TDF.
//!
//! # Units and times
//! BTS stores metres, and the reader keeps them: a trial read here has `units == "m"`.
//! The writer converts from the trial's units (`m`, `cm` or `mm`) to metres. The trial's
//! `first_frame` is `round(start_time * rate) + 1`.
//!
//! # Write-back
//! [`to_bytes`] of a trial read from a TDF replaces only the Data3D block (labels, tracks,
//! frame count, rate, start time) and copies every other byte of the source file — the
//! header, every other block entry and every other block — unchanged; only the offsets
//! of the entries whose blocks follow the Data3D block are shifted when its size changes.
//! A trial whose points, labels, rate and first frame are unchanged is written back as
//! the identical file. A trial that did not come from a TDF becomes a minimal TDF holding
//! only a Data3D block (format 1: by track, no links).
//!
//! # Bad input
//! Every structure is bounds-checked against the bytes present; counts that claim more
//! data than the block holds give an [`crate::Error`]; allocation is bounded by the size
//! of the Data3D block (at most `block size + 65,536` samples are allocated).

mod emg;
mod read;
mod write;

pub use emg::EMG;
pub use read::read;
pub use write::to_bytes;

/// The TDF file signature (four little-endian `u32`).
pub const SIGNATURE: [u32; 4] = [0x41604B82, 0xCA8411D3, 0xACB60060, 0x080C6816];

/// Block type of the Data3D block (3D marker trajectories).
pub const DATA3D: u32 = 5;

/// Size of the file header before the block table.
pub(crate) const HEADER_SIZE: usize = 64;
/// Size of one block-table entry.
pub(crate) const ENTRY_SIZE: usize = 288;
/// Size of the Data3D block header.
pub(crate) const DATA3D_HEADER_SIZE: usize = 80;
/// Size of a track label field.
pub(crate) const LABEL_SIZE: usize = 256;

/// One entry of a TDF block table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TdfBlock {
    /// Block type (5 = Data3D; BTK also names 7 force-platform configuration,
    /// 9 force-platform data, 11 EMG, 12 Force3D).
    pub kind: u32,
    /// Layout of the block (meaning depends on the type; 0 = unused entry).
    pub format: u32,
    /// Offset of the block from the start of the file.
    pub offset: u32,
    /// Size of the block in bytes.
    pub size: u32,
}

impl TdfBlock {
    /// A human-readable name of the block type (BTK's names where known).
    pub fn kind_name(&self) -> String {
        match self.kind {
            5 => "Data3D".into(),
            7 => "PlatformConfig".into(),
            9 => "PlatformData".into(),
            11 => "EMG".into(),
            12 => "Force3D".into(),
            k => format!("type {k}"),
        }
    }

    /// Whether the entry describes a block (format not 0).
    pub fn is_used(&self) -> bool {
        self.format != 0
    }
}

/// A link of the Data3D block: a pair of track indices drawn as a stick.
pub type Link = [i32; 2];

/// Everything a trial read from a TDF keeps so that writing it back loses nothing.
///
/// `source` is the whole source file, byte for byte (header, block table and every block,
/// interpreted or not); `blocks` is its parsed block table; the other fields describe the
/// Data3D block as read.
#[derive(Clone, Default, PartialEq)]
pub struct TdfInfo {
    /// The source file's bytes.
    pub source: Vec<u8>,
    /// The block table, in file order.
    pub blocks: Vec<TdfBlock>,
    /// Index in `blocks` of the Data3D entry, if the file has one.
    pub data3d: Option<usize>,
    /// Data3D format (1, 2: by track; 3, 4: by frame; 1 and 3 carry links).
    pub data3d_format: u32,
    /// Data3D start time in seconds.
    pub start_time: f32,
    /// Data3D links (pairs of track indices).
    pub links: Vec<Link>,
    /// Labels of the Data3D tracks as read (the links refer to them).
    pub track_labels: Vec<String>,
    /// Why the EMG block could not be decoded into the trial's analog channels, if it
    /// could not (the trial is still read; the block is still kept byte for byte).
    pub analog_error: Option<String>,
}

impl std::fmt::Debug for TdfInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TdfInfo")
            .field("source", &format_args!("<{} bytes>", self.source.len()))
            .field("blocks", &self.blocks)
            .field("data3d", &self.data3d)
            .field("data3d_format", &self.data3d_format)
            .field("start_time", &self.start_time)
            .field("links", &self.links.len())
            .field("track_labels", &self.track_labels)
            .field("analog_error", &self.analog_error)
            .finish()
    }
}

impl TdfInfo {
    /// The raw bytes of block `i` of the table (empty for an unused entry or one that
    /// points outside the file).
    pub fn block_bytes(&self, i: usize) -> &[u8] {
        let Some(b) = self.blocks.get(i) else {
            return &[];
        };
        let (o, s) = (b.offset as usize, b.size as usize);
        match o.checked_add(s) {
            Some(end) if end <= self.source.len() && b.is_used() => &self.source[o..end],
            _ => &[],
        }
    }
}

/// Little-endian reader over a byte slice that fails cleanly at the end.
pub(crate) struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    what: &'static str,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(bytes: &'a [u8], what: &'static str) -> Self {
        Cursor {
            bytes,
            pos: 0,
            what,
        }
    }
    pub(crate) fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }
    pub(crate) fn take(&mut self, n: usize) -> crate::Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(crate::Error::Truncated(format!(
                "TDF {} needs {} bytes at its byte {} but has only {} left",
                self.what,
                n,
                self.pos,
                self.remaining()
            )));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub(crate) fn u32(&mut self) -> crate::Result<u32> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    pub(crate) fn i32(&mut self) -> crate::Result<i32> {
        Ok(self.u32()? as i32)
    }
    pub(crate) fn f32(&mut self) -> crate::Result<f32> {
        Ok(f32::from_bits(self.u32()?))
    }
}

/// Decodes a NUL-padded label field (Latin-1, trimmed).
pub(crate) fn decode_label(field: &[u8]) -> String {
    let end = field.iter().position(|b| *b == 0).unwrap_or(field.len());
    crate::params::latin1_decode(&field[..end])
        .trim()
        .to_string()
}
