//! `mocap-label analyze INPUTS... [-o table.xml|.csv|.json]`: the thesis's dataset analysis.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mocap_io::analysis::{analyze, TrialStats};
use mocap_io::{atomic_write, collect_trial_files, read_trial, Format};
use serde::Serialize;

use super::CmdResult;

/// Dataset analysis: per file its format, frames, frames with markers, mean and max markers
/// per frame, best-matching marker set, generic labels, and the first/last frame with data.
#[derive(clap::Args)]
#[command(
    after_help = "One row per input file; a file that cannot be read is a row with its error.\n\n\
Examples:\n  mocap-label analyze data/ -o dataset.xml\n  mocap-label analyze a.c3d b.tdf -o table.csv\n  mocap-label analyze data/ --json"
)]
pub struct Args {
    /// Trial files or folders (walked recursively for .c3d, .tdf, .trc).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Write the table to this file; the format follows the extension (.xml, .csv, .json).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Print the table as JSON on standard output.
    #[arg(long)]
    json: bool,
}

/// One row of the table.
#[derive(Serialize)]
struct Row {
    path: String,
    format: String,
    #[serde(flatten)]
    stats: Option<TrialStats>,
    error: Option<String>,
}

const COLUMNS: &[&str] = &[
    "path",
    "format",
    "frames",
    "frames_with_markers",
    "mean_markers",
    "max_markers",
    "points",
    "generic_labels",
    "markerset",
    "markerset_matched",
    "markerset_size",
    "first_data_frame",
    "last_data_frame",
    "error",
];

fn cells(r: &Row) -> Vec<String> {
    let opt = |v: Option<u64>| v.map(|x| x.to_string()).unwrap_or_default();
    match &r.stats {
        Some(s) => vec![
            r.path.clone(),
            r.format.clone(),
            s.frames.to_string(),
            s.frames_with_markers.to_string(),
            format!("{:.3}", s.mean_markers),
            s.max_markers.to_string(),
            s.points.to_string(),
            s.generic_labels.to_string(),
            s.markerset.clone().unwrap_or_default(),
            s.markerset_matched.to_string(),
            s.markerset_size.to_string(),
            opt(s.first_data_frame),
            opt(s.last_data_frame),
            String::new(),
        ],
        None => {
            let mut v = vec![String::new(); COLUMNS.len()];
            v[0] = r.path.clone();
            v[1] = r.format.clone();
            v[COLUMNS.len() - 1] = r.error.clone().unwrap_or_default();
            v
        }
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn to_csv(rows: &[Row]) -> String {
    let mut s = COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = cells(r).iter().map(|c| csv_field(c)).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// XML data frame in the layout pandas' `DataFrame.to_xml()` writes (the thesis's format).
fn to_xml(rows: &[Row]) -> String {
    let mut s = String::from("<?xml version='1.0' encoding='utf-8'?>\n<data>\n");
    for (i, r) in rows.iter().enumerate() {
        let _ = writeln!(s, "  <row>\n    <index>{i}</index>");
        for (col, val) in COLUMNS.iter().zip(cells(r)) {
            if val.is_empty() {
                let _ = writeln!(s, "    <{col}/>");
            } else {
                let _ = writeln!(s, "    <{col}>{}</{col}>", xml_escape(&val));
            }
        }
        s.push_str("  </row>\n");
    }
    s.push_str("</data>\n");
    s
}

fn to_text(rows: &[Row]) -> String {
    let table: Vec<Vec<String>> = rows.iter().map(cells).collect();
    let shown = [0usize, 1, 2, 3, 4, 5, 8, 9, 7, 11, 12];
    let mut widths: Vec<usize> = shown.iter().map(|c| COLUMNS[*c].len()).collect();
    for row in &table {
        for (w, c) in widths.iter_mut().zip(shown) {
            *w = (*w).max(row[c].len());
        }
    }
    let mut s = String::new();
    for (w, c) in widths.iter().zip(shown) {
        let _ = write!(s, "{:<w$}  ", COLUMNS[c], w = *w);
    }
    s.push('\n');
    for (row, r) in table.iter().zip(rows) {
        for (w, c) in widths.iter().zip(shown) {
            let _ = write!(s, "{:<w$}  ", row[c], w = *w);
        }
        if let Some(e) = &r.error {
            let _ = write!(s, "ERROR: {e}");
        }
        s.push('\n');
    }
    s
}

fn analyze_file(path: &Path) -> Row {
    let format = Format::from_path(path)
        .map(|f| f.name().to_string())
        .unwrap_or_default();
    match read_trial(path) {
        Ok(t) => Row {
            path: path.display().to_string(),
            format,
            stats: Some(analyze(&t)),
            error: None,
        },
        Err(e) => Row {
            path: path.display().to_string(),
            format,
            stats: None,
            error: Some(e.to_string()),
        },
    }
}

/// Runs `analyze`. Exit code 0 even when some files fail (they are rows of the table);
/// 1 when the table cannot be written.
pub fn run(args: Args) -> CmdResult {
    let files = collect_trial_files(&args.inputs);
    if files.is_empty() {
        return Err("no trial files found in the given inputs".into());
    }
    let rows: Vec<Row> = files.iter().map(|f| analyze_file(f)).collect();
    if let Some(out) = &args.output {
        let ext = out
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let text = match ext.as_str() {
            "csv" => to_csv(&rows),
            "xml" => to_xml(&rows),
            "json" => serde_json::to_string_pretty(&rows)? + "\n",
            other => {
                return Err(format!(
                    "{}: unknown table format {other:?}; use .xml, .csv or .json",
                    out.display()
                )
                .into())
            }
        };
        if files.iter().any(|f| mocap_io::same_file(f, out)) {
            return Err(format!("refusing to overwrite the input file {}", out.display()).into());
        }
        atomic_write(out, text.as_bytes()).map_err(|e| e.in_file(out))?;
        eprintln!("wrote {} ({} rows)", out.display(), rows.len());
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&rows)?);
    } else if args.output.is_none() {
        out!("{}", to_text(&rows));
    }
    let failed = rows.iter().filter(|r| r.error.is_some()).count();
    eprintln!("{} files analysed, {} unreadable", rows.len(), failed);
    Ok(ExitCode::SUCCESS)
}
