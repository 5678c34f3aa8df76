//! Every C3D file of the real-data corpus (and the committed samples): reads or fails
//! with a clean error, agrees with MANIFEST.json where the manifest's two readers agree,
//! and survives read -> write -> read unchanged (and a second write is byte-identical).

mod common;

use std::collections::HashMap;
use std::path::Path;

use mocap_io::c3d::{self, WriteOptions};
use mocap_io::FormatExtra;
use mocap_testkit::realdata;

struct Expect {
    points: Option<u64>,
    frames: Option<u64>,
    rate: Option<f64>,
    analog_channels: Option<u64>,
    analog_rate: Option<f64>,
    both_fail: bool,
    readers_agree: bool,
}

fn manifest(dir: &Path) -> HashMap<String, Expect> {
    let mut out = HashMap::new();
    let Ok(text) = std::fs::read_to_string(dir.join("MANIFEST.json")) else {
        return out;
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return out;
    };
    for f in v["files"].as_array().into_iter().flatten() {
        let path = f["path"].as_str().unwrap_or_default().to_string();
        let ok_c3d = f["c3d_pkg_ok"].as_bool().unwrap_or(false);
        let ok_ez = f["ezc3d_ok"].as_bool().unwrap_or(false);
        let ez_frames = f["ezc3d_frames"].as_u64();
        let pkg_frames = f["frames_read_c3d_pkg"].as_u64();
        let agree = ok_c3d && ok_ez;
        out.insert(
            path,
            Expect {
                points: f["point_count"].as_u64(),
                frames: if agree && ez_frames == pkg_frames {
                    ez_frames
                } else {
                    None
                },
                rate: f["frame_rate"].as_f64(),
                analog_channels: f["analog_channels"].as_u64(),
                analog_rate: f["analog_rate"].as_f64(),
                both_fail: !ok_c3d && !ok_ez,
                readers_agree: agree,
            },
        );
    }
    out
}

/// Reads, checks and round-trips one file; returns (row, failures).
fn check(path: &Path, rel: &str, exp: Option<&Expect>) -> (String, Vec<String>) {
    let bytes = std::fs::read(path).expect("readable file");
    let mut fails = Vec::new();
    let t = match std::panic::catch_unwind(|| c3d::read(&bytes)) {
        Err(_) => {
            return (
                format!("{rel:<70} PANIC"),
                vec![format!("{rel}: reader panicked")],
            );
        }
        Ok(Err(e)) => {
            // Any clean error is acceptable; note when both reference readers managed.
            let note = match exp {
                Some(x) if x.both_fail => "(both reference readers fail too)",
                Some(x) if x.readers_agree => "(BOTH reference readers read it)",
                _ => "",
            };
            return (format!("{rel:<70} ERROR {e} {note}"), fails);
        }
        Ok(Ok(t)) => t,
    };
    let info = match &t.extra {
        FormatExtra::C3d(i) => i.clone(),
        _ => unreachable!("the C3D reader sets C3dInfo"),
    };
    if let Some(x) = exp.filter(|x| x.readers_agree) {
        if let Some(p) = x.points {
            if p as usize != t.n_points() {
                fails.push(format!("{rel}: {} points, manifest {p}", t.n_points()));
            }
        }
        if let Some(fr) = x.frames {
            if fr as usize != t.frames() {
                fails.push(format!("{rel}: {} frames, manifest {fr}", t.frames()));
            }
        }
        if let Some(r) = x.rate {
            if (r - t.rate).abs() > 1e-3 * r.max(1.0) {
                fails.push(format!("{rel}: rate {}, manifest {r}", t.rate));
            }
        }
        if let Some(c) = x.analog_channels {
            if c as usize != t.analog.channels() {
                fails.push(format!(
                    "{rel}: {} analog channels, manifest {c}",
                    t.analog.channels()
                ));
            }
        }
        if let (Some(r), true) = (x.analog_rate, t.analog.channels() > 0) {
            if (r - t.analog.rate).abs() > 1e-3 * r.max(1.0) {
                fails.push(format!(
                    "{rel}: analog rate {}, manifest {r}",
                    t.analog.rate
                ));
            }
        }
    }
    // Round trip.
    let rt = (|| -> Result<String, String> {
        let w1 = c3d::to_bytes(&t, &WriteOptions::default()).map_err(|e| format!("write: {e}"))?;
        let t2 = c3d::read(&w1).map_err(|e| format!("re-read: {e}"))?;
        let d = common::trial_diffs(&t, &t2);
        if !d.is_empty() {
            return Err(format!("round trip: {}", d.join("; ")));
        }
        let w2 =
            c3d::to_bytes(&t2, &WriteOptions::default()).map_err(|e| format!("write 2: {e}"))?;
        if w1 != w2 {
            return Err("second write differs from the first".into());
        }
        Ok("ok".into())
    })();
    let rt = match rt {
        Ok(s) => s,
        Err(e) => {
            fails.push(format!("{rel}: {e}"));
            "FAIL".into()
        }
    };
    let row = format!(
        "{rel:<70} {:<5} {:<7} pts {:>4} frames {:>6} rate {:>8.3} an {:>3}x{:<6} ev {:>3} rt {rt} warn {}",
        info.processor.name(),
        format!("{:?}", info.storage),
        t.n_points(),
        t.frames(),
        t.rate,
        t.analog.channels(),
        t.analog.samples(),
        t.events.len(),
        info.warnings.len()
    );
    (row, fails)
}

