//! The in-memory trial that every stage of mocap-label uses.

use ndarray::{Array2, Array3, ArrayView2, Axis};

use crate::params::Parameters;

/// Analog channels of a trial, with scaled values.
///
/// `data` is samples x channels; sample `s` is at time `s / rate` seconds from the first
/// point frame. Values are in the channels' physical units (C3D OFFSET, SCALE and
/// GEN_SCALE already applied).
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogData {
    /// Channel labels (one per column of `data`; may be empty strings).
    pub labels: Vec<String>,
    /// Channel descriptions (same length as `labels`).
    pub descriptions: Vec<String>,
    /// Channel units (same length as `labels`).
    pub units: Vec<String>,
    /// Sampling rate in Hz (0 when the file gives none and it cannot be derived).
    pub rate: f64,
    /// Scaled samples, samples x channels.
    pub data: Array2<f32>,
}

impl Default for AnalogData {
    fn default() -> Self {
        AnalogData {
            labels: Vec::new(),
            descriptions: Vec::new(),
            units: Vec::new(),
            rate: 0.0,
            data: Array2::zeros((0, 0)),
        }
    }
}

impl AnalogData {
    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.data.ncols()
    }
    /// Number of samples per channel.
    pub fn samples(&self) -> usize {
        self.data.nrows()
    }
}

/// A time event (foot strike, foot off, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Event label, e.g. "Foot Strike".
    pub label: String,
    /// Context, e.g. "Left", "Right", "General" (may be empty).
    pub context: String,
    /// Time in seconds from the start of the acquisition (C3D EVENT:TIMES convention).
    pub time: f64,
    /// Free description (may be empty).
    pub description: String,
}

/// Format-specific state kept so that writing back to the same format loses nothing.
///
/// Code that only works with point data can ignore it; writers of another format ignore
/// what they cannot express.
#[derive(Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub enum FormatExtra {
    /// Nothing beyond the common fields (a generated trial, or TRC).
    #[default]
    None,
    /// Details of the C3D file the trial came from.
    C3d(crate::c3d::C3dInfo),
    /// The blocks of the TDF file the trial came from.
    Tdf(crate::tdf::TdfInfo),
    /// What the TRC reader saw beyond the points.
    Trc(crate::trc::TrcInfo),
}

/// One motion-capture trial: 3D points over frames, plus analog data, events and the
/// source file's metadata.
///
/// Points are addressed by index; `labels[i]` names point `i` and may be empty or generic
/// ("*12", "Unlabeled 3"). A missing sample is NaN in all three coordinates of `points`
/// and has a negative residual.
///
/// Invariants kept by every constructor and reader of this crate (check them with
/// [`Trial::validate`] after changing fields by hand):
/// `points` is frames x points x 3, `residuals` and `camera_masks` are frames x points,
/// and `labels` and `descriptions` have one entry per point.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// Coordinates, frames x points x 3, in `units`; NaN = missing.
    pub points: Array3<f32>,
    /// Residual per sample, frames x points; negative = invalid (missing) sample,
    /// 0 = valid with no residual information.
    pub residuals: Array2<f32>,
    /// Camera contribution mask per sample (C3D residual word high byte), frames x points.
    pub camera_masks: Array2<u8>,
    /// Point labels, one per point.
    pub labels: Vec<String>,
    /// Point descriptions, one per point.
    pub descriptions: Vec<String>,
    /// Length unit of `points`, e.g. "mm" or "m".
    pub units: String,
    /// Point frame rate in Hz.
    pub rate: f64,
    /// Number of the first frame (1-based, as in C3D's header).
    pub first_frame: u32,
    /// Analog channels.
    pub analog: AnalogData,
    /// Events.
    pub events: Vec<Event>,
    /// The complete parameter section (C3D), or empty for formats without one.
    pub parameters: Parameters,
    /// Format-specific state for lossless write-back.
    pub extra: FormatExtra,
}

