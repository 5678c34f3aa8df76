//! Expanding command-line inputs (files and folders) into trial files.

use std::path::{Path, PathBuf};

use crate::Format;

/// Expands `inputs` into a sorted, de-duplicated list of trial files: files are kept as
/// given (whatever their extension, so that a wrong file is reported, not skipped);
/// folders are walked recursively for `.c3d`, `.tdf` and `.trc` files (case-insensitive),
/// skipping hidden entries. Paths that do not exist are kept, so the caller reports them.
pub fn collect_trial_files(inputs: &[PathBuf]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for input in inputs {
        if input.is_dir() {
            walk(input, &mut out);
        } else {
            out.push(input.clone());
        }
    }
    out.sort();
    out.dedup();
    out
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        out.push(dir.to_path_buf());
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        let hidden = p
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.starts_with('.'));
        if hidden {
            continue;
        }
        if p.is_dir() {
            walk(&p, out);
        } else if Format::from_path(&p).is_ok() {
            out.push(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walks_folders() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir(d.path().join("sub")).unwrap();
        for f in ["a.c3d", "sub/b.TDF", "sub/c.txt", ".hidden.c3d", "d.trc"] {
            std::fs::write(d.path().join(f), b"x").unwrap();
        }
        let files = collect_trial_files(&[d.path().to_path_buf(), d.path().join("a.c3d")]);
        let names: Vec<_> = files
            .iter()
            .map(|p| {
                p.strip_prefix(d.path())
                    .unwrap()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        assert_eq!(names, vec!["a.c3d", "d.trc", "sub/b.TDF"]);
    }
}
