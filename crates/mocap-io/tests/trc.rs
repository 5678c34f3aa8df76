//! OpenSim TRC reading and round trips on the real files (when the real-data folder is
//! present) and on a committed excerpt (always).
// Expected values are written as the source files' decimal text.
#![allow(clippy::excessive_precision)]

use std::path::PathBuf;

use mocap_io::{trc, Error, Trial};

mod common;
use common::fixture;
use mocap_testkit::realdata::real_bytes;

fn valid_samples(t: &Trial) -> usize {
    t.visibility().iter().filter(|v| **v).count()
}

fn assert_round_trip(t: &Trial, what: &str) {
    let bytes = trc::to_bytes(t).unwrap();
    let back = trc::read(&bytes).unwrap();
    assert_eq!(back.labels, t.labels, "{what}");
    assert_eq!(back.rate, t.rate, "{what}");
    assert_eq!(back.units, t.units, "{what}");
    assert_eq!(back.first_frame, t.first_frame, "{what}");
    assert_eq!(back.points.shape(), t.points.shape(), "{what}");
    for (a, b) in back.points.iter().zip(t.points.iter()) {
        assert!(
            a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
            "{what}: {a} vs {b}"
        );
    }
    assert_eq!(back.residuals, t.residuals, "{what}");
    // Writing again gives the same bytes.
    assert_eq!(trc::to_bytes(&back).unwrap(), bytes, "{what}");
}

#[test]
fn opensim_gait2354_files() {
    // (file, markers, frames, rate, first label, last label)
    for (rel, np, nf, rate, first, last) in [
        (
            "opensim/Gait2354/subject01_walk1.trc",
            41,
            151,
            60.0,
            "R.ASIS",
            "Top.Head",
        ),
        (
            "opensim/Gait2354/subject01_static.trc",
            49,
            300,
            60.0,
            "R.ASIS",
            "Top.Head",
        ),
    ] {
        let Some(bytes) = real_bytes(rel) else {
            return;
        };
        let t = trc::read(&bytes).unwrap();
        assert_eq!(t.n_points(), np, "{rel}");
        assert_eq!(t.frames(), nf, "{rel}");
        assert_eq!(t.rate, rate);
        assert_eq!(t.units, "mm");
        assert_eq!(t.first_frame, 1);
        assert_eq!(t.labels[0], first);
        assert_eq!(t.labels[np - 1], last, "{rel}");
        assert!(t.labels.iter().all(|l| !l.is_empty()), "{rel}");
        assert_round_trip(&t, rel);
    }
    if let Some(bytes) = real_bytes("opensim/Gait2354/subject01_walk1.trc") {
        let t = trc::read(&bytes).unwrap();
        // First data row: 1 0.000000 617.247620 1055.275020 170.781980 ...
        assert_eq!(t.point(0, 0), Some([617.24762, 1055.27502, 170.78198]));
    }
}

#[test]
fn btk_gait_trc_reads_the_named_markers() {
    let Some(bytes) = real_bytes("BTKData/TRC/Gait.trc") else {
        return;
    };
    let t = trc::read(&bytes).unwrap();
    assert_eq!(t.frames(), 487);
    assert_eq!(t.rate, 100.0);
    // The header says 66 markers and the names row names 33; 59 of the 72 marker columns
    // past them hold data. BTK reads 33 points: the named ones. The unnamed columns are a
    // warning, not points.
    assert_eq!(t.n_points(), 33);
    assert_eq!(t.labels.iter().filter(|l| !l.is_empty()).count(), 33);
    assert_eq!(t.labels[32], "PX");
    let mocap_io::FormatExtra::Trc(info) = &t.extra else {
        panic!("no TRC info");
    };
    assert_eq!(info.declared_markers, 66);
    assert_eq!(info.unnamed_columns, 59);
    assert!(info
        .warnings
        .iter()
        .any(|w| w.contains("NumMarkers says 66")));
    assert!(info
        .warnings
        .iter()
        .any(|w| w.contains("59 unnamed marker columns")));
    // Frame 1: no named marker is present (only unnamed columns 67 and 68 hold data).
    assert_eq!(t.visible_per_frame()[0], 0);
    assert!(t.visible_per_frame()[293] > 30);
    assert_round_trip(&t, "Gait.trc");
}

#[test]
fn empty_and_truncated_fail_cleanly() {
    for rel in ["BTKData/TRC/Empty.trc", "BTKData/TRC/Truncated.trc"] {
        let Some(bytes) = real_bytes(rel) else {
            continue;
        };
        let e = trc::read(&bytes).unwrap_err();
        assert!(matches!(e, Error::Truncated(_)), "{rel}: {e}");
    }
}

#[test]
fn committed_excerpt_round_trip() {
    let bytes = fixture("walk1-excerpt.trc");
    let t = trc::read(&bytes).unwrap();
    assert_eq!((t.frames(), t.n_points()), (20, 41));
    assert_eq!(t.labels[2], "V.Sacral");
    assert_eq!(t.point(0, 0), Some([617.24762, 1055.27502, 170.78198]));
    assert!(valid_samples(&t) > 0);
    assert_round_trip(&t, "excerpt");
    // Every prefix of the file either reads or fails cleanly (no panic).
    for len in (0..bytes.len()).step_by(97) {
        let _ = trc::read(&bytes[..len]);
    }
}

#[test]
fn file_dispatch_tdf_to_trc_and_back() {
    // gait9-small.tdf (metres) -> TRC file -> TDF file through read_trial/write_trial.
    let dir = tempfile::tempdir().unwrap();
    let src = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/gait9-small.tdf"
    ));
    let t = mocap_io::read_trial(&src).unwrap();
    let trc_path = dir.path().join("g.trc");
    mocap_io::write_trial(&t, &trc_path).unwrap();
    let from_trc = mocap_io::read_trial(&trc_path).unwrap();
    assert_eq!(from_trc.units, "m");
    assert_eq!(from_trc.labels, t.labels);
    assert_eq!(from_trc.rate, 250.0);
    let tdf_path = dir.path().join("g.tdf");
    mocap_io::write_trial(&from_trc, &tdf_path).unwrap();
    let back = mocap_io::read_trial(&tdf_path).unwrap();
    assert_eq!(back.labels, t.labels);
    for (a, b) in back.points.iter().zip(t.points.iter()) {
        assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
    }
    // Writing over the input is refused.
    assert!(mocap_io::write_trial_checked(&back, &tdf_path, &tdf_path).is_err());
}
