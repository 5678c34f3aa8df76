//! End-to-end test of `mocap-label eval --html`: a synthetic labelled trial (and a copy
//! whose file name is markup) evaluated with corruption; the page has its sections, the
//! JSON's headline figures, and escapes trial-derived text.

mod common;

use std::path::Path;
use std::process::Output;

use common::{bin, text};

fn synth(out: &Path) {
    let o = bin()
        .args([
            "synth", "--task", "gait", "--frames", "150", "--seed", "3", "-o",
        ])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
}

fn eval(truth: &[&Path], extra: &[&str]) -> Output {
    let mut c = bin();
    c.arg("eval").arg("--truth").args(truth);
    c.args([
        "--occlude",
        "2",
        "--ghosts",
        "1",
        "--seed",
        "1",
        "--threads",
        "1",
    ]);
    c.args(extra).output().unwrap()
}

/// The `data-value` of the element with this id.
fn data_value(page: &str, id: &str) -> f64 {
    let key = format!("id=\"{id}\" data-value=\"");
    let at = page
        .find(&key)
        .unwrap_or_else(|| panic!("no {id} in the page"))
        + key.len();
    let end = at + page[at..].find('"').unwrap();
    page[at..end].parse().unwrap()
}

/// The text of the section with this id.
fn section<'a>(page: &'a str, id: &str) -> &'a str {
    let key = format!("<section id=\"{id}\">");
    let at = page.find(&key).unwrap_or_else(|| panic!("no section {id}"));
    let end = at + page[at..].find("</section>").unwrap();
    &page[at..end]
}

#[test]
fn eval_html_page_matches_json_and_escapes_names() {
    let d = tempfile::tempdir().unwrap();
    let walk = d.path().join("walk.c3d");
    synth(&walk);
    // The same trial under a file name that is markup (with its truth sidecar: its task).
    let odd = d.path().join("a<b>.c3d");
    std::fs::copy(&walk, &odd).unwrap();
    std::fs::copy(
        d.path().join("walk.truth.json"),
        d.path().join("a<b>.truth.json"),
    )
    .unwrap();
    let html = d.path().join("out.html");

    let o = eval(
        &[&walk, &odd],
        &["--html", html.to_str().unwrap(), "--json"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>") && page.trim_end().ends_with("</html>"));

    // The new JSON key: ten bins whose frames are the labelled marker-frames.
    let bins = v["reliability"].as_array().unwrap();
    assert_eq!(bins.len(), 10);
    let frames: u64 = bins.iter().map(|b| b["frames"].as_u64().unwrap()).sum();
    assert_eq!(frames, v["counts"]["predicted"].as_u64().unwrap());
    assert!(frames > 0);

    // Header: settings and the headline figures of the JSON, exactly.
    let head = section(&page, "summary");
    assert!(head.contains("plug-in-gait"), "{head}");
    assert!(head.contains("2 evaluated, 0 failed"), "{head}");
    for (id, key) in [
        ("accuracy", "accuracy"),
        ("precision", "precision"),
        ("f1-macro", "f1_macro"),
        ("ghost-rejection", "ghost_rejection"),
        ("ece", "ece"),
    ] {
        // Exactly, but for serde_json's default float parser, which may read the
        // shortest round-trip form a unit in the last place off.
        let (a, b) = (data_value(&page, id), v[key].as_f64().unwrap());
        assert!(
            (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(1e-300),
            "{id}: {a} against {b}"
        );
    }
    let acc = data_value(&page, "accuracy");
    assert!(
        head.contains(&format!("data-value=\"{acc}\">{acc:.4}<")),
        "{head}"
    );

    // Per-label bars: one row per label with support, recall and support printed.
    let bars = section(&page, "per-label");
    assert!(bars.contains("<svg id=\"per-label-bars\""));
    let labels = v["per_label"].as_object().unwrap();
    assert!(bars.matches("<rect").count() >= labels.len());
    for (name, l) in labels {
        if l["support"].as_u64().unwrap() > 0 {
            assert!(
                bars.contains(&format!(">{name}</text>")),
                "no bar for {name}"
            );
            assert!(bars.contains(&format!("(n={})", l["support"])));
        }
    }

    // Confusion table: a row per confused pair of the JSON, or the empty note.
    let conf = section(&page, "confusion");
    assert!(conf.contains("<table id=\"confusion-table\">"));
    let pairs = v["confused"].as_array().unwrap();
    assert_eq!(
        conf.matches("class=\"bar\"").count(),
        pairs.len().min(30),
        "{conf}"
    );
    if pairs.is_empty() {
        assert!(conf.contains("No confused pairs."));
    }

    // Reliability diagram: the SVG, the diagonal, a bar and dot per non-empty bin, the
    // count per bin, and the ECE beside it.
    let rel = section(&page, "reliability");
    assert!(rel.contains("<svg id=\"reliability-diagram\""));
    assert!(rel.contains("stroke-dasharray"));
    let filled = bins
        .iter()
        .filter(|b| b["frames"].as_u64() > Some(0))
        .count();
    assert_eq!(rel.matches("<circle").count(), filled);
    for b in bins {
        assert!(rel.contains(&format!(">{}</text>", b["frames"])));
    }
    assert!(rel.contains(&format!("{:.4}", v["ece"].as_f64().unwrap())));

    // Per-trial table names both files, the markup one escaped and never raw; per task.
    let trials = section(&page, "trials");
    assert!(trials.contains("<table id=\"per-trial\">"));
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    assert!(
        trials.contains(&esc(&walk.display().to_string())),
        "{trials}"
    );
    assert!(trials.contains("a&lt;b&gt;.c3d"), "{trials}");
    assert!(!page.contains("<b>"), "raw file name in the page");
    assert!(!page.contains("<script"), "the page needs no script");
    assert!(trials.contains("<table id=\"per-task\">"));
    assert!(trials.contains(">gait</td>"));
    for f in v["per_file"].as_array().unwrap() {
        let a = f["accuracy"].as_f64().unwrap();
        assert!(trials.contains(&format!("<td>{a:.4}</td>")));
    }

    // Without --json the same run prints the summary; the page is the same.
    let again = d.path().join("again.html");
    let o = eval(&[&walk, &odd], &["--html", again.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains(&format!("accuracy        {acc:.4}")));
    assert_eq!(std::fs::read_to_string(&again).unwrap(), page);

    // The page never replaces an input trial; an unwritable page names its file.
    let before = std::fs::read(&walk).unwrap();
    let o = eval(&[&walk], &["--html", walk.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("refusing to overwrite"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(std::fs::read(&walk).unwrap(), before);
    let bad = d.path().join("no-such-dir").join("e.html");
    let o = eval(&[&walk], &["--html", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("e.html"), "{}", text(&o.stderr));
}
