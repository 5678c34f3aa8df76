//! `mocap-label batch --merge-reports DIR...`: the reports of a sharded batch as one.
//!
//! Each folder gives its shard reports (`batch-report.shard-I-of-N.json`), or its
//! `batch-report.json` when it has none, so a folder that already holds a merged report is
//! merged again from its shards, not from that report. Report files may be named directly.
//! The same trial (input and output) in two reports is an error: counting it once would
//! hide that the shards were run on different inputs or with different N. Missing shards,
//! and shards whose sizes do not fit their plan, are warnings and give exit code 1; the
//! merged report is written all the same.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::{counts, write_reports, Row, Shard, ShardReport};
use crate::commands::CmdResult;

/// Why reports could not be merged.
#[derive(Debug)]
pub enum MergeError {
    /// A folder holds no batch report.
    NoReports(PathBuf),
    /// A report could not be read.
    Read(PathBuf, std::io::Error),
    /// A file is not a batch report.
    Parse(PathBuf, String),
    /// The same trial is in two reports.
    Duplicate {
        /// The trial's input.
        input: String,
        /// The report that had it first.
        first: PathBuf,
        /// The report that had it again.
        second: PathBuf,
    },
}

impl fmt::Display for MergeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MergeError::NoReports(d) => write!(
                f,
                "{}: no batch-report.shard-I-of-N.json nor batch-report.json",
                d.display()
            ),
            MergeError::Read(p, e) => write!(f, "{}: {e}", p.display()),
            MergeError::Parse(p, e) => write!(f, "{}: not a batch report: {e}", p.display()),
            MergeError::Duplicate {
                input,
                first,
                second,
            } => write!(
                f,
                "{input} is in two reports, {} and {}: were the shards run on different inputs \
                 or with different N? Remove the stale report",
                first.display(),
                second.display()
            ),
        }
    }
}

impl std::error::Error for MergeError {}

/// One report read back.
#[derive(Debug)]
struct Report {
    /// Where it was read.
    path: PathBuf,
    /// The shard it covers and the size of the whole plan (none for an unsharded run).
    shard: Option<(Shard, usize)>,
    /// Its rows.
    rows: Vec<Row>,
}

/// The merged rows, sorted like one run's, and what is wrong with the set of reports.
#[derive(Debug)]
struct Merged {
    /// Every report's rows, sorted by input and output path.
    rows: Vec<Row>,
    /// Shards missing or not fitting their plan: the merged report may lack trials.
    warnings: Vec<String>,
}

/// Whether `name` is that of a shard's JSON report, `batch-report.shard-*.json`.
fn is_shard_report(name: &str) -> bool {
    name.starts_with("batch-report.shard-") && name.ends_with(".json")
}

/// The report files to merge: the `paths` that are not folders, and each folder's shard
/// reports (its `batch-report.json` when it has none), without repeats.
fn report_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, MergeError> {
    let mut files = Vec::new();
    for p in paths {
        if !p.is_dir() {
            files.push(p.clone());
            continue;
        }
        let entries = std::fs::read_dir(p).map_err(|e| MergeError::Read(p.clone(), e))?;
        let mut shards: Vec<PathBuf> = entries
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|f| {
                f.is_file()
                    && f.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(is_shard_report)
            })
            .collect();
        shards.sort();
        if shards.is_empty() {
            let whole = p.join("batch-report.json");
            if !whole.is_file() {
                return Err(MergeError::NoReports(p.clone()));
            }
            shards.push(whole);
        }
        files.extend(shards);
    }
    let mut seen = BTreeSet::new();
    files.retain(|f| seen.insert(std::fs::canonicalize(f).unwrap_or_else(|_| f.clone())));
    Ok(files)
}

/// Reads a shard's report or an unsharded run's.
fn read_report(path: &Path) -> Result<Report, MergeError> {
    let text = std::fs::read_to_string(path).map_err(|e| MergeError::Read(path.into(), e))?;
    let parse = |e: serde_json::Error| MergeError::Parse(path.into(), e.to_string());
    let value: serde_json::Value = serde_json::from_str(&text).map_err(parse)?;
    Ok(if value.is_array() {
        Report {
            path: path.into(),
            shard: None,
            rows: serde_json::from_value(value).map_err(parse)?,
        }
    } else {
        let r: ShardReport = serde_json::from_value(value).map_err(parse)?;
        if r.shard.index == 0 || r.shard.index > r.shard.count {
            return Err(MergeError::Parse(
                path.into(),
                format!("shard {} is not one of 1 to N", r.shard),
            ));
        }
        Report {
            path: path.into(),
            shard: Some((r.shard, r.planned)),
            rows: r.rows,
        }
    })
}

