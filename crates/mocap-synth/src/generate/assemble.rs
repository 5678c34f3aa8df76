//! Stage 5, the labelled trial: the frames as a [`Trial`] (empty ghost columns
//! dropped), its labels and descriptions, the truth of every point, and the trial's
//! parameters.

use ndarray::{Array2, Array3};

use mocap_io::params::Parameter;
use mocap_io::Trial;

use crate::config::{Side, Task};
use crate::markers::Placed;
use crate::truth::{ExtraKind, Kind, PointTruth, Span};
use crate::{Error, Result};

use super::extras::{ExtraFill, ExtraSpec};
use super::render::Rendered;

/// The labelled layout of `frames` (markers of `placed`, the first `n_set` of the set
/// and the others worn outside it, then `GHOST_n`, then `EXTRA_n` or `SACR` for the
/// columns of `extras`) at `rate`, with the truth of every point in column order. A
/// ghost column none of whose events was seen is dropped.
pub(super) fn labelled_trial(
    frames: Rendered,
    rate: f64,
    placed: &[Placed],
    n_set: usize,
    extras: &[ExtraSpec],
) -> Result<(Trial, Vec<PointTruth>)> {
    let Rendered {
        frames: n_frames,
        cols,
        points,
        residuals,
        mut spans,
        mut pools,
    } = frames;
    let (n_total, g0, e0) = (cols.total, cols.g0, cols.e0);
    let mut trial = Trial::new(0, n_total, rate);
    trial.points = Array3::from_shape_vec((n_frames, n_total, 3), points)
        .map_err(|e| Error::Config(format!("internal: {e}")))?;
    trial.residuals = Array2::from_shape_vec((n_frames, n_total), residuals)
        .map_err(|e| Error::Config(format!("internal: {e}")))?;
    trial.camera_masks = Array2::zeros((n_frames, n_total));
    // A pool whose events all fell in occlusions is empty: drop its column (rare).
    if pools.iter().any(|p| p.is_empty()) {
        let keep: Vec<bool> = (0..n_total)
            .map(|j| j < g0 || j >= e0 || !pools[j - g0].is_empty())
            .collect();
        trial = keep_columns(&trial, &keep);
        pools.retain(|p| !p.is_empty());
        let mut k = keep.iter();
        spans.retain(|_| *k.next().unwrap_or(&true));
    }
    let e0 = g0 + pools.len();
    let mut truth = Vec::with_capacity(trial.n_points());
    label_markers(&mut trial, placed, n_set, &spans, &mut truth);
    label_ghosts(&mut trial, placed, g0, &pools, &mut truth);
    label_extras(&mut trial, placed, e0, extras, &spans, &mut truth);
    Ok((trial, truth))
}

/// The markers: columns `0..placed.len()`, the set's (`..n_set`) and those worn outside
/// it (extraneous body markers, under their own labels).
fn label_markers(
    trial: &mut Trial,
    placed: &[Placed],
    n_set: usize,
    spans: &[Vec<(usize, usize)>],
    truth: &mut Vec<PointTruth>,
) {
    for (j, p) in placed.iter().enumerate() {
        trial.labels[j] = p.label.clone();
        trial.descriptions[j] = p.description.clone();
        let worn = j >= n_set;
        let kind = if worn { Kind::Extraneous } else { Kind::Marker };
        truth.push(PointTruth {
            index: j,
            label: p.label.clone(),
            kind,
            spans: spans[j]
                .iter()
                .map(|&(a, b)| Span {
                    first: a,
                    last: b,
                    kind,
                    label: (!worn).then(|| p.label.clone()),
                    source: None,
                    extra: worn.then_some(ExtraKind::BodyMarker),
                })
                .collect(),
        });
    }
}

/// The ghost columns from `g0`, one per pool of seen events `(first, last, source)`.
fn label_ghosts(
    trial: &mut Trial,
    placed: &[Placed],
    g0: usize,
    pools: &[Vec<(usize, usize, usize)>],
    truth: &mut Vec<PointTruth>,
) {
    for (gi, events) in pools.iter().enumerate() {
        let j = g0 + gi;
        let label = format!("GHOST_{}", gi + 1);
        let mut sources: Vec<&str> = events.iter().map(|e| placed[e.2].label.as_str()).collect();
        sources.sort_unstable();
        sources.dedup();
        trial.descriptions[j] = if sources.len() == 1 {
            format!("ghost of {}", sources[0])
        } else {
            cut(&format!("ghosts of {}", sources.join(", ")), 120)
        };
        trial.labels[j] = label.clone();
        truth.push(PointTruth {
            index: j,
            label,
            kind: Kind::Ghost,
            spans: events
                .iter()
                .map(|&(a, b, s)| Span {
                    first: a,
                    last: b,
                    kind: Kind::Ghost,
                    label: None,
                    source: Some(placed[s].label.clone()),
                    extra: None,
                })
                .collect(),
        });
    }
}

