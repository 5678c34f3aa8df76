//! `mocap-label label IN [-o OUT] [--model NAME|PATH] ...`: label one trial.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use mocap_features::{SplitSettings, SubjectSplit};
use mocap_io::{read_trial, write_frames_checked, Format, Frames, Trial};
use mocap_model::assign::rigid::StaticAgreement;
use mocap_model::sidecar::{self, Sidecar};
use mocap_model::{LabelSettings, Labeler, Labelled, ModelChoice, MultiLabelled, Template};
use serde::Serialize;

use super::CmdResult;
use crate::settings_args::{SettingsArgs, SettingsError};

/// Label the markers of a C3D or TDF trial with a trained model.
#[derive(clap::Args, Clone)]
#[command(
    after_help = "Without --model, the built-in model whose marker set fits the trial best is used \
(by its labels when they name a set, else by how well each candidate labels a sample of the trial), and the choice is printed.\n\
The output is never the input; it is written atomically, with a JSON sidecar (<stem>.json) that \
`mocap-label report` reads.\n\nExamples:\n  mocap-label label walk.c3d\n  \
mocap-label label walk.c3d -o walk-labelled.c3d --model plug-in-gait --json\n  \
mocap-label label gait.tdf --model my-model/ --min-confidence 0.5 --threads 1"
)]
pub struct Args {
    /// Input trial (.c3d, .tdf; .trc also works).
    pub input: PathBuf,
    /// Output trial (default: `<stem>.labelled.c3d`, or `.tdf` for a TDF input, next to the input).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub common: LabelOptions,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Options shared by `label`, `batch` and `eval`.
#[derive(clap::Args, Clone, Debug)]
pub struct LabelOptions {
    /// Model: a built-in name (see `mocap-label models`) or a model folder / model.json path.
    #[arg(long)]
    pub model: Option<String>,
    /// Restrict the automatic choice to built-in models of this marker set.
    #[arg(long)]
    pub markerset: Option<String>,
    /// Pieces whose label confidence is below this stay unlabelled (0-1).
    #[arg(long, value_parser = parse_unit)]
    pub min_confidence: Option<f32>,
    /// Threads for the network (0 = all cores; the settings' `network.threads` when not
    /// given, all cores by default; `batch`: one per job unless given).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Subjects in the capture: 0 finds them (people standing apart), 1 labels every
    /// marker as one subject's, N splits into N (give it for people who touch).
    #[arg(long, default_value_t = 0)]
    pub subjects: usize,
    /// A static trial of the same subject (.c3d, .tdf, .trc): the distances its markers
    /// keep become the reference of the rigid check, so that a label the network gets
    /// wrong for a whole trial is found. Unlabelled statics are labelled first. One
    /// subject per capture.
    #[arg(long = "static", value_name = "STATIC")]
    pub static_trial: Option<PathBuf>,
    /// The markers the trial wears, of the model's set, comma-separated
    /// (`--markers LASI,RASI,LPSI,RPSI,...`): no other label is given (a lower-body
    /// protocol, a subset of the set). Without it, the head and arm labels of a trial that
    /// does not wear them are found and left out (`regions.*` settings).
    #[arg(long, value_delimiter = ',', value_name = "LABELS")]
    pub markers: Vec<String>,
    #[command(flatten)]
    pub tuning: SettingsArgs,
}

impl LabelOptions {
    /// How the capture is split into subjects (`--subjects`).
    pub fn split_settings(&self) -> SplitSettings {
        SplitSettings {
            count: self.subjects,
            ..SplitSettings::default()
        }
    }

    /// The subjects of `trial` (`--subjects`): its markers (without model outputs) split
    /// by [`mocap_features::split_subjects`]; one subject with `--subjects 1`.
    pub fn split(&self, trial: &Trial) -> SubjectSplit {
        let markers = mocap_features::marker_points(trial);
        if self.subjects == 1 {
            return SubjectSplit {
                subjects: vec![mocap_features::SubjectPoints {
                    points: markers,
                    name: None,
                }],
                apart: Vec::new(),
            };
        }
        mocap_features::split_subjects(trial, &markers, &self.split_settings())
    }

