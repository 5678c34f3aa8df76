//! `mocap-label batch INPUTS... --out-dir DIR [--jobs N] [--resume]`: label many trials.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use mocap_io::{atomic_write, read_trial, Format};
use serde::Serialize;

use super::label::{label_trial, LabelOptions};
use super::CmdResult;

/// Label thousands of trials in parallel; one bad file never stops the run.
#[derive(clap::Args)]
#[command(
    after_help = "Folders are walked for .c3d, .tdf and .trc files. Each output goes to \
OUT_DIR/<path relative to its input folder>/<stem>.labelled.c3d (or .tdf). The run writes \
OUT_DIR/batch-report.json and batch-report.csv (per trial: status, error, labels, unlabelled, linked and rigid-check pieces, confidence, time). \
With --resume, trials whose output already exists are skipped (outputs are written atomically, so an \
existing output is complete).\n\nExit code 0 when every trial was labelled or skipped, 1 when any failed.\n\n\
Examples:\n  mocap-label batch data/ --out-dir labelled/ --jobs 2\n  \
mocap-label batch data/ --out-dir labelled/ --resume --json"
)]
pub struct Args {
    /// Trial files or folders.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output folder (created when missing).
    #[arg(long)]
    out_dir: PathBuf,
    /// Parallel jobs (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Skip trials whose output already exists.
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    common: LabelOptions,
    /// Print the report as JSON on standard output.
    #[arg(long)]
    json: bool,
}

/// One row of the batch report.
#[derive(Serialize, Clone)]
struct Row {
    input: String,
    output: String,
    status: &'static str,
    error: Option<String>,
    labels: usize,
    unlabelled: usize,
    /// Pieces labelled by continuity across a gap (the `linked` of `label`'s summary).
    linked: usize,
    /// Pieces whose label the rigid check changed (the `rigid` of `label`'s summary).
    rigid: usize,
    mean_confidence: Option<f64>,
    model: Option<String>,
    time_ms: f64,
}

/// Pairs every trial file with its output path under `out_dir`.
fn plan(inputs: &[PathBuf], out_dir: &Path) -> Vec<(PathBuf, PathBuf)> {
    let mut jobs = Vec::new();
    for input in inputs {
        let (root, files) = if input.is_dir() {
            (
                input.clone(),
                mocap_io::collect_trial_files(std::slice::from_ref(input)),
            )
        } else {
            (
                input.parent().map(Path::to_path_buf).unwrap_or_default(),
                vec![input.clone()],
            )
        };
        for f in files {
            let rel = f.strip_prefix(&root).unwrap_or(&f);
            let stem = f.file_stem().and_then(|s| s.to_str()).unwrap_or("trial");
            let ext = if matches!(Format::from_path(&f), Ok(Format::Tdf)) {
                "tdf"
            } else {
                "c3d"
            };
            let dir = out_dir.join(rel.parent().unwrap_or(Path::new("")));
            jobs.push((f.clone(), dir.join(format!("{stem}.labelled.{ext}"))));
        }
    }
    jobs.sort();
    jobs.dedup();
    jobs
}

fn run_one(
    input: &Path,
    output: &Path,
    opts: &LabelOptions,
    resume: bool,
    cache: &mut Vec<(String, mocap_model::Labeler)>,
) -> Row {
    let t0 = Instant::now();
    let mut row = Row {
        input: input.display().to_string(),
        output: output.display().to_string(),
        status: "ok",
        error: None,
        labels: 0,
        unlabelled: 0,
        linked: 0,
        rigid: 0,
        mean_confidence: None,
        model: None,
        time_ms: 0.0,
    };
    if resume && output.exists() {
        row.status = "skipped";
        return row;
    }
    let result = (|| -> Result<_, Box<dyn std::error::Error>> {
        if let Some(dir) = output.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let tr = Instant::now();
        let trial = read_trial(input)?;
        let read_ms = tr.elapsed().as_secs_f64() * 1e3;
        label_trial(input, trial, read_ms, output, opts, cache)
    })();
    match result {
        Ok(s) => {
            row.labels = s.labels.len();
            row.unlabelled = s.unlabelled;
            row.linked = s.linked;
            row.rigid = s.rigid;
            row.mean_confidence = Some(s.mean_confidence);
            row.model = Some(s.model.name);
        }
        Err(e) => {
            row.status = "error";
            let msg = e.to_string();
            row.error = Some(if msg.contains(&row.input) {
                msg
            } else {
                format!("{}: {msg}", row.input)
            });
        }
    }
    row.time_ms = t0.elapsed().as_secs_f64() * 1e3;
    row
}

