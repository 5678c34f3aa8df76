//! Labelling a capture of several people: each subject's points
//! ([`mocap_features::split_subjects`]) are labelled as a trial of their own, and the
//! results are merged into one labelled trial whose labels carry each subject's prefix
//! (`Anna:LASI`, `Ben:LASI`), as Vicon Nexus writes a capture of two subjects.

use mocap_features::{model_output_points, SubjectSplit};
use mocap_io::Trial;

use super::{Labeler, Labelled, Timings};
use crate::sidecar::{PointRecord, Sidecar};
use crate::Result;

/// One subject of a [`MultiLabelled`].
#[derive(Debug, Clone)]
pub struct SubjectLabelled {
    /// The subject's name (its label prefix without the colon): the one the trial gives
    /// ([`mocap_features::SubjectPoints::name`]), else `Subject1`, `Subject2`, ... in the
    /// split's order.
    pub name: String,
    /// The subject's points: indices into the input trial.
    pub points: Vec<usize>,
    /// The subject's labels. Its pieces' `source` is the input trial's point index.
    pub labelled: Labelled,
}

/// The result of [`Labeler::label_subjects`]: one [`Labelled`] per subject, and what the
/// input holds besides its markers.
#[derive(Debug, Clone)]
pub struct MultiLabelled {
    /// The subjects, in the split's order.
    pub subjects: Vec<SubjectLabelled>,
    /// The input's points set apart (bystanders: [`SubjectSplit::apart`] and the subjects
    /// given too few labels), ascending.
    apart_points: Vec<usize>,
    /// Those points' samples, in that order.
    apart: Trial,
    /// The input's model outputs (in input order) and every field that is not a point.
    rest: Trial,
}

impl Labeler {
    /// The points of `trial` this labeler treats as model outputs (angles, forces, joint
    /// centres stored as points; [`mocap_features::model_output_points`]), none when the
    /// model's features keep them: the points to leave out of a subject split.
    pub fn model_outputs(&self, trial: &Trial) -> Vec<usize> {
        if self.cfg.exclude_model_outputs {
            model_output_points(trial)
        } else {
            Vec::new()
        }
    }

    /// Labels each subject of `split` (a split of `trial`'s markers, without its
    /// [`Labeler::model_outputs`]) as a trial of its own and merges the results; the
    /// points the split set apart stay unlabelled. A subject given fewer distinct labels
    /// than [`crate::settings::SubjectSettings::min_label_share`] of the best-labelled
    /// subject's is a bystander too (a passer-by's few markers that the split could not
    /// tell from a small marker set): its labels are dropped and its points set apart.
    /// With several subjects left every subject gets a name and so a label prefix; a
    /// single subject left (named as the trial names it, else `Subject1`) keeps the
    /// prefix the input's labels share, as [`Labeler::label`] writes them.
    pub fn label_subjects(&self, trial: &Trial, split: &SubjectSplit) -> Result<MultiLabelled> {
        // Each subject labelled, and whether the trial named it.
        let mut subjects: Vec<(SubjectLabelled, bool)> = Vec::with_capacity(split.subjects.len());
        for (k, s) in split.subjects.iter().enumerate() {
            let mut sub = trial.select_points(&s.points);
            sub.first_frame = trial.first_frame;
            let mut labelled = self.label_owned(sub)?;
            for p in &mut labelled.pieces {
                p.source = s.points.get(p.source).copied().unwrap_or(p.source);
            }
            let name = s
                .name
                .clone()
                .unwrap_or_else(|| format!("Subject{}", k + 1));
            let subject = SubjectLabelled {
                name,
                points: s.points.clone(),
                labelled,
            };
            subjects.push((subject, s.name.is_some()));
        }
        // Bystanders by their labels.
        let given = |l: &Labelled| l.labels_given().iter().filter(|&&g| g).count();
        let best = subjects
            .iter()
            .map(|s| given(&s.0.labelled))
            .max()
            .unwrap_or(0);
        let share = self.settings.subjects.min_label_share;
        let mut apart_points = split.apart.clone();
        if subjects.len() > 1 {
            let (keep, drop): (Vec<_>, Vec<_>) = subjects
                .into_iter()
                .partition(|s| given(&s.0.labelled) as f64 >= share * best as f64);
            subjects = keep;
            for (s, _) in drop {
                apart_points.extend(s.points);
            }
            apart_points.sort_unstable();
        }
        let several = subjects.len() > 1;
        let subjects: Vec<SubjectLabelled> = subjects
            .into_iter()
            .map(|(mut s, named)| {
                if several || named {
                    s.labelled.parts.prefix = Some(format!("{}:", s.name));
                }
                s
            })
            .collect();
        let taken: Vec<usize> = subjects
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(apart_points.iter().copied())
            .collect();
        let mut apart = trial.select_points(&apart_points);
        apart.first_frame = trial.first_frame;
        let outputs: Vec<usize> = (0..trial.n_points())
            .filter(|p| !taken.contains(p))
            .collect();
        let mut rest = trial.select_points(&outputs);
        rest.first_frame = trial.first_frame;
        rest.analog = trial.analog.clone();
        rest.events = trial.events.clone();
        rest.parameters = trial.parameters.clone();
        rest.extra = trial.extra.clone();
        Ok(MultiLabelled {
            subjects,
            apart_points,
            apart,
            rest,
        })
    }
}

