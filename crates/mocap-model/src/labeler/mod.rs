//! The [`Labeler`]: a trial and a model in, a label and a confidence per trajectory piece
//! out, and the labelled [`Trial`].

use std::borrow::Cow;
use std::time::Instant;

use mocap_features::{
    find_pieces, labelling_windows, model_output_points, prepare, FeatureConfig, FeatureExtractor,
    Prepared, Window,
};
use mocap_io::Trial;

use crate::adaptive;
use crate::assign::{self, Assignment, Classes, Span, Template, Tracks, WindowRef};
use crate::error::{ModelError, Result};
use crate::input::{self, Parts, PieceIndex};
use crate::model::Model;
use crate::settings::{LabelSettings, Resolved};

mod blocks;
mod confidence;
mod extras;
mod labelled;
mod network;
mod regions;
mod schedule;
mod subjects;

pub use labelled::{Labelled, PieceLabel, Timings};
use schedule::{first_pass_windows, still_frames, subset, touches, union};
pub use subjects::{MultiLabelled, SubjectLabelled};

/// Labels trials with one model.
#[derive(Debug)]
pub struct Labeler {
    model: Model,
    settings: LabelSettings,
    cfg: FeatureConfig,
    pool: Option<rayon::ThreadPool>,
    /// The subject's static distances, millimetres, and the static's name
    /// ([`Labeler::with_static`]).
    template: Option<(Template, String)>,
    /// Per marker class, whether a trial may take it ([`Labeler::with_labels`]; `None`:
    /// every label).
    only: Option<Vec<bool>>,
    /// The model's labels by body region ([`regions`]).
    regions: Vec<regions::BodyRegion>,
}

