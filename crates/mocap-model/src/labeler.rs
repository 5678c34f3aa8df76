//! The [`Labeler`]: a trial and a model in, a label and a confidence per trajectory piece
//! out, and the labelled [`Trial`].

use std::borrow::Cow;
use std::time::Instant;

use mocap_features::{
    find_pieces, labelling_windows, model_output_points, prepare, FeatureConfig, FeatureExtractor,
};
use mocap_io::Trial;
use serde::{Deserialize, Serialize};

use crate::adaptive::{self, AdaptiveSettings};
use crate::assign::{
    self, AssignSettings, Assignment, Classes, GhostPolicy, Sides, Span, Tracks, WindowRef,
};
use crate::error::{ModelError, Result};
use crate::fused::Output;
use crate::input::{self, Parts, PieceIndex};
use crate::labelled_trial::LabelledTrial;
use crate::model::{Backend, Model};

/// Settings of a label run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LabelSettings {
    /// Assignment thresholds. `assign.ghost_distance` and `assign.link_distance` are in
    /// **millimetres** here and `assign.link_gap` in **seconds** (the Labeler converts
    /// them to the trial's unit and frames).
    pub assign: AssignSettings,
    /// Worker threads for the network (0 = rayon's default, all cores).
    pub threads: usize,
    /// Network implementation.
    pub backend: Backend,
    /// Windows per network batch: bounds the feature buffer to `batch * T * F` floats
    /// (default 4,096 = 3 MB for T=10, F=62).
    pub batch: usize,
    /// With a model whose features have `facing`: label the windows of still frames a
    /// second time with the direction the first pass's labels face (see
    /// [`Labeler::label`]). On by default; off labels once.
    pub refine_still: bool,
    /// Most frames between the starts of a piece's windows; the windows are spread evenly
    /// over each piece so that its first and last frames are seen
    /// ([`mocap_features::labelling_windows`]). 0 (the default) = the model's labelling
    /// step, its saved `features.step` but at most one and a half window lengths (a
    /// training export's sparse step is not a labelling step): 15 frames for the built-in
    /// models, whose 10-frame windows then leave about one frame in three between windows
    /// (labelled from the windows around it, [`crate::assign`]) and the network runs on
    /// two thirds of the windows of a 10-frame step, with the same accuracy (see the
    /// README).
    pub step: usize,
    /// Adaptive inference: the network first sees a few windows of each piece and the
    /// rest only of pieces it is not sure of ([`crate::adaptive`]). On by default.
    pub adaptive: AdaptiveSettings,
}

impl Default for LabelSettings {
    fn default() -> Self {
        LabelSettings {
            assign: AssignSettings::default(),
            threads: 0,
            backend: Backend::Fused,
            batch: 4096,
            refine_still: true,
            step: 0,
            adaptive: AdaptiveSettings::default(),
        }
    }
}

impl Serialize for Backend {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(match self {
            Backend::Fused => "fused",
            Backend::Candle => "candle",
        })
    }
}

impl<'de> Deserialize<'de> for Backend {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        match s.as_str() {
            "fused" => Ok(Backend::Fused),
            "candle" => Ok(Backend::Candle),
            other => Err(serde::de::Error::custom(format!(
                "unknown backend {other:?}"
            ))),
        }
    }
}

/// Wall-clock time of each stage of a label run, in milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Reading the file (0 when the trial was given in memory).
    pub read_ms: f64,
    /// Splitting into pieces and preprocessing (gap fill, filter).
    pub preprocess_ms: f64,
    /// Cutting windows and computing features.
    pub features_ms: f64,
    /// The network over all windows.
    pub network_ms: f64,
    /// Assignment (steps 1-6 of [`crate::assign`]).
    pub assignment_ms: f64,
}

