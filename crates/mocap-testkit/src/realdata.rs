//! The folder of real trials that some tests read when it is present.
//!
//! The folder is `$MOCAP_REALDATA` when that is set, else `shared/realdata` next to the
//! repository (`<repo>/../shared/realdata`). It is not part of the repository: tests that
//! need it call [`require_dir`] or [`real_path`], which print a `SKIP` line saying what is
//! missing and return `None`, and the test returns early.

use std::path::PathBuf;

/// Where the real-data folder is looked for: `$MOCAP_REALDATA`, else
/// `<repo>/../shared/realdata`. The folder need not exist.
pub fn location() -> PathBuf {
    std::env::var_os("MOCAP_REALDATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../../shared/realdata"
            ))
        })
}

/// The real-data folder ([`location`]) when it exists, silently `None` otherwise.
pub fn dir() -> Option<PathBuf> {
    let p = location();
    p.is_dir().then_some(p)
}

/// The real-data folder, or `None` after printing
/// `SKIP: real-data folder <path> not found (set MOCAP_REALDATA)`.
pub fn require_dir() -> Option<PathBuf> {
    let found = dir();
    if found.is_none() {
        println!(
            "SKIP: real-data folder {} not found (set MOCAP_REALDATA)",
            location().display()
        );
    }
    found
}

/// The file or folder `rel` (a path relative to the real-data folder) when it exists, or
/// `None` after printing `SKIP: <path> not found`.
pub fn real_path(rel: &str) -> Option<PathBuf> {
    let p = location().join(rel);
    if p.exists() {
        Some(p)
    } else {
        println!("SKIP: {} not found", p.display());
        None
    }
}

/// The bytes of the real-data file `rel`, or `None` after printing a `SKIP` line when it
/// is absent or cannot be read.
pub fn real_bytes(rel: &str) -> Option<Vec<u8>> {
    let p = real_path(rel)?;
    match std::fs::read(&p) {
        Ok(b) => Some(b),
        Err(e) => {
            println!("SKIP: {} unreadable ({e})", p.display());
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_file_is_none() {
        assert_eq!(real_path("no/such/file-of-mocap-testkit.c3d"), None);
        assert_eq!(real_bytes("no/such/file-of-mocap-testkit.c3d"), None);
    }
}
