//! Preprocessing (thesis 5.3.1, 5.3.10): unit conversion to metres, linear interpolation
//! of short interior gaps, and a zero-phase Butterworth low-pass per continuous run of
//! samples. [`prepare`] turns a [`Trial`] into a [`Prepared`] trial that windows and
//! features read.
//!
//! # Filtering rules
//! - The design equals `scipy.signal.butter(order, cutoff / (rate / 2))` and the
//!   application equals `scipy.signal.filtfilt(b, a, x, padtype="odd")` (initial
//!   conditions from `lfilter_zi`, pad length `3 * (order + 1)`), applied separately to
//!   each coordinate of each continuous run of samples (after gap filling), because
//!   filtfilt cannot run across missing data.
//! - A run not longer than the default pad length is filtered with the pad length
//!   reduced to `len - 1` (the largest scipy accepts; equals scipy's
//!   `filtfilt(..., padlen=len - 1)`). A run of one sample has no pad and comes out
//!   unchanged (the filter has unit DC gain and starts in its steady state).
//! - A cut-off at or above the Nyquist frequency, a non-positive or non-finite cut-off
//!   or rate, or an order of 0 leaves the data unfiltered (nothing to remove, or no way
//!   to design the filter). [`FeatureConfig::validate`] reports bad settings to callers
//!   that want an error instead.

use mocap_io::Trial;
use ndarray::Array3;

use crate::body::BodyFrame;
use crate::config::FeatureConfig;

pub use crate::butter::{butter_lowpass, FiltScratch, Iir};
pub use crate::gaps::runs;

/// A preprocessed trial: positions in metres (f64), NaN = missing, gaps filled and
/// filtered; what windows and features are computed from.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// Positions in metres, frames x points x 3 (standard layout), NaN = missing.
    pub points: Array3<f64>,
    /// Frame rate in Hz, as in the trial.
    pub rate: f64,
    /// Point labels, as in the trial.
    pub labels: Vec<String>,
    /// Metres per unit of the source trial (0.001 for mm).
    pub unit_scale: f64,
    /// Body-aligned frame per frame (variants of the body frame only, [`crate::Variant::uses_body_frame`]).
    pub body: Option<BodyFrame>,
}

impl Prepared {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.points.shape()[0]
    }

    /// Number of points.
    pub fn n_points(&self) -> usize {
        self.points.shape()[1]
    }

    /// Position of point `p` at frame `f` in metres, or `None` when missing / out of range.
    pub fn pos(&self, f: usize, p: usize) -> Option<[f64; 3]> {
        if f >= self.frames() || p >= self.n_points() {
            return None;
        }
        let v = [
            self.points[[f, p, 0]],
            self.points[[f, p, 1]],
            self.points[[f, p, 2]],
        ];
        if v[0].is_finite() {
            Some(v)
        } else {
            None
        }
    }
}

/// Metres per unit for a C3D/TRC unit string ("mm", "cm", "m", ...); unknown or empty
/// units are taken as millimetres (what nearly every optical system writes).
pub fn unit_scale(units: &str) -> f64 {
    match units.trim().to_ascii_lowercase().as_str() {
        "m" | "meter" | "meters" | "metre" | "metres" => 1.0,
        "dm" => 0.1,
        "cm" => 0.01,
        "in" | "inch" | "inches" => 0.0254,
        _ => 0.001,
    }
}

/// Linearly interpolates the interior gaps of at most `max_gap` missing samples of one
/// coordinate series in place (NaN = missing): the gaps inside the series' pieces
/// ([`crate::gaps::piece_spans`], the rule that also splits trajectories into pieces).
/// Leading and trailing gaps and longer gaps stay NaN.
pub fn fill_gaps(x: &mut [f64], max_gap: usize) {
    for (first, last) in crate::gaps::piece_spans(x.iter().map(|v| v.is_finite()), max_gap) {
        let mut l = first;
        for i in first + 1..=last {
            if !x[i].is_finite() {
                continue;
            }
            if i - l > 1 {
                let (a, b) = (x[l], x[i]);
                let span = (i - l) as f64;
                for (j, v) in x.iter_mut().enumerate().take(i).skip(l + 1) {
                    let t = (j - l) as f64 / span;
                    *v = a + (b - a) * t;
                }
            }
            l = i;
        }
    }
}

