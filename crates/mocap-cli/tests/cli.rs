//! End-to-end tests of the `mocap-label` binary: real files in, exit codes, outputs parsed
//! back.

mod common;

use std::path::Path;
use std::process::Output;

use common::{run, sample};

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

/// Counts the occurrences of `needle` in `hay`.
fn count(hay: &str, needle: &str) -> usize {
    hay.matches(needle).count()
}

#[test]
fn an_error_is_one_line_naming_the_file_and_the_cause_once() {
    let d = tempfile::tempdir().unwrap();
    let missing = d.path().join("missing.c3d");
    let cause = std::fs::read(&missing).unwrap_err().to_string();
    let o = run(&["label", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert_eq!(count(&err, "missing.c3d"), 1, "{err}");
    assert_eq!(count(&err, &cause), 1, "{err}");
    assert!(err.starts_with("error: "), "{err}");
    // A file that is there but is no trial: the file and the format's complaint, once.
    let bad = d.path().join("broken.c3d");
    std::fs::write(&bad, b"this is not a c3d file at all, not even close").unwrap();
    let o = run(&["label", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert_eq!(count(&err, "broken.c3d"), 1, "{err}");
    assert_eq!(count(&err, "C3D"), 1, "{err}");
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

/// `relabel` applies a corrections file: one correction swaps LKNE and RKNE over 100
/// frames (both move), the output's sidecar marks the corrected pieces manual, a file
/// made on another labelling is refused naming the problem, and a report of a trial
/// whose label is markup carries it only as escaped text.
#[test]
fn relabel_applies_corrections_and_the_report_escapes_labels() {
    let d = tempfile::tempdir().unwrap();
    let s = sample();
    let o = run(&["info", "--json", s.to_str().unwrap()]);
    let info: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let labels: Vec<String> = info["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap().to_string())
        .collect();
    let lkne = labels.iter().position(|l| l == "LKNE").unwrap();
    let fixes = d.path().join("fixes.json");
    let write_fixes = |from: &str, to: &str| {
        let j = serde_json::json!({"format": "mocap-label-fixes/1", "trial": "x", "frames": 721,
            "corrections": [{"point": lkne, "first": 0, "last": 99, "from": from, "to": to}]});
        std::fs::write(&fixes, j.to_string()).unwrap();
    };
    write_fixes("LKNE", "RKNE");
    let out = d.path().join("fixed.c3d");
    let o = run(&[
        "relabel",
        s.to_str().unwrap(),
        fixes.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["corrections"][0]["moved"], 100);
    assert_eq!(v["corrections"][0]["exchanged"], 100);
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("fixed.json")).unwrap())
            .unwrap();
    assert_eq!(side["corrections"].as_array().unwrap().len(), 1);
    let rkne = side["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["label"] == "RKNE")
        .unwrap();
    let manual: Vec<bool> = rkne["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["manual"].as_bool().unwrap())
        .collect();
    assert!(manual.contains(&true), "{rkne}");
    // The swap is real: the knees' heights exchange over the first 100 frames only.
    let trc = d.path().join("fixed.trc");
    assert!(
        run(&["convert", out.to_str().unwrap(), trc.to_str().unwrap()])
            .status
            .success()
    );
    let src_trc = d.path().join("src.trc");
    assert!(
        run(&["convert", s.to_str().unwrap(), src_trc.to_str().unwrap()])
            .status
            .success()
    );
    let row = |path: &Path, frame: usize| -> Vec<String> {
        let text = std::fs::read_to_string(path).unwrap();
        text.lines()
            .nth(5 + frame)
            .unwrap()
            .split('\t')
            .map(String::from)
            .collect()
    };
    let rk = labels.iter().position(|l| l == "RKNE").unwrap();
    let (a, b) = (row(&src_trc, 50), row(&trc, 50));
    assert_eq!(b[2 + 3 * lkne..5 + 3 * lkne], a[2 + 3 * rk..5 + 3 * rk]);
    assert_eq!(b[2 + 3 * rk..5 + 3 * rk], a[2 + 3 * lkne..5 + 3 * lkne]);
    let (a, b) = (row(&src_trc, 300), row(&trc, 300));
    assert_eq!(b[2 + 3 * lkne..5 + 3 * lkne], a[2 + 3 * lkne..5 + 3 * lkne]);
    // Made on another labelling: refused, naming the correction.
    write_fixes("RKNE", "LKNE");
    let o = run(&[
        "relabel",
        s.to_str().unwrap(),
        fixes.to_str().unwrap(),
        "-o",
        d.path().join("x.c3d").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("correction 0"), "{}", stderr(&o));
    // Never over the input.
    write_fixes("LKNE", "RKNE");
    let o = run(&[
        "relabel",
        out.to_str().unwrap(),
        fixes.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    // A label that is markup.
    write_fixes("LKNE", "</script><img src=x onerror=alert(1)>");
    let hostile = d.path().join("hostile.c3d");
    assert!(run(&[
        "relabel",
        s.to_str().unwrap(),
        fixes.to_str().unwrap(),
        "-o",
        hostile.to_str().unwrap()
    ])
    .status
    .success());
    let html = d.path().join("h.html");
    assert!(run(&[
        "report",
        hostile.to_str().unwrap(),
        "-o",
        html.to_str().unwrap()
    ])
    .status
    .success());
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(!page.contains("<img") && !page.contains("</script><img"));
    assert!(page.contains("&lt;img src=x onerror=alert(1)&gt;"));
    assert!(page.contains("<canvas id=\"view\"") && page.contains("id=\"mocap-data\""));
    assert_eq!(
        page.matches("</script>").count(),
        2,
        "only the page's own scripts end"
    );
}
