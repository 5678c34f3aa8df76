//! Choosing a built-in model for a trial.

use mocap_io::markerset::MarkerSet;
use mocap_io::Trial;

use crate::builtin;
use crate::error::{ModelError, Result};
use crate::labeler::{Labeler, Labelled};
use crate::settings::LabelSettings;

/// The built-in model chosen for a trial, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// Name of the built-in model.
    pub name: String,
    /// A sentence saying why it was chosen.
    pub reason: String,
}

/// Chooses the built-in model whose marker set fits `trial` best.
///
/// When the trial carries labels that name at least half the markers of some model's set,
/// the model with the best label-match score wins ([`MarkerSet::match_labels`]).
/// Otherwise the choice is by fit: every candidate labels the same sample of the trial
/// (the [`FIT_SAMPLE_S`] seconds with the most visible markers, one pass) and the model
/// that explains it best wins ([`fit_score`]: the share of the sample's marker-frames it
/// labels, weighted by confidence, times the share of its set's labels it uses; marker
/// counts alone cannot tell Plug-in Gait's 39 from the CMU set's 41). `markerset`, when
/// given, restricts the choice to models of that set.
pub fn choose_builtin(trial: &Trial, markerset: Option<&str>) -> Result<Choice> {
    // The sets come from each model's description; weights are decoded only for a fit.
    let mut candidates: Vec<(String, MarkerSet)> = Vec::new();
    for name in builtin::names() {
        let set = builtin::meta(name)?.markerset;
        if let Some(want) = markerset {
            if !set.name.eq_ignore_ascii_case(want) && !name.eq_ignore_ascii_case(want) {
                continue;
            }
        }
        candidates.push((name.to_string(), set));
    }
    if candidates.is_empty() {
        return Err(ModelError::UnknownBuiltin {
            name: markerset.unwrap_or("(any)").to_string(),
            available: builtin::names().into_iter().map(String::from).collect(),
        });
    }
    // By labels.
    let mut best: Option<(f64, usize)> = None;
    for (i, (_, set)) in candidates.iter().enumerate() {
        let m = set.match_labels(&trial.labels);
        let frac = m.covered() as f64 / set.len().max(1) as f64;
        if frac >= 0.5 && best.is_none_or(|(s, _)| m.score() > s) {
            best = Some((m.score(), i));
        }
    }
    if let Some((score, i)) = best {
        let (name, set) = &candidates[i];
        return Ok(Choice {
            name: name.clone(),
            reason: format!("its labels match the {} set (score {score:.2})", set.name),
        });
    }
    // By fit.
    if candidates.len() == 1 {
        let (name, set) = &candidates[0];
        return Ok(Choice {
            name: name.clone(),
            reason: format!("the only built-in model of the {} set", set.name),
        });
    }
    let sample = fit_sample(trial);
    let mut scored: Vec<(f64, usize)> = Vec::with_capacity(candidates.len());
    for (i, (name, _)) in candidates.iter().enumerate() {
        let model = builtin::load(name)?;
        let mut settings = LabelSettings::default();
        settings.still.refine = false;
        // The fit weighs labels by the network's own vote shares, which it was measured
        // with: each model's calibration maps them to probabilities in its own way.
        settings.calibrated = false;
        let labeler = Labeler::new(model, settings)?;
        let labelled = labeler.label(&sample)?;
        scored.push((fit_score(&labelled, &sample), i));
    }
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let (best, i) = scored[0];
    let others: Vec<String> = scored[1..]
        .iter()
        .map(|(s, j)| format!("{} {s:.2}", candidates[*j].0))
        .collect();
    let (name, set) = &candidates[i];
    let mut reason = format!(
        "no labels name a set; of the built-in models it explains a {:.1} s sample best with its {} markers (fit {best:.2}",
        sample.frames() as f64 / sample.rate.max(1e-9),
        set.len()
    );
    if !others.is_empty() {
        reason.push_str(&format!("; {}", others.join(", ")));
    }
    reason.push(')');
    Ok(Choice {
        name: name.clone(),
        reason,
    })
}

/// Seconds of the trial that the candidate models label to judge their fit (about
/// 0.1-0.15 s of labelling per candidate for a 40-marker trial on two cores; give
/// `--model` to skip the choice).
pub const FIT_SAMPLE_S: f64 = 1.0;

/// The [`FIT_SAMPLE_S`] seconds of `trial` with the most visible markers (the whole
/// trial when shorter), labels cleared.
fn fit_sample(trial: &Trial) -> Trial {
    let nf = trial.frames();
    let rate = if trial.rate.is_finite() && trial.rate > 0.0 {
        trial.rate
    } else {
        100.0
    };
    let len = ((FIT_SAMPLE_S * rate).round() as usize).clamp(1, nf.max(1));
    let counts = trial.visible_per_frame();
    let mut best = (0usize, 0usize);
    let mut sum: usize = counts.iter().take(len).sum();
    best.1 = sum;
    for start in 1..=nf.saturating_sub(len) {
        sum = sum + counts[start + len - 1] - counts[start - 1];
        if sum > best.1 {
            best = (start, sum);
        }
    }
    let end = (best.0 + len).min(nf);
    let mut t = Trial::new(end - best.0, trial.n_points(), rate);
    t.units = trial.units.clone();
    t.points
        .assign(&trial.points.slice(ndarray::s![best.0..end, .., ..]));
    t.residuals
        .assign(&trial.residuals.slice(ndarray::s![best.0..end, ..]));
    t.camera_masks
        .assign(&trial.camera_masks.slice(ndarray::s![best.0..end, ..]));
    t
}

/// How well a labelling explains its trial, in [0, 1]: the confidence-weighted share (vote
/// shares, as [`choose_builtin`] labels the sample uncalibrated) of
/// the visible marker-frames that got a label, times the share of the model's labels
/// that were used. A model of another marker set labels fewer trajectories, or leaves
/// labels of its set unused, or is less sure.
pub fn fit_score(labelled: &Labelled, trial: &Trial) -> f64 {
    let visible: usize = trial.visible_per_frame().iter().sum();
    if visible == 0 || labelled.labels.is_empty() {
        return 0.0;
    }
    let mut explained = 0.0f64;
    let mut used = vec![false; labelled.labels.len()];
    for p in &labelled.pieces {
        if let Some(l) = p.label {
            let frames = (p.first..=p.last)
                .filter(|&f| trial.is_visible(f, p.source))
                .count();
            explained += frames as f64 * p.confidence as f64;
            if let Some(u) = used.get_mut(l) {
                *u = true;
            }
        }
    }
    let share_used = used.iter().filter(|u| **u).count() as f64 / used.len() as f64;
    (explained / visible as f64).min(1.0) * share_used
}
