//! C3D reading and writing. (Being implemented: see issue 2.)

use crate::{Error, Result, Trial};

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

/// How points (and analog samples) are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Storage {
    /// 32-bit floats (POINT:SCALE negative).
    #[default]
    Float,
    /// 16-bit integers scaled by POINT:SCALE.
    Integer,
}

/// Facts about the C3D file a trial was read from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct C3dInfo {
    /// Processor type.
    pub processor: Processor,
    /// Point storage.
    pub storage: Storage,
    /// POINT:SCALE (absolute value).
    pub point_scale: f32,
}

/// Options of the C3D writer.
#[derive(Debug, Clone, Default)]
pub struct WriteOptions {}

/// Reads a C3D file from memory.
pub fn read(_bytes: &[u8]) -> Result<Trial> {
    Err(Error::Unsupported {
        format: "C3D",
        reason: "reader not implemented yet".into(),
    })
}

/// Serialises a trial as C3D.
pub fn to_bytes(_trial: &Trial, _opts: &WriteOptions) -> Result<Vec<u8>> {
    Err(Error::Unsupported {
        format: "C3D",
        reason: "writer not implemented yet".into(),
    })
}
