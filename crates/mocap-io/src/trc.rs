//! OpenSim TRC reading and writing. (Being implemented: see issue 2.)

use crate::{Error, Result, Trial};

/// Reads a TRC file from memory.
pub fn read(_bytes: &[u8]) -> Result<Trial> {
    Err(Error::Unsupported {
        format: "TRC",
        reason: "reader not implemented yet".into(),
    })
}

/// Serialises a trial as TRC.
pub fn to_bytes(_trial: &Trial) -> Result<Vec<u8>> {
    Err(Error::Unsupported {
        format: "TRC",
        reason: "writer not implemented yet".into(),
    })
}
