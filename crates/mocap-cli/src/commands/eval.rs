//! `mocap-label eval --truth FILES...`: the evaluation protocol.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use mocap_eval::{prepare, Accumulator, Corruption, EvalCase, PieceTruth, Prediction, Scores};
use mocap_io::{atomic_write, collect_trial_files, read_trial, same_file};
use mocap_model::{select, Labeler, Model};
use serde::Serialize;

use super::label::LabelOptions;
use super::CmdResult;

/// Evaluate a model on labelled trials: strip the labels, split every trajectory at its
/// gaps, shuffle the pieces, optionally add occlusions, ghosts, markers outside the set and
/// noise (seeded), label, and score every true marker-frame.
#[derive(clap::Args)]
#[command(
    after_help = "Truth labels outside the model's marker set count as extraneous (like ghosts). \
A synthetic trial's <stem>.truth.json sidecar (from `mocap-label synth`) adds per-task figures.\n\n\
--html writes one self-contained page (inline SVG and CSS, no script, opens offline) of the same \
figures: per-label accuracy, confused pairs, a reliability diagram and the per-trial table.\n\n\
JSON keys: accuracy, precision, recall, f1_macro, ghost_rejection, ece, reliability, per_label, confused, \
counts, per_task, per_file, model, markerset, settings.\n\nExamples:\n  mocap-label eval --truth data/pig/*.c3d --json\n  \
mocap-label eval --truth synth/ --model plug-in-gait --occlude 5 --ghosts 3 --seed 1\n  \
mocap-label eval --truth synth/ --occlude 2 --ghosts 1 --seed 1 --html eval.html\n  \
mocap-label eval --truth lab/ --extras 20 --seed 1   (a protocol with 20 markers outside the set)"
)]
pub struct Args {
    /// Labelled trials (files or folders).
    #[arg(long, required = true, num_args = 1..)]
    truth: Vec<PathBuf>,
    #[command(flatten)]
    common: LabelOptions,
    /// Added occlusions: mean number of markers hidden at any frame.
    #[arg(long, default_value_t = 0.0)]
    occlude: f64,
    /// Added ghost markers: mean number present at any frame.
    #[arg(long, default_value_t = 0.0)]
    ghosts: f64,
    /// Added markers outside the set, per trial: each worn on a segment of the trial
    /// (fixed to three of its markers that keep their distances: a foot, the pelvis, the
    /// head), 1-4 cm off their plane, seen where they are; scored as extraneous. Labs add
    /// such markers (clusters, foot models, medial markers).
    #[arg(long, default_value_t = 0, value_name = "N")]
    extras: usize,
    /// Added Gaussian noise, standard deviation in mm.
    #[arg(long, default_value_t = 0.0)]
    noise: f64,
    /// Seed of the shuffle and corruption (trial i uses SEED + i).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Also write a self-contained HTML page of the results (headline figures,
    /// per-label accuracy, confused pairs, reliability diagram, per-trial table).
    #[arg(long, value_name = "FILE")]
    html: Option<PathBuf>,
    /// Also write every scored piece as one JSON line (file, frames, label or null, truth, right,
    /// confidence and the calibration's evidence): the input of `mocap-label calibrate`.
    #[arg(long, value_name = "FILE")]
    pieces: Option<PathBuf>,
}

/// One scored piece (a line of `--pieces`).
#[derive(Serialize)]
struct PieceLine<'a> {
    file: &'a str,
    first: usize,
    last: usize,
    label: Option<&'a str>,
    truth: Option<&'a str>,
    correct: bool,
    confidence: f32,
    evidence: mocap_model::calibration::Evidence,
}

/// One truth file's figures (`per_file` in the JSON).
#[derive(Serialize)]
pub(crate) struct FileRow {
    pub(crate) path: String,
    pub(crate) task: Option<String>,
    pub(crate) accuracy: Option<f64>,
    pub(crate) ghost_rejection: Option<f64>,
    pub(crate) pieces: usize,
    pub(crate) error: Option<String>,
}

/// One task's figures (`per_task` in the JSON).
#[derive(Serialize)]
pub(crate) struct TaskRow {
    pub(crate) trials: u64,
    pub(crate) accuracy: f64,
    pub(crate) ghost_rejection: f64,
    pub(crate) f1_macro: f64,
}

/// Everything `eval --json` prints; `--html` draws the same.
#[derive(Serialize)]
pub(crate) struct Report {
    #[serde(flatten)]
    pub(crate) scores: Scores,
    pub(crate) model: String,
    pub(crate) markerset: String,
    pub(crate) per_task: BTreeMap<String, TaskRow>,
    pub(crate) per_file: Vec<FileRow>,
    pub(crate) settings: Corruption,
    pub(crate) network: NetworkRow,
}

