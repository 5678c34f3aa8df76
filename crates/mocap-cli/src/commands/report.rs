//! `mocap-label report IN.labelled.c3d -o report.html`: a self-contained HTML page.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use mocap_io::{atomic_write, is_generic_label, read_trial, same_file, Trial};

use super::CmdResult;
use mocap_model::sidecar::{self, PieceRecord, PointRecord, Sidecar};

/// Write a self-contained HTML report of a labelled trial: a 3D view (markers, sticks,
/// colour by confidence, frame slider, play), corrections made in the page and
/// downloaded as JSON for `relabel`, the pieces that need review, the label timeline,
/// a confidence plot per label, and the summary table.
#[derive(clap::Args)]
#[command(
    after_help = "The page needs no network (one file: inline SVG, CSS and script; the 3D view is drawn on a canvas). \
Fix labels in it: click a marker, pick its label, Apply, then Download corrections and run \
`mocap-label relabel IN FIXES.json -o OUT`. Confidences come from the \
JSON sidecar that `label` writes next to its output (<stem>.json); without it, the timeline is drawn \
from the trial alone.\n\nExamples:\n  mocap-label report walk.labelled.c3d -o walk.html\n  \
mocap-label report walk.labelled.c3d -o walk.html --json"
)]
pub struct Args {
    /// The labelled trial (.c3d, .tdf, .trc).
    input: PathBuf,
    /// The HTML file to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Print a JSON summary of what was written.
    #[arg(long)]
    json: bool,
}

use crate::html::escape as esc;

/// The record of point `p` from the trial alone: its label and visible runs.
fn record_from_trial(trial: &Trial, p: usize) -> PointRecord {
    let label = trial.labels[p].trim().to_string();
    PointRecord {
        index: p,
        label: (!is_generic_label(&label)).then_some(label),
        confidence: f32::NAN,
        pieces: trial
            .visible_runs(p)
            .into_iter()
            .map(|(first, last)| PieceRecord {
                first,
                last,
                confidence: f32::NAN,
                manual: false,
            })
            .collect(),
    }
}

/// Points as records: from the sidecar when it matches the trial (the points it does
/// not list, model outputs written after the labelled points, from the trial), else
/// from the labels.
fn records(trial: &Trial, side: Option<&Sidecar>) -> Vec<PointRecord> {
    let matching = side.filter(|s| {
        s.frames == trial.frames()
            && s.points.len() <= trial.n_points()
            && s.points.iter().enumerate().all(|(i, r)| r.index == i)
    });
    let listed = matching.map_or(0, |s| s.points.len());
    let mut out: Vec<PointRecord> = matching.map(|s| s.points.clone()).unwrap_or_default();
    out.extend((listed..trial.n_points()).map(|p| record_from_trial(trial, p)));
    out
}

fn colour(conf: f32) -> &'static str {
    if !conf.is_finite() {
        "#4a7fb5"
    } else if conf >= 0.9 {
        "#2e8b57"
    } else if conf >= 0.6 {
        "#d8a31a"
    } else {
        "#c0392b"
    }
}

