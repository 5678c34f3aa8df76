//! The page `mocap-label eval --html FILE` writes: one self-contained HTML file (inline
//! SVG and CSS, no script, no network) drawn from the same report `eval --json` prints.

use std::fmt::Write as _;

use super::eval::Report;
use crate::html::escape as esc;

/// How many confused pairs the table shows.
const CONFUSED_ROWS: usize = 30;

const STYLE: &str = "\
body{font-family:system-ui,sans-serif;margin:24px;color:#222;max-width:1100px}\
h2{margin-top:32px;border-bottom:1px solid #ddd;padding-bottom:4px}\
table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}\
th{background:#f0f0f0}td.l,th.l{text-align:left}tr.failed td{background:#fdecea}\
.settings td:first-child{text-align:left;background:#fafafa}\
.figs{display:flex;flex-wrap:wrap;gap:12px;margin:12px 0}\
.fig{border:1px solid #ddd;border-radius:6px;padding:8px 14px;min-width:110px}\
.fig .v{font-size:24px;font-weight:600}.fig .k{font-size:12px;color:#666}\
.bar{display:inline-block;height:10px;background:#c0504d;vertical-align:middle}\
td.barcell{width:160px;text-align:left}\
.row{display:flex;flex-wrap:wrap;gap:24px;align-items:flex-start}\
svg text{font-family:system-ui,sans-serif}.note{color:#666;font-size:13px}";

/// A figure with 4 decimals, or a dash.
fn fmt(v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.4}"),
        _ => "&ndash;".to_string(),
    }
}

/// Bar colour of an accuracy: red below 0.9, amber below 0.98, green above.
fn colour(acc: f64) -> &'static str {
    if acc < 0.9 {
        "#c0504d"
    } else if acc < 0.98 {
        "#e3a21a"
    } else {
        "#4f9d4f"
    }
}

/// The whole page.
pub(crate) fn page(r: &Report) -> String {
    let mut s = String::with_capacity(64 * 1024);
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
<title>mocap-label eval: {m}</title><style>{STYLE}</style></head><body>\n\
<h1>Evaluation: model {m}</h1>\n",
        m = esc(&r.model)
    );
    header(&mut s, r);
    per_label(&mut s, r);
    confusion(&mut s, r);
    reliability(&mut s, r);
    trials(&mut s, r);
    s.push_str("<p class=\"note\">Written by mocap-label eval.</p>\n</body></html>\n");
    s
}

/// Settings and headline figures.
fn header(s: &mut String, r: &Report) {
    let sc = &r.scores;
    let c = &sc.counts;
    let failed = r.per_file.iter().filter(|f| f.error.is_some()).count();
    let set = &r.settings;
    s.push_str("<section id=\"summary\">\n<table class=\"settings\">\n");
    let rows = [
        ("model", esc(&r.model)),
        ("marker set", esc(&r.markerset)),
        ("occlude (mean hidden markers)", set.occlusions.to_string()),
        ("ghosts (mean present)", set.ghosts.to_string()),
        ("noise (mm)", set.noise_mm.to_string()),
        ("seed", set.seed.to_string()),
        ("trials", format!("{} evaluated, {failed} failed", c.trials)),
        (
            "marker-frames",
            format!(
                "{} true ({} correct, {} missed), {} extraneous",
                c.true_marker_frames, c.correct, c.missed, c.extraneous_frames
            ),
        ),
    ];
    for (k, v) in rows {
        let _ = writeln!(s, "<tr><td>{k}</td><td class=\"l\">{v}</td></tr>");
    }
    s.push_str("</table>\n<div class=\"figs\">\n");
    let figs = [
        ("accuracy", "accuracy", sc.accuracy),
        ("precision", "precision", sc.precision),
        ("f1-macro", "macro F1", sc.f1_macro),
        ("ghost-rejection", "ghost rejection", sc.ghost_rejection),
        ("ece", "ECE", sc.ece),
    ];
    for (id, name, v) in figs {
        // data-value: the exact figure of the JSON report (shortest round-trip form).
        let _ = writeln!(
            s,
            "<div class=\"fig\"><div class=\"v\" id=\"{id}\" data-value=\"{v}\">{}</div>\
<div class=\"k\">{name}</div></div>",
            fmt(Some(v))
        );
    }
    s.push_str("</div>\n</section>\n");
}