/// `items` as prose, joined by `word`: "2", "2 or 5", "2, 5 or 7".
fn list<T: fmt::Display>(items: &[T], word: &str) -> String {
    let s: Vec<String> = items.iter().map(T::to_string).collect();
    match s.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} {word} {last}", rest.join(", ")),
        _ => s.concat(),
    }
}

/// Sorted shard numbers as Slurm's `--array` writes them: "2", "2,5", "2,4-6".
fn ranges(sorted: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < sorted.len() {
        let mut end = k;
        while end + 1 < sorted.len() && sorted[end + 1] == sorted[end] + 1 {
            end += 1;
        }
        parts.push(if end == k {
            sorted[k].to_string()
        } else {
            format!("{}-{}", sorted[k], sorted[end])
        });
        k = end + 1;
    }
    parts.join(",")
}

/// Concatenates the reports' rows, refusing a trial found twice, and checks that every
/// shard of each N is there with the size its plan gives.
fn merge(reports: Vec<Report>) -> Result<Merged, MergeError> {
    let mut owner: HashMap<(String, String), usize> = HashMap::new();
    for (k, r) in reports.iter().enumerate() {
        for row in &r.rows {
            if let Some(&first) = owner.get(&(row.input.clone(), row.output.clone())) {
                return Err(MergeError::Duplicate {
                    input: row.input.clone(),
                    first: reports[first].path.clone(),
                    second: r.path.clone(),
                });
            }
            owner.insert((row.input.clone(), row.output.clone()), k);
        }
    }
    let mut warnings = Vec::new();
    let mut by_count: BTreeMap<usize, Vec<&Report>> = BTreeMap::new();
    for r in &reports {
        if let Some((shard, _)) = r.shard {
            by_count.entry(shard.count).or_default().push(r);
        }
    }
    for (&count, group) in &by_count {
        let present: BTreeSet<usize> = group
            .iter()
            .filter_map(|r| r.shard.map(|(s, _)| s.index))
            .collect();
        let missing: Vec<usize> = (1..=count).filter(|i| !present.contains(i)).collect();
        if let [index] = missing[..] {
            warnings.push(format!(
                "shard {index} of {count} is missing (no {}.json): the merged report lacks its \
                 trials",
                Shard { index, count }.report_stem()
            ));
        } else if !missing.is_empty() {
            let r = ranges(&missing);
            warnings.push(format!(
                "shards {r} of {count} are missing (no batch-report.shard-I-of-{count}.json for \
                 I = {r}; with Slurm, run them again with --array={r}): the merged report lacks \
                 their trials"
            ));
        }
        let planned: BTreeSet<usize> = group
            .iter()
            .filter_map(|r| r.shard.map(|(_, p)| p))
            .collect();
        if planned.len() > 1 {
            let planned: Vec<usize> = planned.into_iter().collect();
            warnings.push(format!(
                "the shards of {count} were planned over {} trials: the inputs changed between \
                 shard runs, so some trials may be in no shard; run every shard again",
                list(&planned, "or")
            ));
            continue;
        }
        for r in group {
            let Some((shard, planned)) = r.shard else {
                continue;
            };
            let expected = shard.size(planned);
            if r.rows.len() != expected {
                warnings.push(format!(
                    "{}: shard {shard} has {} trials where a plan of {planned} gives it {expected}",
                    r.path.display(),
                    r.rows.len()
                ));
            }
        }
    }
    let mut rows: Vec<Row> = reports.into_iter().flat_map(|r| r.rows).collect();
    // By path, as `plan` sorts, so the order is that of one unsharded run.
    rows.sort_by(|a, b| {
        (Path::new(&a.input), Path::new(&a.output))
            .cmp(&(Path::new(&b.input), Path::new(&b.output)))
    });
    Ok(Merged { rows, warnings })
}

/// Where the merged report goes without `--out-dir`: the first folder given, or the folder
/// of the first report file.
fn default_out_dir(paths: &[PathBuf]) -> PathBuf {
    match paths.first() {
        Some(p) if p.is_dir() => p.clone(),
        Some(p) => p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from(".")),
        None => PathBuf::from("."),
    }
}

