//! OpenSim TRC (track row column) reading and writing.
//!
//! # The format
//! Tab-separated text:
//! ```text
//! PathFileType  4  (X/Y/Z)  walk.trc
//! DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
//! 60.00     60.00       151        41          mm     60.00         1                   151
//! Frame#  Time  R.ASIS        L.ASIS  ...
//!               X1  Y1  Z1    X2  Y2  Z2  ...
//!
//! 1       0.000 617.2 1055.2 170.7 ...
//! ```
//! The marker names sit in columns `2 + 3k` of the fourth line. A missing coordinate is a
//! blank field or `NaN`; a row may stop early (its remaining markers are missing).
//!
//! # Reading
//! The trial gets one point per marker named in the fourth line, as BTK and OpenSim
//! read it. `NumMarkers` is used only when that line names no marker. Columns past the
//! named markers (Cortex and BTK exports leave unnamed trajectories there) are not
//! points: the reader counts their samples and says so in [`TrcInfo::warnings`], as it
//! does when `NumMarkers` disagrees with the names. Frames are the data rows present (a
//! `NumFrames` that disagrees is ignored, with a warning). `first_frame` is the first
//! row's `Frame#`, `rate` is `DataRate` (else `CameraRate`), `units` is `Units`
//! (default `mm`). Allocation is bounded by the file size: at most `file size + 65,536`
//! samples.
//!
//! # Writing
//! [`to_bytes`] writes the OpenSim header with `DataRate = CameraRate = OrigDataRate =`
//! the trial's rate, `OrigDataStartFrame` its first frame, the labels (tabs and line
//! breaks replaced by blanks), `Frame#` from `first_frame` and `Time = (Frame# - 1) / rate`, coordinates in the trial's units with the shortest decimal form that reads back
//! to the same `f32`, and blank fields for missing samples. Read -> write -> read gives
//! identical points, labels, rate, units and first frame.

use ndarray::{Array2, Array3};

use crate::{Error, Result, Trial};

/// What the TRC reader saw beyond the points ([`crate::FormatExtra::Trc`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrcInfo {
    /// The header's `NumMarkers` (0 when absent).
    pub declared_markers: usize,
    /// Marker columns past the named markers that hold at least one sample (not read as
    /// points).
    pub unnamed_columns: usize,
    /// What the reader ignored or derived, for `info`.
    pub warnings: Vec<String>,
}

/// Samples (frames x markers) a TRC may hold beyond its size in bytes.
const SAMPLE_SLACK: usize = 1 << 16;

fn invalid(line: usize, reason: impl std::fmt::Display) -> Error {
    Error::invalid("TRC", format!("line {line}: {reason}"))
}

