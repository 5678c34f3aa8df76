//! End-to-end tests of the `mocap-label` binary: real files in, exit codes, outputs parsed
//! back.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mocap-label"))
}

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/samples/nexgen-walk.c3d")
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn info_json_on_the_sample() {
    let s = sample();
    let o = run(&["info", "--json", s.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    for key in [
        "path",
        "format",
        "processor",
        "frames",
        "rate",
        "points",
        "labels",
        "analog_channels",
        "analog_rate",
        "events",
        "first_frame",
        "last_frame",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["format"], "C3D");
    assert_eq!(v["processor"], "Intel");
    assert_eq!(v["frames"], 721);
    assert_eq!(v["points"], 40);
    assert_eq!(v["labels"].as_array().unwrap().len(), 40);
    // Several files give an array.
    let o = run(&["info", "--json", s.to_str().unwrap(), s.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 2);
}

#[test]
fn usage_error_exits_2() {
    let o = run(&["info"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["no-such-command"]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
}

#[test]
fn bad_file_exits_1_and_names_it() {
    let d = tempfile::tempdir().unwrap();
    let bad = d.path().join("broken.c3d");
    std::fs::write(&bad, b"this is not a c3d file at all, not even close").unwrap();
    let o = run(&["info", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("broken.c3d"), "{}", stderr(&o));
    let o = run(&["info", d.path().join("missing.c3d").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("missing.c3d"));
}

#[test]
fn convert_roundtrip_and_refuses_its_input() {
    let d = tempfile::tempdir().unwrap();
    let input = d.path().join("walk.c3d");
    std::fs::copy(sample(), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let trc = d.path().join("walk.trc");
    let o = run(&["convert", input.to_str().unwrap(), trc.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["info", "--json", trc.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["frames"], 721);
    assert_eq!(v["points"], 40);
    // Back to C3D.
    let back = d.path().join("back.c3d");
    let o = run(&["convert", trc.to_str().unwrap(), back.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Over the input: refused, input untouched, no temporary files left.
    let o = run(&["convert", input.to_str().unwrap(), input.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("overwrite"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&input).unwrap(), before);
    let leftovers: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn analyze_reports_every_file_including_broken_ones() {
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(sample(), d.path().join("a.c3d")).unwrap();
    std::fs::write(d.path().join("b.c3d"), vec![0u8; 700]).unwrap();
    std::fs::copy(sample(), d.path().join("c.c3d")).unwrap();
    let csv = d.path().join("table.csv");
    let o = run(&[
        "analyze",
        d.path().to_str().unwrap(),
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("path,format,frames,frames_with_markers,mean_markers,max_markers"));
    assert_eq!(lines.len(), 4, "{text}");
    assert!(lines[1].contains("a.c3d") && lines[1].contains(",721,"));
    assert!(lines[2].contains("b.c3d") && lines[2].ends_with(|c: char| c != ','));
    let o = run(&["analyze", "--json", d.path().to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert!(rows[1]["error"].is_string());
    assert_eq!(rows[0]["frames"], 721);
    assert_eq!(rows[0]["markerset"], "plug-in-gait");
    let xml = d.path().join("table.xml");
    let o = run(&[
        "analyze",
        d.path().to_str().unwrap(),
        "-o",
        xml.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&xml).unwrap();
    assert_eq!(text.matches("<row>").count(), 3);
}

#[test]
fn report_writes_a_self_contained_page() {
    let d = tempfile::tempdir().unwrap();
    let html = d.path().join("r.html");
    let s = sample();
    let o = run(&[
        "report",
        s.to_str().unwrap(),
        "-o",
        html.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["labels"], 40);
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("<svg") && page.contains("LASI"));
    // No network: the only URL is the SVG namespace.
    assert!(page
        .replace("http://www.w3.org/2000/svg", "")
        .find("http")
        .is_none());
    assert!(!page.contains("<script src") && !page.contains("<link"));
}
