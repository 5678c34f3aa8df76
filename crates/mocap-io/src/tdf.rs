//! BTS TDF reading and Data3D write-back. (Being implemented: see issue 2.)

use crate::{Error, Result, Trial};

/// The blocks of the TDF file a trial was read from, for byte-exact write-back.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TdfInfo {}

/// Reads a TDF file from memory.
pub fn read(_bytes: &[u8]) -> Result<Trial> {
    Err(Error::Unsupported {
        format: "TDF",
        reason: "reader not implemented yet".into(),
    })
}

/// Serialises a trial as TDF.
pub fn to_bytes(_trial: &Trial) -> Result<Vec<u8>> {
    Err(Error::Unsupported {
        format: "TDF",
        reason: "writer not implemented yet".into(),
    })
}