fn fields(line: &str) -> Vec<&str> {
    let line = line.trim_end_matches(['\r', '\n']);
    if line.contains('\t') {
        line.split('\t').collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// The fields of a data row without allocating: tab-separated, or (for a line without
/// tabs) separated by runs of blanks.
fn row_fields(line: &str) -> impl Iterator<Item = &str> + '_ {
    let line = line.trim_end_matches(['\r', '\n']);
    let tabbed = line.contains('\t');
    line.split(move |c: char| if tabbed { c == '\t' } else { c.is_whitespace() })
        .filter(move |s| tabbed || !s.is_empty())
}

fn parse_value(s: &str) -> Option<f32> {
    let s = s.trim();
    if s.is_empty() {
        return None;
    }
    s.parse::<f32>().ok()
}

/// Reads an OpenSim TRC file from memory.
pub fn read(bytes: &[u8]) -> Result<Trial> {
    let text = String::from_utf8_lossy(bytes);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let mut next = |what: &str| {
        lines
            .next()
            .ok_or_else(|| Error::Truncated(format!("TRC file ends before its {what} line")))
    };
    let (n1, l1) = next("PathFileType")?;
    if !l1
        .trim_start_matches('\u{feff}')
        .starts_with("PathFileType")
    {
        return Err(invalid(n1, "does not start with PathFileType"));
    }
    let (_, keys) = next("header keyword")?;
    let (n3, values) = next("header value")?;
    let keys = fields(keys);
    let values = fields(values);
    let get = |k: &str| -> Option<&str> {
        keys.iter()
            .position(|x| x.trim().eq_ignore_ascii_case(k))
            .and_then(|i| values.get(i))
            .map(|v| v.trim())
            .filter(|v| !v.is_empty())
    };
    let num = |k: &str| -> Result<Option<f64>> {
        match get(k) {
            None => Ok(None),
            Some(v) => v
                .parse::<f64>()
                .map(Some)
                .map_err(|_| invalid(n3, format!("{k} {v:?} is not a number"))),
        }
    };
    let rate = match num("DataRate")? {
        Some(r) => r,
        None => num("CameraRate")?.unwrap_or(0.0),
    };
    if !rate.is_finite() || rate < 0.0 {
        return Err(invalid(n3, format!("bad DataRate {rate}")));
    }
    let declared = num("NumMarkers")?.unwrap_or(0.0);
    if !(0.0..=bytes.len() as f64).contains(&declared) || declared.fract() != 0.0 {
        return Err(invalid(n3, format!("NumMarkers {declared} is impossible")));
    }
    let units = get("Units").unwrap_or("mm").to_string();
    let orig_start = num("OrigDataStartFrame")?;

    let (_, names_line) = next("marker names")?;
    let names = fields(names_line);
    let mut labels: Vec<String> = (2..names.len().max(2))
        .step_by(3)
        .map(|i| names[i].trim().to_string())
        .collect();
    // Whole marker slots of the names row (three fields each), and the named ones.
    let named = labels
        .iter()
        .rposition(|l| !l.is_empty())
        .map_or(0, |i| i + 1);
    let slots = (names.len().saturating_sub(2) / 3).max(named);
    let (_, _xyz) = next("coordinate names")?;

    // Data rows: blank lines skipped.
    let rows: Vec<(usize, &str)> = lines.filter(|(_, l)| !l.trim().is_empty()).collect();
    let declared = declared as usize;
    // The named markers, and unnamed slots of the names row up to NumMarkers (a writer
    // may leave a point's name empty); NumMarkers alone when nothing is named.
    let np = if named == 0 {
        declared
    } else {
        named.max(declared.min(slots))
    };
    let nf = rows.len();
    if nf.saturating_mul(np) > bytes.len() + SAMPLE_SLACK {
        return Err(invalid(
            n3,
            format!(
                "{nf} frames x {np} markers cannot fit in {} bytes",
                bytes.len()
            ),
        ));
    }
    labels.resize(np, String::new());
    let mut warnings = Vec::new();
    if named > 0 && declared != np && declared != 0 {
        warnings.push(format!(
            "NumMarkers says {declared}, the names row names {np}; {np} markers read"
        ));
    }
    if let Some(claimed) = num("NumFrames")?.filter(|c| *c != nf as f64) {
        warnings.push(format!(
            "NumFrames says {claimed}, the file holds {nf} data rows; {nf} read"
        ));
    }

    let mut points = Array3::from_elem((nf, np, 3), f32::NAN);
    let mut residuals = Array2::from_elem((nf, np), -1.0f32);
    let mut first_frame = None;
    // Which marker columns past the named ones hold data.
    let mut unnamed: Vec<bool> = Vec::new();
    let mut unnamed_values = 0usize;
    for (f, (n, line)) in rows.iter().enumerate() {
        let mut it = row_fields(line);
        let frame = it.next().unwrap_or("");
        if it.next().is_none() {
            return Err(invalid(*n, "a data row needs Frame# and Time"));
        }
        if f == 0 {
            first_frame = frame.trim().parse::<u32>().ok();
        }
        let mut v = [f32::NAN; 3];
        for (k, s) in it.enumerate() {
            let (p, d) = (k / 3, k % 3);
            if d == 0 {
                v = [f32::NAN; 3];
            }
            let s = s.trim();
            if s.is_empty() {
                continue;
            }
            if p >= np {
                let u = p - np;
                if u >= unnamed.len() {
                    unnamed.resize(u + 1, false);
                }
                unnamed[u] = true;
                unnamed_values += 1;
                continue;
            }
            v[d] = match parse_value(s) {
                Some(x) => x,
                None => return Err(invalid(*n, format!("{s:?} is not a number"))),
            };
            if d == 2 && v.iter().all(|x| x.is_finite()) {
                for (c, x) in v.iter().enumerate() {
                    points[[f, p, c]] = *x;
                }
                residuals[[f, p]] = 0.0;
            }
        }
    }
    let first_frame = first_frame
        .or_else(|| {
            orig_start
                .filter(|s| *s >= 1.0 && *s < u32::MAX as f64)
                .map(|s| s as u32)
        })
        .unwrap_or(1)
        .max(1);
    let mut t = Trial::new(0, 0, rate);
    t.points = points;
    t.residuals = residuals;
    t.camera_masks = Array2::zeros((nf, np));
    t.labels = labels;
    t.descriptions = vec![String::new(); np];
    t.units = units;
    t.first_frame = first_frame;
    let unnamed_columns = unnamed.iter().filter(|u| **u).count();
    if unnamed_columns > 0 {
        warnings.push(format!(
            "{unnamed_columns} unnamed marker columns past the {np} named markers hold {unnamed_values} values; not read as points"
        ));
    }
    t.extra = crate::FormatExtra::Trc(TrcInfo {
        declared_markers: declared,
        unnamed_columns,
        warnings,
    });
    Ok(t)
}

fn clean(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c == '\t' || c == '\n' || c == '\r' {
                ' '
            } else {
                c
            }
        })
        .collect()
}