impl Trial {
    /// An empty trial of `frames` x `points`, every sample missing, at `rate` Hz, in mm,
    /// with empty labels.
    pub fn new(frames: usize, points: usize, rate: f64) -> Trial {
        Trial {
            points: Array3::from_elem((frames, points, 3), f32::NAN),
            residuals: Array2::from_elem((frames, points), -1.0),
            camera_masks: Array2::zeros((frames, points)),
            labels: vec![String::new(); points],
            descriptions: vec![String::new(); points],
            units: "mm".to_string(),
            rate,
            first_frame: 1,
            analog: AnalogData::default(),
            events: Vec::new(),
            parameters: Parameters::default(),
            extra: FormatExtra::None,
        }
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.points.shape()[0]
    }

    /// Makes point `to` of this trial a copy of point `from` of `src` (samples,
    /// residuals, camera masks, label and description). Nothing happens when either
    /// index is out of range or the trials' frame counts differ.
    pub fn copy_point(&mut self, to: usize, src: &Trial, from: usize) {
        if to >= self.n_points() || from >= src.n_points() || self.frames() != src.frames() {
            return;
        }
        self.labels[to] = src.labels.get(from).cloned().unwrap_or_default();
        self.descriptions[to] = src.descriptions.get(from).cloned().unwrap_or_default();
        self.points
            .slice_mut(ndarray::s![.., to, ..])
            .assign(&src.points.slice(ndarray::s![.., from, ..]));
        self.residuals
            .slice_mut(ndarray::s![.., to])
            .assign(&src.residuals.slice(ndarray::s![.., from]));
        self.camera_masks
            .slice_mut(ndarray::s![.., to])
            .assign(&src.camera_masks.slice(ndarray::s![.., from]));
    }

    /// The points `which` of this trial, in that order (samples, residuals, camera masks,
    /// labels and descriptions), with its units and rate; nothing else (no analog data,
    /// events or parameters, first frame 1). Indices out of range give empty points.
    pub fn select_points(&self, which: &[usize]) -> Trial {
        let mut out = Trial::new(self.frames(), which.len(), self.rate);
        out.units = self.units.clone();
        for (i, &p) in which.iter().enumerate() {
            out.copy_point(i, self, p);
        }
        out
    }

    /// The points of frames `start..end` of this trial (samples, residuals, camera masks,
    /// labels and descriptions), with its units and rate and the first frame moved by
    /// `start`; nothing else (no analog data, events or parameters). The range is clipped
    /// to the trial's frames.
    pub fn select_frames(&self, start: usize, end: usize) -> Trial {
        let end = end.min(self.frames());
        let start = start.min(end);
        let range = ndarray::s![start..end, .., ..];
        let rows = ndarray::s![start..end, ..];
        Trial {
            points: self.points.slice(range).to_owned(),
            residuals: self.residuals.slice(rows).to_owned(),
            camera_masks: self.camera_masks.slice(rows).to_owned(),
            labels: self.labels.clone(),
            descriptions: self.descriptions.clone(),
            units: self.units.clone(),
            rate: self.rate,
            first_frame: self
                .first_frame
                .saturating_add(u32::try_from(start).unwrap_or(u32::MAX)),
            analog: AnalogData::default(),
            events: Vec::new(),
            parameters: Parameters::default(),
            extra: FormatExtra::None,
        }
    }

    /// Number of points (trajectories).
    pub fn n_points(&self) -> usize {
        self.points.shape()[1]
    }

    /// The position of point `p` at frame `f`, or `None` when missing or out of range.
    pub fn point(&self, f: usize, p: usize) -> Option<[f32; 3]> {
        if f >= self.frames() || p >= self.n_points() {
            return None;
        }
        let v = [
            self.points[[f, p, 0]],
            self.points[[f, p, 1]],
            self.points[[f, p, 2]],
        ];
        if v.iter().all(|c| c.is_finite()) {
            Some(v)
        } else {
            None
        }
    }

    /// Sets point `p` at frame `f` (residual 0) or clears it (`None`: NaN, residual -1).
    /// Out-of-range indices are ignored.
    pub fn set_point(&mut self, f: usize, p: usize, v: Option<[f32; 3]>) {
        if f >= self.frames() || p >= self.n_points() {
            return;
        }
        match v {
            Some(v) => {
                for (c, x) in v.iter().enumerate() {
                    self.points[[f, p, c]] = *x;
                }
                self.residuals[[f, p]] = 0.0;
            }
            None => {
                for c in 0..3 {
                    self.points[[f, p, c]] = f32::NAN;
                }
                self.residuals[[f, p]] = -1.0;
                self.camera_masks[[f, p]] = 0;
            }
        }
    }