    /// The label settings these options give for `model`: the settings its model.json
    /// carries (the defaults when none), then `--settings` and `--set`, then
    /// `--min-confidence` and `--threads`; with `--subjects N` (N >= 2) no subject is taken
    /// for a bystander by its labels.
    pub fn settings_for(&self, model: &mocap_model::Model) -> Result<LabelSettings, SettingsError> {
        let mut s = self.tuning.apply(model.meta().label_settings())?;
        if let Some(t) = self.threads {
            s.network.threads = t;
        }
        if let Some(p) = self.min_confidence {
            s.min_confidence = p;
        }
        if self.subjects >= 2 {
            // The count is given: every subject found is one, however few its labels.
            s.subjects.min_label_share = 0.0;
        }
        Ok(s)
    }
}

impl LabelOptions {
    /// `labeler` giving only the labels of `--markers` ([`Labeler::with_labels`]) and with
    /// the distances of `--static` ([`LabelOptions::with_static`]).
    pub fn configure(&self, labeler: Labeler) -> Result<Labeler, Box<dyn std::error::Error>> {
        let labeler = labeler.with_labels(&self.markers)?;
        self.with_static(labeler)
    }

    /// `labeler` with the distances of `--static` ([`Labeler::with_static`]), when given:
    /// from the static's own labels, or, when fewer than three of them name the model's
    /// markers, from the labels `labeler` gives it.
    pub fn with_static(&self, labeler: Labeler) -> Result<Labeler, Box<dyn std::error::Error>> {
        let Some(path) = &self.static_trial else {
            return Ok(labeler);
        };
        let set = &labeler.model().meta().markerset;
        let trial = read_trial(path)?;
        let bodies = Template::bodies(set);
        let template = match Template::from_trial(&trial, set, &bodies) {
            Ok(t) => t,
            Err(_) => {
                let labelled = labeler.label(&trial)?.to_trial();
                Template::from_trial(&labelled, set, &bodies)
                    .map_err(|e| format!("{}: {e}", path.display()))?
            }
        };
        Ok(labeler.with_static(template, path.display().to_string())?)
    }

    /// Fails when `--static` is given for a capture of several subjects.
    pub fn check_static_subjects(&self, subjects: usize) -> Result<(), String> {
        match &self.static_trial {
            Some(p) if subjects > 1 => Err(format!(
                "--static {}: a static is of one subject, and this capture has {subjects} \
                 (label it with --subjects 1, or without --static)",
                p.display()
            )),
            _ => Ok(()),
        }
    }
}

fn parse_unit(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("{s:?} is not a number"))?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is not in [0, 1]"))
    }
}

/// The model section of the JSON summary.
#[derive(Serialize, Clone)]
pub struct ModelSummary {
    /// Model name.
    pub name: String,
    /// LSTM layers.
    pub layers: usize,
    /// LSTM units.
    pub hidden: usize,
    /// Features per frame.
    pub inputs: usize,
    /// Window length (frames).
    pub window: usize,
    /// Why this model was chosen.
    pub chosen: String,
}

/// Stage timings in milliseconds.
#[derive(Serialize, Clone, Default)]
pub struct TimingsMs {
    read: f64,
    preprocess: f64,
    features: f64,
    network: f64,
    assignment: f64,
    write: f64,
    total: f64,
}

