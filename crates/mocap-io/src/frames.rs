//! A trial produced one frame at a time ([`Frames`]): what the C3D writer streams to a
//! file ([`crate::c3d::write`]) without the trial's samples in memory. A [`Trial`] is one;
//! so is a labelling's result, whose labelled trial can be far larger than its input
//! (one point per unlabelled piece).

use crate::params::Parameters;
use crate::trial::{AnalogData, Event, FormatExtra};
use crate::{Error, Result, Trial};

/// Everything about a trial but its point samples, borrowed: the fields of [`Trial`]
/// other than `points`, `residuals` and `camera_masks`, with the same meaning.
#[derive(Debug, Clone, Copy)]
pub struct TrialInfo<'a> {
    /// Point labels, one per point.
    pub labels: &'a [String],
    /// Point descriptions, one per point.
    pub descriptions: &'a [String],
    /// Length unit of the points.
    pub units: &'a str,
    /// Point frame rate in Hz.
    pub rate: f64,
    /// Number of the first frame (1-based).
    pub first_frame: u32,
    /// Analog channels.
    pub analog: &'a AnalogData,
    /// Events.
    pub events: &'a [Event],
    /// The parameter section.
    pub parameters: &'a Parameters,
    /// Format-specific state.
    pub extra: &'a FormatExtra,
}

impl<'a> TrialInfo<'a> {
    /// The fields of `trial` other than its samples.
    pub fn of(trial: &'a Trial) -> TrialInfo<'a> {
        TrialInfo {
            labels: &trial.labels,
            descriptions: &trial.descriptions,
            units: &trial.units,
            rate: trial.rate,
            first_frame: trial.first_frame,
            analog: &trial.analog,
            events: &trial.events,
            parameters: &trial.parameters,
            extra: &trial.extra,
        }
    }

    /// Number of points (labels).
    pub fn points(&self) -> usize {
        self.labels.len()
    }
}

/// One frame's samples, one entry per point: its coordinates at `points[3 i..3 i + 3]`
/// (NaN = missing), its residual (negative = missing) and its camera mask, as in
/// [`Trial`].
#[derive(Debug, Clone, Copy)]
pub struct FrameSamples<'a> {
    /// Coordinates, 3 per point.
    pub points: &'a [f32],
    /// Residual per point.
    pub residuals: &'a [f32],
    /// Camera mask per point.
    pub camera_masks: &'a [u8],
}

/// A trial whose samples come one frame at a time, in order.
pub trait Frames {
    /// The trial's fields other than its samples.
    fn info(&self) -> TrialInfo<'_>;

    /// Number of frames.
    fn frames(&self) -> usize;

    /// Calls `visit` with every frame's index and samples, frames in order (each call's
    /// slices hold `info().points()` entries), and stops at its first error, which it
    /// returns. A source may be visited any number of times and gives the same samples
    /// each time.
    fn for_each_frame(
        &self,
        visit: &mut dyn FnMut(usize, FrameSamples<'_>) -> Result<()>,
    ) -> Result<()>;
}

impl Frames for Trial {
    fn info(&self) -> TrialInfo<'_> {
        TrialInfo::of(self)
    }

    fn frames(&self) -> usize {
        Trial::frames(self)
    }