    /// Whether the sample of point `p` at frame `f` is a gap coded by value: a sample at
    /// exactly (0, 0, 0), or one whose camera mask has bit 7 set (the sign bit of a 16-bit
    /// residual word stored unsigned, as Vicon writes the invalid word -1 in float C3D
    /// files: 65535.0). Readers keep such samples as the file stores them so that a
    /// conversion writes them back unchanged; a real marker exactly at the lab origin
    /// is far less likely than such a gap. False for missing samples and out of range.
    pub fn is_coded_gap(&self, f: usize, p: usize) -> bool {
        match self.point(f, p) {
            Some(v) => v == [0.0; 3] || self.camera_masks[[f, p]] & 0x80 != 0,
            None => false,
        }
    }

    /// Turns every gap coded by value ([`Trial::is_coded_gap`]) into a missing sample
    /// (NaN, residual -1, camera mask 0) and returns how many there were. Labelling,
    /// evaluation, training export and the dataset analysis call it on their copy of a
    /// trial; conversions do not.
    pub fn hide_coded_gaps(&mut self) -> usize {
        let (nf, np) = (self.frames(), self.n_points());
        let mut n = 0;
        for f in 0..nf {
            for p in 0..np {
                if self.is_coded_gap(f, p) {
                    self.set_point(f, p, None);
                    n += 1;
                }
            }
        }
        n
    }

    /// The number of gaps coded by value ([`Trial::is_coded_gap`]).
    pub fn coded_gaps(&self) -> usize {
        let (nf, np) = (self.frames(), self.n_points());
        (0..nf)
            .map(|f| (0..np).filter(|&p| self.is_coded_gap(f, p)).count())
            .sum()
    }

    /// Whether point `p` has data at frame `f`.
    pub fn is_visible(&self, f: usize, p: usize) -> bool {
        self.point(f, p).is_some()
    }

    /// The runs of consecutive frames in which point `p` is visible, as `(first, last)`
    /// (inclusive, 0-based); empty when `p` is out of range.
    pub fn visible_runs(&self, p: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let nf = self.frames();
        let mut f = 0;
        while f < nf {
            if !self.is_visible(f, p) {
                f += 1;
                continue;
            }
            let a = f;
            while f < nf && self.is_visible(f, p) {
                f += 1;
            }
            out.push((a, f - 1));
        }
        out
    }

    /// The frames x points visibility matrix.
    pub fn visibility(&self) -> Array2<bool> {
        let (nf, np) = (self.frames(), self.n_points());
        Array2::from_shape_fn((nf, np), |(f, p)| {
            self.points[[f, p, 0]].is_finite()
                && self.points[[f, p, 1]].is_finite()
                && self.points[[f, p, 2]].is_finite()
        })
    }

    /// Number of visible points at each frame.
    pub fn visible_per_frame(&self) -> Vec<usize> {
        self.visibility()
            .axis_iter(Axis(0))
            .map(|row| row.iter().filter(|v| **v).count())
            .collect()
    }

    /// Index (0-based) of the first and last frame with at least one visible point, or
    /// `None` when the trial has no data.
    pub fn data_range(&self) -> Option<(usize, usize)> {
        let counts = self.visible_per_frame();
        let first = counts.iter().position(|c| *c > 0)?;
        let last = counts.iter().rposition(|c| *c > 0)?;
        Some((first, last))
    }

