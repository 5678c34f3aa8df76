//! Export round trip: shards read back with the `safetensors` crate, checked against the
//! features computed directly, plus the manifest.

use mocap_features::export::{export, read_manifest_config, shard_name};
use mocap_features::{
    compute_array, prepare, reorder, windows, ExportOptions, FeatureConfig, MemorySource, Window,
};
use mocap_io::markerset::{MarkerDef, MarkerSet};
use mocap_io::Trial;
use safetensors::{Dtype, SafeTensors};

fn set() -> MarkerSet {
    MarkerSet::new(
        "tiny",
        ["A", "B", "C", "D"]
            .iter()
            .map(|l| MarkerDef::new(l, ""))
            .collect(),
    )
}

/// Trial `i`: markers C, A, ghost, B (D absent), 60 frames, B with a long gap.
fn trial(i: usize) -> Trial {
    let mut t = Trial::new(60 + 7 * i, 4, 100.0);
    t.labels = vec!["S:C".into(), "A".into(), "*7".into(), "B".into()];
    for f in 0..t.frames() {
        let s = f as f32 / 100.0;
        let x = 1000.0 * s + 30.0 * i as f32;
        t.set_point(f, 0, Some([x, 200.0, 900.0 + 10.0 * (5.0 * s).sin()]));
        t.set_point(f, 1, Some([x + 80.0, 0.0, 1000.0]));
        if f % 20 < 12 {
            t.set_point(f, 2, Some([x - 300.0, 50.0, 20.0]));
        }
        if !(20..35).contains(&f) {
            t.set_point(f, 3, Some([x, -150.0, 950.0]));
        }
    }
    t
}

fn f32s(v: &safetensors::tensor::TensorView<'_>) -> Vec<f32> {
    assert_eq!(v.dtype(), Dtype::F32);
    v.data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

fn i64s(v: &safetensors::tensor::TensorView<'_>) -> Vec<i64> {
    assert_eq!(v.dtype(), Dtype::I64);
    v.data()
        .chunks_exact(8)
        .map(|b| i64::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

#[test]
fn round_trip() {
    for unlabelled in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let mut src = MemorySource {
            trials: (0..3)
                .map(|i| (format!("trial{i}.c3d"), trial(i)))
                .collect(),
        };
        let cfg = FeatureConfig {
            unlabelled_class: unlabelled,
            neighbours: 4,
            ..FeatureConfig::default()
        };
        let opts = ExportOptions {
            shard_size: 17,
            ..ExportOptions::default()
        };
        let sum = export(&mut src, &set(), &cfg, dir.path(), &opts).unwrap();
        let used = sum.config.clone();
        assert!(used.scales.is_some());
        assert_eq!(used.markerset, "tiny");
        let (t, f) = (used.window, used.n_features());
        assert_eq!(f, 2 + 6 * 4);
        // Expected windows: per trial, set markers in set order, then the ghost.
        let mut expect_x = Vec::new();
        let mut expect_meta = Vec::new();
        for i in 0..3 {
            let r = reorder(&trial(i), &set());
            let p = prepare(&r.trial, &used);
            let all = windows(&p, i as u32, &used);
            let keep: Vec<Window> = all
                .into_iter()
                .filter(|w| (w.marker as usize) < 4 || unlabelled)
                .collect();
            let x = compute_array(&p, &keep, &used).unwrap();
            expect_x.extend(x.iter().copied());
            for w in &keep {
                let y = (w.marker as usize).min(4) as i64;
                expect_meta.push((w.len() as i64, y, i as i64, w.marker as i64, w.first as i64));
            }
        }
        let n = expect_meta.len();
        assert_eq!(sum.windows as usize, n);
        assert_eq!(sum.shards.len(), n.div_ceil(17));
        assert_eq!(sum.class_counts[3], 0, "D absent");
        assert_eq!(sum.class_counts.len(), if unlabelled { 5 } else { 4 });
        if unlabelled {
            assert!(sum.class_counts[4] > 0);
        }
        // Read every shard back.
        let mut got_x = Vec::new();
        let mut got_meta = Vec::new();
        for (k, name) in sum.shards.iter().enumerate() {
            assert_eq!(name, &shard_name(k));
            let bytes = std::fs::read(dir.path().join(name)).unwrap();
            let st = SafeTensors::deserialize(&bytes).unwrap();
            let x = st.tensor("x").unwrap();
            let rows = x.shape()[0];
            assert_eq!(x.shape(), &[rows, t, f]);
            assert!(rows <= 17 && rows > 0);
            let xs = f32s(&x);
            let cols: Vec<Vec<i64>> = ["lengths", "y", "trial", "marker", "start"]
                .iter()
                .map(|c| {
                    let v = st.tensor(c).unwrap();
                    assert_eq!(v.shape(), &[rows]);
                    i64s(&v)
                })
                .collect();
            for r in 0..rows {
                let len = cols[0][r] as usize;
                // Zero after the true length.
                assert!(xs[r * t * f + len * f..(r + 1) * t * f]
                    .iter()
                    .all(|v| *v == 0.0));
                got_meta.push((cols[0][r], cols[1][r], cols[2][r], cols[3][r], cols[4][r]));
            }
            got_x.extend(xs);
        }
        assert_eq!(got_meta, expect_meta);
        assert_eq!(got_x, expect_x);
        // Manifest.
        let m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("manifest.json")).unwrap())
                .unwrap();
        assert_eq!(m["format"], "mocap-label-windows/1");
        assert_eq!(m["windows"], n as u64);
        assert_eq!(m["window"], t as u64);
        assert_eq!(m["features"], f as u64);
        assert_eq!(m["trials"].as_array().unwrap().len(), 3);
        assert_eq!(m["trials"][1]["path"], "trial1.c3d");
        assert_eq!(m["trials"][2]["frames"], 74);
        assert_eq!(m["markerset"]["name"], "tiny");
        let classes: Vec<&str> = m["classes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        let mut want = vec!["A", "B", "C", "D"];
        if unlabelled {
            want.push("unlabelled");
        }
        assert_eq!(classes, want);
        let shard_sum: u64 = m["shards"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["windows"].as_u64().unwrap())
            .sum();
        assert_eq!(shard_sum, n as u64);
        assert_eq!(read_manifest_config(dir.path()).unwrap(), used);
        // Re-exporting with the saved config (scales given) reproduces the data, and a
        // larger shard size removes the stale shards.
        let again = export(
            &mut src,
            &set(),
            &used,
            dir.path(),
            &ExportOptions {
                shard_size: 1000,
                ..opts.clone()
            },
        )
        .unwrap();
        assert_eq!(again.config, used);
        assert_eq!(again.shards.len(), 1);
        assert!(!dir.path().join(shard_name(1)).exists());
    }
}

#[test]
fn errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut empty = MemorySource {
        trials: vec![("none".into(), Trial::new(10, 1, 100.0))],
    };
    let cfg = FeatureConfig::default();
    assert!(export(
        &mut empty,
        &set(),
        &cfg,
        dir.path(),
        &ExportOptions::default()
    )
    .is_err());
    let bad = FeatureConfig {
        window: 0,
        ..cfg.clone()
    };
    let mut src = MemorySource {
        trials: vec![("t".into(), trial(0))],
    };
    assert!(export(
        &mut src,
        &set(),
        &bad,
        dir.path(),
        &ExportOptions::default()
    )
    .is_err());
    // Unreadable files: error, or skipped when asked.
    let mut files = mocap_features::FileSource {
        paths: vec![dir.path().join("missing.c3d")],
    };
    assert!(export(
        &mut files,
        &set(),
        &cfg,
        dir.path(),
        &ExportOptions::default()
    )
    .is_err());
}