/// Builds the page.
fn html(
    trial: &Trial,
    input: &str,
    side: Option<&Sidecar>,
    choices: &[String],
    fixes_name: &str,
) -> (String, usize, usize) {
    let recs = records(trial, side);
    let nf = trial.frames().max(1);
    let mut labelled: Vec<&PointRecord> = recs.iter().filter(|r| r.label.is_some()).collect();
    labelled.sort_by(|a, b| a.label.cmp(&b.label));
    let unlabelled: Vec<&PointRecord> = recs.iter().filter(|r| r.label.is_none()).collect();
    let (w, row_h, left) = (900.0f64, 14.0f64, 90.0f64);
    let x = |f: usize| left + (f as f64 / nf as f64) * (w - left - 10.0);
    let mut s = String::new();
    let model = side
        .map(|s| s.model.as_str())
        .unwrap_or("(unknown: no sidecar)");
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
<title>mocap-label report: {t}</title><style>\
body{{font-family:system-ui,sans-serif;margin:24px;color:#222}}\
table{{border-collapse:collapse;font-size:13px}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}\
th{{background:#f0f0f0}}td:first-child,th:first-child{{text-align:left}}\
.plots{{display:flex;flex-wrap:wrap;gap:8px}}.plot{{border:1px solid #ddd;padding:4px}}\
.legend span{{display:inline-block;width:12px;height:12px;margin:0 4px 0 12px;vertical-align:middle}}\
#view{{border:1px solid #ccc;cursor:crosshair;max-width:100%}}.controls{{margin:6px 0}}#frame{{width:560px;vertical-align:middle}}\
#fix{{border:1px solid #ddd;padding:8px;margin:8px 0;background:#f8f8ff}}#fixes-json{{width:100%;font-size:11px}}\
#review{{max-height:220px;overflow:auto;font-size:13px}}#review button{{font-size:12px;text-align:left}}\
</style></head><body>\n<h1>Labelling report</h1>\n<p><b>{t}</b> &middot; {nf} frames at {rate} Hz &middot; model {m}</p>\n",
        t = esc(input),
        nf = trial.frames(),
        rate = trial.rate,
        m = esc(model)
    );
    // Summary.
    let confs: Vec<f32> = labelled
        .iter()
        .map(|r| r.confidence)
        .filter(|c| c.is_finite())
        .collect();
    let mean = if confs.is_empty() {
        f32::NAN
    } else {
        confs.iter().sum::<f32>() / confs.len() as f32
    };
    let _ = write!(
        s,
        "<h2>Summary</h2>\n<table><tr><th>labels found</th><th>unlabelled pieces</th><th>mean confidence</th></tr>\
<tr><td>{}</td><td>{}</td><td>{}</td></tr></table>\n",
        labelled.len(),
        unlabelled.iter().map(|r| r.pieces.len().max(1)).sum::<usize>(),
        if mean.is_finite() { format!("{mean:.3}") } else { "n/a".into() }
    );

    // 3D view, fix panel and review list (drawn by report_view.js from the data below).
    s.push_str(VIEW_HTML);
    s.push_str("<h3>Needs review</h3>\n<p>Unlabelled pieces and labels with confidence under 0.6; a click shows the piece.</p>\n<ol id=\"review\">\n");
    let mut review = 0usize;
    for r in labelled.iter().chain(unlabelled.iter()) {
        for (k, p) in r.pieces.iter().enumerate() {
            let low = p.confidence.is_finite() && p.confidence < REVIEW_CONFIDENCE;
            if (r.label.is_some() && !low) || p.manual || review >= MAX_REVIEW {
                continue;
            }
            review += 1;
            let what = match &r.label {
                Some(l) => format!("{} (confidence {:.2})", esc(l), p.confidence),
                None => format!(
                    "unlabelled {}",
                    esc(trial.labels.get(r.index).map(|l| l.as_str()).unwrap_or(""))
                ),
            };
            let _ = writeln!(
                s,
                "<li><button data-p=\"{}\" data-k=\"{k}\">{what}, frames {}-{}</button></li>",
                r.index, p.first, p.last
            );
        }
    }
    if review == 0 {
        s.push_str("<li>nothing: every piece is labelled with confidence 0.6 or more</li>\n");
    }
    s.push_str("</ol>\n");
    // Timeline.
    let rows: Vec<&PointRecord> = labelled.iter().chain(unlabelled.iter()).copied().collect();
    let h = rows.len() as f64 * row_h + 30.0;
    let _ = write!(
        s,
        "<h2>Label timeline</h2>\n<p class=\"legend\">confidence<span style=\"background:#2e8b57\"></span>&ge; 0.9\
<span style=\"background:#d8a31a\"></span>0.6-0.9<span style=\"background:#c0392b\"></span>&lt; 0.6\
<span style=\"background:#4a7fb5\"></span>unknown<span style=\"background:#999\"></span>unlabelled piece; blank = gap</p>\n\
<svg id=\"timeline\" data-left=\"{left}\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-size=\"10\">\n"
    );
    for (i, r) in rows.iter().enumerate() {
        let y = 20.0 + i as f64 * row_h;
        let name = r.label.clone().unwrap_or_else(|| {
            trial
                .labels
                .get(r.index)
                .map(|l| l.as_str())
                .unwrap_or("?")
                .to_string()
        });
        let _ = writeln!(
            s,
            "<text x=\"2\" y=\"{:.1}\">{}</text>",
            y + row_h * 0.75,
            esc(&name)
        );
        for (k, p) in r.pieces.iter().enumerate() {
            let fill = if p.manual {
                "#7d3cc8"
            } else if r.label.is_some() {
                colour(p.confidence)
            } else {
                "#999"
            };
            let _ = writeln!(
                s,
                "<rect data-p=\"{}\" data-k=\"{k}\" x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{fill}\"><title>{} frames {}-{}{}</title></rect>",
                r.index,
                x(p.first),
                y + 1.0,
                (x(p.last + 1) - x(p.first)).max(0.8),
                row_h - 2.0,
                esc(&name),
                p.first,
                p.last,
                if p.confidence.is_finite() { format!(", confidence {:.3}", p.confidence) } else { String::new() }
            );
        }
    }
    let _ = writeln!(s, "<text x=\"{left}\" y=\"12\">frame 0</text><text x=\"{:.0}\" y=\"12\" text-anchor=\"end\">{}</text>", w - 10.0, nf - 1);
    let _ = writeln!(
        s,
        "<line id=\"cursor\" x1=\"{left}\" y1=\"14\" x2=\"{left}\" y2=\"{h}\" stroke=\"#000\" stroke-width=\"1\"/>\n</svg>"
    );
    let _ = write!(s, "<h3>Per label</h3>\n<table><tr><th>label</th><th>frames</th><th>coverage</th><th>pieces</th><th>confidence</th></tr>\n");
    for r in &labelled {
        let frames: usize = r
            .pieces
            .iter()
            .map(|p| p.last + 1 - p.first.min(p.last + 1))
            .sum();
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{:.1} %</td><td>{}</td><td>{}</td></tr>",
            esc(r.label.as_deref().unwrap_or("")),
            frames,
            100.0 * frames as f64 / nf as f64,
            r.pieces.len(),
            if r.confidence.is_finite() {
                format!("{:.3}", r.confidence)
            } else {
                "n/a".into()
            }
        );
    }
    s.push_str("</table>\n");
    // Confidence plots.
    s.push_str("<h2>Confidence per label</h2>\n<div class=\"plots\">\n");
    for r in &labelled {
        let (pw, ph) = (200.0f64, 60.0f64);
        let _ = write!(s, "<div class=\"plot\"><div>{}</div><svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{pw}\" height=\"{ph}\">\
<rect x=\"0\" y=\"0\" width=\"{pw}\" height=\"{ph}\" fill=\"#fafafa\"/>", esc(r.label.as_deref().unwrap_or("")));
        for p in &r.pieces {
            let c = if p.confidence.is_finite() {
                p.confidence as f64
            } else {
                0.0
            };
            let x0 = p.first as f64 / nf as f64 * pw;
            let x1 = (p.last + 1) as f64 / nf as f64 * pw;
            let y = ph - c * (ph - 4.0) - 2.0;
            let _ = write!(s, "<line x1=\"{x0:.1}\" y1=\"{y:.1}\" x2=\"{x1:.1}\" y2=\"{y:.1}\" stroke=\"{}\" stroke-width=\"3\"/>", colour(p.confidence));
        }
        s.push_str("</svg></div>\n");
    }
    s.push_str("</div>\n<p><small>Written by mocap-label.</small></p>\n");
    let data = super::report_view::data(trial, &recs, input, choices, fixes_name);
    let _ = write!(
        s,
        "<script type=\"application/json\" id=\"mocap-data\">{}</script>\n<script>\n{}</script>\n</body></html>\n",
        crate::html::script_json(&data),
        VIEW_JS
    );
    (s, labelled.len(), unlabelled.len())
}

/// Confidence under which a labelled piece is listed for review.
const REVIEW_CONFIDENCE: f32 = 0.6;
/// Most pieces listed for review.
const MAX_REVIEW: usize = 500;

/// The 3D view's script (see `report_view.js`).
const VIEW_JS: &str = include_str!("report_view.js");

/// The 3D view's elements; `report_view.js` fills them.
const VIEW_HTML: &str = "<h2>3D view</h2>\n<canvas id=\"view\" width=\"900\" height=\"560\"></canvas>\n\
<div class=\"controls\"><button id=\"play\">Play</button> <input type=\"range\" id=\"frame\" min=\"0\" max=\"0\" value=\"0\"> \
<span id=\"frame-text\"></span> <label><input type=\"checkbox\" id=\"names\"> names</label></div>\n\
<p><small>Drag to turn, wheel to zoom; click a marker to select its piece. Colour: confidence as in the timeline, \
grey unlabelled, purple fixed by hand.</small></p>\n\
<div id=\"fix\"><b>Fix a label</b>: <span id=\"sel-desc\"></span> <select id=\"fix-label\"></select> \
<button id=\"fix-apply\" disabled>Apply</button> <span id=\"fix-count\">0 correction(s)</span> \
<button id=\"fix-download\" disabled>Download corrections</button>\n\
<textarea id=\"fixes-json\" rows=\"4\" readonly></textarea>\n\
<small>Apply them with <code>mocap-label relabel IN.labelled.c3d FIXES.json -o OUT.c3d</code>.</small></div>\n";

/// The labels a correction may choose: the model's marker set (a built-in one) in its
/// order, then the trial's other labels.
fn label_choices(trial: &Trial, side: Option<&Sidecar>) -> Vec<String> {
    let mut out: Vec<String> = side
        .and_then(|s| mocap_io::markerset::MarkerSet::builtin(&s.model).ok())
        .map(|set| set.labels().iter().map(|l| l.to_string()).collect())
        .unwrap_or_default();
    for l in &trial.labels {
        let l = l.trim();
        if !is_generic_label(l) && !out.iter().any(|o| o == l) {
            out.push(l.to_string());
        }
    }
    out
}

/// Runs `report`.
pub fn run(args: Args) -> CmdResult {
    if same_file(&args.input, &args.output) {
        return Err(format!(
            "refusing to overwrite the input file {}",
            args.output.display()
        )
        .into());
    }
    let trial = read_trial(&args.input)?;
    let side = sidecar::read(&sidecar::path_for(&args.input));
    let choices = label_choices(&trial, side.as_ref());
    let stem = args
        .input
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "trial".into());
    let (page, labels, unlabelled) = html(
        &trial,
        &args.input.display().to_string(),
        side.as_ref(),
        &choices,
        &format!("{stem}.fixes.json"),
    );
    atomic_write(&args.output, page.as_bytes()).map_err(|e| e.in_file(&args.output))?;
    if args.json {
        outln!(
            "{}",
            serde_json::json!({
                "output": args.output.display().to_string(),
                "labels": labels,
                "unlabelled": unlabelled,
                "sidecar": side.is_some(),
                "bytes": page.len(),
            })
        );
    } else {
        eprintln!(
            "wrote {} ({labels} labels, {unlabelled} unlabelled points)",
            args.output.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