    /// The frames x 3 trajectory of point `p`.
    ///
    /// # Panics
    /// Panics if `p >= self.n_points()`.
    pub fn trajectory(&self, p: usize) -> ArrayView2<'_, f32> {
        self.points.index_axis(Axis(1), p)
    }

    /// Appends a point with the given label and frames x 3 data (NaN = missing).
    ///
    /// Returns the new point's index, or an error when `data` has the wrong shape.
    pub fn push_point(
        &mut self,
        label: impl Into<String>,
        data: ArrayView2<'_, f32>,
    ) -> crate::Result<usize> {
        if data.shape() != [self.frames(), 3] {
            return Err(crate::Error::invalid(
                "trial",
                format!(
                    "point data of shape {:?} pushed into a trial of {} frames",
                    data.shape(),
                    self.frames()
                ),
            ));
        }
        let p = self.n_points();
        let nf = self.frames();
        let mut pts = Array3::from_elem((nf, p + 1, 3), f32::NAN);
        pts.slice_mut(ndarray::s![.., ..p, ..]).assign(&self.points);
        pts.slice_mut(ndarray::s![.., p, ..]).assign(&data);
        let mut res = Array2::from_elem((nf, p + 1), -1.0f32);
        res.slice_mut(ndarray::s![.., ..p]).assign(&self.residuals);
        let mut cam = Array2::zeros((nf, p + 1));
        cam.slice_mut(ndarray::s![.., ..p])
            .assign(&self.camera_masks);
        for f in 0..nf {
            if data.row(f).iter().all(|v| v.is_finite()) {
                res[[f, p]] = 0.0;
            }
        }
        self.points = pts;
        self.residuals = res;
        self.camera_masks = cam;
        self.labels.push(label.into());
        self.descriptions.push(String::new());
        Ok(p)
    }

    /// Checks the shape invariants documented on [`Trial`].
    pub fn validate(&self) -> crate::Result<()> {
        let (nf, np) = (self.frames(), self.n_points());
        let bad = |what: String| Err(crate::Error::invalid("trial", what));
        if self.points.shape()[2] != 3 {
            return bad(format!(
                "points have {} coordinates",
                self.points.shape()[2]
            ));
        }
        if self.residuals.shape() != [nf, np] {
            return bad(format!("residuals shape {:?}", self.residuals.shape()));
        }
        if self.camera_masks.shape() != [nf, np] {
            return bad(format!("camera mask shape {:?}", self.camera_masks.shape()));
        }
        if self.labels.len() != np || self.descriptions.len() != np {
            return bad(format!(
                "{} labels / {} descriptions for {} points",
                self.labels.len(),
                self.descriptions.len(),
                np
            ));
        }
        let a = &self.analog;
        let nc = a.channels();
        if a.labels.len() != nc || a.units.len() != nc || a.descriptions.len() != nc {
            return bad(format!("analog metadata does not match {nc} channels"));
        }
        Ok(())
    }

    /// What the reader of the source file repaired, derived or ignored (C3D and TRC;
    /// empty for other sources).
    pub fn reader_warnings(&self) -> &[String] {
        match &self.extra {
            FormatExtra::C3d(i) => &i.warnings,
            FormatExtra::Trc(i) => &i.warnings,
            _ => &[],
        }
    }

    /// The label of point `p` without a `Subject:` prefix, or "" when out of range.
    pub fn bare_label(&self, p: usize) -> &str {
        self.labels.get(p).map(|l| bare_label(l)).unwrap_or("")
    }
}

/// A label without any `Subject:` prefix, trimmed: `"Derrick:LASI"` -> `"LASI"`.
pub fn bare_label(label: &str) -> &str {
    let l = label.trim();
    match l.rfind(':') {
        Some(i) => l[i + 1..].trim(),
        None => l,
    }
}

/// The subject prefix of one label, trimmed, without its colon: `"Derrick:LASI"` ->
/// `Some("Derrick")`; `None` for a label without one.
pub fn label_prefix(label: &str) -> Option<&str> {
    let l = label.trim();
    let p = l[..l.rfind(':')?].trim();
    (!p.is_empty()).then_some(p)
}

/// The subject prefix that every prefixed label of a trial shares (`"Male"` for
/// `Male:LFHD`, `Male:RFHD`, ...), or `None` when no label has one or the labels name
/// several subjects. Labelling writes it back in front of the labels it gives.
pub fn subject_prefix(labels: &[String]) -> Option<&str> {
    let mut prefix: Option<&str> = None;
    for l in labels {
        let Some(p) = label_prefix(l) else {
            continue;
        };
        if is_generic_label(l) {
            continue;
        }
        match prefix {
            None => prefix = Some(p),
            Some(q) if q == p => {}
            Some(_) => return None,
        }
    }
    prefix
}

