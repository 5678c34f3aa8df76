//! BTS TDF reading and write-back, on BTKData's gait9.tdf (when the real-data folder is
//! present) and on the committed small fixtures derived from it (always).
// Expected values are written as the source files' decimal text.
#![allow(clippy::excessive_precision)]

use mocap_io::tdf::{self, TdfInfo};
use mocap_io::{Error, FormatExtra, Trial};

mod common;
use common::fixture;
use mocap_testkit::realdata::real_bytes;

fn info(t: &Trial) -> &TdfInfo {
    match &t.extra {
        FormatExtra::Tdf(i) => i,
        other => panic!("not a TDF trial: {other:?}"),
    }
}

fn valid_samples(t: &Trial) -> usize {
    t.visibility().iter().filter(|v| **v).count()
}

/// Bitwise equality of points (NaN equal to NaN).
fn same_points(a: &Trial, b: &Trial) -> bool {
    a.points.shape() == b.points.shape()
        && a.points
            .iter()
            .zip(b.points.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

#[test]
fn gait9_reads_with_btk_figures() {
    let Some(bytes) = real_bytes("BTKData/TDF/gait9.tdf") else {
        return;
    };
    let t = tdf::read(&bytes).unwrap();
    // Figures cross-checked with an independent Python parse (struct) and BTK's reader
    // logic: 30 tracks of 1686 frames at 250 Hz, start time 0, 44,052 valid samples.
    assert_eq!(t.n_points(), 30);
    assert_eq!(t.frames(), 1686);
    assert_eq!(t.rate, 250.0);
    assert_eq!(t.first_frame, 1);
    assert_eq!(t.units, "m");
    assert_eq!(valid_samples(&t), 44052);
    assert_eq!(t.labels[0], "sacrum");
    assert_eq!(t.labels[1], "r asis");
    assert_eq!(t.labels[24], "Mk19");
    assert_eq!(t.labels[29], "Mk29");
    // sacrum: one segment from frame 111.
    assert!(!t.is_visible(110, 0));
    assert_eq!(
        t.point(111, 0).unwrap(),
        [-0.061175636947155, 1.0629867315292358, 3.1146280765533447]
    );
    assert_eq!(t.residuals[[110, 0]], -1.0);
    assert_eq!(t.residuals[[111, 0]], 0.0);
    let i = info(&t);
    assert_eq!(i.blocks.len(), 14);
    assert_eq!(i.blocks.iter().filter(|b| b.is_used()).count(), 8);
    assert_eq!(i.data3d, Some(6));
    assert_eq!(i.data3d_format, 1);
    assert_eq!(i.links.len(), 39);
    assert_eq!(i.links[0], [0, 1]);
    // EMG block: 6 channels, 1000 Hz, 8108 samples; the analog data cover the 3D span,
    // 1686 frames x 4 = 6744 samples.
    assert_eq!(t.analog.channels(), 6);
    assert_eq!(t.analog.rate, 1000.0);
    assert_eq!(t.analog.samples(), 6744);
    assert_eq!(t.analog.labels[0], "EMG Signal 9");
    assert_eq!(t.analog.data[[300, 0]], 3.033976099686697e-06);
    t.validate().unwrap();
}

#[test]
fn gait9_unchanged_writes_back_identical() {
    let Some(bytes) = real_bytes("BTKData/TDF/gait9.tdf") else {
        return;
    };
    let t = tdf::read(&bytes).unwrap();
    assert_eq!(tdf::to_bytes(&t).unwrap(), bytes);
}

/// Relabels and drops tracks, writes back, and checks that every other block is kept
/// byte for byte and the Data3D block re-reads as written.
fn check_relabel_write_back(bytes: &[u8]) {
    let orig = tdf::read(bytes).unwrap();
    let oi = info(&orig).clone();
    let mut t = orig.clone();
    t.labels[0] = "SACR".into();
    t.labels[1] = "RASI".into();
    // Drop the last track ("Mk29") so that the Data3D block changes size.
    let np = t.n_points() - 1;
    t.points = t.points.slice(ndarray::s![.., ..np, ..]).to_owned();
    t.residuals = t.residuals.slice(ndarray::s![.., ..np]).to_owned();
    t.camera_masks = t.camera_masks.slice(ndarray::s![.., ..np]).to_owned();
    t.labels.truncate(np);
    t.descriptions.truncate(np);
    let out = tdf::to_bytes(&t).unwrap();
    assert_ne!(out, bytes);
    let back = tdf::read(&out).unwrap();
    assert_eq!(back.labels, t.labels);
    assert_eq!(back.rate, t.rate);
    assert_eq!(back.first_frame, t.first_frame);
    assert!(same_points(&back, &t));
    let bi = info(&back);
    assert_eq!(bi.blocks.len(), oi.blocks.len());
    for (k, (a, b)) in oi.blocks.iter().zip(&bi.blocks).enumerate() {
        assert_eq!((a.kind, a.format), (b.kind, b.format));
        if Some(k) != oi.data3d {
            assert_eq!(oi.block_bytes(k), bi.block_bytes(k), "block {k} changed");
        }
    }
    // The header and the block table's time stamps and comments are kept.
    assert_eq!(out[..64], bytes[..64]);
    for k in 0..oi.blocks.len() {
        let at = 64 + 288 * k;
        assert_eq!(out[at + 16..at + 288], bytes[at + 16..at + 288]);
    }
    // Links to kept tracks survive (remapped by label); the link to Mk29 is gone, and
    // those to the relabelled tracks too.
    let dropped = oi
        .links
        .iter()
        .filter(|l| l.iter().any(|&i| i == 0 || i == 1 || i as usize == np))
        .count();
    assert_eq!(bi.links.len(), oi.links.len() - dropped);
    // A second write of the re-read trial is identical (fixed point).
    assert_eq!(tdf::to_bytes(&back).unwrap(), out);
}

#[test]
fn gait9_relabelled_write_back_keeps_other_blocks() {
    let Some(bytes) = real_bytes("BTKData/TDF/gait9.tdf") else {
        return;
    };
    check_relabel_write_back(&bytes);
}

#[test]
fn small_fixture_matches_independent_parse() {
    let expect: serde_json::Value = serde_json::from_slice(&fixture("gait9-small.json")).unwrap();
    for name in ["gait9-small.tdf", "gait9-small-byframe.tdf"] {
        let bytes = fixture(name);
        let t = tdf::read(&bytes).unwrap();
        assert_eq!(
            t.frames() as u64,
            expect["frames"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(t.n_points() as u64, expect["tracks"].as_u64().unwrap());
        assert_eq!(t.rate, expect["rate"].as_f64().unwrap());
        let labels: Vec<String> = expect["labels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l.as_str().unwrap().to_string())
            .collect();
        assert_eq!(t.labels, labels);
        assert_eq!(
            valid_samples(&t) as u64,
            expect["valid_samples"].as_u64().unwrap()
        );
        assert_eq!(
            info(&t).links.len() as u64,
            expect["links"].as_u64().unwrap()
        );
        for s in expect["samples"].as_array().unwrap() {
            let (p, f) = (
                s["track"].as_u64().unwrap() as usize,
                s["frame"].as_u64().unwrap() as usize,
            );
            match s["xyz"].as_array() {
                Some(v) => {
                    let v: Vec<f32> = v.iter().map(|x| x.as_f64().unwrap() as f32).collect();
                    assert_eq!(t.point(f, p).unwrap().to_vec(), v, "{name} {p} {f}");
                }
                None => assert!(!t.is_visible(f, p)),
            }
        }
    }
    // Both layouts hold the same trajectories.
    let a = tdf::read(&fixture("gait9-small.tdf")).unwrap();
    let b = tdf::read(&fixture("gait9-small-byframe.tdf")).unwrap();
    assert!(same_points(&a, &b));
}

#[test]
fn small_fixtures_write_back() {
    for name in ["gait9-small.tdf", "gait9-small-byframe.tdf"] {
        let bytes = fixture(name);
        let t = tdf::read(&bytes).unwrap();
        assert_eq!(tdf::to_bytes(&t).unwrap(), bytes, "{name}");
        check_relabel_write_back(&bytes);
    }
}

#[test]
fn foreign_trial_becomes_minimal_tdf() {
    let a = tdf::read(&fixture("gait9-small.tdf")).unwrap();
    let mut t = Trial::new(a.frames(), a.n_points(), 250.0);
    t.points = a.points.mapv(|v| v * 1000.0);
    t.residuals = a.residuals.clone();
    t.labels = a.labels.clone();
    t.units = "mm".into();
    t.first_frame = 11;
    let out = tdf::to_bytes(&t).unwrap();
    let back = tdf::read(&out).unwrap();
    assert_eq!(back.units, "m");
    assert_eq!(back.first_frame, 11);
    assert_eq!(back.labels, a.labels);
    assert_eq!(info(&back).blocks.len(), 1);
    for (x, y) in back.points.iter().zip(a.points.iter()) {
        assert!(x.is_nan() && y.is_nan() || (x - y).abs() <= 1e-6 * y.abs().max(1.0));
    }
    t.units = "furlong".into();
    assert!(tdf::to_bytes(&t).is_err());
}

#[test]
fn empty_and_false_files_fail_cleanly() {
    for (bytes, name) in [
        (real_bytes("BTKData/TDF/empty.tdf"), "empty"),
        (real_bytes("BTKData/TDF/false.tdf"), "false"),
    ] {
        let Some(bytes) = bytes else { continue };
        let e = tdf::read(&bytes).unwrap_err();
        assert!(
            matches!(e, Error::Invalid { format: "TDF", .. }),
            "{name}: {e}"
        );
        assert!(e.to_string().contains("signature"), "{name}: {e}");
    }
    // The same two cases without the real files.
    assert!(tdf::read(b"").is_err());
    assert!(tdf::read(&[0x12, 0x34, 0x56, 0x78, 0x90, 0x10, 0x11, 0x12]).is_err());
}

#[test]
fn broken_emg_block_does_not_fail_the_read() {
    let mut bytes = fixture("gait9-small.tdf");
    let t = tdf::read(&bytes).unwrap();
    let emg = info(&t).blocks[4];
    assert_eq!(emg.kind, tdf::EMG);
    // Claim 2^30 samples in the EMG header.
    let at = emg.offset as usize + 12;
    bytes[at..at + 4].copy_from_slice(&(1i32 << 30).to_le_bytes());
    let t = tdf::read(&bytes).unwrap();
    assert_eq!(t.analog.channels(), 0);
    assert!(info(&t).analog_error.as_deref().unwrap().contains("EMG"));
    assert_eq!(t.n_points(), 30);
    // Write-back keeps the (broken) EMG block as it was.
    assert_eq!(tdf::to_bytes(&t).unwrap(), bytes);
}

#[test]
fn deterministic_bit_flips_never_panic() {
    let bytes = fixture("gait9-small.tdf");
    // A small xorshift generator: fixed seed, so failures reproduce.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for _ in 0..3000 {
        let mut b = bytes.clone();
        for _ in 0..1 + next() % 4 {
            let at = (next() as usize) % b.len();
            b[at] ^= 1 << (next() % 8);
        }
        if let Ok(t) = tdf::read(&b) {
            // Whatever reads must also write back.
            let _ = tdf::to_bytes(&t);
        }
    }
}

#[test]
fn truncations_and_lies_never_panic() {
    let bytes = fixture("gait9-small.tdf");
    // Truncations up to the end of the Data3D block fail; inside the EMG block after
    // it, the trial reads without analog data and says why.
    let t = tdf::read(&bytes).unwrap();
    let emg = info(&t).blocks[4];
    for len in (0..bytes.len()).step_by(7) {
        let r = tdf::read(&bytes[..len]);
        if len < emg.offset as usize {
            assert!(r.is_err(), "truncated to {len} bytes read fine");
        } else {
            let t = r.unwrap();
            assert!(info(&t).analog_error.is_some(), "{len}");
            assert_eq!(t.n_points(), 30);
        }
    }
    // Lying counts in the Data3D header and block table.
    let d3 = info(&t).blocks[info(&t).data3d.unwrap()];
    for (at, value) in [
        (d3.offset as usize, i32::MAX),         // frames
        (d3.offset as usize + 12, i32::MAX),    // tracks
        (d3.offset as usize + 80, 100_000_000), // links
        (d3.offset as usize, -5),               // negative frames
        (20, 1_000_000),                        // block count
        (64 + 288 * 3 + 12, i32::MAX),          // Data3D size
        (64 + 288 * 3 + 4, 9),                  // Data3D format
    ] {
        let mut b = bytes.clone();
        b[at..at + 4].copy_from_slice(&value.to_le_bytes());
        assert!(tdf::read(&b).is_err(), "lie at {at} accepted");
    }
}