/// What the network ran over all trials (`network` in the JSON).
#[derive(Serialize, Default)]
pub(crate) struct NetworkRow {
    /// Windows the network saw.
    pub(crate) windows: usize,
    /// Labelling windows of the trials (all of which it sees with `--set adaptive.enabled=false`).
    pub(crate) all_windows: usize,
    /// Windows run again among the labelled pieces alone (`extras.*` settings).
    pub(crate) pass_windows: usize,
    /// Time in the network, ms.
    pub(crate) network_ms: f64,
    /// Time labelling (preprocess, features, network, assignment), ms.
    pub(crate) label_ms: f64,
}

/// The subject names of a labelled capture: the distinct prefixes of its labels
/// (`Anna:LASI`), in order of first appearance.
fn subject_names(trial: &mocap_io::Trial) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for l in &trial.labels {
        if let Some(n) = mocap_io::label_prefix(l) {
            if !names.iter().any(|m| m == n) {
                names.push(n.to_string());
            }
        }
    }
    names
}

/// The scored pieces of one trial: truth and prediction in one class space, each
/// piece's record for `--pieces`, and what the network ran.
#[derive(Default)]
struct Scored {
    truth: Vec<PieceTruth>,
    pred: Vec<Prediction>,
    /// Per scored piece: its prediction (label in the scored class space) and evidence.
    lines: Vec<(mocap_model::PieceLabel, mocap_model::calibration::Evidence)>,
    windows: usize,
    all_windows: usize,
    pass_windows: usize,
    network_ms: f64,
    label_ms: f64,
}

impl Scored {
    /// Adds the pieces of `labelled`. With `subject = Some((g, n))`, classes are those of
    /// subjects x markers: a predicted label `c` becomes `g n + c`, a true class `c` of a
    /// piece whose `subject_of` is `k` becomes `k n + c` (no class when it has none).
    fn add(
        &mut self,
        labelled: &mocap_model::Labelled,
        subject: Option<(usize, usize)>,
        case: &EvalCase,
        subject_of: impl Fn(&PieceTruth) -> Option<usize>,
    ) {
        let t = &labelled.timings;
        self.windows += labelled.windows;
        self.all_windows += labelled.all_windows;
        self.pass_windows += labelled.pass_windows;
        self.network_ms += t.network_ms;
        self.label_ms += t.preprocess_ms + t.features_ms + t.network_ms + t.assignment_ms;
        for (i, p) in labelled.pieces.iter().enumerate() {
            let Some(tr) = case.truth_at(p.source, p.first) else {
                continue;
            };
            let class = true_class(tr, subject.map(|s| s.1), &subject_of);
            let label = match subject {
                Some((g, n)) => p.label.map(|c| g * n + c),
                None => p.label,
            };
            let mut q = p.clone();
            q.label = label;
            self.push(class, tr.source, q, labelled.assignment.evidence[i]);
        }
    }

    /// Adds one scored piece: its true class and source, and its prediction (`line`,
    /// label in the scored class space) with its evidence.
    fn push(
        &mut self,
        class: Option<usize>,
        source: Option<usize>,
        line: mocap_model::PieceLabel,
        evidence: mocap_model::calibration::Evidence,
    ) {
        self.truth.push(PieceTruth {
            class,
            source,
            first: line.first,
            last: line.last,
        });
        self.pred.push(Prediction {
            class: line.label,
            confidence: line.confidence,
        });
        self.lines.push((line, evidence));
    }

    /// Adds the pieces of the points `apart` (set apart as a bystander's) as left
    /// unlabelled. With `subjects = Some(n)`, true classes are those of subjects x
    /// markers, as in [`Scored::add`].
    fn add_apart(
        &mut self,
        apart: &[usize],
        case: &EvalCase,
        subjects: Option<usize>,
        subject_of: impl Fn(&PieceTruth) -> Option<usize>,
    ) {
        for &p in apart {
            for &i in case.points.get(p).map(Vec::as_slice).unwrap_or_default() {
                let tr = &case.truth[i];
                let line = mocap_model::PieceLabel {
                    source: p,
                    first: tr.first,
                    last: tr.last,
                    label: None,
                    name: None,
                    confidence: 0.0,
                };
                let class = true_class(tr, subjects, &subject_of);
                self.push(class, tr.source, line, Default::default());
            }
        }
    }
}

/// A piece's true class in the scored space: its class, or with `subjects = Some(n)` (a
/// truth of several subjects) `k n + class` for the piece's subject `k`.
fn true_class(
    tr: &PieceTruth,
    subjects: Option<usize>,
    subject_of: &impl Fn(&PieceTruth) -> Option<usize>,
) -> Option<usize> {
    match subjects {
        Some(n) => tr.class.and_then(|c| subject_of(tr).map(|k| k * n + c)),
        None => tr.class,
    }
}