impl MultiLabelled {
    /// The input's points set apart as bystanders' (unlabelled), ascending.
    pub fn apart_points(&self) -> &[usize] {
        &self.apart_points
    }

    /// The stage timings summed over the subjects.
    pub fn timings(&self) -> Timings {
        let mut t = Timings::default();
        for s in &self.subjects {
            let u = &s.labelled.timings;
            t.read_ms += u.read_ms;
            t.preprocess_ms += u.preprocess_ms;
            t.features_ms += u.features_ms;
            t.network_ms += u.network_ms;
            t.assignment_ms += u.assignment_ms;
        }
        t
    }

    /// The labelled trial: each subject's labelled trial in turn ([`Labelled::to_trial`],
    /// labels with the subject's prefix), its unlabelled pieces numbered `*1`, `*2`, ...
    /// across subjects, then the points set apart (their samples unchanged, a generic
    /// label numbered on), then the input's model outputs unchanged. Rate, units, first frame, analog data, events, parameters and format
    /// extras are the input's; the `SUBJECTS` group (`USED`, `NAMES`, `LABEL_PREFIXES`,
    /// `USES_PREFIXES`) names the subjects.
    ///
    /// The trial is collected in memory (each subject's in turn), unlike the single
    /// subject's streamed [`Labelled::frames`].
    pub fn to_trial(&self) -> Trial {
        let parts: Vec<Trial> = self
            .subjects
            .iter()
            .map(|s| s.labelled.to_trial())
            .collect();
        let rest = &self.rest;
        let apart = &self.apart;
        let n =
            parts.iter().map(Trial::n_points).sum::<usize>() + apart.n_points() + rest.n_points();
        let mut out = Trial::new(rest.frames(), n, rest.rate);
        out.units = rest.units.clone();
        out.first_frame = rest.first_frame;
        out.analog = rest.analog.clone();
        out.events = rest.events.clone();
        out.parameters = rest.parameters.clone();
        out.extra = rest.extra.clone();
        let (mut k, mut unlabelled) = (0, 0);
        for t in &parts {
            for p in 0..t.n_points() {
                out.copy_point(k, t, p);
                if t.labels[p].starts_with('*') {
                    unlabelled += 1;
                    out.labels[k] = format!("*{unlabelled}");
                }
                k += 1;
            }
        }
        for p in 0..apart.n_points() {
            out.copy_point(k, apart, p);
            if mocap_io::is_generic_label(&apart.labels[p]) {
                unlabelled += 1;
                out.labels[k] = format!("*{unlabelled}");
            }
            k += 1;
        }
        for p in 0..rest.n_points() {
            out.copy_point(k, rest, p);
            k += 1;
        }
        if self.subjects.len() > 1 {
            let names: Vec<String> = self.subjects.iter().map(|s| s.name.clone()).collect();
            out.parameters.set_subjects(&names);
        }
        out
    }

    /// The sidecar of the run ([`Sidecar::of_labelled`] of each subject in turn, labels
    /// with the subject's prefix), in the point order of [`MultiLabelled::to_trial`].
    pub fn sidecar(
        &self,
        input: &std::path::Path,
        model: &str,
        rate: f64,
        frames: usize,
    ) -> Sidecar {
        let mut points: Vec<PointRecord> = Vec::new();
        for s in &self.subjects {
            let one = Sidecar::of_labelled(&s.labelled, input, model, rate, frames);
            for mut p in one.points {
                p.index = points.len();
                if self.subjects.len() > 1 {
                    p.label = p.label.map(|l| format!("{}:{l}", s.name));
                }
                points.push(p);
            }
        }
        Sidecar::new(input, model, rate, frames, points)
    }
}
