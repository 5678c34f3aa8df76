use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Every way reading or writing a trial can fail.
///
/// Errors from the format readers carry no path; [`crate::read_trial`] and
/// [`crate::write_trial`] wrap them in [`Error::File`] so that a message always names the
/// file and the problem.
///
/// The message ([`std::fmt::Display`]) is whole: it includes the message of the cause a
/// variant carries, so [`std::error::Error::source`] returns `None` and a reporter that
/// walks the cause chain prints each cause once. The typed cause stays in the variant.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// An operating-system I/O error.
    Io(std::io::Error),
    /// The input ended before a structure that its headers announce.
    Truncated(String),
    /// The bytes do not form a valid file of the expected format.
    Invalid {
        /// Format name ("C3D", "TDF", "TRC", "XML").
        format: &'static str,
        /// What is wrong, in words.
        reason: String,
    },
    /// A valid file that uses a feature this crate does not implement.
    Unsupported {
        /// Format name.
        format: &'static str,
        /// What is not supported.
        reason: String,
    },
    /// The file extension names no format this crate reads or writes.
    UnknownFormat(String),
    /// A marker-set name or file could not be resolved.
    MarkerSet(String),
    /// A write would replace its own input.
    WouldOverwriteInput(PathBuf),
    /// An error from one named file.
    File {
        /// The file that failed.
        path: PathBuf,
        /// The underlying error.
        source: Box<Error>,
    },
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Io(e) => write!(f, "{e}"),
            Error::Truncated(what) => write!(f, "truncated file: {what}"),
            Error::Invalid { format, reason } => write!(f, "invalid {format} file: {reason}"),
            Error::Unsupported { format, reason } => {
                write!(f, "unsupported {format} feature: {reason}")
            }
            Error::UnknownFormat(ext) => write!(
                f,
                "unknown file format (extension {ext:?}); expected .c3d, .tdf or .trc"
            ),
            Error::MarkerSet(what) => write!(f, "marker set: {what}"),
            Error::WouldOverwriteInput(path) => {
                write!(f, "refusing to overwrite the input file {}", path.display())
            }
            Error::File { path, source } => write!(f, "{}: {source}", path.display()),
        }
    }
}

impl std::error::Error for Error {}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Io(e)
    }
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