/// The summary of one label run (`--json` output).
#[derive(Serialize, Clone)]
pub struct Summary {
    /// Input path.
    pub input: String,
    /// Output path.
    pub output: String,
    /// Labels found, in marker-set order.
    pub labels: Vec<String>,
    /// Marker-set labels not found (of those the trial may take).
    pub missing: Vec<String>,
    /// Marker-set labels the trial was not given: left out by `--markers`, or of a body
    /// region it does not wear.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_worn: Vec<String>,
    /// The body regions found absent (`head`, `left arm`, `right arm`), whose labels are
    /// in `not_worn`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub absent_regions: Vec<String>,
    /// Unlabelled pieces.
    pub unlabelled: usize,
    /// Pieces labelled by continuity across a gap (`links.max_gap_s`), not by the network.
    pub linked: usize,
    /// Pieces whose label the rigid check changed (gave one, took it off or exchanged it).
    pub rigid: usize,
    /// Trajectory pieces labelled in all.
    pub pieces: usize,
    /// Mean confidence over labelled pieces, weighted by frames.
    pub mean_confidence: f64,
    /// Windows the network saw.
    pub windows: usize,
    /// Labelling windows of the trial (the network sees them all with `--set adaptive.enabled=false`).
    pub all_windows: usize,
    /// Of those, windows of still frames labelled a second time with the direction the
    /// first pass's labels face (models with the facing feature).
    pub refined_windows: usize,
    /// Windows run again among the labelled pieces alone (the pass over a trial crowded
    /// with markers outside the set or ghosts; `extras.*` settings).
    pub pass_windows: usize,
    /// Blocks of frames the trial was labelled in (1 = at once; `blocks.frames`).
    pub blocks: usize,
    /// The model.
    pub model: ModelSummary,
    /// Stage timings.
    pub timings_ms: TimingsMs,
    /// Per subject, for a capture of several (absent for one): its name, labels found
    /// and missing (unprefixed) and mean confidence. The fields above are over all
    /// subjects, their labels prefixed (`Anna:LASI`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub subjects: Vec<SubjectSummary>,
    /// With `--static`: how well the static's distances agree with the trial's and
    /// whether they were used (summed over subjects and blocks).
    #[serde(rename = "static", skip_serializing_if = "Option::is_none")]
    pub static_trial: Option<StaticSummary>,
    /// The process's peak resident memory after labelling and writing, MB (`label` on
    /// Linux; absent in batch reports, where trials share the process).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_rss_mb: Option<f64>,
}

/// The static trial's part in a label run (`--static`).
#[derive(Serialize, Clone)]
pub struct StaticSummary {
    /// The static trial.
    pub file: String,
    /// Pairs of labels on one body, rigid in the trial, that the static measured.
    pub pairs: usize,
    /// Of those, pairs that keep the static's distance in the trial.
    pub agreeing: usize,
    /// Whether the rigid check used the static's distances (enough pairs agree,
    /// `rigid.static_min_agreement`); a static of another subject or session is not used.
    pub used: bool,
}

/// One subject of a capture of several, in the summary.
#[derive(Serialize, Clone)]
pub struct SubjectSummary {
    /// The subject's name (its label prefix without the colon).
    pub name: String,
    /// Labels found, in marker-set order.
    pub labels: Vec<String>,
    /// Marker-set labels not found.
    pub missing: Vec<String>,
    /// Mean confidence over the subject's labelled pieces, weighted by frames.
    pub mean_confidence: f64,
}

/// The default output path of an input: `<stem>.labelled.c3d` (or `.tdf`) beside it.
pub fn default_output(input: &Path) -> PathBuf {
    let ext = match Format::from_path(input) {
        Ok(Format::Tdf) => "tdf",
        _ => "c3d",
    };
    let stem = input
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("trial");
    input.with_file_name(format!("{stem}.labelled.{ext}"))
}

/// The labeler for `trial` (by `--model`, `--markerset` or fit), loaded once per model
/// into `cache`, and why it was chosen.
fn labeler_for<'c>(
    trial: &Trial,
    opts: &LabelOptions,
    cache: &'c mut Vec<(String, Labeler)>,
) -> Result<(&'c Labeler, String), Box<dyn std::error::Error>> {
    // The built-in model is chosen once per trial (by fit, it labels a sample with every
    // candidate).
    let choice = ModelChoice::for_trial(opts.model.as_deref(), opts.markerset.as_deref(), trial)?;
    if !cache.iter().any(|(k, _)| *k == choice.key) {
        let model = choice.load()?;
        let settings = opts.settings_for(&model)?;
        let labeler = opts.configure(Labeler::new(model, settings)?)?;
        cache.push((choice.key.clone(), labeler));
    }
    let labeler = &cache
        .iter()
        .find(|(k, _)| *k == choice.key)
        .expect("inserted above")
        .1;
    Ok((labeler, choice.reason))
}