/// The outcome for one piece.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PieceLabel {
    /// Point index in the input trial.
    pub source: usize,
    /// First frame (0-based).
    pub first: usize,
    /// Last frame (inclusive).
    pub last: usize,
    /// Marker class index, or `None` for unlabelled.
    pub label: Option<usize>,
    /// Marker label, or `None`.
    pub name: Option<String>,
    /// Vote share of the label (see [`Assignment::confidence`]).
    pub confidence: f32,
}

/// The result of [`Labeler::label`].
#[derive(Debug, Clone)]
pub struct Labelled {
    /// One entry per piece, in the order of [`mocap_features::find_pieces`] (that of
    /// [`mocap_features::split_pieces_with_gap`]): by input point, then first frame.
    pub pieces: Vec<PieceLabel>,
    /// The full assignment (per-segment choices = the per-frame assignment, ghosts, ...).
    pub assignment: Assignment,
    /// Marker labels in class order.
    pub labels: Vec<String>,
    /// Number of windows the network saw (each once, however often it ran on it).
    pub windows: usize,
    /// Number of labelling windows of the trial: those the network would see without
    /// adaptive inference ([`LabelSettings::adaptive`]).
    pub all_windows: usize,
    /// Number of those windows labelled again with the direction the first pass's labels
    /// face (models with `facing`, windows over still frames; 0 otherwise).
    pub refined_windows: usize,
    /// Stage timings.
    pub timings: Timings,
    pub(crate) ghost_policy: GhostPolicy,
    /// The input's markers, where piece `i` is read in column `column[i]`; the input's
    /// model outputs (angles, forces, segment frames stored as points: not labelled,
    /// appended unchanged by [`Labelled::to_trial`]) and other fields in `rest`.
    pub(crate) parts: Parts,
    pub(crate) column: Vec<usize>,
}

impl Labelled {
    /// The labelled trial: one point per label that received a piece (marker-set order,
    /// its pieces joined; samples, residuals and camera masks from the pieces; with the
    /// subject prefix the input's labels share, [`mocap_io::subject_prefix`]), then one
    /// point per unlabelled piece named `*1`, `*2`, ... Rate, units, first frame, analog
    /// data, events, parameters and format extras are those of the input trial.
    ///
    /// It is collected from [`Labelled::frames`]; writing that instead
    /// ([`mocap_io::write_frames`]) gives the same file without the labelled trial in
    /// memory.
    pub fn to_trial(&self) -> Trial {
        let frames = self.frames();
        // Unreachable failure: the source gives one sample per point.
        Trial::from_frames(&frames).unwrap_or_else(|_| Trial::new(0, 0, self.parts.rest.rate))
    }

    /// The labelled trial of [`Labelled::to_trial`], produced one frame at a time: a
    /// [`mocap_io::Frames`] source that [`mocap_io::write_frames`] streams to a file. It
    /// holds the point labels and the pieces' order; each frame is made as it is visited
    /// (the labels' pieces joined frame by frame, [`crate::assign::JoinFrames`]).
    pub fn frames(&self) -> LabelledTrial<'_> {
        LabelledTrial::new(self)
    }
}

/// Labels trials with one model.
#[derive(Debug)]
pub struct Labeler {
    model: Model,
    settings: LabelSettings,
    cfg: FeatureConfig,
    pool: Option<rayon::ThreadPool>,
}

