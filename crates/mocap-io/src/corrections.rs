//! Corrections made by a person to a labelled trial (the report page's "fix" panel), and
//! their application: `mocap-label relabel IN.labelled.c3d fixes.json -o OUT.c3d`.
//!
//! # The corrections file
//! JSON, `format` = [`FORMAT`]:
//! ```json
//! {"format": "mocap-label-fixes/1", "trial": "walk.labelled.c3d", "frames": 721,
//!  "corrections": [{"point": 12, "first": 0, "last": 410, "from": "LKNE", "to": "RKNE"},
//!                  {"point": 40, "first": 90, "last": 120, "from": null, "to": null}]}
//! ```
//! `point` is a point index of the labelled trial the corrections were made on, `first`
//! and `last` (inclusive, 0-based) the frames of the piece, `from` the label that point
//! had (checked, so that fixes made on one file are not applied to another), `to` the
//! label it should have, or `null` for "unlabelled" (a ghost or an extra marker).
//!
//! # What applying one does
//! The samples of `point` in `first..=last` move to the point labelled `to` (a new
//! point with that label when the trial has none; a new unlabelled point `*N` for
//! `null`). Where the target already has a sample in a frame that the piece fills, the
//! two are exchanged: the occupant moves to `point`, so a swapped pair (LKNE for RKNE) is
//! fixed by one correction. Corrections apply in order; point indices stay those of the
//! input trial (new points are appended). Residuals and camera masks move with their
//! samples.

use serde::{Deserialize, Serialize};

use crate::{bare_label, is_generic_label, Error, Result, Trial};

/// The format tag of a corrections file.
pub const FORMAT: &str = "mocap-label-fixes/1";

/// One correction: the piece of `point` over `first..=last` should be labelled `to`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Correction {
    /// Point index in the labelled trial.
    pub point: usize,
    /// First frame of the piece (0-based).
    pub first: usize,
    /// Last frame of the piece (inclusive).
    pub last: usize,
    /// The label the point had (`None`: unlabelled); checked against the trial.
    #[serde(default)]
    pub from: Option<String>,
    /// The label it should have (`None`: unlabelled).
    pub to: Option<String>,
}

/// A corrections file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Corrections {
    /// Always [`FORMAT`].
    pub format: String,
    /// The labelled trial they were made on (informative).
    #[serde(default)]
    pub trial: String,
    /// Its frame count (checked when non-zero).
    #[serde(default)]
    pub frames: usize,
    /// The corrections, applied in order.
    pub corrections: Vec<Correction>,
}

impl Corrections {
    /// Parses a corrections file's text.
    pub fn from_json(text: &str) -> Result<Corrections> {
        let c: Corrections = serde_json::from_str(text)
            .map_err(|e| Error::invalid("corrections", format!("not a corrections file: {e}")))?;
        if c.format != FORMAT {
            return Err(Error::invalid(
                "corrections",
                format!("format is {:?}, not {FORMAT:?}", c.format),
            ));
        }
        Ok(c)
    }
}

/// What one applied correction did.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Applied {
    /// The correction's position in the file.
    pub index: usize,
    /// The point that received the piece.
    pub target: usize,
    /// Samples moved to the target.
    pub moved: usize,
    /// Samples of the target exchanged back to the corrected point.
    pub exchanged: usize,
}

/// The label a point carries, `None` when it is unlabelled (empty or generic).
fn label_of(trial: &Trial, p: usize) -> Option<&str> {
    let l = trial.labels[p].trim();
    (!is_generic_label(l)).then_some(l)
}