/// Recall per label, worst first, as an SVG bar chart.
fn per_label(s: &mut String, r: &Report) {
    let mut rows: Vec<(&String, f64, u64)> = r
        .scores
        .per_label
        .iter()
        .filter(|(_, l)| l.support > 0)
        .map(|(k, l)| (k, l.recall, l.support))
        .collect();
    rows.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(b.0)));
    let absent = r.scores.per_label.len() - rows.len();
    s.push_str(
        "<section id=\"per-label\">\n<h2>Per-label accuracy</h2>\n\
<p class=\"note\">Recall of each label (correct / true marker-frames), worst first; n = true marker-frames.</p>\n",
    );
    if rows.is_empty() {
        s.push_str("<p>No label of the marker set occurs in the truth.</p>\n");
    } else {
        let (lw, bw, rh) = (120.0, 480.0, 18.0);
        let w = lw + bw + 150.0;
        let h = rh * rows.len() as f64 + 24.0;
        let _ = writeln!(
            s,
            "<svg id=\"per-label-bars\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
viewBox=\"0 0 {w} {h}\" role=\"img\" aria-label=\"per-label accuracy\">"
        );
        for (i, (label, recall, support)) in rows.iter().enumerate() {
            let y = i as f64 * rh;
            let l = esc(label);
            let _ = writeln!(
                s,
                "<g><title>{l}: {recall:.4} of {support} marker-frames</title>\
<text x=\"{tx}\" y=\"{ty:.1}\" font-size=\"12\" text-anchor=\"end\">{l}</text>\
<rect x=\"{lw}\" y=\"{ry:.1}\" width=\"{bw}\" height=\"{bh:.1}\" fill=\"#eee\"/>\
<rect x=\"{lw}\" y=\"{ry:.1}\" width=\"{rw:.1}\" height=\"{bh:.1}\" fill=\"{c}\"/>\
<text x=\"{vx}\" y=\"{ty:.1}\" font-size=\"12\">{recall:.4} (n={support})</text></g>",
                tx = lw - 6.0,
                ty = y + rh - 5.0,
                ry = y + 2.0,
                bh = rh - 4.0,
                rw = recall.clamp(0.0, 1.0) * bw,
                c = colour(*recall),
                vx = lw + bw + 6.0,
            );
        }
        // Axis: 0, 0.5, 1.
        let ay = rh * rows.len() as f64 + 2.0;
        let _ = writeln!(
            s,
            "<line x1=\"{lw}\" y1=\"{ay}\" x2=\"{x1}\" y2=\"{ay}\" stroke=\"#999\"/>",
            x1 = lw + bw
        );
        for t in [0.0, 0.5, 1.0] {
            let _ = writeln!(
                s,
                "<text x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"11\" text-anchor=\"middle\" fill=\"#666\">{t}</text>",
                x = lw + t * bw,
                y = ay + 14.0
            );
        }
        s.push_str("</svg>\n");
    }
    if absent > 0 {
        let _ = writeln!(
            s,
            "<p class=\"note\">{absent} label(s) predicted but absent from the truth are not shown.</p>"
        );
    }
    s.push_str("</section>\n");
}

/// The confused pairs, with a bar per row.
fn confusion(s: &mut String, r: &Report) {
    let pairs = &r.scores.confused;
    s.push_str(
        "<section id=\"confusion\">\n<h2>Confused pairs</h2>\n\
<p class=\"note\">Truth label (or extraneous: ghosts and markers outside the set) given another label, \
most marker-frames first.</p>\n<table id=\"confusion-table\">\n\
<tr><th class=\"l\">truth</th><th class=\"l\">predicted</th><th>marker-frames</th><th class=\"l\"></th></tr>\n",
    );
    let max = pairs.iter().map(|c| c.frames).max().unwrap_or(0).max(1) as f64;
    for c in pairs.iter().take(CONFUSED_ROWS) {
        let _ = writeln!(
            s,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td>\
<td class=\"barcell\"><span class=\"bar\" style=\"width:{:.1}px\"></span></td></tr>",
            esc(&c.truth),
            esc(&c.predicted),
            c.frames,
            c.frames as f64 / max * 150.0
        );
    }
    if pairs.is_empty() {
        s.push_str("<tr><td class=\"l\" colspan=\"4\">No confused pairs.</td></tr>\n");
    }
    s.push_str("</table>\n</section>\n");
}