impl Labeler {
    /// A labeler for `model`. Fails when the model's feature configuration cannot be read,
    /// does not give the network's input size, or a setting is out of range.
    pub fn new(model: Model, settings: LabelSettings) -> Result<Labeler> {
        settings.assign.check().map_err(ModelError::Setting)?;
        settings.adaptive.check().map_err(ModelError::Setting)?;
        if settings.batch == 0 {
            return Err(ModelError::Setting("batch must be at least 1".into()));
        }
        let meta = model.meta();
        // The saved step is the labelling step of a shipped model, the export's step of a
        // freshly trained one (see `LabelSettings::step`).
        let cfg: FeatureConfig = meta.features.clone();
        cfg.validate()?;
        if cfg.n_features() != meta.architecture.input_size {
            return Err(ModelError::Meta(format!(
                "the feature configuration gives {} features per frame, the network takes {}",
                cfg.n_features(),
                meta.architecture.input_size
            )));
        }
        if meta.n_markers() != meta.markerset.len() {
            return Err(ModelError::Meta(format!(
                "{} marker classes but the marker set has {} markers",
                meta.n_markers(),
                meta.markerset.len()
            )));
        }
        let pool = if settings.threads > 0 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(settings.threads)
                    .build()
                    .map_err(|e| ModelError::Threads(e.to_string()))?,
            )
        } else {
            None
        };
        Ok(Labeler {
            model,
            settings,
            cfg,
            pool,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The settings.
    pub fn settings(&self) -> &LabelSettings {
        &self.settings
    }

    /// Reads a trial file (any format mocap-io reads) and labels it; `timings.read_ms`
    /// includes the read.
    pub fn label_path(&self, path: impl AsRef<std::path::Path>) -> Result<Labelled> {
        let t0 = Instant::now();
        let trial = mocap_io::read_trial(path.as_ref())?;
        let read_ms = ms(t0);
        let mut l = self.label_owned(trial)?;
        l.timings.read_ms = read_ms;
        Ok(l)
    }

    /// Labels a trial: split into pieces at gaps longer than the model's `max_gap`,
    /// preprocess, cut windows, compute features, run the network over all windows in
    /// batches, and assign (see [`crate::assign`]). With a model whose features have
    /// `facing` and [`LabelSettings::refine_still`], frames where the marker cloud is
    /// still (no direction of motion) are labelled in two passes: the first runs the
    /// network on one in [`FIRST_PASS_STRIDE`] of their windows and assigns, the still
    /// frames get the direction those labels face
    /// ([`mocap_features::facing::facing_from_labels`]), and the second runs the network
    /// on all their windows and assigns again. When the first pass's labels give no
    /// direction, the second runs without one. Windows of moving frames go through the
    /// network once.
    ///
    /// With [`LabelSettings::adaptive`] on (the default), the network first sees a sparse
    /// subset of each long piece's windows; after the first assignment, the pieces those
    /// do not settle get the rest of their windows (those over still frames after the
    /// direction above), and a piece that the direction unsettles gets them last. See
    /// [`crate::adaptive`].
    ///
    /// Each piece is read in its trajectory's point ([`mocap_features::find_pieces`]):
    /// memory grows with frames x points, not frames x pieces, and the labels are those
    /// of the trial split into one point per piece.
    pub fn label(&self, trial: &Trial) -> Result<Labelled> {
        self.label_cow(Cow::Borrowed(trial))
    }

    /// [`Labeler::label`] of a trial the caller no longer needs: without model outputs
    /// among its points, the trial becomes the [`Labelled`]'s store of samples without a
    /// copy. The same result as [`Labeler::label`].
    pub fn label_owned(&self, trial: Trial) -> Result<Labelled> {
        self.label_cow(Cow::Owned(trial))
    }

    fn label_cow(&self, trial: Cow<'_, Trial>) -> Result<Labelled> {
        let mut tm = Timings::default();
        let t0 = Instant::now();
        let rate = if trial.rate.is_finite() && trial.rate > 0.0 {
            trial.rate
        } else {
            100.0
        };
        // Model outputs stored as points (angles, forces, segment frames) are not markers.
        let outputs = if self.cfg.exclude_model_outputs {
            model_output_points(&trial)
        } else {
            Vec::new()
        };
        // Samples stored as data that code a gap ((0,0,0), Vicon's unsigned -1 word) are
        // gaps in the markers; the model outputs written back keep them.
        let parts = input::split(trial, &outputs);
        let markers = &parts.tracks;
        let mut pieces = find_pieces(markers, self.cfg.max_gap);
        // Piece i lives in column `column[i]` of the markers; `source` is the input point.
        let column: Vec<usize> = pieces.iter().map(|p| p.source).collect();
        let index = PieceIndex::new(&pieces, markers.n_points());
        for p in &mut pieces {
            p.source = parts.kept.get(p.source).copied().unwrap_or(p.source);
        }
        let mut prepared = prepare(markers, &self.cfg);
        tm.preprocess_ms = ms(t0);

        let t1 = Instant::now();
        let step = if self.settings.step == 0 {
            self.cfg.step.min(self.cfg.window + self.cfg.window / 2)
        } else {
            self.settings.step
        };
        let wins = labelling_windows(&prepared, &self.cfg, step);
        // A point holds its pieces: each continuous run is a neighbour of its own.
        let mut extractor = FeatureExtractor::new(&self.cfg).split_runs(true);
        tm.features_ms = ms(t1);

        let c = self.model.meta().architecture.classes;
        let mut probs = vec![0f32; wins.len() * c];
        let adapt = self.settings.adaptive;
        // With `facing`, still frames are labelled twice (see `label`'s docs): the first
        // pass needs only enough of their windows to tell which way the labels face.
        let still: Option<Vec<bool>> = match &prepared.body {
            Some(b) if self.cfg.facing && self.settings.refine_still => still_frames(b),
            _ => None,
        };
        // The first pass: the sparse windows of each piece with adaptive inference, else
        // every window of moving frames and one in FIRST_PASS_STRIDE of the rest (and
        // each piece's first).
        // The pieces' windows (a window's `marker` is its piece's point, the piece the
        // one holding its first frame: a window lies within one piece).
        let wrefs: Vec<WindowRef> = wins
            .iter()
            .map(|w| WindowRef {
                piece: index
                    .at(w.marker as usize, w.first as usize)
                    .unwrap_or(usize::MAX),
                first: w.first as usize,
                last: w.last as usize,
            })
            .collect();
        let first: Vec<usize> = if adapt.enabled {
            adaptive::sparse_windows(
                &wrefs,
                (adapt.spacing * rate).round() as usize,
                (adapt.min_duration * rate).round() as usize,
            )
        } else {
            match &still {
                Some(mask) => first_pass_windows(&wrefs, mask),
                None => (0..wins.len()).collect(),
            }
        };
        self.run_subset(
            &prepared,
            &wins,
            &first,
            &mut extractor,
            &mut probs,
            &mut tm,
        )?;

        let spans: Vec<Span> = pieces
            .iter()
            .map(|p| Span {
                first: p.first,
                last: p.last,
            })
            .collect();
        let tracks = Tracks::new(markers.points.view(), &column, &spans).ok_or_else(|| {
            ModelError::Features(mocap_features::Error::Window(
                "pieces outside their trial".into(),
            ))
        })?;
        let meta = self.model.meta();
        let classes = Classes {
            labels: meta.n_markers(),
            unlabelled_class: meta.unlabelled_class,
        };
        let mut s = self.settings.assign;
        // mm -> trial units.
        let unit_scale = if prepared.unit_scale > 0.0 {
            prepared.unit_scale
        } else {
            0.001
        };
        s.ghost_distance = self.settings.assign.ghost_distance * 0.001 / unit_scale;
        s.link_distance = self.settings.assign.link_distance * 0.001 / unit_scale;
        s.rigid_spread = self.settings.assign.rigid_spread * 0.001 / unit_scale;
        s.rigid_tolerance = self.settings.assign.rigid_tolerance * 0.001 / unit_scale;
        s.rigid_max_distance = self.settings.assign.rigid_max_distance * 0.001 / unit_scale;
        // Bilateral pairs by name; each pair's direction averaged over +-0.5 s; a lone
        // piece must be 30 mm off the midline to count.
        s.link_gap = self.settings.assign.link_gap * rate;
        let sides = Sides::from_labels(
            &meta.classes[..meta.n_markers()],
            (0.5 * rate).round() as usize,
        )
        .with_margin(0.030 / unit_scale);
        // Assigns with the windows `done` (ascending indices into `wins`).
        let solve = |done: &[usize], probs: &[f32]| {
            let (refs, rows) = subset(done, &wrefs, probs, c);
            assign::assign_tracks(tracks, &refs, &rows, classes, &sides, &s)
        };
        let mut done = first;
        let mut refined = 0;
        let mut faced = false;
        // With still frames (and `facing`), the windows over still frames that no pass has
        // run yet wait for the direction.
        let first_pass = still.as_ref().map(|mask| first_pass_windows(&wrefs, mask));
        let mut deferred: Vec<usize> = match &first_pass {
            Some(fp) if !adapt.enabled => (0..wins.len())
                .filter(|i| fp.binary_search(i).is_err())
                .collect(),
            _ => Vec::new(),
        };
        if adapt.enabled {
            // The pieces whose sparse windows agree wait; the others get their other
            // windows: now those of moving frames and one in FIRST_PASS_STRIDE of still
            // ones (the evidence a full first pass gives the direction below), the other
            // still ones after it.
            let sure = adaptive::sure_classes(&wrefs, &done, &probs, c, pieces.len(), &adapt);
            let waiting: Vec<bool> = sure.iter().map(Option::is_some).collect();
            let rest = adaptive::unsettled_windows(&wrefs, &done, &waiting);
            let now: Vec<usize> = match &first_pass {
                Some(fp) => {
                    let (now, later): (Vec<usize>, Vec<usize>) =
                        rest.into_iter().partition(|i| fp.binary_search(i).is_ok());
                    deferred = later;
                    now
                }
                None => rest,
            };
            if !now.is_empty() {
                self.run_subset(&prepared, &wins, &now, &mut extractor, &mut probs, &mut tm)?;
                done = union(&done, &now);
            }
        }
        let ta = Instant::now();
        let mut assignment = solve(&done, &probs);
        tm.assignment_ms += ms(ta);
        if let Some(mask) = &still {
            // The direction the labels so far face; then the windows of still frames
            // again with it (when there is one) and those not run yet.
            let pairs = mocap_features::facing::bilateral_pairs(&meta.classes[..meta.n_markers()]);
            let label_at = |f: usize, col: usize| {
                index
                    .at(col, f)
                    .and_then(|i| assignment.label.get(i).copied().flatten())
            };
            let dir = mocap_features::facing::facing_from_labels_at(&prepared, label_at, &pairs);
            if let (Some(dir), Some(b)) = (dir, prepared.body.as_mut()) {
                b.fill_still(dir);
            }
            let mut again = deferred;
            if dir.is_some() {
                faced = true;
                let seen: Vec<usize> = done
                    .iter()
                    .copied()
                    .filter(|&i| touches(mask, &wrefs[i]))
                    .collect();
                again = union(&again, &seen);
                refined = again.len();
            }
            if !again.is_empty() {
                self.run_subset(
                    &prepared,
                    &wins,
                    &again,
                    &mut extractor,
                    &mut probs,
                    &mut tm,
                )?;
                done = union(&done, &again);
                let ta = Instant::now();
                assignment = solve(&done, &probs);
                tm.assignment_ms += ms(ta);
            }
        }
        if adapt.enabled {
            // A waiting piece is settled when the assignment gave it the class its windows
            // agree on (with the direction, when its still windows ran again) and no check
            // touched it; the others get the rest of their windows.
            let sure = adaptive::sure_classes(&wrefs, &done, &probs, c, pieces.len(), &adapt);
            let unlabelled = meta.unlabelled_class.then_some(meta.n_markers());
            let settled = adaptive::settled_pieces(&sure, &assignment, unlabelled);
            let rest = adaptive::unsettled_windows(&wrefs, &done, &settled);
            if !rest.is_empty() {
                self.run_subset(&prepared, &wins, &rest, &mut extractor, &mut probs, &mut tm)?;
                if let (true, Some(mask)) = (faced, &still) {
                    refined += rest.iter().filter(|&&i| touches(mask, &wrefs[i])).count();
                }
                done = union(&done, &rest);
                let ta = Instant::now();
                assignment = solve(&done, &probs);
                tm.assignment_ms += ms(ta);
            }
        }

        let labels: Vec<String> = meta.classes[..meta.n_markers()].to_vec();
        let out_pieces = pieces
            .iter()
            .enumerate()
            .map(|(i, p)| PieceLabel {
                source: p.source,
                first: p.first,
                last: p.last,
                label: assignment.label[i],
                name: assignment.label[i].map(|l| labels[l].clone()),
                confidence: assignment.confidence[i],
            })
            .collect();
        Ok(Labelled {
            pieces: out_pieces,
            assignment,
            labels,
            windows: done.len(),
            all_windows: wins.len(),
            refined_windows: refined,
            timings: tm,
            ghost_policy: self.settings.assign.ghost_policy,
            parts,
            column,
        })
    }
}

/// The window references and probability rows (`classes` wide) of the windows `which`.
fn subset(
    which: &[usize],
    refs: &[WindowRef],
    probs: &[f32],
    classes: usize,
) -> (Vec<WindowRef>, Vec<f32>) {
    if which.len() == refs.len() {
        return (refs.to_vec(), probs.to_vec());
    }
    let mut rows = Vec::with_capacity(which.len() * classes);
    for &i in which {
        rows.extend_from_slice(&probs[i * classes..(i + 1) * classes]);
    }
    (which.iter().map(|&i| refs[i]).collect(), rows)
}

/// The sorted union of two ascending index lists.
fn union(a: &[usize], b: &[usize]) -> Vec<usize> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let next = match (a.get(i), b.get(j)) {
            (Some(&x), Some(&y)) if x == y => {
                i += 1;
                j += 1;
                x
            }
            (Some(&x), Some(&y)) if x < y => {
                i += 1;
                x
            }
            (Some(_), Some(&y)) => {
                j += 1;
                y
            }
            (Some(&x), None) => {
                i += 1;
                x
            }
            (None, Some(&y)) => {
                j += 1;
                y
            }
            (None, None) => break,
        };
        out.push(next);
    }
    out
}