/// Applies `fixes` to a copy of `trial` (see the module docs). Fails, naming the
/// correction, when a point or frame is out of range, `from` is not the point's label,
/// or the frame count differs from the file's; the trial is then left unchanged.
pub fn apply(trial: &Trial, fixes: &Corrections) -> Result<(Trial, Vec<Applied>)> {
    let bad =
        |i: usize, what: String| Error::invalid("corrections", format!("correction {i}: {what}"));
    let (nf, np) = (trial.frames(), trial.n_points());
    if fixes.frames != 0 && fixes.frames != nf {
        return Err(Error::invalid(
            "corrections",
            format!(
                "made on a trial of {} frames, this one has {nf}",
                fixes.frames
            ),
        ));
    }
    let mut out = trial.clone();
    let mut applied = Vec::with_capacity(fixes.corrections.len());
    for (i, c) in fixes.corrections.iter().enumerate() {
        if c.point >= np {
            return Err(bad(
                i,
                format!("point {} of a trial of {np} points", c.point),
            ));
        }
        if c.first > c.last || c.last >= nf {
            return Err(bad(
                i,
                format!("frames {}-{} of a trial of {nf} frames", c.first, c.last),
            ));
        }
        let had = label_of(trial, c.point).map(bare_label);
        if c.from.as_deref().map(bare_label) != had {
            return Err(bad(
                i,
                format!(
                    "point {} is labelled {:?}, the correction says {:?}",
                    c.point, had, c.from
                ),
            ));
        }
        let to = c.to.as_deref().map(str::trim).filter(|t| !t.is_empty());
        if to.map(bare_label) == label_of(&out, c.point).map(bare_label) && to.is_some() {
            applied.push(Applied {
                index: i,
                target: c.point,
                moved: 0,
                exchanged: 0,
            });
            continue;
        }
        let target = match to {
            // Labels match without their subject prefix (the page offers the set's
            // labels; the trial may write `Male:RKNE`); a new point takes the prefix the
            // trial's labels share.
            Some(l) => match (0..out.n_points())
                .find(|&q| q != c.point && label_of(&out, q).map(bare_label) == Some(bare_label(l)))
            {
                Some(q) => q,
                None => {
                    let name = match crate::subject_prefix(&out.labels) {
                        Some(p) if !l.contains(':') => format!("{p}:{l}"),
                        _ => l.to_string(),
                    };
                    append_point(&mut out, name)
                }
            },
            None => {
                let name = next_unlabelled_name(&out);
                append_point(&mut out, name)
            }
        };
        let (mut moved, mut exchanged) = (0, 0);
        for f in c.first..=c.last {
            let mine = out.is_visible(f, c.point);
            let theirs = out.is_visible(f, target);
            if !mine {
                continue;
            }
            swap_sample(&mut out, f, c.point, target);
            moved += 1;
            if theirs {
                exchanged += 1;
            }
        }
        applied.push(Applied {
            index: i,
            target,
            moved,
            exchanged,
        });
    }
    Ok((out, applied))
}

/// Appends an empty point labelled `label`; returns its index.
fn append_point(t: &mut Trial, label: String) -> usize {
    let empty = ndarray::Array2::from_elem((t.frames(), 3), f32::NAN);
    // The shape always fits: frames x 3.
    t.push_point(label, empty.view())
        .unwrap_or(t.n_points().saturating_sub(1))
}

/// `*N` with N one more than the largest `*N` label of the trial.
fn next_unlabelled_name(t: &Trial) -> String {
    let n = t
        .labels
        .iter()
        .filter_map(|l| l.trim().strip_prefix('*')?.parse::<usize>().ok())
        .max()
        .unwrap_or(0);
    format!("*{}", n + 1)
}