impl Labeler {
    /// A labeler for `model`. Fails when the model's feature configuration cannot be read,
    /// does not give the network's input size, or a setting is out of range.
    pub fn new(model: Model, settings: LabelSettings) -> Result<Labeler> {
        settings.check()?;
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
        let pool = if settings.network.threads > 0 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(settings.network.threads)
                    .build()
                    .map_err(|e| ModelError::Threads(e.to_string()))?,
            )
        } else {
            None
        };
        let regions = regions::body_regions(&meta.classes[..meta.n_markers()]);
        Ok(Labeler {
            model,
            settings,
            cfg,
            pool,
            template: None,
            only: None,
            regions,
        })
    }

    /// This labeler giving only the labels `labels` (`label --markers`: the markers the
    /// trial wears, of the model's set; matched like trial labels, case and `Subject:`
    /// prefix ignored): the others are never given. An empty list allows every label.
    /// Fails, naming them, when some are not labels of the model.
    pub fn with_labels<S: AsRef<str>>(mut self, labels: &[S]) -> Result<Labeler> {
        if labels.is_empty() {
            self.only = None;
            return Ok(self);
        }
        let meta = self.model.meta();
        let set = &meta.markerset;
        let mut allowed = vec![false; meta.n_markers()];
        let mut unknown = Vec::new();
        for l in labels {
            let l = l.as_ref().trim();
            match set.markers.iter().position(|m| m.matches(l)) {
                Some(c) => allowed[c] = true,
                None => unknown.push(l.to_string()),
            }
        }
        if !unknown.is_empty() {
            return Err(ModelError::UnknownLabels {
                unknown,
                available: meta.classes[..meta.n_markers()].to_vec(),
            });
        }
        self.only = Some(allowed);
        Ok(self)
    }

    /// This labeler with the subject's own distances from a static trial
    /// ([`Template::from_trial`] of the model's marker set): the rigid check holds the
    /// pairs the static measured to them (`label --static`). Fails when the template is
    /// of another number of labels than the model's. `name` names the static (its file)
    /// in reports.
    pub fn with_static(mut self, template: Template, name: String) -> Result<Labeler> {
        let n = self.model.meta().n_markers();
        if template.n_labels() != n {
            return Err(ModelError::Meta(format!(
                "the static template has {} labels, the model {n}",
                template.n_labels()
            )));
        }
        self.template = Some((template, name));
        Ok(self)
    }

    /// The static template, if one was given ([`Labeler::with_static`]).
    pub fn template(&self) -> Option<&Template> {
        self.template.as_ref().map(|t| &t.0)
    }

    /// The name of the static the template came from ([`Labeler::with_static`]).
    pub fn static_file(&self) -> Option<&str> {
        self.template.as_ref().map(|t| t.1.as_str())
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
    /// `facing` and [`crate::settings::StillSettings::refine`], frames where the marker cloud is
    /// still (no direction of motion) are labelled in two passes: the first runs the
    /// network on one in [`crate::settings::StillSettings::first_pass_stride`] of their windows and assigns, the still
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
        let t0 = Instant::now();
        // Model outputs stored as points (angles, forces, segment frames) are not markers.
        let outputs = if self.cfg.exclude_model_outputs {
            model_output_points(&trial)
        } else {
            Vec::new()
        };
        // Samples stored as data that code a gap ((0,0,0), Vicon's unsigned -1 word) are
        // gaps in the markers; the model outputs written back keep them.
        let parts = input::split(trial, &outputs);
        let split_ms = ms(t0);
        let markers = &parts.tracks;
        let plan = blocks::plan(
            markers.frames(),
            self.rate_of(markers),
            &self.settings.blocks,
        );
        let mut run = if plan.len() > 1 {
            blocks::label_in_blocks(self, markers, &plan)?
        } else {
            self.label_markers(markers)?
        };
        run.timings.preprocess_ms += split_ms;
        self.finish(parts, run)
    }

    /// The rate a trial's settings are resolved at: its own, else the fallback.
    fn rate_of(&self, trial: &Trial) -> f64 {
        self.settings.windows.rate_or_fallback(trial.rate)
    }

    /// The reported confidence, the least confidence and the [`Labelled`] of a run over
    /// the markers of `parts`.
    fn finish(&self, parts: Parts, run: MarkerRun) -> Result<Labelled> {
        let MarkerRun {
            mut pieces,
            mut assignment,
            windows,
            all_windows,
            refined_windows,
            pass_windows,
            timings,
            blocks,
            absent_regions,
            excluded,
        } = run;
        let meta = self.model.meta();
        // Piece i lives in column `column[i]` of the markers; `source` is the input point.
        let column: Vec<usize> = pieces.iter().map(|p| p.source).collect();
        for p in &mut pieces {
            p.source = parts.kept.get(p.source).copied().unwrap_or(p.source);
        }
        // Ghost pairs: with the drop policy only the piece with more evidence keeps the label.
        if self.settings.assign.ghost_policy == crate::assign::GhostPolicy::Drop {
            confidence::drop_weaker_ghosts(&mut assignment, &pieces);
        }
        // The confidence reported: calibrated when the model has a calibration (and the
        // settings want it), else the vote share.
        let confidence = confidence::reported(
            meta.calibration
                .as_ref()
                .filter(|_| self.settings.calibrated),
            &mut assignment,
            &pieces,
            self.rate_of(&parts.tracks),
        );
        // Labels below the least confidence asked for are dropped everywhere: the pieces,
        // the assignment and so the labelled trial.
        let least = self.settings.min_confidence;
        if least > 0.0 {
            for (l, &c) in assignment.label.iter_mut().zip(&confidence) {
                if c < least {
                    *l = None;
                }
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
                confidence: confidence[i],
            })
            .collect();
        Ok(Labelled {
            pieces: out_pieces,
            assignment,
            labels,
            windows,
            all_windows,
            refined_windows,
            pass_windows,
            timings,
            blocks,
            absent_regions,
            excluded,
            ghost_policy: self.settings.assign.ghost_policy,
            parts,
            column,
        })
    }

    /// Labels the markers of a split trial at once: pieces (their `source` the column of
    /// `markers`), features, the network's passes and the assignment, before the ghost
    /// policy and the reported confidence ([`Labeler::finish`]).
    fn label_markers(&self, markers: &Trial) -> Result<MarkerRun> {
        let mut tm = Timings::default();
        let t0 = Instant::now();
        let pieces = find_pieces(markers, self.cfg.max_gap);
        let column: Vec<usize> = pieces.iter().map(|p| p.source).collect();
        let index = PieceIndex::new(&pieces, markers.n_points());
        let prepared = prepare(markers, &self.cfg);
        tm.preprocess_ms = ms(t0);

        let t1 = Instant::now();
        let meta = self.model.meta();
        // The settings in this trial's unit and frames.
        let resolved = self.settings.resolve(
            markers.rate,
            prepared.unit_scale,
            &meta.classes[..meta.n_markers()],
        );
        let wins = labelling_windows(&prepared, &self.cfg, self.labelling_step());
        // The pieces' windows (a window's `marker` is its piece's point, the piece the
        // one holding its first frame: a window lies within one piece).
        let refs: Vec<WindowRef> = wins
            .iter()
            .map(|w| WindowRef {
                piece: index
                    .at(w.marker as usize, w.first as usize)
                    .unwrap_or(usize::MAX),
                first: w.first as usize,
                last: w.last as usize,
            })
            .collect();
        tm.features_ms = ms(t1);
        // With `facing`, still frames are labelled twice (see `label`'s docs): the first
        // pass needs only enough of their windows to tell which way the labels face.
        let still: Option<Vec<bool>> = match &prepared.body {
            Some(b) if self.cfg.facing && self.settings.still.refine => still_frames(b),
            _ => None,
        };
        let mut run = Passes::new(self, prepared, wins, refs, tm);

        let spans: Vec<Span> = pieces.iter().map(Span::from).collect();
        let tracks = Tracks::new(markers.points.view(), &column, &spans).ok_or_else(|| {
            ModelError::Features(mocap_features::Error::Window(
                "pieces outside their trial".into(),
            ))
        })?;
        let solver = Solver {
            tracks,
            classes: Classes {
                labels: meta.n_markers(),
                unlabelled_class: meta.unlabelled_class,
            },
            resolved: &resolved,
            template: self
                .template()
                .map(|t| t.scaled(0.001 / run.prepared.unit_scale)),
        };
        let (deferred, adaptive) =
            self.first_pass(&mut run, still.as_deref(), &resolved, pieces.len())?;
        let mut assignment = run.solve(&solver);
        let mut refined = 0;
        let mut faced = false;
        if let Some(mask) = &still {
            // The direction the labels so far face; then the windows of still frames
            // again with it (when there is one) and those not run yet.
            // The model's bilateral pairs, as the side check found them by name.
            let pairs = &resolved.sides.pairs;
            let label_at = |f: usize, col: usize| {
                index
                    .at(col, f)
                    .and_then(|i| assignment.label.get(i).copied().flatten())
            };
            let dir = mocap_features::facing::facing_from_labels_at(&run.prepared, label_at, pairs);
            if let (Some(dir), Some(b)) = (dir, run.prepared.body.as_mut()) {
                b.fill_still(dir);
            }
            let mut again = deferred;
            if dir.is_some() {
                faced = true;
                let seen: Vec<usize> = run
                    .done
                    .iter()
                    .copied()
                    .filter(|&i| touches(mask, &run.refs[i]))
                    .collect();
                again = union(&again, &seen);
                refined = again.len();
            }
            if !again.is_empty() {
                run.run(&again)?;
                // The last assignment goes before the next is made (bounded memory).
                drop(assignment);
                assignment = run.solve(&solver);
            }
        }
        if adaptive {
            // A waiting piece is settled when the assignment gave it the class its windows
            // agree on (with the direction, when its still windows ran again) and no check
            // touched it; the others get the rest of their windows.
            let sure = run.sure_classes(pieces.len());
            let unlabelled = meta.unlabelled_class.then_some(meta.n_markers());
            let settled = adaptive::settled_pieces(&sure, &assignment, unlabelled);
            let rest = adaptive::unsettled_windows(&run.refs, &run.done, &settled);
            if !rest.is_empty() {
                run.run(&rest)?;
                if let (true, Some(mask)) = (faced, &still) {
                    refined += rest
                        .iter()
                        .filter(|&&i| touches(mask, &run.refs[i]))
                        .count();
                }
                // The last assignment goes before the next is made (bounded memory).
                drop(assignment);
                assignment = run.solve(&solver);
            }
        }

        // Labels of the body regions the trial does not wear are taken away.
        let mut absent_regions = Vec::new();
        if self.settings.regions.enabled {
            let n = meta.n_markers();
            let given = regions::given_labels(&assignment, n);
            let found =
                regions::absent_regions(&self.regions, &given, self.settings.regions.min_share);
            let allowed = run.allowed.get_or_insert_with(|| vec![true; n]);
            let mut changed = false;
            for r in found {
                // A region the caller did not allow anyway is not reported.
                if r.classes.iter().all(|&c| !allowed[c]) {
                    continue;
                }
                absent_regions.push(r.name.to_string());
                for &c in &r.classes {
                    changed |= given[c];
                    allowed[c] = false;
                }
            }
            if changed {
                drop(assignment);
                assignment = run.solve(&solver);
            }
        }

        // A trial crowded with markers outside the set: the labels again without them
        // among the neighbours.
        let mut pass_windows = 0;
        if self.settings.extras.enabled && meta.unlabelled_class {
            (assignment, pass_windows) =
                extras::passes(self, &mut run, &solver, assignment, &pieces, &column)?;
        }
        Ok(MarkerRun {
            pieces,
            assignment,
            windows: run.done.len(),
            all_windows: run.wins.len(),
            refined_windows: refined,
            pass_windows,
            blocks: 1,
            absent_regions,
            excluded: run
                .allowed
                .as_ref()
                .map(|a| (0..a.len()).filter(|&c| !a[c]).collect())
                .unwrap_or_default(),
            timings: run.timings,
        })
    }

    /// The labelling step in frames: [`crate::settings::WindowSettings::step_frames`], or
    /// the model's saved step, at most one and a half window lengths (a training
    /// export's sparse step is not a labelling step).
    fn labelling_step(&self) -> usize {
        match self.settings.windows.step_frames {
            0 => self.cfg.step.min(self.cfg.window + self.cfg.window / 2),
            step => step,
        }
    }

    /// Runs the windows the first assignment needs and returns those that wait for the
    /// direction the labels face (windows over the `still` frames not run yet), and
    /// whether the block is labelled adaptively.
    ///
    /// Without adaptive inference: every window of moving frames and one in
    /// [`crate::settings::StillSettings::first_pass_stride`] of each piece's still ones
    /// (all windows without `still`). With it: the sparse windows of each piece, then, of
    /// the pieces whose sparse windows do not agree, the other windows of moving frames
    /// and the same share of still ones. A block whose sparse windows are more than
    /// [`crate::settings::AdaptiveSettings::max_sparse_share`] of its windows is labelled
    /// without adaptive inference.
    fn first_pass(
        &self,
        run: &mut Passes,
        still: Option<&[bool]>,
        resolved: &Resolved,
        n_pieces: usize,
    ) -> Result<(Vec<usize>, bool)> {
        let stride = self.settings.still.first_pass_stride;
        let all = run.wins.len();
        let first_pass = still.map(|mask| first_pass_windows(&run.refs, mask, stride));
        let s = &self.settings.adaptive;
        let sparse = if s.enabled {
            adaptive::sparse_windows(
                &run.refs,
                resolved.adaptive_spacing,
                resolved.adaptive_min_duration,
            )
        } else {
            Vec::new()
        };
        if !s.enabled || sparse.len() as f64 > s.max_sparse_share * all as f64 {
            let deferred = match &first_pass {
                Some(fp) => {
                    run.run(fp)?;
                    (0..all).filter(|i| fp.binary_search(i).is_err()).collect()
                }
                None => {
                    run.run(&(0..all).collect::<Vec<_>>())?;
                    Vec::new()
                }
            };
            return Ok((deferred, false));
        }
        run.run(&sparse)?;
        // A piece whose sparse windows agree but for a few gets the windows around those
        // few, and is judged again on all it has.
        let c = self.model.meta().architecture.classes;
        let mut sure = run.sure_classes(n_pieces);
        let near = adaptive::dissent_neighbourhoods(&run.refs, &sparse, &sure, &run.probs, c, s);
        if !near.is_empty() {
            run.run(&adaptive::windows_in(&near, &run.done))?;
            sure = run.sure_classes(n_pieces);
        }
        // The pieces whose windows agree wait; the others get their other windows: now
        // those of moving frames and one in `stride` of still ones (the evidence a full
        // first pass gives the direction), the other still ones after it.
        let waiting: Vec<bool> = sure.iter().map(Option::is_some).collect();
        let rest = adaptive::unsettled_windows(&run.refs, &run.done, &waiting);
        let (now, later): (Vec<usize>, Vec<usize>) = match &first_pass {
            Some(fp) => rest.into_iter().partition(|i| fp.binary_search(i).is_ok()),
            None => (rest, Vec::new()),
        };
        if !now.is_empty() {
            run.run(&now)?;
        }
        Ok((later, true))
    }
}

