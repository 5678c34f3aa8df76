//! Format dispatch by extension, and safe (atomic, never-over-the-input) writes.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{Error, Frames, Result, Trial};

/// A trial file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// C3D (c3d.org).
    C3d,
    /// BTS TDF.
    Tdf,
    /// OpenSim TRC.
    Trc,
}

impl Format {
    /// The format named by a path's extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "c3d" => Ok(Format::C3d),
            "tdf" => Ok(Format::Tdf),
            "trc" => Ok(Format::Trc),
            _ => Err(Error::UnknownFormat(ext)),
        }
    }

    /// Upper-case display name ("C3D", "TDF", "TRC").
    pub fn name(self) -> &'static str {
        match self {
            Format::C3d => "C3D",
            Format::Tdf => "TDF",
            Format::Trc => "TRC",
        }
    }

    /// Lower-case file extension without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::C3d => "c3d",
            Format::Tdf => "tdf",
            Format::Trc => "trc",
        }
    }

    /// Parses bytes of this format.
    pub fn read_bytes(self, bytes: &[u8]) -> Result<Trial> {
        match self {
            Format::C3d => crate::c3d::read(bytes),
            Format::Tdf => crate::tdf::read(bytes),
            Format::Trc => crate::trc::read(bytes),
        }
    }

    /// Serialises a trial in this format.
    pub fn write_bytes(self, trial: &Trial) -> Result<Vec<u8>> {
        match self {
            Format::C3d => crate::c3d::to_bytes(trial, &crate::c3d::WriteOptions::default()),
            Format::Tdf => crate::tdf::to_bytes(trial),
            Format::Trc => crate::trc::to_bytes(trial),
        }
    }
}

/// Reads a trial, choosing the format by extension. Errors name the file.
pub fn read_trial(path: impl AsRef<Path>) -> Result<Trial> {
    let path = path.as_ref();
    let inner = || -> Result<Trial> {
        let format = Format::from_path(path)?;
        let bytes = std::fs::read(path)?;
        format.read_bytes(&bytes)
    };
    inner().map_err(|e| e.in_file(path))
}

/// Writes a trial, choosing the format by extension, atomically (temporary file in the
/// target folder, then rename). Errors name the file.
pub fn write_trial(trial: &Trial, path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    let inner = || -> Result<()> {
        let format = Format::from_path(path)?;
        let bytes = format.write_bytes(trial)?;
        atomic_write(path, &bytes)
    };
    inner().map_err(|e| e.in_file(path))
}

/// Like [`write_trial`], but refuses (with [`Error::WouldOverwriteInput`]) when `out` is the
/// same file as `input`.
pub fn write_trial_checked(trial: &Trial, out: &Path, input: &Path) -> Result<()> {
    if same_file(out, input) {
        return Err(Error::WouldOverwriteInput(out.to_path_buf()));
    }
    write_trial(trial, out)
}

/// Writes the trial `src` gives ([`Frames`]), choosing the format by extension,
/// atomically: C3D is streamed frame by frame ([`crate::c3d::write`]), so neither the
/// trial nor the file is held in memory; TDF and TRC are written from the trial
/// collected first ([`Trial::from_frames`]). The bytes are those [`write_trial`] writes
/// for that trial. Errors name the file.
pub fn write_frames(src: &(impl Frames + ?Sized), path: impl AsRef<Path>) -> Result<()> {
    let path = path.as_ref();
    let inner = || -> Result<()> {
        match Format::from_path(path)? {
            Format::C3d => atomic_write_with(path, |w| {
                crate::c3d::write(src, &crate::c3d::WriteOptions::default(), w)
            }),
            format => {
                let trial = Trial::from_frames(src)?;
                atomic_write(path, &format.write_bytes(&trial)?)
            }
        }
    };
    inner().map_err(|e| e.in_file(path))
}

/// Like [`write_frames`], but refuses (with [`Error::WouldOverwriteInput`]) when `out` is
/// the same file as `input`.
pub fn write_frames_checked(src: &(impl Frames + ?Sized), out: &Path, input: &Path) -> Result<()> {
    if same_file(out, input) {
        return Err(Error::WouldOverwriteInput(out.to_path_buf()));
    }
    write_frames(src, out)
}

/// Whether two paths name the same file (after resolving links; a path that does not
/// exist yet is compared by its absolute form).
pub fn same_file(a: &Path, b: &Path) -> bool {
    fn norm(p: &Path) -> PathBuf {
        if let Ok(c) = p.canonicalize() {
            return c;
        }
        // Not existing: canonicalise the parent and append the name.
        let parent = p
            .parent()
            .filter(|q| !q.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        match (parent.canonicalize(), p.file_name()) {
            (Ok(dir), Some(name)) => dir.join(name),
            _ => p.to_path_buf(),
        }
    }
    norm(a) == norm(b)
}

/// Writes `bytes` to `path` through a temporary file in the same folder, synced and
/// renamed into place, so that a reader never sees a half-written file and a failed write
/// leaves any previous file untouched.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write_with(path, |w| Ok(w.write_all(bytes)?))
}

/// [`atomic_write`] of what `write` writes to the (buffered) temporary file: the file
/// appears, complete, only when `write` succeeds; on its error (returned) any previous
/// file is left untouched.
pub fn atomic_write_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| -> Result<()> {
        let mut f = std::io::BufWriter::with_capacity(64 * 1024, std::fs::File::create(&tmp)?);
        write(&mut f)?;
        let f = f.into_inner().map_err(|e| Error::from(e.into_error()))?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_from_ext() {
        assert_eq!(
            Format::from_path(Path::new("a/B.C3D")).unwrap(),
            Format::C3d
        );
        assert_eq!(Format::from_path(Path::new("x.tdf")).unwrap(), Format::Tdf);
        assert!(Format::from_path(Path::new("x.txt")).is_err());
    }

    #[test]
    fn same_and_atomic() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.bin");
        atomic_write(&p, b"hello").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hello");
        assert!(same_file(&p, &d.path().join(".").join("a.bin")));
        assert!(!same_file(&p, &d.path().join("b.bin")));
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
    }
}
