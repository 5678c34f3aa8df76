//! Scoring a trial's labels against a marker set.

use super::MarkerSet;
use crate::trial::{bare_label, is_generic_label};

/// How well a trial's labels match a marker set.
///
/// Made by [`MarkerSet::match_labels`]. Each trial label is, in order: a match of a set
/// marker (label or alias; the first such label wins, later ones are `duplicates`), a
/// generic label (empty, `*12`, `Unlabeled 3`, ... see [`crate::is_generic_label`]), a
/// substitute covering set markers that no label matched directly, or an extra label.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SetMatch {
    /// For each set marker (class order), the index of the trial label that provides it
    /// (directly or through a substitute), if any.
    pub assignment: Vec<Option<usize>>,
    /// Set markers matched by their own label or an alias.
    pub matched: usize,
    /// Set markers covered only through a substitute (e.g. LPSI and RPSI by SACR).
    pub substituted: usize,
    /// Set markers (indices into the set) no label provides.
    pub missing: Vec<usize>,
    /// Trial labels (indices) that are named, not generic, and match nothing.
    pub extra: Vec<usize>,
    /// Trial labels (indices) naming a set marker an earlier label already matched.
    pub duplicates: Vec<usize>,
    /// Number of generic or empty trial labels.
    pub generic: usize,
}

impl SetMatch {
    /// Set markers provided, directly or by substitutes.
    pub fn covered(&self) -> usize {
        self.matched + self.substituted
    }

    /// A score in [0, 1] for choosing among sets: covered markers divided by the set's
    /// size plus the extra labels (a Jaccard index of the named labels); 0 for an empty
    /// set.
    pub fn score(&self) -> f64 {
        let denom = self.assignment.len() + self.extra.len();
        if denom == 0 {
            0.0
        } else {
            self.covered() as f64 / denom as f64
        }
    }

    /// Whether every set marker is provided and no named label is left over.
    pub fn is_complete(&self) -> bool {
        self.missing.is_empty() && self.extra.is_empty()
    }
}

pub(super) fn match_labels<S: AsRef<str>>(set: &MarkerSet, labels: &[S]) -> SetMatch {
    let mut m = SetMatch {
        assignment: vec![None; set.len()],
        ..SetMatch::default()
    };
    let mut substitutes: Vec<usize> = Vec::new();
    for (i, l) in labels.iter().enumerate() {
        let l = l.as_ref();
        if let Some(c) = set.index_of(l) {
            if m.assignment[c].is_none() {
                m.assignment[c] = Some(i);
                m.matched += 1;
            } else {
                m.duplicates.push(i);
            }
        } else if set.substitute_of(l).is_some() {
            substitutes.push(i);
        } else if is_generic_label(l) {
            m.generic += 1;
        } else {
            m.extra.push(i);
        }
    }
    for i in substitutes {
        let Some(s) = set.substitute_of(bare_label(labels[i].as_ref())) else {
            continue;
        };
        let mut used = false;
        for r in &s.replaces {
            if let Some(c) = set.index_of(r) {
                if m.assignment[c].is_none() {
                    m.assignment[c] = Some(i);
                    m.substituted += 1;
                    used = true;
                }
            }
        }
        if !used {
            m.extra.push(i);
        }
    }
    m.extra.sort_unstable();
    m.missing = (0..set.len())
        .filter(|c| m.assignment[*c].is_none())
        .collect();
    m
}

#[cfg(test)]
mod tests {
    use crate::markerset::MarkerSet;

    #[test]
    fn plug_in_gait_with_sacr_is_complete() {
        let pig = MarkerSet::builtin("plug-in-gait").unwrap();
        let mut labels: Vec<String> = pig
            .labels()
            .iter()
            .filter(|l| **l != "LPSI" && **l != "RPSI")
            .map(|l| format!("Bob:{l}"))
            .collect();
        labels.push("SACR".into());
        labels.push("*3".into());
        let m = pig.match_labels(&labels);
        assert_eq!(m.matched, 37);
        assert_eq!(m.substituted, 2);
        assert_eq!(m.covered(), 39);
        assert!(m.is_complete());
        assert_eq!(m.generic, 1);
        assert_eq!(m.score(), 1.0);
        let sacr = labels.len() - 2;
        assert_eq!(m.assignment[25], Some(sacr));
        assert_eq!(m.assignment[26], Some(sacr));
    }

    #[test]
    fn counts_missing_extra_duplicates() {
        let pig = MarkerSet::builtin("plug-in-gait").unwrap();
        let labels = ["LASI", "rasi", "LASI", "FOO", "", "SACR", "LPSI", "RPSI"];
        let m = pig.match_labels(&labels);
        assert_eq!(m.matched, 4);
        assert_eq!(m.substituted, 0);
        assert_eq!(m.duplicates, vec![2]);
        // FOO is extra; SACR is extra too, as both PSIS markers are present.
        assert_eq!(m.extra, vec![3, 5]);
        assert_eq!(m.generic, 1);
        assert_eq!(m.missing.len(), 35);
        assert!((m.score() - 4.0 / 41.0).abs() < 1e-12);
        // Partial substitution: SACR with only LPSI present covers RPSI.
        let m = pig.match_labels(&["LPSI", "SACR"]);
        assert_eq!((m.matched, m.substituted), (1, 1));
        assert!(m.extra.is_empty());
    }

    #[test]
    fn ior_lower_vs_full() {
        let full = MarkerSet::builtin("ior-full").unwrap();
        let lower = MarkerSet::builtin("ior-lower").unwrap();
        let labels = lower.labels();
        let ml = lower.match_labels(&labels);
        let mf = full.match_labels(&labels);
        assert!(ml.is_complete());
        assert_eq!(mf.missing.len(), 4);
        assert!(ml.score() > mf.score());
    }
}