/// One labelling of a split trial's markers (or of a block of them): its pieces, their
/// `source` the markers' column, and the assignment before the ghost policy and the
/// reported confidence.
struct MarkerRun {
    pieces: Vec<mocap_features::Piece>,
    assignment: Assignment,
    windows: usize,
    all_windows: usize,
    refined_windows: usize,
    /// Windows run again by the passes of [`extras`].
    pass_windows: usize,
    timings: Timings,
    blocks: usize,
    /// The body regions found absent ([`regions`]), by name.
    absent_regions: Vec<String>,
    /// The classes the assignment could not give (`--markers`, absent regions), ascending.
    excluded: Vec<usize>,
}

/// The assignment's inputs that stay the same over a trial's passes.
struct Solver<'a> {
    tracks: Tracks<'a>,
    classes: Classes,
    resolved: &'a Resolved,
    /// The static template in the trial's unit.
    template: Option<Template>,
}

/// The network's evidence over one trial's labelling windows as the passes add to it:
/// the windows, the features' inputs, the probabilities of the windows run so far.
struct Passes<'l> {
    labeler: &'l Labeler,
    prepared: Prepared,
    /// When set, the neighbours' samples: `prepared` with the pieces set aside hidden
    /// (the pass without the unsure pieces, [`extras`]); each window's own marker is
    /// still read from `prepared`.
    among: Option<Prepared>,
    wins: Vec<Window>,
    refs: Vec<WindowRef>,
    extractor: FeatureExtractor,
    /// `wins.len() x classes` probabilities; rows of windows not run yet are 0.
    probs: Vec<f32>,
    /// The windows run so far, ascending.
    done: Vec<usize>,
    timings: Timings,
    /// Per marker class, whether the assignment may give it (`None`: every class).
    allowed: Option<Vec<bool>>,
}