fn rate_text(rate: f64) -> String {
    if rate.fract() == 0.0 {
        format!("{rate:.2}")
    } else {
        format!("{rate}")
    }
}

/// Serialises a trial as an OpenSim TRC file (see the module documentation).
pub fn to_bytes(trial: &Trial) -> Result<Vec<u8>> {
    use std::fmt::Write;
    trial.validate()?;
    let (nf, np) = (trial.frames(), trial.n_points());
    let units = if trial.units.trim().is_empty() {
        "mm".to_string()
    } else {
        clean(trial.units.trim())
    };
    let rate = rate_text(trial.rate);
    let mut s = String::with_capacity(256 + np * 40 + nf * (16 + np * 30));
    let _ = writeln!(s, "PathFileType\t4\t(X/Y/Z)\tmocap-label.trc");
    let _ = writeln!(
        s,
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames"
    );
    let _ = writeln!(
        s,
        "{rate}\t{rate}\t{nf}\t{np}\t{units}\t{rate}\t{}\t{nf}",
        trial.first_frame
    );
    s.push_str("Frame#\tTime");
    for l in &trial.labels {
        let _ = write!(s, "\t{}\t\t", clean(l.trim()));
    }
    s.push_str("\n\t");
    for p in 1..=np {
        let _ = write!(s, "\tX{p}\tY{p}\tZ{p}");
    }
    s.push_str("\n\n");
    for f in 0..nf {
        let time = if trial.rate > 0.0 {
            (trial.first_frame.saturating_sub(1) as f64 + f as f64) / trial.rate
        } else {
            0.0
        };
        let _ = write!(s, "{}\t{time:.6}", trial.first_frame as u64 + f as u64);
        for p in 0..np {
            match trial.point(f, p) {
                Some([x, y, z]) => {
                    let _ = write!(s, "\t{x}\t{y}\t{z}");
                }
                None => s.push_str("\t\t\t"),
            }
        }
        s.push('\n');
    }
    Ok(s.into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_roundtrip_and_missing() {
        let mut t = Trial::new(4, 2, 60.0);
        t.labels = vec!["LASI".into(), "".into()];
        t.first_frame = 7;
        t.set_point(0, 0, Some([1.5, -2.25, 1e-7]));
        t.set_point(3, 1, Some([1234.5678, 0.0, -0.1]));
        let b = to_bytes(&t).unwrap();
        let back = read(&b).unwrap();
        assert_eq!(back.labels, t.labels);
        assert_eq!(back.first_frame, 7);
        assert_eq!(back.rate, 60.0);
        assert_eq!(back.units, "mm");
        assert_eq!(back.point(0, 0), Some([1.5, -2.25, 1e-7]));
        assert_eq!(back.point(3, 1), Some([1234.5678, 0.0, -0.1]));
        assert_eq!(back.point(1, 0), None);
        assert_eq!(back.residuals, t.residuals);
    }

    #[test]
    fn nan_fields_and_short_rows() {
        let text = "PathFileType\t4\t(X/Y/Z)\tx.trc\n\
            DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
            100\t100\t2\t2\tm\n\
            Frame#\tTime\tA\t\t\tB\n\
            \t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\
            5\t0\t1\t2\t3\tNaN\tNaN\tNaN\n\
            6\t0.01\t4\t5\t6\n";
        let t = read(text.as_bytes()).unwrap();
        assert_eq!((t.frames(), t.n_points()), (2, 2));
        assert_eq!(t.first_frame, 5);
        assert_eq!(t.units, "m");
        assert_eq!(t.point(1, 0), Some([4.0, 5.0, 6.0]));
        assert_eq!(t.point(0, 1), None);
        assert_eq!(t.point(1, 1), None);
    }

    #[test]
    fn bad_files() {
        assert!(matches!(read(b""), Err(Error::Truncated(_))));
        assert!(matches!(read(b"hello\n"), Err(Error::Invalid { .. })));
        let lie = "PathFileType\t4\n\
            DataRate\tNumMarkers\n\
            100\t1000000000\n";
        assert!(read(lie.as_bytes()).is_err());
        let bad = "PathFileType\t4\nDataRate\tNumMarkers\n100\t1\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n1\t0\t1\tx\t3\n";
        assert!(matches!(read(bad.as_bytes()), Err(Error::Invalid { .. })));
    }
}