fn task_of(path: &std::path::Path) -> Option<String> {
    let stem = path.file_stem()?.to_str()?;
    let side = path.with_file_name(format!("{stem}.truth.json"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(side).ok()?).ok()?;
    v.get("task")?.as_str().map(String::from)
}

/// Runs `eval`.
pub fn run(args: Args) -> CmdResult {
    let files = collect_trial_files(&args.truth);
    if files.is_empty() {
        return Err("no trial files found in --truth".into());
    }
    for out in args.html.iter().chain(&args.pieces) {
        if files.iter().any(|f| same_file(f, out)) {
            return Err(format!("refusing to overwrite the input file {}", out.display()).into());
        }
    }
    let mut piece_lines = String::new();
    let mut labeler: Option<Labeler> = None;
    let mut acc: Option<Accumulator> = None;
    let mut per_task: BTreeMap<String, Accumulator> = BTreeMap::new();
    let mut rows = Vec::new();
    let mut failed = 0;
    let mut network = NetworkRow::default();
    for (i, path) in files.iter().enumerate() {
        let mut row = FileRow {
            path: path.display().to_string(),
            task: task_of(path),
            accuracy: None,
            ghost_rejection: None,
            pieces: 0,
            error: None,
        };
        let result = (|| -> Result<_, Box<dyn std::error::Error>> {
            let trial = read_trial(path)?;
            // Model outputs stored as points (angles, forces, PiG segment frames) are
            // neither markers nor tracker trajectories: drop them from the truth.
            let (trial, _) = mocap_features::without_points(
                &trial,
                &mocap_features::model_output_points(&trial),
            );
            if labeler.is_none() {
                let model = match &args.common.model {
                    Some(m) if std::path::Path::new(m).exists() => Model::load(m)?,
                    Some(m) => Model::builtin(m)?,
                    None => {
                        let c = select::choose_builtin(&trial, args.common.markerset.as_deref())?;
                        eprintln!("model: {} ({})", c.name, c.reason);
                        Model::builtin(&c.name)?
                    }
                };
                let settings = args.common.settings_for(&model)?;
                labeler = Some(args.common.with_static(Labeler::new(model, settings)?)?);
            }
            let lab = labeler.as_ref().expect("set above");
            let set = &lab.model().meta().markerset;
            let corruption = Corruption {
                occlusions: args.occlude,
                ghosts: args.ghosts,
                noise_mm: args.noise,
                seed: args.seed.wrapping_add(i as u64),
                // Pieces share points, more missing frames apart than the gap fill
                // bridges: the case's memory grows with frames x markers, not pieces.
                pack_gap: lab.model().meta().features.max_gap + 1,
                extras: args.extras,
            };
            let case = prepare(&trial, set, &corruption);
            // A capture of several subjects (their labels carry different prefixes) is
            // scored in the space subjects x markers: each predicted subject stands for
            // the true subject most of its labelled frames come from. The capture is split
            // as `label` splits it: when the split finds more subjects than the truth has,
            // or a bystander's points, it is labelled subject by subject too, and the
            // points set apart are scored as left unlabelled.
            let names = subject_names(&trial);
            let several = names.len() > 1 && args.common.subjects != 1;
            let split = (args.common.subjects != 1).then(|| args.common.split(&case.trial));
            let apart_or_more = split
                .as_ref()
                .is_some_and(|s| s.subjects.len() > 1 || !s.apart.is_empty());
            let scored = if let (true, Some(split)) = (several || apart_or_more, &split) {
                args.common.check_static_subjects(split.subjects.len())?;
                let multi = lab.label_subjects(&case.trial, split)?;
                let subject_of = |t: &PieceTruth| {
                    t.source.and_then(|p| trial.labels.get(p)).and_then(|l| {
                        names
                            .iter()
                            .position(|n| Some(n.as_str()) == mocap_io::label_prefix(l))
                    })
                };
                let mut scored = Scored::default();
                for s in &multi.subjects {
                    if !several {
                        // One true subject: every label given stands for it.
                        scored.add(&s.labelled, None, &case, |_| None);
                        continue;
                    }
                    let mut votes = vec![0usize; names.len()];
                    for p in s.labelled.pieces.iter().filter(|p| p.label.is_some()) {
                        if let Some(k) = case.truth_at(p.source, p.first).and_then(subject_of) {
                            votes[k] += p.last + 1 - p.first;
                        }
                    }
                    let g = (0..names.len()).max_by_key(|&k| votes[k]).unwrap_or(0);
                    scored.add(&s.labelled, Some((g, set.len())), &case, |t| subject_of(t));
                }
                scored.add_apart(
                    multi.apart_points(),
                    &case,
                    several.then_some(set.len()),
                    |t| subject_of(t),
                );
                scored
            } else {
                let labelled = lab.label(&case.trial)?;
                let mut scored = Scored::default();
                scored.add(&labelled, None, &case, |_| None);
                scored
            };
            network.windows += scored.windows;
            network.all_windows += scored.all_windows;
            network.pass_windows += scored.pass_windows;
            network.network_ms += scored.network_ms;
            network.label_ms += scored.label_ms;
            let (truth, pred) = (scored.truth, scored.pred);
            let base = &lab.model().meta().classes[..set.len()];
            let classes: Vec<String> = if several {
                names
                    .iter()
                    .flat_map(|n| base.iter().map(move |c| format!("{n}:{c}")))
                    .collect()
            } else {
                base.to_vec()
            };
            if args.pieces.is_some() {
                for (t, (p, evidence)) in truth.iter().zip(&scored.lines) {
                    let line = PieceLine {
                        file: &row.path,
                        first: p.first,
                        last: p.last,
                        label: p.label.and_then(|c| classes.get(c)).map(String::as_str),
                        truth: t.class.and_then(|c| classes.get(c)).map(String::as_str),
                        correct: t.class.is_some() && t.class == p.label,
                        confidence: p.confidence,
                        evidence: *evidence,
                    };
                    piece_lines.push_str(&serde_json::to_string(&line)?);
                    piece_lines.push('\n');
                }
            }
            Ok((classes, truth, pred))
        })();
        match result {
            Ok((classes, truth, pred)) => {
                let a = acc.get_or_insert_with(|| Accumulator::new(&classes));
                a.add(&truth, &pred);
                let s = mocap_eval::score(&classes, &truth, &pred);
                row.accuracy = Some(s.accuracy);
                row.ghost_rejection = Some(s.ghost_rejection);
                row.pieces = truth.len();
                if let Some(t) = &row.task {
                    per_task
                        .entry(t.clone())
                        .or_insert_with(|| Accumulator::new(&classes))
                        .add(&truth, &pred);
                }
                if !args.json {
                    eprintln!(
                        "{}: accuracy {:.4}, ghost rejection {:.4}, {} pieces",
                        row.path, s.accuracy, s.ghost_rejection, row.pieces
                    );
                }
            }
            Err(e) => {
                failed += 1;
                let msg = e.to_string();
                let msg = if msg.contains(&row.path) {
                    msg
                } else {
                    format!("{}: {msg}", row.path)
                };
                eprintln!("error: {msg}");
                row.error = Some(msg);
            }
        }
        rows.push(row);
    }
    let (Some(acc), Some(lab)) = (acc, labeler) else {
        return Err(format!("none of the {} truth files could be evaluated", files.len()).into());
    };
    let scores = acc.finish();
    let report = Report {
        model: lab.model().meta().name.clone(),
        markerset: lab.model().meta().markerset.name.clone(),
        per_task: per_task
            .into_iter()
            .map(|(k, a)| {
                let s = a.finish();
                (
                    k,
                    TaskRow {
                        trials: s.counts.trials,
                        accuracy: s.accuracy,
                        ghost_rejection: s.ghost_rejection,
                        f1_macro: s.f1_macro,
                    },
                )
            })
            .collect(),
        per_file: rows,
        settings: Corruption {
            occlusions: args.occlude,
            ghosts: args.ghosts,
            noise_mm: args.noise,
            seed: args.seed,
            pack_gap: lab.model().meta().features.max_gap + 1,
            extras: args.extras,
        },
        network,
        scores,
    };
    if let Some(out) = &args.html {
        let page = super::eval_html::page(&report);
        atomic_write(out, page.as_bytes()).map_err(|e| e.in_file(out))?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(out) = &args.pieces {
        atomic_write(out, piece_lines.as_bytes()).map_err(|e| e.in_file(out))?;
        eprintln!("wrote {}", out.display());
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let s = &report.scores;
        outln!(
            "model {}: {} trials ({} failed)",
            report.model,
            s.counts.trials,
            failed
        );
        outln!(
            "  accuracy        {:.4} ({} / {} marker-frames)",
            s.accuracy,
            s.counts.correct,
            s.counts.true_marker_frames
        );
        outln!("  precision       {:.4}", s.precision);
        outln!("  recall          {:.4}", s.recall);
        outln!("  f1 (macro)      {:.4}", s.f1_macro);
        outln!(
            "  ghost rejection {:.4} ({} / {} frames)",
            s.ghost_rejection,
            s.counts.extraneous_rejected,
            s.counts.extraneous_frames
        );
        outln!("  ECE             {:.4}", s.ece);
        for (t, r) in &report.per_task {
            outln!(
                "  task {t:<13} accuracy {:.4}, ghost rejection {:.4} ({} trials)",
                r.accuracy,
                r.ghost_rejection,
                r.trials
            );
        }
        for c in s.confused.iter().take(5) {
            outln!(
                "  confused        {} -> {} ({} frames)",
                c.truth,
                c.predicted,
                c.frames
            );
        }
    }
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
