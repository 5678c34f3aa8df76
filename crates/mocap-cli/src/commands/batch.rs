//! `mocap-label batch INPUTS... --out-dir DIR [--jobs N] [--resume] [--shard I/N]`: label
//! many trials; `mocap-label batch --merge-reports DIR...`: merge the reports of shards.

mod merge;
mod shard;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use mocap_io::{atomic_write, read_trial, Format};
use serde::{Deserialize, Serialize};

use super::label::{label_trial, LabelOptions};
use super::CmdResult;
use shard::Shard;

/// Label thousands of trials in parallel; one bad file never stops the run.
#[derive(clap::Args)]
#[command(
    group = clap::ArgGroup::new("what").required(true).args(["inputs", "merge_reports"]),
    after_help = "Folders are walked for .c3d, .tdf and .trc files. Each output goes to \
OUT_DIR/<path relative to its input folder>/<stem>.labelled.c3d (or .tdf). The run writes \
OUT_DIR/batch-report.json and batch-report.csv (per trial: status, error, labels, unlabelled, linked and rigid-check pieces, confidence, time). \
With --resume, trials whose output already exists are skipped (outputs are written atomically, so an \
existing output is complete).\n\n\
With --shard I/N (1 <= I <= N) the run labels one of N parts of the planned trials: sorted by \
path and dealt round-robin, shard I takes the trials at positions I, I+N, I+2N, ... . Every \
shard must be given the same INPUTS (same paths). Its report is \
OUT_DIR/batch-report.shard-I-of-N.json (and .csv), so shards can share one OUT_DIR. \
--merge-reports DIR... labels nothing: it merges the shard reports of each DIR (or \
batch-report.json when a DIR has none; report files may be given too) into \
OUT_DIR/batch-report.json and .csv (OUT_DIR defaults to the first DIR), like one run's. \
The same trial in two reports is an error; missing shards are named in a warning.\n\n\
Exit code 0 when every trial was labelled or skipped, 1 when any failed (with \
--merge-reports, also when a shard is missing).\n\n\
Examples:\n  mocap-label batch data/ --out-dir labelled/ --jobs 2\n  \
mocap-label batch data/ --out-dir labelled/ --resume --json\n  \
mocap-label batch data/ --out-dir labelled/ --shard ${SLURM_ARRAY_TASK_ID}/8 --resume\n  \
mocap-label batch --merge-reports labelled/"
)]
pub struct Args {
    /// Trial files or folders (not with --merge-reports).
    #[arg(conflicts_with = "merge_reports")]
    inputs: Vec<PathBuf>,
    /// Output folder (created when missing). With --merge-reports: where the merged report
    /// goes [default: the first DIR, or the folder of the first report file].
    #[arg(long, required_unless_present = "merge_reports")]
    out_dir: Option<PathBuf>,
    /// Parallel jobs (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Skip trials whose output already exists.
    #[arg(long)]
    resume: bool,
    /// Label only shard I of N (1 <= I <= N) of the sorted trials; the report is
    /// batch-report.shard-I-of-N.json / .csv.
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Label nothing: merge the batch reports in these folders (or these report files)
    /// into OUT_DIR/batch-report.json and .csv.
    #[arg(
        long,
        value_name = "DIR",
        num_args = 1..,
        conflicts_with_all = ["shard", "resume", "jobs"]
    )]
    merge_reports: Vec<PathBuf>,
    #[command(flatten)]
    common: LabelOptions,
    /// Print the report as JSON on standard output.
    #[arg(long)]
    json: bool,
}

/// What became of one trial.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum Status {
    /// Labelled and written.
    Ok,
    /// Not labelled: its output already existed (`--resume`).
    Skipped,
    /// Could not be labelled (`error` says why).
    Error,
}

impl Status {
    /// The name used in the reports.
    fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Skipped => "skipped",
            Status::Error => "error",
        }
    }
}

/// One row of the batch report.
#[derive(Serialize, Deserialize, Clone, Debug)]
struct Row {
    /// The trial file.
    input: String,
    /// Its labelled output.
    output: String,
    /// What became of it.
    status: Status,
    /// Why it failed.
    error: Option<String>,
    /// Labels found.
    labels: usize,
    /// Pieces left unlabelled.
    unlabelled: usize,
    /// Pieces labelled by continuity across a gap (the `linked` of `label`'s summary).
    linked: usize,
    /// Pieces whose label the rigid check changed (the `rigid` of `label`'s summary).
    rigid: usize,
    /// Mean label confidence.
    mean_confidence: Option<f64>,
    /// The model that labelled it.
    model: Option<String>,
    /// Wall time for the trial, in milliseconds.
    time_ms: f64,
}