/// Labels `trial` (already read from `input`) and writes `output` and its sidecar. A
/// capture of several subjects (`--subjects`, [`LabelOptions::split`]) is labelled subject
/// by subject with the model chosen for its largest subject.
pub fn label_trial(
    input: &Path,
    trial: Trial,
    read_ms: f64,
    output: &Path,
    opts: &LabelOptions,
    cache: &mut Vec<(String, Labeler)>,
) -> Result<Summary, Box<dyn std::error::Error>> {
    let t_total = Instant::now();
    let split = opts.split(&trial);
    opts.check_static_subjects(split.subjects.len())?;
    if split.subjects.len() > 1 || !split.apart.is_empty() {
        return label_subjects(input, &trial, &split, read_ms, output, opts, cache, t_total);
    }
    let (labeler, chosen) = labeler_for(&trial, opts, cache)?;
    let labelled = labeler.label_owned(trial)?;
    // The labelled trial streams to the file frame by frame (it can hold far more points
    // than the input: one per unlabelled piece).
    let out = labelled.frames();
    let tw = Instant::now();
    write_frames_checked(&out, output, input)?;
    let meta = labeler.model().meta();
    let side = Sidecar::of_labelled(&labelled, input, &meta.name, out.info().rate, out.frames());
    let side_path = sidecar::path_for(output);
    mocap_io::atomic_write(&side_path, serde_json::to_string_pretty(&side)?.as_bytes())
        .map_err(|e| e.in_file(&side_path))?;
    let write_ms = tw.elapsed().as_secs_f64() * 1e3;
    let mut s = summarise(&[(None, &labelled)], labeler, chosen);
    s.finish(input, output, &labelled.timings, read_ms, write_ms, t_total);
    Ok(s)
}

/// [`label_trial`] of a capture of several subjects, or of one beside a bystander's few
/// markers (set apart, written back unlabelled).
#[allow(clippy::too_many_arguments)]
fn label_subjects(
    input: &Path,
    trial: &Trial,
    split: &SubjectSplit,
    read_ms: f64,
    output: &Path,
    opts: &LabelOptions,
    cache: &mut Vec<(String, Labeler)>,
    t_total: Instant,
) -> Result<Summary, Box<dyn std::error::Error>> {
    let largest = split
        .subjects
        .iter()
        .max_by_key(|s| s.points.len())
        .map(|s| s.points.as_slice())
        .unwrap_or_default();
    let (labeler, chosen) = labeler_for(&trial.select_points(largest), opts, cache)?;
    let multi: MultiLabelled = labeler.label_subjects(trial, split)?;
    let tw = Instant::now();
    let out = multi.to_trial();
    mocap_io::write_trial_checked(&out, output, input)?;
    let meta = labeler.model().meta();
    let side = multi.sidecar(input, &meta.name, out.rate, out.frames());
    let side_path = sidecar::path_for(output);
    mocap_io::atomic_write(&side_path, serde_json::to_string_pretty(&side)?.as_bytes())
        .map_err(|e| e.in_file(&side_path))?;
    let write_ms = tw.elapsed().as_secs_f64() * 1e3;
    let one = multi.subjects.len() == 1;
    let parts: Vec<(Option<&str>, &Labelled)> = multi
        .subjects
        .iter()
        .map(|s| ((!one).then_some(s.name.as_str()), &s.labelled))
        .collect();
    let mut why = if one {
        chosen
    } else {
        format!("{chosen}; {} subjects", parts.len())
    };
    if !multi.apart_points().is_empty() {
        why.push_str(&format!(
            "; {} points of a bystander set apart, unlabelled",
            multi.apart_points().len()
        ));
    }
    let mut s = summarise(&parts, labeler, why);
    s.finish(input, output, &multi.timings(), read_ms, write_ms, t_total);
    Ok(s)
}

fn frames(p: &mocap_model::PieceLabel) -> f64 {
    (p.last + 1).saturating_sub(p.first) as f64
}

