//! OpenSim `.mot` / `.sto` motion files: joint-angle replay.

use crate::body::{self, Pose, N_COORD};
use crate::{Error, Result};

/// A parsed motion: time samples and the columns that name model coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct MotData {
    /// Sample times, seconds, increasing.
    pub times: Vec<f64>,
    /// (coordinate index, values in radians or metres) per known column.
    pub columns: Vec<(usize, Vec<f64>)>,
    /// Column names that name no coordinate of the model (ignored).
    pub ignored: Vec<String>,
}

/// Parses a `.mot`/`.sto` file's text. Angles are converted from degrees when the header
/// says `inDegrees=yes` (the default of OpenSim's IK output). Errors name the line.
pub fn parse_mot(text: &str) -> Result<MotData> {
    let mut lines = text.lines().enumerate();
    let mut in_degrees = true;
    let mut header_end = false;
    for (_, l) in lines.by_ref() {
        let t = l.trim();
        if t.eq_ignore_ascii_case("endheader") {
            header_end = true;
            break;
        }
        if let Some(v) = t.strip_prefix("inDegrees=") {
            in_degrees = v.trim().eq_ignore_ascii_case("yes");
        }
    }
    if !header_end {
        return Err(Error::Mot("no 'endheader' line".into()));
    }
    let (hl, names) = lines
        .by_ref()
        .find(|(_, l)| !l.trim().is_empty())
        .ok_or_else(|| Error::Mot("no column-name line after endheader".into()))?;
    let names: Vec<&str> = names.split_whitespace().collect();
    if names.first().map(|n| n.eq_ignore_ascii_case("time")) != Some(true) {
        return Err(Error::Mot(format!(
            "line {}: first column is not 'time'",
            hl + 1
        )));
    }
    let mut map: Vec<Option<usize>> = Vec::with_capacity(names.len());
    let mut ignored = Vec::new();
    for n in &names[1..] {
        let c = body::coord_index(n).filter(|c| *c < body::q::HEADING);
        if c.is_none() {
            ignored.push(n.to_string());
        }
        map.push(c);
    }
    let mut times = Vec::new();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); map.len()];
    for (i, l) in lines {
        if l.trim().is_empty() {
            continue;
        }
        let mut it = l.split_whitespace();
        let parse = |s: Option<&str>| -> Result<f64> {
            let s = s.ok_or_else(|| Error::Mot(format!("line {}: too few values", i + 1)))?;
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::Mot(format!("line {}: bad number {s:?}", i + 1)))
        };
        let t = parse(it.next())?;
        if let Some(&last) = times.last() {
            if t <= last {
                return Err(Error::Mot(format!(
                    "line {}: time {t} not increasing",
                    i + 1
                )));
            }
        }
        times.push(t);
        for (c, col) in cols.iter_mut().enumerate() {
            let v = parse(it.next())?;
            let is_angle =
                map[c].is_some_and(|k| !(body::q::PELVIS_TX..=body::q::PELVIS_TZ).contains(&k));
            col.push(if in_degrees && is_angle {
                v.to_radians()
            } else {
                v
            });
        }
    }
    if times.len() < 2 {
        return Err(Error::Mot(format!("{} samples (need 2)", times.len())));
    }
    let columns = map
        .into_iter()
        .zip(cols)
        .filter_map(|(m, c)| m.map(|k| (k, c)))
        .collect::<Vec<_>>();
    if columns.is_empty() {
        return Err(Error::Mot("no column names a model coordinate".into()));
    }
    Ok(MotData {
        times,
        columns,
        ignored,
    })
}

/// Reads a `.mot` file.
pub fn read_mot(path: &std::path::Path) -> Result<MotData> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Mot(format!("{}: {e}", path.display())))?;
    parse_mot(&text).map_err(|e| Error::Mot(format!("{}: {e}", path.display())))
}

impl MotData {
    /// Duration, seconds.
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    /// Sets the file's coordinates (except the pelvis translations, which the contact
    /// model sets) in `pose` at time `t` from the first sample, looping the file with a
    /// 0.2 s cross-fade from its end into its start. No allocation.
    pub fn apply(&self, t: f64, pose: &mut Pose) {
        let d = self.duration();
        let fade = (0.2f64).min(d / 4.0);
        let period = d - fade;
        let u = t.rem_euclid(period.max(1e-6));
        let w = if u < fade && t >= period {
            u / fade
        } else {
            1.0
        };
        for (k, col) in &self.columns {
            if (body::q::PELVIS_TX..=body::q::PELVIS_TZ).contains(k) || *k >= N_COORD {
                continue;
            }
            let a = self.sample(col, u);
            pose.0[*k] = if w < 1.0 {
                let b = self.sample(col, u + period);
                w * a + (1.0 - w) * b
            } else {
                a
            };
        }
    }

    fn sample(&self, col: &[f64], u: f64) -> f64 {
        let t = self.times[0] + u;
        let i = self.times.partition_point(|x| *x <= t);
        if i == 0 {
            return col[0];
        }
        if i >= self.times.len() {
            return col[col.len() - 1];
        }
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        let a = (t - t0) / (t1 - t0);
        col[i - 1] * (1.0 - a) + col[i] * a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_small() {
        let txt = "x\nversion=1\ninDegrees=yes\nendheader\ntime knee_angle_r foo pelvis_ty\n0 -10 1 0.9\n1 -20 2 1.0\n";
        let m = parse_mot(txt).unwrap();
        assert_eq!(m.times, vec![0.0, 1.0]);
        assert_eq!(m.ignored, vec!["foo"]);
        let knee = &m.columns.iter().find(|c| c.0 == body::q::KNEE_R).unwrap().1;
        assert!((knee[1] + 20f64.to_radians()).abs() < 1e-12);
        let ty = &m
            .columns
            .iter()
            .find(|c| c.0 == body::q::PELVIS_TY)
            .unwrap()
            .1;
        assert_eq!(ty[0], 0.9);
        let mut p = Pose::default();
        m.apply(0.25, &mut p);
        assert!((p.0[body::q::KNEE_R] + 12.5f64.to_radians()).abs() < 1e-9);
        assert!(parse_mot("time a\n").is_err());
        assert!(parse_mot("endheader\ntime knee_angle_r\n0 x\n1 2\n").is_err());
    }
}
