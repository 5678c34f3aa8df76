//! Helpers shared by the mocap-cli integration tests: running the built binary and the
//! committed inputs they run it on.
// Each test file uses a part of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A command for the `mocap-label` binary built for these tests.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mocap-label"))
}

/// Runs the binary with `args` and returns what it did.
///
/// # Panics
/// Panics when the binary cannot be started.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

/// Output bytes as text (invalid UTF-8 replaced).
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Generates a synthetic trial at `out` with `mocap-label synth ARGS -o OUT`.
///
/// # Panics
/// Panics when the binary cannot be started or the generation fails (with its message).
pub fn synth(out: &Path, args: &[&str]) {
    let o = bin()
        .arg("synth")
        .args(args)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
}

/// The repository's root folder.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The committed Plug-in Gait sample trial.
pub fn sample() -> PathBuf {
    root().join("data/samples/nexgen-walk.c3d")
}

/// The small committed parity model's folder (a generic marker set), as an argument.
pub fn parity_model() -> String {
    root()
        .join("crates/mocap-model/tests/fixtures/parity")
        .display()
        .to_string()
}