/// Exchanges the samples (coordinates, residual, camera mask) of points `a` and `b` at
/// frame `f`.
fn swap_sample(t: &mut Trial, f: usize, a: usize, b: usize) {
    for c in 0..3 {
        let tmp = t.points[[f, a, c]];
        t.points[[f, a, c]] = t.points[[f, b, c]];
        t.points[[f, b, c]] = tmp;
    }
    let r = t.residuals[[f, a]];
    t.residuals[[f, a]] = t.residuals[[f, b]];
    t.residuals[[f, b]] = r;
    let m = t.camera_masks[[f, a]];
    t.camera_masks[[f, a]] = t.camera_masks[[f, b]];
    t.camera_masks[[f, b]] = m;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three points over 10 frames: LKNE (frames 0-9), RKNE (0-9), *1 (3-5).
    fn trial() -> Trial {
        let mut t = Trial::new(10, 3, 100.0);
        t.labels = vec!["LKNE".into(), "RKNE".into(), "*1".into()];
        for f in 0..10 {
            t.set_point(f, 0, Some([f as f32, 0.0, 500.0]));
            t.set_point(f, 1, Some([f as f32, 200.0, 500.0]));
        }
        for f in 3..=5 {
            t.set_point(f, 2, Some([9.0, 9.0, 9.0]));
        }
        t
    }

    fn fixes(c: Vec<Correction>) -> Corrections {
        Corrections {
            format: FORMAT.into(),
            trial: String::new(),
            frames: 10,
            corrections: c,
        }
    }

    fn fix(
        point: usize,
        first: usize,
        last: usize,
        from: Option<&str>,
        to: Option<&str>,
    ) -> Correction {
        Correction {
            point,
            first,
            last,
            from: from.map(Into::into),
            to: to.map(Into::into),
        }
    }

    #[test]
    fn a_swapped_pair_is_fixed_by_one_correction() {
        let t = trial();
        let (out, applied) =
            apply(&t, &fixes(vec![fix(0, 2, 6, Some("LKNE"), Some("RKNE"))])).unwrap();
        assert_eq!(
            applied[0],
            Applied {
                index: 0,
                target: 1,
                moved: 5,
                exchanged: 5
            }
        );
        assert_eq!(out.point(4, 1), Some([4.0, 0.0, 500.0]));
        assert_eq!(out.point(4, 0), Some([4.0, 200.0, 500.0]));
        assert_eq!(out.point(7, 0), Some([7.0, 0.0, 500.0]));
        assert_eq!(out.n_points(), 3);
    }

    #[test]
    fn unlabelled_pieces_take_labels_and_labels_can_be_removed() {
        let t = trial();
        let c = vec![
            fix(2, 3, 5, None, Some("LASI")),
            fix(0, 0, 1, Some("LKNE"), None),
        ];
        let (out, applied) = apply(&t, &fixes(c)).unwrap();
        assert_eq!(out.labels[3], "LASI");
        assert_eq!(out.point(4, 3), Some([9.0; 3]));
        assert!(!out.is_visible(4, 2));
        assert_eq!(out.labels[4], "*2");
        assert_eq!(out.point(0, 4), Some([0.0, 0.0, 500.0]));
        assert!(!out.is_visible(0, 0) && out.is_visible(2, 0));
        assert_eq!((applied[0].moved, applied[1].moved), (3, 2));
    }

    #[test]
    fn labels_match_across_a_subject_prefix() {
        let mut t = trial();
        t.labels = vec!["Male:LKNE".into(), "Male:RKNE".into(), "*1".into()];
        let c = vec![
            fix(0, 2, 6, Some("LKNE"), Some("RKNE")),
            fix(2, 3, 5, None, Some("LASI")),
        ];
        let (out, applied) = apply(&t, &fixes(c)).unwrap();
        assert_eq!(applied[0].target, 1);
        assert_eq!(out.labels[3], "Male:LASI");
    }

    #[test]
    fn a_wrong_file_or_range_is_refused() {
        let t = trial();
        let e = apply(&t, &fixes(vec![fix(0, 0, 3, Some("RKNE"), Some("LKNE"))])).unwrap_err();
        assert!(e.to_string().contains("correction 0"), "{e}");
        assert!(apply(&t, &fixes(vec![fix(7, 0, 3, None, None)])).is_err());
        assert!(apply(&t, &fixes(vec![fix(0, 5, 10, Some("LKNE"), None)])).is_err());
        let mut other = fixes(vec![]);
        other.frames = 11;
        assert!(apply(&t, &other).is_err());
        assert!(Corrections::from_json("{\"format\": \"x\", \"corrections\": []}").is_err());
        let ok = Corrections::from_json(
            &serde_json::to_string(&fixes(vec![fix(1, 0, 0, Some("RKNE"), None)])).unwrap(),
        )
        .unwrap();
        assert_eq!(ok.corrections.len(), 1);
    }
}