fn csv(rows: &[Row]) -> String {
    let f = |s: &str| {
        if s.contains([',', '"', '\n']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    };
    let mut out = String::from(
        "input,output,status,error,labels,unlabelled,mean_confidence,model,time_ms,linked,rigid\n",
    );
    for r in rows {
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{:.1},{},{}\n",
            f(&r.input),
            f(&r.output),
            r.status,
            f(r.error.as_deref().unwrap_or("")),
            r.labels,
            r.unlabelled,
            r.mean_confidence
                .map(|c| format!("{c:.4}"))
                .unwrap_or_default(),
            f(r.model.as_deref().unwrap_or("")),
            r.time_ms,
            r.linked,
            r.rigid
        ));
    }
    out
}

/// Runs `batch`.
pub fn run(args: Args) -> CmdResult {
    let jobs = plan(&args.inputs, &args.out_dir);
    if jobs.is_empty() {
        return Err("no trial files found in the given inputs".into());
    }
    std::fs::create_dir_all(&args.out_dir)
        .map_err(|e| format!("{}: {e}", args.out_dir.display()))?;
    let n_jobs = args
        .jobs
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .clamp(1, jobs.len());
    // Each job labels with one network thread unless told otherwise: the jobs are the
    // parallelism.
    let mut opts = args.common.clone();
    if opts.threads == 0 {
        opts.threads = 1;
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; jobs.len()]);
    let tty = std::io::stderr().is_terminal();
    let t0 = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..n_jobs {
            s.spawn(|| {
                let mut cache = Vec::new();
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some((input, output)) = jobs.get(i) else {
                        break;
                    };
                    let row = run_one(input, output, &opts, args.resume, &mut cache);
                    if row.status == "error" {
                        eprintln!(
                            "{}error: {}",
                            if tty { "\r\x1b[K" } else { "" },
                            row.error.as_deref().unwrap_or("")
                        );
                    }
                    if let Ok(mut r) = rows.lock() {
                        r[i] = Some(row);
                    }
                    let d = done.fetch_add(1, Ordering::SeqCst) + 1;
                    if tty {
                        eprint!("\r\x1b[K[{d}/{}] {}", jobs.len(), input.display());
                    }
                }
            });
        }
    });
    if tty {
        eprintln!();
    }
    let rows: Vec<Row> = rows
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect();
    let json = serde_json::to_string_pretty(&rows)?;
    let jp = args.out_dir.join("batch-report.json");
    atomic_write(&jp, json.as_bytes()).map_err(|e| e.in_file(&jp))?;
    let cp = args.out_dir.join("batch-report.csv");
    atomic_write(&cp, csv(&rows).as_bytes()).map_err(|e| e.in_file(&cp))?;
    let count = |s: &str| rows.iter().filter(|r| r.status == s).count();
    let (ok, skipped, failed) = (count("ok"), count("skipped"), count("error"));
    if args.json {
        outln!("{json}");
    }
    eprintln!(
        "{} trials: {ok} labelled, {skipped} skipped, {failed} failed in {:.1} s ({} jobs); report {}",
        rows.len(),
        t0.elapsed().as_secs_f64(),
        n_jobs,
        jp.display()
    );
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
