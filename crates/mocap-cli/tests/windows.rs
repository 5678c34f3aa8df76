//! `mocap-label windows` end to end on the committed Plug-in Gait sample.

mod common;

use std::path::Path;
use std::process::Output;

use common::{run, sample};

fn manifest(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap()
}

/// `windows` on the sample with plug-in-gait, `--variant variant`, step 50 and `flags`,
/// into `out`.
fn export_sample(out: &Path, variant: &str, flags: &[&str]) -> Output {
    let (s, o) = (sample(), out.to_str().unwrap().to_string());
    let mut args = vec![
        "windows",
        "--markerset",
        "plug-in-gait",
        "--variant",
        variant,
        "--set",
        "step=50",
        "--out",
        &o,
    ];
    args.extend_from_slice(flags);
    args.push(s.to_str().unwrap());
    run(&args)
}

#[test]
fn windows_exports_the_sample() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("train");
    let s = sample();
    let o = run(&[
        "windows",
        "--markerset",
        "plug-in-gait",
        "--out",
        out.to_str().unwrap(),
        "--shard-size",
        "1000",
        s.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = manifest(&out);
    assert_eq!(m["format"], "mocap-label-windows/1");
    assert_eq!(m["features"], 62);
    assert_eq!(m["window"], 10);
    assert_eq!(m["classes"].as_array().unwrap().len(), 39);
    let n = m["windows"].as_u64().unwrap();
    assert!(n > 1000, "{n} windows");
    let mut total = 0;
    for sh in m["shards"].as_array().unwrap() {
        let w = sh["windows"].as_u64().unwrap();
        total += w;
        let bytes = std::fs::read(out.join(sh["file"].as_str().unwrap())).unwrap();
        let h = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        assert_eq!(bytes.len(), 8 + h + (w * 10 * 62 * 4 + 5 * w * 8) as usize);
        let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + h]).unwrap();
        assert_eq!(header["x"]["shape"], serde_json::json!([w, 10, 62]));
        assert_eq!(header["y"]["dtype"], "I64");
    }
    assert_eq!(total, n);
    let scales = m["config"]["scales"].clone();
    assert!(scales["position"].as_f64().unwrap() > 0.01);
    // Reusing the manifest's config keeps its scales; options override the rest.
    let out2 = d.path().join("val");
    let o = run(&[
        "windows",
        "--markerset",
        "plug-in-gait",
        "--out",
        out2.to_str().unwrap(),
        "--config",
        out.join("manifest.json").to_str().unwrap(),
        "--set",
        "neighbours=4",
        s.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m2 = manifest(&out2);
    assert_eq!(m2["config"]["scales"], scales);
    assert_eq!(m2["features"], 2 + 6 * 4);
}

#[test]
fn windows_errors_exit_1() {
    let d = tempfile::tempdir().unwrap();
    let s = sample();
    let o = run(&[
        "windows",
        "--markerset",
        "no-such-set",
        "--out",
        d.path().to_str().unwrap(),
        s.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let o = run(&[
        "windows",
        "--markerset",
        "plug-in-gait",
        "--out",
        d.path().to_str().unwrap(),
        "--set",
        "window=0",
        s.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("window"));
}

/// Every `--variant` is stored by its name in the config, as models and `models` read it,
/// and reads back as that variant.
#[test]
fn variants_are_stored_in_the_config() {
    let d = tempfile::tempdir().unwrap();
    for v in ["upright", "local", "body", "relative", "absolute"] {
        let out = d.path().join(v);
        let o = export_sample(&out, v, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let c = &manifest(&out)["config"];
        assert_eq!(c["variant"], v, "{v}");
        assert!(c.get("local_heading").is_none(), "{v}");
        let cfg: mocap_features::FeatureConfig = serde_json::from_value(c.clone()).unwrap();
        assert_eq!(cfg.variant.name(), v);
    }
}

/// `--own-height` adds one value per frame (F = 3 + 6 K) and is stored; with the
/// relative variant it is refused, naming the setting. `--facing` adds two more.
#[test]
fn own_height_is_stored_and_needs_a_body_variant() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("h");
    let o = export_sample(&out, "local", &["--own-height"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = manifest(&out);
    assert_eq!(m["config"]["own_height"], true);
    assert_eq!(m["config"]["neighbours"], 10);
    assert_eq!(m["features"], 63, "{m}");
    let o = export_sample(&d.path().join("r"), "relative", &["--own-height"]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("own_height"), "{e}");
    // `--facing` adds two more (F = 5 + 6 K).
    let out = d.path().join("f");
    let o = export_sample(&out, "local", &["--own-height", "--facing"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = manifest(&out);
    assert_eq!(m["config"]["facing"], true);
    assert_eq!(m["features"], 65, "{m}");
    // `--no-own-height` and `--no-facing` take them off a reused configuration; of a pair
    // the last one given wins.
    let config = out.join("manifest.json");
    let out = d.path().join("n");
    let o = export_sample(
        &out,
        "local",
        &[
            "--config",
            config.to_str().unwrap(),
            "--no-own-height",
            "--facing",
            "--no-facing",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = manifest(&out);
    assert_eq!(m["config"]["own_height"], false);
    assert_eq!(m["config"]["facing"], false);
    assert_eq!(m["features"], 62, "{m}");
}