/// The extraneous columns from `e0`.
fn label_extras(
    trial: &mut Trial,
    placed: &[Placed],
    e0: usize,
    extras: &[ExtraSpec],
    spans: &[Vec<(usize, usize)>],
    truth: &mut Vec<PointTruth>,
) {
    for (ei, x) in extras.iter().enumerate() {
        let j = e0 + ei;
        let label = match x.fill {
            ExtraFill::Between { sacrum: true, .. } => "SACR".to_string(),
            _ => format!("EXTRA_{}", ei + 1),
        };
        let source = x.source().map(|s| placed[s].label.clone());
        trial.descriptions[j] = match x.kind {
            ExtraKind::Static => "extraneous: static object".to_string(),
            ExtraKind::Reflection => "extraneous: reflection".to_string(),
            ExtraKind::BodyMarker => match x.fill {
                ExtraFill::Between { sacrum: true, .. } => {
                    "extraneous: sacrum marker (SACR)".to_string()
                }
                ExtraFill::Between { a, b, .. } => format!(
                    "extraneous: body marker (between {} and {})",
                    placed[a].label, placed[b].label
                ),
                _ => "extraneous: body marker".to_string(),
            },
            ExtraKind::SecondPerson => format!(
                "extraneous: second person ({})",
                source.clone().unwrap_or_default()
            ),
        };
        trial.labels[j] = label.clone();
        truth.push(PointTruth {
            index: j,
            label,
            kind: Kind::Extraneous,
            spans: spans[j]
                .iter()
                .map(|&(a, b)| Span {
                    first: a,
                    last: b,
                    kind: Kind::Extraneous,
                    label: None,
                    source: source.clone(),
                    extra: Some(x.kind),
                })
                .collect(),
        });
    }
}

/// A copy of `trial` with only the columns where `keep` is true.
fn keep_columns(trial: &Trial, keep: &[bool]) -> Trial {
    let cols: Vec<usize> = (0..trial.n_points()).filter(|&j| keep[j]).collect();
    let mut t = Trial::new(trial.frames(), cols.len(), trial.rate);
    for (k, &j) in cols.iter().enumerate() {
        t.points
            .slice_mut(ndarray::s![.., k, ..])
            .assign(&trial.points.slice(ndarray::s![.., j, ..]));
        t.residuals.column_mut(k).assign(&trial.residuals.column(j));
        t.labels[k] = trial.labels[j].clone();
        t.descriptions[k] = trial.descriptions[j].clone();
    }
    t
}

/// `s` cut to `n` characters, the last three `...` when cut.
pub(super) fn cut(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut o: String = s.chars().take(n - 3).collect();
        o.push_str("...");
        o
    }
}

/// The `POINT` screen axes, `MANUFACTURER`, and `SYNTH` seed, task and side of a
/// generated trial.
pub(super) fn set_parameters(trial: &mut Trial, z_up: bool, seed: u64, task: Task, side: Side) {
    let p = &mut trial.parameters;
    p.set("POINT", Parameter::strings("X_SCREEN", &["+X".into()]));
    p.set(
        "POINT",
        Parameter::strings("Y_SCREEN", &[if z_up { "+Z" } else { "+Y" }.into()]),
    );
    p.set(
        "MANUFACTURER",
        Parameter::strings("COMPANY", &["mocap-label".into()]),
    );
    p.set(
        "MANUFACTURER",
        Parameter::strings("SOFTWARE", &["mocap-label synth".into()]),
    );
    p.set("SYNTH", Parameter::strings("SEED", &[seed.to_string()]));
    p.set("SYNTH", Parameter::strings("TASK", &[task.name().into()]));
    p.set(
        "SYNTH",
        Parameter::strings(
            "SIDE",
            &[match side {
                Side::Left => "left",
                Side::Right => "right",
                Side::Both => "both",
            }
            .into()],
        ),
    );
}