/// The labels `l` found and those it did not (of those it could take), in marker-set
/// order, and its mean confidence over labelled frames.
fn found_missing(l: &Labelled) -> (Vec<String>, Vec<String>, f64, f64) {
    let (mut found, mut missing) = (Vec::new(), Vec::new());
    let given = l.labels_given();
    for (i, s) in l.labels.iter().enumerate() {
        if given[i] {
            found.push(s.clone());
        } else if l.excluded.binary_search(&i).is_err() {
            missing.push(s.clone());
        }
    }
    let (mut wsum, mut csum) = (0.0, 0.0);
    for p in l.pieces.iter().filter(|p| p.label.is_some()) {
        wsum += frames(p);
        csum += frames(p) * p.confidence as f64;
    }
    (found, missing, wsum, csum)
}

/// The summary of the subjects `parts` (name, labels; one unnamed part for a
/// single-subject trial), without paths and timings ([`Summary::finish`]).
fn summarise(parts: &[(Option<&str>, &Labelled)], labeler: &Labeler, chosen: String) -> Summary {
    let meta = labeler.model().meta();
    let prefixed = |name: Option<&str>, v: Vec<String>| -> Vec<String> {
        match name {
            Some(n) => v.into_iter().map(|l| format!("{n}:{l}")).collect(),
            None => v,
        }
    };
    let (mut labels, mut missing, mut subjects) = (Vec::new(), Vec::new(), Vec::new());
    let (mut not_worn, mut absent_regions) = (Vec::new(), Vec::<String>::new());
    let (mut wsum, mut csum) = (0.0, 0.0);
    let (mut unlabelled, mut linked, mut rigid, mut pieces) = (0, 0, 0, 0);
    let (mut windows, mut all_windows, mut refined_windows, mut pass_windows, mut blocks) =
        (0, 0, 0, 0, 0);
    let mut agreement: Option<StaticAgreement> = None;
    for &(name, l) in parts {
        let (found, miss, w, c) = found_missing(l);
        if let Some(n) = name {
            subjects.push(SubjectSummary {
                name: n.to_string(),
                labels: found.clone(),
                missing: miss.clone(),
                mean_confidence: if w > 0.0 { c / w } else { 0.0 },
            });
        }
        labels.extend(prefixed(name, found));
        missing.extend(prefixed(name, miss));
        let excluded = l.excluded.iter().map(|&c| l.labels[c].clone()).collect();
        not_worn.extend(prefixed(name, excluded));
        let regions = l.absent_regions.to_vec();
        for r in prefixed(name, regions) {
            if !absent_regions.contains(&r) {
                absent_regions.push(r);
            }
        }
        wsum += w;
        csum += c;
        unlabelled += l.pieces.iter().filter(|p| p.label.is_none()).count();
        linked += l
            .assignment
            .linked
            .iter()
            .filter(|&&p| l.pieces.get(p).is_some_and(|p| p.label.is_some()))
            .count();
        rigid += l.assignment.rigid.changed.len();
        pieces += l.pieces.len();
        windows += l.windows;
        all_windows += l.all_windows;
        refined_windows += l.refined_windows;
        pass_windows += l.pass_windows;
        blocks = blocks.max(l.blocks);
        StaticAgreement::add_to(l.assignment.rigid.static_agreement, &mut agreement);
    }
    Summary {
        input: String::new(),
        output: String::new(),
        labels,
        missing,
        not_worn,
        absent_regions,
        unlabelled,
        linked,
        rigid,
        pieces,
        mean_confidence: if wsum > 0.0 { csum / wsum } else { 0.0 },
        windows,
        all_windows,
        refined_windows,
        pass_windows,
        blocks,
        model: ModelSummary {
            name: meta.name.clone(),
            layers: meta.architecture.layers,
            hidden: meta.architecture.hidden,
            inputs: meta.architecture.input_size,
            window: meta.features.window,
            chosen,
        },
        timings_ms: TimingsMs::default(),
        subjects,
        static_trial: labeler.static_file().map(|f| {
            let g = agreement.unwrap_or_default();
            StaticSummary {
                file: f.to_string(),
                pairs: g.pairs,
                agreeing: g.agreeing,
                used: g.used,
            }
        }),
        peak_rss_mb: None,
    }
}