/// Which frames have no direction of motion, when some have none.
fn still_frames(body: &mocap_features::body::BodyFrame) -> Option<Vec<bool>> {
    let m: Vec<bool> = (0..body.motion.len()).map(|f| body.is_still(f)).collect();
    m.iter().any(|&x| x).then_some(m)
}

/// Whether window `w` covers a frame that `mask` marks.
fn touches(mask: &[bool], w: &WindowRef) -> bool {
    mask[w.first..=w.last].iter().any(|&x| x)
}

/// The windows of the first pass, ascending: every window of moving frames, and of each
/// piece's windows over still frames the first and then one in [`FIRST_PASS_STRIDE`]
/// (windows come grouped by piece).
fn first_pass_windows(wins: &[WindowRef], still: &[bool]) -> Vec<usize> {
    let (mut piece, mut k) = (usize::MAX, 0usize);
    (0..wins.len())
        .filter(|&i| {
            let w = &wins[i];
            if !touches(still, w) {
                return true;
            }
            if w.piece != piece {
                (piece, k) = (w.piece, 0);
            }
            k += 1;
            (k - 1) % FIRST_PASS_STRIDE == 0
        })
        .collect()
}

/// In the first labelling pass of a model with `facing`, one window in this many of each
/// piece's windows over still frames is labelled (the pass only has to tell which way
/// the labels face; the second pass labels them all).
pub const FIRST_PASS_STRIDE: usize = 8;