    fn for_each_frame(
        &self,
        visit: &mut dyn FnMut(usize, FrameSamples<'_>) -> Result<()>,
    ) -> Result<()> {
        self.validate()?;
        let np = self.n_points();
        // Contiguous views (copies only when a caller built non-standard-layout arrays).
        let pts = self.points.as_standard_layout();
        let res = self.residuals.as_standard_layout();
        let cam = self.camera_masks.as_standard_layout();
        let (Some(pts), Some(res), Some(cam)) = (pts.as_slice(), res.as_slice(), cam.as_slice())
        else {
            return Err(Error::invalid("trial", "samples not contiguous"));
        };
        for f in 0..Trial::frames(self) {
            visit(
                f,
                FrameSamples {
                    points: &pts[f * np * 3..(f + 1) * np * 3],
                    residuals: &res[f * np..(f + 1) * np],
                    camera_masks: &cam[f * np..(f + 1) * np],
                },
            )?;
        }
        Ok(())
    }
}

impl Trial {
    /// The trial `src` gives: its samples collected frame by frame, its other fields
    /// cloned. Fails when a frame's samples are not one per point.
    pub fn from_frames(src: &(impl Frames + ?Sized)) -> Result<Trial> {
        let info = src.info();
        let (nf, np) = (src.frames(), info.points());
        let mut t = Trial::new(nf, np, info.rate);
        t.labels = info.labels.to_vec();
        t.descriptions = info.descriptions.to_vec();
        t.units = info.units.to_string();
        t.first_frame = info.first_frame;
        t.analog = info.analog.clone();
        t.events = info.events.to_vec();
        t.parameters = info.parameters.clone();
        t.extra = info.extra.clone();
        src.for_each_frame(&mut |f, s| {
            check_frame(f, nf, np, &s)?;
            for p in 0..np {
                for c in 0..3 {
                    t.points[[f, p, c]] = s.points[3 * p + c];
                }
                t.residuals[[f, p]] = s.residuals[p];
                t.camera_masks[[f, p]] = s.camera_masks[p];
            }
            Ok(())
        })?;
        Ok(t)
    }
}

/// Checks that frame `f` of a source of `nf` frames holds one sample per point.
pub(crate) fn check_frame(f: usize, nf: usize, np: usize, s: &FrameSamples<'_>) -> Result<()> {
    if f >= nf || s.points.len() != 3 * np || s.residuals.len() != np || s.camera_masks.len() != np
    {
        return Err(Error::invalid(
            "trial",
            format!(
                "frame {f} of {nf}: {} coordinates, {} residuals, {} camera masks for {np} points",
                s.points.len(),
                s.residuals.len(),
                s.camera_masks.len()
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trial read frame by frame and collected again is the same trial.
    #[test]
    fn a_trial_round_trips_through_its_frames() {
        let mut t = Trial::new(4, 2, 50.0);
        t.labels = vec!["A".into(), "B".into()];
        t.set_point(1, 0, Some([1.0, 2.0, 3.0]));
        t.set_point(3, 1, Some([4.0, 5.0, 6.0]));
        t.camera_masks[[3, 1]] = 7;
        t.events.push(Event {
            label: "Foot Strike".into(),
            context: "Left".into(),
            time: 0.02,
            description: String::new(),
        });
        let u = Trial::from_frames(&t).unwrap();
        assert_eq!(u.point(1, 0), Some([1.0, 2.0, 3.0]));
        assert_eq!(u.point(3, 1), Some([4.0, 5.0, 6.0]));
        assert_eq!(u.point(0, 0), None);
        assert_eq!(u.residuals, t.residuals);
        assert_eq!(u.camera_masks, t.camera_masks);
        assert_eq!((u.labels, u.events, u.rate), (t.labels, t.events, t.rate));
    }

    /// A source whose frames do not match its labels is an error, not a panic.
    #[test]
    fn a_frame_of_the_wrong_size_is_an_error() {
        struct Short(Trial);
        impl Frames for Short {
            fn info(&self) -> TrialInfo<'_> {
                TrialInfo::of(&self.0)
            }
            fn frames(&self) -> usize {
                2
            }
            fn for_each_frame(
                &self,
                visit: &mut dyn FnMut(usize, FrameSamples<'_>) -> Result<()>,
            ) -> Result<()> {
                visit(
                    0,
                    FrameSamples {
                        points: &[0.0; 3],
                        residuals: &[0.0],
                        camera_masks: &[0],
                    },
                )
            }
        }
        let t = Trial::new(2, 2, 100.0);
        assert!(Trial::from_frames(&Short(t)).is_err());
    }
}
