//! Captures of several subjects: each subject is generated as a trial of its own (seed
//! `seed + 1000 k` for subject `k`), moved apart along the horizontal axis where the
//! first subject's markers range least, and merged into one trial whose labels carry
//! each subject's prefix (`Subject1:LASI`), as Vicon Nexus writes a capture of two.

use mocap_io::Trial;

use super::{generate_with_motion, Synthetic};
use crate::config::{Layout, SynthConfig, Vertical};
use crate::mot::MotData;
use crate::{Error, Result};

/// A generated capture of several subjects.
#[derive(Debug, Clone)]
pub struct Crowd {
    /// The merged labelled trial: subject 1's points (labels `Subject1:...`, its ghost and
    /// extraneous points `Subject1:GHOST_n`, ...), then subject 2's, ...; the `SUBJECTS`
    /// group names them.
    pub trial: Trial,
    /// Each subject as generated, before the move (its own truth).
    pub subjects: Vec<Synthetic>,
    /// The horizontal offset of each subject, in millimetres along `axis`.
    pub offsets_mm: Vec<f64>,
    /// The axis the subjects were moved along (0 = x, 1 = y, 2 = z).
    pub axis: usize,
}

/// Generates `n` subjects (at least 1) from `cfg`, `spacing_m` apart beyond the extent of
/// their body markers along the horizontal axis where subject 1's body markers range
/// least (ghosts and extraneous points are moved with their subject, wherever they are). Every
/// subject has subject 1's rate and frame count. The tracker layout is not made for a
/// crowd (`layout` must be `labelled`).
pub fn generate_crowd(
    cfg: &SynthConfig,
    seed: u64,
    mot: Option<&MotData>,
    n: usize,
    spacing_m: f64,
) -> Result<Crowd> {
    if cfg.layout != Layout::Labelled {
        return Err(Error::Config(
            "a capture of several subjects is made in the labelled layout only".into(),
        ));
    }
    let first = generate_with_motion(cfg, seed, mot)?;
    let mut same = cfg.clone();
    same.rate = first.trial.rate;
    same.rate_choices.clear();
    same.frames = first.trial.frames();
    same.frames_max = None;
    same.vertical = if first.truth.vertical == "y" {
        Vertical::Y
    } else {
        Vertical::Z
    };
    let mut subjects = vec![first];
    for k in 1..n.max(1) {
        subjects.push(generate_with_motion(&same, seed + 1000 * k as u64, mot)?);
    }
    let up = if subjects[0].truth.vertical == "y" {
        1
    } else {
        2
    };
    // The extent of a subject's body markers (not its ghosts and extraneous points,
    // which may stand anywhere in the room) along axis `a`.
    let range = |t: &Trial, a: usize| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in 0..t.n_points() {
            let l = &t.labels[p];
            if l.starts_with("GHOST_") || l.starts_with("EXTRA_") {
                continue;
            }
            for v in t.points.slice(ndarray::s![.., p, a]).iter() {
                if v.is_finite() {
                    lo = lo.min(*v as f64);
                    hi = hi.max(*v as f64);
                }
            }
        }
        if hi >= lo {
            (lo, hi)
        } else {
            (0.0, 0.0)
        }
    };
    let axis = (0..3)
        .filter(|&a| a != up)
        .min_by(|&a, &b| {
            let (ra, rb) = (range(&subjects[0].trial, a), range(&subjects[0].trial, b));
            (ra.1 - ra.0).total_cmp(&(rb.1 - rb.0))
        })
        .unwrap_or(1);
    let mut offsets_mm = Vec::with_capacity(subjects.len());
    let mut next = f64::NEG_INFINITY;
    let total: usize = subjects.iter().map(|s| s.trial.n_points()).sum();
    let frames = subjects[0].trial.frames();
    let mut trial = Trial::new(frames, total, subjects[0].trial.rate);
    trial.units = subjects[0].trial.units.clone();
    trial.parameters = subjects[0].trial.parameters.clone();
    let mut p0 = 0;
    let mut names = Vec::new();
    for (k, s) in subjects.iter().enumerate() {
        let (lo, hi) = range(&s.trial, axis);
        let off = if k == 0 {
            0.0
        } else {
            next + spacing_m * 1000.0 - lo
        };
        next = hi + off;
        offsets_mm.push(off);
        let name = format!("Subject{}", k + 1);
        for p in 0..s.trial.n_points() {
            trial.copy_point(p0 + p, &s.trial, p);
            trial.labels[p0 + p] = format!("{name}:{}", s.trial.labels[p]);
            let mut col = trial.points.slice_mut(ndarray::s![.., p0 + p, axis]);
            col.mapv_inplace(|v| v + off as f32);
        }
        p0 += s.trial.n_points();
        names.push(name);
    }
    trial.parameters.set_subjects(&names);
    Ok(Crowd {
        trial,
        subjects,
        offsets_mm,
        axis,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_subjects_stand_apart_with_prefixed_labels() {
        let cfg = SynthConfig {
            frames: 300,
            ..SynthConfig::default()
        };
        let c = generate_crowd(&cfg, 5, None, 2, 1.0).unwrap();
        let n = c.subjects[0].trial.n_points();
        assert_eq!(c.trial.n_points(), n + c.subjects[1].trial.n_points());
        assert!(c.trial.labels[..n]
            .iter()
            .all(|l| l.starts_with("Subject1:")));
        assert!(c.trial.labels[n..]
            .iter()
            .all(|l| l.starts_with("Subject2:")));
        // Along the axis of the move, every body marker of subject 2 lies beyond every
        // body marker of subject 1 by the spacing at least.
        let along = |p: std::ops::Range<usize>| {
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            let body = p.filter(|&q| {
                let l = &c.trial.labels[q];
                !l.contains("GHOST_") && !l.contains("EXTRA_")
            });
            let v: Vec<f32> = body
                .flat_map(|q| c.trial.points.slice(ndarray::s![.., q, c.axis]).to_vec())
                .collect();
            for x in v.iter().filter(|x| x.is_finite()) {
                lo = lo.min(*x);
                hi = hi.max(*x);
            }
            (lo, hi)
        };
        let (a, b) = (along(0..n), along(n..c.trial.n_points()));
        assert!(b.0 - a.1 >= 999.0, "{a:?} {b:?}");
        assert_eq!(
            c.trial.parameters.strings("SUBJECTS", "NAMES"),
            vec!["Subject1".to_string(), "Subject2".to_string()]
        );
        let mut tracker = cfg.clone();
        tracker.layout = Layout::Both;
        assert!(generate_crowd(&tracker, 5, None, 2, 1.0).is_err());
    }
}