fn run(dir: &Path, man: &HashMap<String, Expect>) -> (usize, usize, Vec<String>) {
    let files = common::c3d_files(dir);
    let (mut read, mut errored) = (0, 0);
    let mut fails = Vec::new();
    for f in &files {
        let rel = f
            .strip_prefix(dir)
            .unwrap_or(f)
            .to_string_lossy()
            .replace('\\', "/");
        let (row, mut fl) = check(f, &rel, man.get(&rel));
        if row.contains(" ERROR ") || row.ends_with("PANIC") {
            errored += 1;
        } else {
            read += 1;
        }
        println!("{row}");
        fails.append(&mut fl);
    }
    (read, errored, fails)
}

#[test]
fn committed_samples() {
    let dir = common::committed_dir();
    let (read, errored, fails) = run(&dir, &HashMap::new());
    println!("committed samples: {read} read, {errored} failed cleanly");
    assert!(read >= 3, "the committed samples must read");
    assert_eq!(errored, 0);
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}

#[test]
fn realdata_corpus() {
    let Some(dir) = realdata::require_dir() else {
        return;
    };
    let man = manifest(&dir);
    let (read, errored, fails) = run(&dir, &man);
    println!(
        "corpus: {read} read, {errored} failed cleanly, {} problems",
        fails.len()
    );
    assert!(fails.is_empty(), "{}", fails.join("\n"));
    assert!(read > 0);
}

/// The committed samples hold one trial in three encodings: they must decode alike.
#[test]
fn processors_agree_on_the_same_trial() {
    let dir = common::committed_dir();
    let read = |name: &str| c3d::read(&std::fs::read(dir.join(name)).unwrap()).unwrap();
    let (intel, mips, dec) = (
        read("pc_real.c3d"),
        read("sgi_real.c3d"),
        read("dec_int.c3d"),
    );
    // Same floats, different byte order: identical.
    assert!(
        common::trial_diffs(&intel, &mips).is_empty(),
        "{:?}",
        common::trial_diffs(&intel, &mips)
    );
    // DEC integer storage: within half a scale step of the float file.
    let FormatExtra::C3d(info) = &dec.extra else {
        panic!()
    };
    assert_eq!(info.processor, mocap_io::c3d::Processor::Dec);
    assert_eq!(info.storage, mocap_io::c3d::Storage::Integer);
    assert_eq!(dec.points.shape(), intel.points.shape());
    let mut compared = 0;
    for (a, b) in dec.points.iter().zip(intel.points.iter()) {
        if a.is_finite() && b.is_finite() {
            assert!(
                (a - b).abs() <= info.point_scale * 0.51 + 1e-3,
                "{a} vs {b}"
            );
            compared += 1;
        }
    }
    assert!(compared > 36 * 89 * 3 / 2, "{compared}");
    assert_eq!(dec.labels, intel.labels);
    assert_eq!(dec.analog.channels(), 16);
    assert_eq!(dec.analog.rate, 200.0);
    assert_eq!(intel.rate, 50.0);
    assert_eq!(intel.labels.len(), 36);
}

/// Vicon exports that store a gap as (0, 0, 0) with the residual word -1 written unsigned
/// (65535.0): the reader keeps those samples as stored (a conversion writes them back),
/// and labelling's view of the trial ([`Trial::hide_coded_gaps`]) makes them gaps, the
/// others keeping their data. Vicon_analysis.c3d starts with 114 frames in which no
/// marker was reconstructed.
#[test]
fn unsigned_invalid_residual_words_are_gaps() {
    let Some(dir) = realdata::require_dir() else {
        return;
    };
    let path = dir.join("c3d.org/sample23/Vicon_analysis.c3d");
    if !path.is_file() {
        println!("SKIP: {} not found", path.display());
        return;
    }
    let mut t = mocap_io::read_trial(&path).unwrap();
    let lasi = t.labels.iter().position(|l| l == "LASI").unwrap();
    assert!(t.is_visible(0, lasi) && t.is_coded_gap(0, lasi));
    let coded = t.coded_gaps();
    assert_eq!(t.hide_coded_gaps(), coded);
    assert!(coded > 20_000, "{coded}");
    let visible = |f: usize| (0..t.n_points()).filter(|&p| t.is_visible(f, p)).count();
    assert_eq!(visible(0), 0, "frame 1 has no reconstructed marker");
    assert_eq!(visible(113), 0);
    assert!(!t.is_visible(200, lasi));
    assert!(t.is_visible(300, lasi));
    let p = t.point(300, lasi).unwrap();
    assert!((p[2] - 935.07).abs() < 0.01, "LASI height {}", p[2]);
    // No visible sample sits at the origin.
    for f in 0..t.frames() {
        for q in 0..t.n_points() {
            if let Some(p) = t.point(f, q) {
                assert!(p != [0.0; 3], "frame {f} point {q} at the origin");
            }
        }
    }
}