/// Runs `batch --merge-reports`: merges, writes OUT_DIR/batch-report.json and .csv, prints
/// the warnings and a summary (and the merged report with `json`).
pub fn run(paths: &[PathBuf], out_dir: Option<&Path>, json: bool) -> CmdResult {
    let files = report_files(paths)?;
    let reports = files
        .iter()
        .map(|f| read_report(f))
        .collect::<Result<Vec<_>, _>>()?;
    let merged = merge(reports)?;
    let out_dir = out_dir.map_or_else(|| default_out_dir(paths), Path::to_path_buf);
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let text = serde_json::to_string_pretty(&merged.rows)?;
    let jp = write_reports(&out_dir, "batch-report", &text, &merged.rows)?;
    for w in &merged.warnings {
        eprintln!("warning: {w}");
    }
    if json {
        outln!("{text}");
    }
    let (ok, skipped, failed) = counts(&merged.rows);
    let time_s: f64 = merged.rows.iter().map(|r| r.time_ms).sum::<f64>() / 1e3;
    eprintln!(
        "{} trials from {} reports: {ok} labelled, {skipped} skipped, {failed} failed in {time_s:.1} s of trial time{}; report {}",
        merged.rows.len(),
        files.len(),
        if merged.warnings.is_empty() { "" } else { " (incomplete)" },
        jp.display()
    );
    Ok(if failed > 0 || !merged.warnings.is_empty() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

#[cfg(test)]
mod tests {
    use super::super::Status;
    use super::*;

    fn row(input: &str) -> Row {
        Row {
            input: input.into(),
            output: format!("out/{input}"),
            status: Status::Ok,
            error: None,
            labels: 39,
            unlabelled: 0,
            linked: 0,
            rigid: 0,
            mean_confidence: Some(0.9),
            model: Some("plug-in-gait".into()),
            time_ms: 100.0,
        }
    }

    /// Shard `index` of `count` over inputs t00..t(planned-1), as `batch --shard` reports it.
    fn shard(index: usize, count: usize, planned: usize) -> Report {
        let s = Shard { index, count };
        let all: Vec<String> = (0..planned).map(|i| format!("t{i:02}.c3d")).collect();
        Report {
            path: PathBuf::from(format!("{}.json", s.report_stem())),
            shard: Some((s, planned)),
            rows: s.take(all).iter().map(|i| row(i)).collect(),
        }
    }

    #[test]
    fn merges_every_shard_into_one_sorted_report() {
        let m = merge((1..=3).rev().map(|i| shard(i, 3, 10)).collect()).unwrap();
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
        let inputs: Vec<&str> = m.rows.iter().map(|r| r.input.as_str()).collect();
        let all: Vec<String> = (0..10).map(|i| format!("t{i:02}.c3d")).collect();
        assert_eq!(inputs, all);
    }

    #[test]
    fn names_the_missing_shards_and_refuses_a_trial_twice() {
        let m = merge(vec![shard(1, 4, 10), shard(3, 4, 10)]).unwrap();
        assert_eq!(m.rows.len(), 5, "3 + 2 trials");
        assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
        let w = &m.warnings[0];
        assert!(w.contains("shards 2,4 of 4 are missing"), "{w}");
        assert!(w.contains("--array=2,4"), "{w}");
        let m = merge(vec![shard(2, 4, 10)]).unwrap();
        assert!(
            m.warnings[0].contains("shards 1,3-4 of 4"),
            "{:?}",
            m.warnings
        );
        let m = merge(vec![shard(1, 2, 10)]).unwrap();
        let w = &m.warnings[0];
        assert!(
            w.contains("shard 2 of 2 is missing (no batch-report.shard-2-of-2.json)"),
            "{w}"
        );

        let mut again = shard(1, 4, 10);
        again.path = "elsewhere/batch-report.json".into();
        again.shard = None;
        let e = merge(vec![shard(1, 4, 10), again]).unwrap_err().to_string();
        assert!(e.contains("t00.c3d is in two reports"), "{e}");
        assert!(e.contains("elsewhere/batch-report.json"), "{e}");

        // Shards of plans of different sizes: the inputs changed between runs.
        let m = merge(vec![shard(1, 2, 10), shard(2, 2, 11)]).unwrap();
        assert!(
            m.warnings[0].contains("10 or 11 trials"),
            "{:?}",
            m.warnings
        );
        // A shard short of its plan's size.
        let mut short = shard(2, 2, 10);
        short.rows.pop();
        let m = merge(vec![shard(1, 2, 10), short]).unwrap();
        assert!(
            m.warnings[0].contains("has 4 trials where a plan of 10 gives it 5"),
            "{:?}",
            m.warnings
        );
    }

    #[test]
    fn shard_numbers_read_like_slurm_arrays() {
        assert_eq!(ranges(&[2]), "2");
        assert_eq!(ranges(&[2, 5]), "2,5");
        assert_eq!(ranges(&[1, 2, 3, 5, 7, 8]), "1-3,5,7-8");
    }

    #[test]
    fn lists_read_like_prose() {
        assert_eq!(list(&[2], "or"), "2");
        assert_eq!(list(&[2, 5], "or"), "2 or 5");
        assert_eq!(list(&[2, 5, 7], "and"), "2, 5 and 7");
    }
}
