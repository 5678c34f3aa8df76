//! `mocap-label report IN.labelled.c3d -o report.html`: a self-contained HTML page.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use mocap_io::{atomic_write, is_generic_label, read_trial, same_file, Trial};

use super::CmdResult;
use crate::sidecar::{self, PieceRecord, PointRecord, Sidecar};

/// Write a self-contained HTML report of a labelled trial: label timeline (which label
/// when, gaps, unlabelled pieces), a confidence plot per label, and the summary table.
#[derive(clap::Args)]
#[command(
    after_help = "The page needs no network (inline SVG and CSS). Confidences come from the \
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

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Visible runs `(first, last)` of point `p`.
fn runs(trial: &Trial, p: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let nf = trial.frames();
    let mut f = 0;
    while f < nf {
        if !trial.is_visible(f, p) {
            f += 1;
            continue;
        }
        let a = f;
        while f < nf && trial.is_visible(f, p) {
            f += 1;
        }
        out.push((a, f - 1));
    }
    out
}

/// Points as records: from the sidecar when it matches the trial, else from the labels.
fn records(trial: &Trial, side: Option<&Sidecar>) -> Vec<PointRecord> {
    if let Some(s) =
        side.filter(|s| s.points.len() == trial.n_points() && s.frames == trial.frames())
    {
        return s.points.clone();
    }
    (0..trial.n_points())
        .map(|p| {
            let label = trial.labels[p].trim().to_string();
            PointRecord {
                index: p,
                label: (!is_generic_label(&label)).then_some(label),
                confidence: f32::NAN,
                pieces: runs(trial, p)
                    .into_iter()
                    .map(|(first, last)| PieceRecord {
                        first,
                        last,
                        confidence: f32::NAN,
                    })
                    .collect(),
            }
        })
        .collect()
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
fn html(trial: &Trial, input: &str, side: Option<&Sidecar>) -> (String, usize, usize) {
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
    // Timeline.
    let rows: Vec<&PointRecord> = labelled.iter().chain(unlabelled.iter()).copied().collect();
    let h = rows.len() as f64 * row_h + 30.0;
    let _ = write!(
        s,
        "<h2>Label timeline</h2>\n<p class=\"legend\">confidence<span style=\"background:#2e8b57\"></span>&ge; 0.9\
<span style=\"background:#d8a31a\"></span>0.6-0.9<span style=\"background:#c0392b\"></span>&lt; 0.6\
<span style=\"background:#4a7fb5\"></span>unknown<span style=\"background:#999\"></span>unlabelled piece; blank = gap</p>\n\
<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-size=\"10\">\n"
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
        for p in &r.pieces {
            let fill = if r.label.is_some() {
                colour(p.confidence)
            } else {
                "#999"
            };
            let _ = writeln!(
                s,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{fill}\"><title>{} frames {}-{}{}</title></rect>",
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
    let _ = writeln!(s, "<text x=\"{left}\" y=\"12\">frame 0</text><text x=\"{:.0}\" y=\"12\" text-anchor=\"end\">{}</text>\n</svg>", w - 10.0, nf - 1);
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
    s.push_str("</div>\n<p><small>Written by mocap-label.</small></p></body></html>\n");
    (s, labelled.len(), unlabelled.len())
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
    let (page, labels, unlabelled) = html(&trial, &args.input.display().to_string(), side.as_ref());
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
