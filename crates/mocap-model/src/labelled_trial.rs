//! The labelled trial of a [`Labelled`], produced one frame at a time
//! ([`mocap_io::Frames`]): one point per label that received a piece, one per unlabelled
//! piece, then the model outputs. It can hold far more points than the input (a long
//! trial has hundreds of unlabelled pieces), so writers stream it
//! ([`mocap_io::write_frames`]) rather than collect it ([`Labelled::to_trial`]).

use mocap_io::{FrameSamples, Frames, TrialInfo};

use crate::assign::{JoinFrames, JoinedSample, Span, Tracks};
use crate::labeler::Labelled;

/// The labelled trial of a [`Labelled`] ([`Labelled::frames`]); see
/// [`Labelled::to_trial`] for its points.
#[derive(Debug)]
pub struct LabelledTrial<'a> {
    l: &'a Labelled,
    labels: Vec<String>,
    descriptions: Vec<String>,
    /// Labels that received a piece, in marker-set order: point k is label `used[k]`.
    used: Vec<usize>,
    /// Unlabelled pieces: point `used.len() + j` is piece `unlabelled[j]`.
    unlabelled: Vec<usize>,
    spans: Vec<Span>,
}

impl<'a> LabelledTrial<'a> {
    pub(crate) fn new(l: &'a Labelled) -> LabelledTrial<'a> {
        let (tracks, rest) = (&l.parts.tracks, &l.parts.rest);
        // Pieces beyond those labelled (a caller may have pushed some) have no samples.
        let n_pieces = l.pieces.len().min(l.column.len());
        let spans: Vec<Span> = l.pieces[..n_pieces]
            .iter()
            .map(|p| Span {
                first: p.first,
                last: p.last,
            })
            .collect();
        let used: Vec<usize> = (0..l.labels.len())
            .filter(|&c| l.pieces.iter().any(|p| p.label == Some(c)))
            .collect();
        let unlabelled: Vec<usize> = (0..l.pieces.len())
            .filter(|&i| l.pieces[i].label.is_none())
            .collect();
        let n = used.len() + unlabelled.len() + rest.n_points();
        let (mut labels, mut descriptions) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for &c in &used {
            // A single subject's prefix (`Male:LFHD`) is written back as the input had it.
            labels.push(match &l.parts.prefix {
                Some(p) => format!("{p}{}", l.labels[c]),
                None => l.labels[c].clone(),
            });
            descriptions.push(
                l.pieces
                    .iter()
                    .position(|p| p.label == Some(c))
                    .and_then(|i| l.column.get(i))
                    .and_then(|&col| tracks.descriptions.get(col).cloned())
                    .unwrap_or_default(),
            );
        }
        for j in 0..unlabelled.len() {
            labels.push(format!("*{}", j + 1));
            descriptions.push(String::new());
        }
        for j in 0..rest.n_points() {
            labels.push(rest.labels.get(j).cloned().unwrap_or_default());
            descriptions.push(rest.descriptions.get(j).cloned().unwrap_or_default());
        }
        LabelledTrial {
            l,
            labels,
            descriptions,
            used,
            unlabelled,
            spans,
        }
    }
}

impl Frames for LabelledTrial<'_> {
    fn info(&self) -> TrialInfo<'_> {
        let rest = &self.l.parts.rest;
        TrialInfo {
            labels: &self.labels,
            descriptions: &self.descriptions,
            ..TrialInfo::of(rest)
        }
    }

    fn frames(&self) -> usize {
        self.l.parts.tracks.frames()
    }

    fn for_each_frame(
        &self,
        visit: &mut dyn FnMut(usize, FrameSamples<'_>) -> mocap_io::Result<()>,
    ) -> mocap_io::Result<()> {
        let (tracks, rest) = (&self.l.parts.tracks, &self.l.parts.rest);
        let column = &self.l.column[..self.spans.len()];
        let none = ndarray::Array3::<f32>::zeros((tracks.frames(), 0, 3));
        let tr = Tracks::new(tracks.points.view(), column, &self.spans)
            .unwrap_or_else(|| Tracks::dense(none.view(), &[]));
        let n_labels = self.l.labels.len();
        let mut sweep = JoinFrames::new(tr, &self.l.assignment, n_labels, self.l.ghost_policy);
        let mut joined = vec![JoinedSample::default(); n_labels];
        let n = self.labels.len();
        let (mut pts, mut res, mut cam) = (vec![0f32; 3 * n], vec![0f32; n], vec![0u8; n]);
        let k0 = self.used.len() + self.unlabelled.len();
        for f in 0..tracks.frames() {
            sweep.next_frame(&mut joined);
            pts.fill(f32::NAN);
            res.fill(-1.0);
            cam.fill(0);
            // The labels' joined trajectories, residuals and masks from the source piece.
            for (k, &c) in self.used.iter().enumerate() {
                let s = joined[c];
                let Some(&col) = s.source.and_then(|p| column.get(p)) else {
                    continue;
                };
                pts[3 * k..3 * k + 3].copy_from_slice(&s.point);
                res[k] = tracks.residuals[[f, col]];
                cam[k] = tracks.camera_masks[[f, col]];
            }
            // Each unlabelled piece as stored over its frames.
            for (j, &i) in self.unlabelled.iter().enumerate() {
                let (Some(s), Some(&col)) = (self.spans.get(i), column.get(i)) else {
                    continue;
                };
                if f < s.first || f > s.last {
                    continue;
                }
                let k = self.used.len() + j;
                for x in 0..3 {
                    pts[3 * k + x] = tracks.points[[f, col, x]];
                }
                res[k] = tracks.residuals[[f, col]];
                cam[k] = tracks.camera_masks[[f, col]];
            }
            // The model outputs, unchanged.
            for j in 0..rest.n_points() {
                let k = k0 + j;
                for x in 0..3 {
                    pts[3 * k + x] = rest.points[[f, j, x]];
                }
                res[k] = rest.residuals[[f, j]];
                cam[k] = rest.camera_masks[[f, j]];
            }
            visit(
                f,
                FrameSamples {
                    points: &pts,
                    residuals: &res,
                    camera_masks: &cam,
                },
            )?;
        }
        Ok(())
    }
}
