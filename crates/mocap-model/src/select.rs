//! Choosing a built-in model for a trial.

use mocap_io::markerset::MarkerSet;
use mocap_io::Trial;

use crate::builtin;
use crate::error::{ModelError, Result};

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
/// the model with the best label-match score wins ([`MarkerSet::match_labels`]). Otherwise
/// the choice is by marker count: the median number of visible trajectories per frame
/// (over frames with data; robust to short ghosts) is compared with each set's size and
/// the closest set wins (on a tie, the larger set). `markerset`, when given, restricts
/// the choice to models of that set.
pub fn choose_builtin(trial: &Trial, markerset: Option<&str>) -> Result<Choice> {
    let mut candidates: Vec<(String, MarkerSet)> = Vec::new();
    for name in builtin::names() {
        let model = builtin::load(name)?;
        let set = model.meta().markerset.clone();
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
    // By marker count.
    let mut counts: Vec<usize> = trial
        .visible_per_frame()
        .into_iter()
        .filter(|c| *c > 0)
        .collect();
    counts.sort_unstable();
    let median = counts.get(counts.len() / 2).copied().unwrap_or(0);
    let (i, _) = candidates
        .iter()
        .enumerate()
        .map(|(i, (_, s))| {
            (
                i,
                (s.len() as i64 - median as i64).abs() * 2 - (s.len() > median) as i64,
            )
        })
        .min_by_key(|(_, d)| *d)
        .unwrap_or((0, 0));
    let (name, set) = &candidates[i];
    Ok(Choice {
        name: name.clone(),
        reason: format!(
            "median {median} visible markers per frame, closest to the {} markers of {}",
            set.len(),
            set.name
        ),
    })
}