/// The report of one shard (`batch-report.shard-I-of-N.json`): its rows and what merging
/// needs to check that every shard is there. An unsharded run's report is the bare rows.
#[derive(Serialize, Deserialize, Debug)]
struct ShardReport {
    /// Which shard this is.
    shard: Shard,
    /// Trials in the whole plan, all shards together.
    planned: usize,
    /// This shard's trials, in sorted order.
    rows: Vec<Row>,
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

/// Labels one trial and reports what became of it.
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
        status: Status::Ok,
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
        row.status = Status::Skipped;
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
            row.status = Status::Error;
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

/// The report as CSV, one line per row.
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
            r.status.as_str(),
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

/// How many rows have each status: (labelled, skipped, failed).
fn counts(rows: &[Row]) -> (usize, usize, usize) {
    let count = |s: Status| rows.iter().filter(|r| r.status == s).count();
    (
        count(Status::Ok),
        count(Status::Skipped),
        count(Status::Error),
    )
}

/// Writes the JSON and CSV reports as OUT_DIR/STEM.json and STEM.csv; returns the JSON
/// path.
fn write_reports(
    out_dir: &Path,
    stem: &str,
    json: &str,
    rows: &[Row],
) -> Result<PathBuf, mocap_io::Error> {
    let jp = out_dir.join(format!("{stem}.json"));
    atomic_write(&jp, json.as_bytes()).map_err(|e| e.in_file(&jp))?;
    let cp = out_dir.join(format!("{stem}.csv"));
    atomic_write(&cp, csv(rows).as_bytes()).map_err(|e| e.in_file(&cp))?;
    Ok(jp)
}

/// Labels `jobs` on `n_jobs` threads; the rows come back in the order of `jobs`.
fn label_all(
    jobs: &[(PathBuf, PathBuf)],
    opts: &LabelOptions,
    resume: bool,
    n_jobs: usize,
) -> Vec<Row> {
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; jobs.len()]);
    let tty = std::io::stderr().is_terminal();
    std::thread::scope(|s| {
        for _ in 0..n_jobs {
            s.spawn(|| {
                let mut cache = Vec::new();
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some((input, output)) = jobs.get(i) else {
                        break;
                    };
                    let row = run_one(input, output, opts, resume, &mut cache);
                    if row.status == Status::Error {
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
    if tty && !jobs.is_empty() {
        eprintln!();
    }
    rows.into_inner()
        .unwrap_or_default()
        .into_iter()
        .flatten()
        .collect()
}

/// Runs `batch`.
pub fn run(args: Args) -> CmdResult {
    if !args.merge_reports.is_empty() {
        return merge::run(&args.merge_reports, args.out_dir.as_deref(), args.json);
    }
    let out_dir = args
        .out_dir
        .as_deref()
        .ok_or("--out-dir is required to label")?;
    let mut jobs = plan(&args.inputs, out_dir);
    if jobs.is_empty() {
        return Err("no trial files found in the given inputs".into());
    }
    let planned = jobs.len();
    if let Some(shard) = args.shard {
        jobs = shard.take(jobs);
    }
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let n_jobs = args
        .jobs
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .clamp(1, jobs.len().max(1));
    // Each job labels with one network thread unless told otherwise: the jobs are the
    // parallelism.
    let mut opts = args.common.clone();
    if opts.threads.is_none_or(|t| t == 0) {
        opts.threads = Some(1);
    }
    let t0 = Instant::now();
    let rows = label_all(&jobs, &opts, args.resume, n_jobs);
    let (stem, what, json, rows) = match args.shard {
        Some(shard) => {
            let report = ShardReport {
                shard,
                planned,
                rows,
            };
            let json = serde_json::to_string_pretty(&report)?;
            let what = format!("shard {shard}: {} of {planned} trials", report.rows.len());
            (shard.report_stem(), what, json, report.rows)
        }
        None => (
            "batch-report".to_string(),
            format!("{} trials", rows.len()),
            serde_json::to_string_pretty(&rows)?,
            rows,
        ),
    };
    let jp = write_reports(out_dir, &stem, &json, &rows)?;
    let (ok, skipped, failed) = counts(&rows);
    if args.json {
        outln!("{json}");
    }
    eprintln!(
        "{what}: {ok} labelled, {skipped} skipped, {failed} failed in {:.1} s ({} jobs); report {}",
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_of_the_plan_do_not_depend_on_the_order_of_the_inputs() {
        let d = tempfile::tempdir().unwrap();
        for f in ["s2/b.c3d", "s1/c.c3d", "s1/a.c3d", "s3/a.tdf", "s2/a.trc"] {
            let p = d.path().join("data").join(f);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, b"").unwrap();
        }
        let data = d.path().join("data");
        let out = d.path().join("out");
        let (a, b) = (data.join("s2"), data.join("s1/c.c3d"));
        let (s3, s1) = (data.join("s3"), data.join("s1/a.c3d"));
        let one = plan(&[a.clone(), b.clone(), s3.clone(), s1.clone()], &out);
        let other = plan(&[s1, s3, b, a], &out);
        assert_eq!(one.len(), 5);
        assert!(
            one.windows(2).all(|w| w[0].0 < w[1].0),
            "sorted by input path"
        );
        for count in 1..=3 {
            for index in 1..=count {
                let s = Shard { index, count };
                assert_eq!(s.take(one.clone()), s.take(other.clone()));
            }
        }
    }
}