/// Memory check for the brief (run by hand with `/usr/bin/time -v`): 120,000+ windows.
#[test]
#[ignore]
fn large_export() {
    let dir = tempfile::tempdir().unwrap();
    let mut big = Trial::new(20_000, 30, 100.0);
    for f in 0..big.frames() {
        for p in 0..30 {
            let s = f as f32 / 100.0;
            big.set_point(
                f,
                p,
                Some([
                    1000.0 * s + 10.0 * p as f32,
                    (p * 37 % 300) as f32,
                    (p * 53 % 1700) as f32,
                ]),
            );
        }
    }
    let mut names: Vec<String> = (0..30).map(|i| format!("M{i:02}")).collect();
    big.labels = names.clone();
    let set = MarkerSet::new(
        "big",
        names.drain(..).map(|l| MarkerDef::new(&l, "")).collect(),
    );
    let mut src = MemorySource {
        trials: vec![("big".into(), big)],
    };
    // MOCAP_EXPORT_DIR keeps the output (e.g. to read it from Python).
    let out = std::env::var_os("MOCAP_EXPORT_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| dir.path().to_path_buf());
    let t0 = std::time::Instant::now();
    let s = export(
        &mut src,
        &set,
        &FeatureConfig::default(),
        &out,
        &ExportOptions::default(),
    )
    .unwrap();
    eprintln!(
        "{} windows in {} shards, {:.1} s",
        s.windows,
        s.shards.len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(s.windows > 100_000);
}

/// A trajectory labelled with one of the set's substitutes (as a SACR stands for the two
/// PSIS) is taught as "unlabelled" like any extraneous one: the network has no class for
/// it, and one never asked about it labels it as something else.
#[test]
fn substitutes_are_taught_as_unlabelled() {
    let mut s = set();
    s.substitutes.push(mocap_io::markerset::Substitute {
        label: "E".into(),
        replaces: vec!["C".into(), "D".into()],
    });
    let mut t = trial(0);
    t.labels[2] = "E".into(); // the only point the set does not name
    let dir = tempfile::tempdir().unwrap();
    let mut src = MemorySource {
        trials: vec![("t.c3d".into(), t.clone())],
    };
    let cfg = FeatureConfig {
        unlabelled_class: true,
        neighbours: 4,
        ..FeatureConfig::default()
    };
    let sum = export(&mut src, &s, &cfg, dir.path(), &ExportOptions::default()).unwrap();
    let r = reorder(&t, &s);
    assert_eq!(r.substitutes.len(), 1, "E is recognised as a substitute");
    let used = sum.config.clone();
    let p = prepare(&r.trial, &used);
    let of_e = windows(&p, 0, &used)
        .iter()
        .filter(|w| w.marker as usize == r.substitutes[0])
        .count();
    assert!(of_e > 0);
    assert_eq!(
        sum.class_counts[4], of_e as u64,
        "E's windows are unlabelled"
    );
}