impl Summary {
    /// Fills in the paths and the stage timings.
    fn finish(
        &mut self,
        input: &Path,
        output: &Path,
        t: &mocap_model::Timings,
        read_ms: f64,
        write_ms: f64,
        t_total: Instant,
    ) {
        self.input = input.display().to_string();
        self.output = output.display().to_string();
        self.timings_ms = TimingsMs {
            read: read_ms,
            preprocess: t.preprocess_ms,
            features: t.features_ms,
            network: t.network_ms,
            assignment: t.assignment_ms,
            write: write_ms,
            total: read_ms + t_total.elapsed().as_secs_f64() * 1e3,
        };
    }
}

/// Prints a summary as text.
pub fn print_summary(s: &Summary) {
    outln!("{} -> {}", s.input, s.output);
    outln!(
        "  model       {} ({}; {} x {} LSTM, {} inputs, window {})",
        s.model.name,
        s.model.chosen,
        s.model.layers,
        s.model.hidden,
        s.model.inputs,
        s.model.window
    );
    outln!(
        "  labels      {} found, {} missing{}",
        s.labels.len(),
        s.missing.len(),
        if s.missing.is_empty() {
            String::new()
        } else {
            format!(" ({})", s.missing.join(" "))
        }
    );
    if !s.not_worn.is_empty() {
        outln!(
            "  not worn    {} label(s) not given{}: {}",
            s.not_worn.len(),
            if s.absent_regions.is_empty() {
                " (--markers)".to_string()
            } else {
                format!(" (absent: {})", s.absent_regions.join(", "))
            },
            s.not_worn.join(" ")
        );
    }
    outln!(
        "  pieces      {} ({} unlabelled, {} linked across gaps, {} changed by the rigid check), {} of {} windows{}{}{}",
        s.pieces,
        s.unlabelled,
        s.linked,
        s.rigid,
        s.windows,
        s.all_windows,
        if s.refined_windows > 0 {
            format!(" ({} again with the direction faced)", s.refined_windows)
        } else {
            String::new()
        },
        if s.pass_windows > 0 {
            format!(" ({} again among the labelled)", s.pass_windows)
        } else {
            String::new()
        },
        if s.blocks > 1 {
            format!(", in {} blocks of frames", s.blocks)
        } else {
            String::new()
        }
    );
    outln!(
        "  confidence  {:.3} (mean over labelled frames)",
        s.mean_confidence
    );
    if let Some(st) = &s.static_trial {
        outln!(
            "  static      {}: {} of {} rigid pairs keep its distances; {}",
            st.file,
            st.agreeing,
            st.pairs,
            if st.used {
                "used by the rigid check"
            } else {
                "NOT used (too few agree: another subject or session, or most labels wrong)"
            }
        );
    }
    for sub in &s.subjects {
        outln!(
            "  subject     {}: {} labels, {} missing{}, confidence {:.3}",
            sub.name,
            sub.labels.len(),
            sub.missing.len(),
            if sub.missing.is_empty() {
                String::new()
            } else {
                format!(" ({})", sub.missing.join(" "))
            },
            sub.mean_confidence
        );
    }
    let t = &s.timings_ms;
    outln!(
        "  time        {:.0} ms: read {:.1}, preprocess {:.1}, features {:.1}, network {:.1}, assignment {:.1}, write {:.1}",
        t.total, t.read, t.preprocess, t.features, t.network, t.assignment, t.write
    );
    if let Some(mb) = s.peak_rss_mb {
        outln!("  memory      peak {mb:.0} MB resident");
    }
}

/// Runs `label`.
pub fn run(args: Args) -> CmdResult {
    let t0 = Instant::now();
    let trial = read_trial(&args.input)?;
    let read_ms = t0.elapsed().as_secs_f64() * 1e3;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.input));
    let mut cache = Vec::new();
    let mut s = label_trial(
        &args.input,
        trial,
        read_ms,
        &output,
        &args.common,
        &mut cache,
    )
    .map_err(|e| format!("{}: {e}", args.input.display()))?;
    s.peak_rss_mb = crate::peak_memory::peak_rss_mb();
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        print_summary(&s);
    }
    Ok(ExitCode::SUCCESS)
}