impl Labeler {
    /// Runs the network over the windows `wins[i]` for `i` in `which` (ascending) and
    /// writes their probabilities into rows `i` of `probs`.
    fn run_subset(
        &self,
        prepared: &mocap_features::Prepared,
        wins: &[mocap_features::Window],
        which: &[usize],
        extractor: &mut FeatureExtractor,
        probs: &mut [f32],
        tm: &mut Timings,
    ) -> Result<()> {
        let c = self.model.meta().architecture.classes;
        if which.len() == wins.len() {
            return self.run_network(prepared, wins, extractor, probs, tm);
        }
        let sub: Vec<mocap_features::Window> = which.iter().map(|&i| wins[i]).collect();
        let mut p = vec![0f32; sub.len() * c];
        self.run_network(prepared, &sub, extractor, &mut p, tm)?;
        for (&i, row) in which.iter().zip(p.chunks_exact(c)) {
            probs[i * c..(i + 1) * c].copy_from_slice(row);
        }
        Ok(())
    }

    /// Computes the features of `wins` and runs the network over them in batches,
    /// writing `wins.len() x classes` probabilities into `probs`; adds to the feature and
    /// network timings.
    fn run_network(
        &self,
        prepared: &mocap_features::Prepared,
        wins: &[mocap_features::Window],
        extractor: &mut FeatureExtractor,
        probs: &mut [f32],
        tm: &mut Timings,
    ) -> Result<()> {
        let a = &self.model.meta().architecture;
        let (t, f, c) = (self.cfg.window, a.input_size, a.classes);
        let batch = self.settings.batch.min(wins.len().max(1));
        let mut x = vec![0f32; batch * t * f];
        let mut lengths = Vec::with_capacity(batch);
        for (ws, out) in wins.chunks(batch).zip(probs.chunks_mut(batch * c)) {
            let tf = Instant::now();
            let xs = &mut x[..ws.len() * t * f];
            extractor.compute(prepared, ws, xs)?;
            tm.features_ms += ms(tf);
            let tn = Instant::now();
            lengths.clear();
            lengths.extend(ws.iter().map(|w| w.len()));
            let mut run = || {
                self.model
                    .run(self.settings.backend, xs, &lengths, t, out, Output::Probs)
            };
            match &self.pool {
                Some(pool) => pool.install(run)?,
                None => run()?,
            }
            tm.network_ms += ms(tn);
        }
        Ok(())
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two pieces of 20 windows each over frames 0-199; frames 50-199 are still. The
    /// first pass keeps every window over moving frames, and of each piece's still
    /// windows the first and every eighth after it.
    #[test]
    fn the_first_pass_samples_still_windows_per_piece() {
        let still: Vec<bool> = (0..200).map(|f| f >= 50).collect();
        let wins: Vec<WindowRef> = (0..2)
            .flat_map(|p| {
                (0..20).map(move |k| WindowRef {
                    piece: p,
                    first: 10 * k,
                    last: 10 * k + 9,
                })
            })
            .collect();
        let first = first_pass_windows(&wins, &still);
        // Moving: windows 0-4 of each piece (frames 0-49); still: 5, 13 of piece 0 and
        // 25, 33 of piece 1 (the 1st and 9th still window of each).
        assert_eq!(
            first,
            vec![0, 1, 2, 3, 4, 5, 13, 20, 21, 22, 23, 24, 25, 33]
        );
        assert!(touches(&still, &wins[5]) && !touches(&still, &wins[4]));
        assert_eq!(
            still_frames(&mocap_features::body::BodyFrame {
                up_axis: 2,
                up_sign: 1.0,
                forward: vec![[1.0, 0.0, 0.0]; 3],
                moving: true,
                floor: 0.0,
                motion: vec![[1.0, 0.0, 0.0]; 3],
            }),
            None
        );
    }
}
