use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Every way reading or writing a trial can fail.
///
/// Errors from the format readers carry no path; [`crate::read_trial`] and
/// [`crate::write_trial`] wrap them in [`Error::File`] so that a message always names the
/// file and the problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An operating-system I/O error.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The input ended before a structure that its headers announce.
    #[error("truncated file: {0}")]
    Truncated(String),
    /// The bytes do not form a valid file of the expected format.
    #[error("invalid {format} file: {reason}")]
    Invalid {
        /// Format name ("C3D", "TDF", "TRC", "XML").
        format: &'static str,
        /// What is wrong, in words.
        reason: String,
    },
    /// A valid file that uses a feature this crate does not implement.
    #[error("unsupported {format} feature: {reason}")]
    Unsupported {
        /// Format name.
        format: &'static str,
        /// What is not supported.
        reason: String,
    },
    /// The file extension names no format this crate reads or writes.
    #[error("unknown file format (extension {0:?}); expected .c3d, .tdf or .trc")]
    UnknownFormat(String),
    /// A marker-set name or file could not be resolved.
    #[error("marker set: {0}")]
    MarkerSet(String),
    /// A write would replace its own input.
    #[error("refusing to overwrite the input file {0}")]
    WouldOverwriteInput(PathBuf),
    /// An error from one named file.
    #[error("{path}: {source}")]
    File {
        /// The file that failed.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: Box<Error>,
    },
}

impl Error {
    /// Wraps `self` with the path of the file it concerns (once: an error that already
    /// names a file is returned unchanged).
    pub fn in_file(self, path: impl Into<PathBuf>) -> Error {
        match self {
            e @ Error::File { .. } => e,
            e => Error::File {
                path: path.into(),
                source: Box::new(e),
            },
        }
    }

    /// Shorthand for an [`Error::Invalid`].
    pub fn invalid(format: &'static str, reason: impl Into<String>) -> Error {
        Error::Invalid {
            format,
            reason: reason.into(),
        }
    }
}
