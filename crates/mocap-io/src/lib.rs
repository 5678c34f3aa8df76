//! Motion-capture trial input and output.
//!
//! `mocap-io` owns the one in-memory representation of a trial that every later stage of
//! mocap-label uses, [`Trial`], and the readers and writers of the formats labs produce:
//!
//! - [`c3d`]: C3D read and write (Intel, DEC and MIPS processors; integer and float storage);
//! - [`tdf`]: BTS TDF read (Data3D points, EMG as analog), and write-back of the Data3D
//!   block keeping every other block byte for byte;
//! - [`trc`]: OpenSim TRC read and write;
//! - [`markerset`]: marker-set definitions (the project's XML schema, OpenSim MarkerSet XML,
//!   `.osim` models) and the built-in sets `ior-full`, `ior-lower` and `plug-in-gait`.
//!
//! No machine learning lives here. Nothing in this crate panics on bad input: every reader
//! returns an [`Error`] naming the problem, and no reader allocates more than a small
//! multiple of its input's size, whatever the headers claim.
//!
//! [`read_trial`] and [`write_trial`] pick the format from the file extension; writes go to a
//! temporary file in the target folder and are renamed into place, and a write over the
//! input file is refused by [`write_trial_checked`].
#![deny(missing_docs)]

pub mod analysis;
pub mod c3d;
pub mod corrections;
mod error;
mod file;
mod frames;
pub mod markerset;
pub mod params;
pub mod tdf;
pub mod trc;
mod trial;
mod walk;

pub use error::{Error, Result};
pub use file::{
    atomic_write, atomic_write_with, read_trial, same_file, write_frames, write_frames_checked,
    write_trial, write_trial_checked, Format,
};
pub use frames::{FrameSamples, Frames, TrialInfo};
pub use trial::{
    bare_label, is_generic_label, label_prefix, subject_prefix, AnalogData, Event, FormatExtra,
    Trial,
};
pub use walk::collect_trial_files;