/// The filter a config asks for at `rate`, or `None` when the data stays unfiltered
/// (filter disabled, cut-off at or above Nyquist, bad cut-off or rate).
pub fn filter_for(cfg: &FeatureConfig, rate: f64) -> Option<Iir> {
    if !(cfg.filter.enabled && rate.is_finite() && rate > 0.0) {
        return None;
    }
    let wn = cfg.filter.cutoff_hz / (rate / 2.0);
    if !(wn.is_finite() && wn > 0.0 && wn < 1.0) {
        return None;
    }
    butter_lowpass(cfg.filter.order, wn)
}

/// Preprocesses a trial: converts to metres (f64), marks a sample missing when any
/// coordinate is not finite, fills interior gaps of at most `cfg.max_gap` frames
/// linearly, low-pass filters every continuous run (see the module docs), and computes
/// the body-aligned frame when `cfg.variant` uses it ([`crate::Variant::uses_body_frame`]). Never panics.
pub fn prepare(trial: &Trial, cfg: &FeatureConfig) -> Prepared {
    let scale = unit_scale(&trial.units);
    let (nf, np) = (trial.frames(), trial.n_points());
    let mut pts = Array3::<f64>::from_elem((nf, np, 3), f64::NAN);
    for f in 0..nf {
        for p in 0..np {
            let v = [
                trial.points[[f, p, 0]],
                trial.points[[f, p, 1]],
                trial.points[[f, p, 2]],
            ];
            if v.iter().all(|c| c.is_finite()) {
                for c in 0..3 {
                    pts[[f, p, c]] = v[c] as f64 * scale;
                }
            }
        }
    }
    let iir = filter_for(cfg, trial.rate);
    let mut scratch = iir.as_ref().map(FiltScratch::new);
    let mut col = vec![0.0f64; nf];
    for p in 0..np {
        for c in 0..3 {
            for (f, v) in col.iter_mut().enumerate() {
                *v = pts[[f, p, c]];
            }
            fill_gaps(&mut col, cfg.max_gap);
            if let (Some(iir), Some(s)) = (&iir, scratch.as_mut()) {
                for (a, b) in runs(col.iter().map(|v| v.is_finite())) {
                    iir.filtfilt_in_place(&mut col[a..=b], iir.default_padlen(), s);
                }
            }
            for (f, v) in col.iter().enumerate() {
                pts[[f, p, c]] = *v;
            }
        }
    }
    let body = cfg
        .variant
        .uses_body_frame()
        .then(|| BodyFrame::detect(&pts, trial.rate, cfg));
    Prepared {
        points: pts,
        rate: trial.rate,
        labels: trial.labels.clone(),
        unit_scale: scale,
        body,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gap_fill() {
        let n = f64::NAN;
        let mut x = vec![n, 1.0, n, n, 4.0, n, n, n, n, 9.0, n];
        fill_gaps(&mut x, 3);
        assert!(x[0].is_nan() && x[10].is_nan());
        assert_eq!(&x[1..5], &[1.0, 2.0, 3.0, 4.0]);
        assert!(x[5..9].iter().all(|v| v.is_nan()), "gap of 4 stays");
        let mut y = vec![0.0, n, n, n, n, 5.0];
        fill_gaps(&mut y, 4);
        assert_eq!(y, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        let mut z = vec![0.0, n, 2.0];
        fill_gaps(&mut z, 0);
        assert!(z[1].is_nan());
    }

    #[test]
    fn prepare_fills_filters_and_converts() {
        let mut t = Trial::new(200, 2, 100.0);
        for f in 0..200 {
            let x = 1000.0 * (f as f32 * 0.05).sin();
            t.set_point(f, 0, Some([x, 0.0, 500.0]));
            if !(50..52).contains(&f) && !(100..110).contains(&f) {
                t.set_point(f, 1, Some([x + 100.0, 10.0, 500.0]));
            }
        }
        let cfg = FeatureConfig::default();
        let p = prepare(&t, &cfg);
        assert_eq!(p.unit_scale, 0.001);
        assert!(p.pos(50, 1).is_some(), "2-frame gap filled");
        assert!(p.pos(105, 1).is_none(), "10-frame gap kept");
        // z constant 0.5 m stays 0.5 after filtering.
        assert!((p.points[[10, 0, 2]] - 0.5).abs() < 1e-9);
        // Low-pass keeps a 0.8 Hz sine nearly intact.
        let raw = (20.0f64 * 0.05).sin();
        assert!((p.points[[20, 0, 0]] - raw).abs() < 0.01);
        // Cut-off above Nyquist: unfiltered.
        let mut c2 = cfg.clone();
        c2.filter.cutoff_hz = 60.0;
        let q = prepare(&t, &c2);
        assert_eq!(q.points[[20, 0, 0]], (t.points[[20, 0, 0]] as f64) * 0.001);
    }
}