impl<'l> Passes<'l> {
    fn new(
        labeler: &'l Labeler,
        prepared: Prepared,
        wins: Vec<Window>,
        refs: Vec<WindowRef>,
        timings: Timings,
    ) -> Passes<'l> {
        let c = labeler.model.meta().architecture.classes;
        Passes {
            labeler,
            prepared,
            among: None,
            probs: vec![0f32; wins.len() * c],
            wins,
            refs,
            // A point holds its pieces: each continuous run is a neighbour of its own.
            extractor: FeatureExtractor::new(&labeler.cfg).split_runs(true),
            done: Vec::new(),
            timings,
            allowed: labeler.only.clone(),
        }
    }

    /// Runs the network over the windows `which` (ascending) and adds them to the done.
    fn run(&mut self, which: &[usize]) -> Result<()> {
        self.labeler.run_subset(
            &self.prepared,
            self.among.as_ref(),
            &self.wins,
            which,
            &mut self.extractor,
            &mut self.probs,
            &mut self.timings,
        )?;
        self.done = union(&self.done, which);
        Ok(())
    }

    /// The assignment from the windows run so far, timed.
    fn solve(&mut self, s: &Solver) -> Assignment {
        let ta = Instant::now();
        let c = self.labeler.model.meta().architecture.classes;
        let (refs, mut rows) = subset(&self.done, &self.refs, &self.probs, c);
        if let Some(allowed) = &self.allowed {
            regions::mask_rows(&mut rows, c, allowed);
        }
        let a = assign::assign_tracks(
            s.tracks,
            &refs,
            &rows,
            s.classes,
            &s.resolved.sides,
            s.template.as_ref(),
            &s.resolved.assign,
        );
        self.timings.assignment_ms += ms(ta);
        a
    }

    /// Per piece, the class its windows run so far agree on ([`adaptive::sure_classes`]).
    fn sure_classes(&self, n_pieces: usize) -> Vec<Option<usize>> {
        let c = self.labeler.model.meta().architecture.classes;
        let s = &self.labeler.settings.adaptive;
        adaptive::sure_classes(&self.refs, &self.done, &self.probs, c, n_pieces, s)
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