/// The reliability diagram (accuracy against confidence over the 10 bins) and its table.
fn reliability(s: &mut String, r: &Report) {
    let bins = &r.scores.reliability;
    let (ml, mt, pw, ph) = (44.0, 12.0, 300.0, 300.0);
    let (w, h) = (ml + pw + 16.0, mt + ph + 58.0);
    let x = |v: f64| ml + v.clamp(0.0, 1.0) * pw;
    let y = |v: f64| mt + (1.0 - v.clamp(0.0, 1.0)) * ph;
    s.push_str(
        "<section id=\"reliability\">\n<h2>Reliability</h2>\n\
<p class=\"note\">Marker-frames given a label, in 10 equal-width confidence bins: the bar is the fraction \
labelled correctly, the dot the mean confidence; a calibrated labeller sits on the diagonal. \
The count of marker-frames per bin is under the axis.</p>\n<div class=\"row\">\n",
    );
    let _ = writeln!(
        s,
        "<svg id=\"reliability-diagram\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
viewBox=\"0 0 {w} {h}\" role=\"img\" aria-label=\"reliability diagram\">\
<rect x=\"{ml}\" y=\"{mt}\" width=\"{pw}\" height=\"{ph}\" fill=\"#fafafa\" stroke=\"#999\"/>"
    );
    for i in 0..=5 {
        let t = i as f64 / 5.0;
        let _ = writeln!(
            s,
            "<line x1=\"{ml}\" y1=\"{yy:.1}\" x2=\"{x1}\" y2=\"{yy:.1}\" stroke=\"#e4e4e4\"/>\
<text x=\"{tx}\" y=\"{ty:.1}\" font-size=\"11\" text-anchor=\"end\" fill=\"#666\">{t:.1}</text>\
<text x=\"{xx:.1}\" y=\"{bx}\" font-size=\"11\" text-anchor=\"middle\" fill=\"#666\">{t:.1}</text>",
            yy = y(t),
            x1 = ml + pw,
            tx = ml - 4.0,
            ty = y(t) + 4.0,
            xx = x(t),
            bx = mt + ph + 14.0,
        );
    }
    for b in bins {
        let (x0, x1) = (x(b.lower), x(b.upper));
        if let (Some(acc), Some(conf)) = (b.accuracy, b.mean_confidence) {
            let _ = writeln!(
                s,
                "<g><title>{lo:.1}-{hi:.1}: accuracy {acc:.4}, mean confidence {conf:.4}, {n} marker-frames</title>\
<rect x=\"{rx:.1}\" y=\"{ry:.1}\" width=\"{rw:.1}\" height=\"{rh:.1}\" fill=\"#4f81bd\" fill-opacity=\"0.7\" stroke=\"#2f5f9d\"/>\
<circle cx=\"{cx:.1}\" cy=\"{ry:.1}\" r=\"3.5\" fill=\"#c0504d\"/></g>",
                lo = b.lower,
                hi = b.upper,
                n = b.frames,
                rx = x0 + 1.0,
                ry = y(acc),
                rw = (x1 - x0 - 2.0).max(0.0),
                rh = y(0.0) - y(acc),
                cx = x(conf),
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{cx:.1}\" y=\"{cy}\" font-size=\"9\" text-anchor=\"middle\" fill=\"#444\">{}</text>",
            b.frames,
            cx = (x0 + x1) / 2.0,
            cy = mt + ph + 28.0,
        );
    }
    let _ = writeln!(
        s,
        "<line x1=\"{x0}\" y1=\"{y0}\" x2=\"{x1}\" y2=\"{y1}\" stroke=\"#666\" stroke-dasharray=\"4 3\"/>\
<text x=\"{mx}\" y=\"{ly}\" font-size=\"12\" text-anchor=\"middle\">confidence</text>\
<text x=\"12\" y=\"{my}\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 12 {my})\">accuracy</text>\
</svg>",
        x0 = x(0.0),
        y0 = y(0.0),
        x1 = x(1.0),
        y1 = y(1.0),
        mx = ml + pw / 2.0,
        ly = mt + ph + 48.0,
        my = mt + ph / 2.0,
    );
    let _ = writeln!(
        s,
        "<div><div class=\"fig\"><div class=\"v\">{}</div><div class=\"k\">ECE (expected calibration error)</div></div>\n\
<table id=\"reliability-table\"><tr><th class=\"l\">confidence</th><th>marker-frames</th>\
<th>mean confidence</th><th>accuracy</th></tr>",
        fmt(Some(r.scores.ece))
    );
    for b in bins {
        let _ = writeln!(
            s,
            "<tr><td class=\"l\">{:.1}&ndash;{:.1}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            b.lower,
            b.upper,
            b.frames,
            fmt(b.mean_confidence),
            fmt(b.accuracy)
        );
    }
    s.push_str("</table></div>\n</div>\n</section>\n");
}

/// The per-trial and per-task tables.
fn trials(s: &mut String, r: &Report) {
    s.push_str(
        "<section id=\"trials\">\n<h2>Trials</h2>\n<table id=\"per-trial\">\n\
<tr><th class=\"l\">file</th><th class=\"l\">task</th><th>accuracy</th><th>ghost rejection</th>\
<th>pieces</th><th class=\"l\">error</th></tr>\n",
    );
    for f in &r.per_file {
        let _ = writeln!(
            s,
            "<tr{}><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td>\
<td class=\"l\">{}</td></tr>",
            if f.error.is_some() {
                " class=\"failed\""
            } else {
                ""
            },
            esc(&f.path),
            f.task.as_deref().map(esc).unwrap_or_default(),
            fmt(f.accuracy),
            fmt(f.ghost_rejection),
            f.pieces,
            f.error.as_deref().map(esc).unwrap_or_default()
        );
    }
    s.push_str("</table>\n");
    if !r.per_task.is_empty() {
        s.push_str(
            "<h3>Per task</h3>\n<table id=\"per-task\">\n<tr><th class=\"l\">task</th><th>trials</th>\
<th>accuracy</th><th>ghost rejection</th><th>macro F1</th></tr>\n",
        );
        for (t, row) in &r.per_task {
            let _ = writeln!(
                s,
                "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(t),
                row.trials,
                fmt(Some(row.accuracy)),
                fmt(Some(row.ghost_rejection)),
                fmt(Some(row.f1_macro))
            );
        }
        s.push_str("</table>\n");
    }
    s.push_str("</section>\n");
}

#[cfg(test)]
mod tests {
    use super::super::eval::{FileRow, TaskRow};
    use super::*;
    use mocap_eval::{Corruption, PieceTruth, Prediction};

    /// A report with a hostile label and file name, confusions and several bins.
    fn report() -> Report {
        let classes: Vec<String> = ["<script>", "B&B"].iter().map(|s| s.to_string()).collect();
        let t = |class: Option<usize>, last: usize| PieceTruth {
            class,
            source: class,
            first: 0,
            last,
        };
        let p = |class: Option<usize>, confidence: f32| Prediction { class, confidence };
        let truth = [t(Some(0), 9), t(Some(1), 19), t(None, 4)];
        let pred = [p(Some(0), 0.95), p(Some(0), 0.45), p(Some(1), 0.15)];
        let scores = mocap_eval::score(&classes, &truth, &pred);
        let mut per_task = std::collections::BTreeMap::new();
        per_task.insert(
            "<i>walk".to_string(),
            TaskRow {
                trials: 1,
                accuracy: scores.accuracy,
                ghost_rejection: scores.ghost_rejection,
                f1_macro: scores.f1_macro,
            },
        );
        Report {
            network: Default::default(),
            model: "m<1>".into(),
            markerset: "set\"x".into(),
            per_task,
            per_file: vec![
                FileRow {
                    path: "dir/a<b>.c3d".into(),
                    task: Some("<i>walk".into()),
                    accuracy: Some(scores.accuracy),
                    ghost_rejection: Some(scores.ghost_rejection),
                    pieces: 3,
                    error: None,
                },
                FileRow {
                    path: "bad.c3d".into(),
                    task: None,
                    accuracy: None,
                    ghost_rejection: None,
                    pieces: 0,
                    error: Some("bad.c3d: <broken>".into()),
                },
            ],
            settings: Corruption {
                occlusions: 2.0,
                ghosts: 1.0,
                noise_mm: 0.5,
                seed: 7,
                pack_gap: 4,
                extras: 0,
            },
            scores,
        }
    }

    #[test]
    fn page_has_sections_and_escapes_trial_text() {
        let r = report();
        let s = page(&r);
        for id in [
            "id=\"summary\"",
            "id=\"per-label-bars\"",
            "id=\"confusion-table\"",
            "id=\"reliability-diagram\"",
            "id=\"per-trial\"",
            "id=\"per-task\"",
        ] {
            assert!(s.contains(id), "missing {id}");
        }
        // Hostile text is escaped everywhere, never raw.
        for raw in ["<script>", "<b>", "<i>", "<1>", "<broken>", "B&B", "set\"x"] {
            assert!(!s.contains(raw), "raw {raw}");
        }
        for escaped in [
            "&lt;script&gt;",
            "a&lt;b&gt;.c3d",
            "&lt;i&gt;walk",
            "B&amp;B",
            "&lt;broken&gt;",
        ] {
            assert!(s.contains(escaped), "missing {escaped}");
        }
        assert!(!s.contains("<script"), "no script at all");
        // B&B was called <script> on 20 frames: the one truth-label confusion.
        assert!(s.contains(
            "<td class=\"l\">B&amp;B</td><td class=\"l\">&lt;script&gt;</td><td>20</td>"
        ));
        // Headline accuracy: exact value in data-value, 10 / 30 frames.
        let want = format!(
            "id=\"accuracy\" data-value=\"{}\">0.3333<",
            r.scores.accuracy
        );
        assert!(s.contains(&want), "{want}");
        // Two bars per label row (track and value); one dot per non-empty bin.
        assert_eq!(s.matches("<circle").count(), 3);
        assert!(s.matches("<rect").count() >= 4);
        assert!(s.contains("class=\"failed\""));
    }
}