/// Whether a label is generic (carries no marker identity): empty, "*12", "M003",
/// "Unlabeled 3", "Channel012", "Mk19", "100000", "Point4", "V_..." not included.
pub fn is_generic_label(label: &str) -> bool {
    let l = bare_label(label);
    if l.is_empty() {
        return true;
    }
    let lower = l.to_ascii_lowercase();
    if lower.starts_with('*') {
        return true;
    }
    if lower.chars().all(|c| c.is_ascii_digit()) {
        return true;
    }
    for prefix in [
        "unlabeled",
        "unlabelled",
        "channel",
        "point",
        "marker",
        "mk",
        "m",
        "traj",
        "track",
    ] {
        if let Some(rest) = lower.strip_prefix(prefix) {
            let rest = rest.trim_start_matches([' ', '_', '-', '#']);
            if !rest.is_empty() && rest.chars().all(|c| c.is_ascii_digit()) {
                return true;
            }
        }
    }
    false
}

#[cfg(test)]
mod tests {
    /// A frame range keeps the points, their residuals, masks and labels of those
    /// frames, moves the first frame and is clipped to the trial.
    #[test]
    fn select_frames_keeps_the_range() {
        let mut t = Trial::new(10, 2, 50.0);
        t.labels = vec!["A".into(), "B".into()];
        t.units = "m".into();
        for f in 0..10 {
            t.set_point(f, 0, Some([f as f32, 0.0, 0.0]));
            t.residuals[[f, 0]] = f as f32 / 10.0;
            t.camera_masks[[f, 0]] = f as u8;
        }
        let s = t.select_frames(4, 7);
        assert_eq!((s.frames(), s.n_points()), (3, 2));
        assert_eq!(s.point(0, 0), Some([4.0, 0.0, 0.0]));
        assert_eq!(s.point(2, 1), None);
        assert_eq!((s.residuals[[1, 0]], s.camera_masks[[2, 0]]), (0.5, 6));
        assert_eq!((s.first_frame, s.rate, s.units.as_str()), (5, 50.0, "m"));
        assert_eq!(s.labels, t.labels);
        assert_eq!(t.select_frames(8, 100).frames(), 2);
        assert_eq!(t.select_frames(12, 100).frames(), 0);
    }

    use super::*;

    #[test]
    fn subject_prefixes() {
        let l = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            subject_prefix(&l(&["Male:LFHD", "Male:RFHD", "*3"])),
            Some("Male")
        );
        assert_eq!(subject_prefix(&l(&["LFHD", "RFHD"])), None);
        assert_eq!(subject_prefix(&l(&["A:LFHD", "B:LFHD"])), None);
    }

    #[test]
    fn labels() {
        assert_eq!(bare_label("Derrick:LASI"), "LASI");
        assert_eq!(bare_label(" RKNE "), "RKNE");
        assert!(is_generic_label("*12"));
        assert!(is_generic_label("Unlabeled 3"));
        assert!(is_generic_label("Channel012"));
        assert!(is_generic_label("Mk19"));
        assert!(is_generic_label(""));
        assert!(!is_generic_label("LASI"));
        assert!(!is_generic_label("MT5"));
    }

    #[test]
    fn push_and_range() {
        let mut t = Trial::new(5, 0, 100.0);
        let mut d = ndarray::Array2::from_elem((5, 3), f32::NAN);
        d.row_mut(2).fill(1.0);
        d.row_mut(3).fill(2.0);
        let p = t.push_point("A", d.view()).unwrap();
        assert_eq!(p, 0);
        assert_eq!(t.data_range(), Some((2, 3)));
        assert_eq!(t.visible_runs(0), vec![(2, 3)]);
        assert!(t.visible_runs(5).is_empty());
        assert_eq!(t.visible_per_frame(), vec![0, 0, 1, 1, 0]);
        assert_eq!(t.residuals[[2, 0]], 0.0);
        assert_eq!(t.residuals[[0, 0]], -1.0);
        t.validate().unwrap();
        assert!(t
            .push_point("B", ndarray::Array2::zeros((4, 3)).view())
            .is_err());
    }
}
