//! What labelling keeps of its input trial, and where it finds each piece.
//!
//! The input is split once into its markers ([`Parts::tracks`]: the points the model
//! labels, gaps coded by value hidden) and the rest ([`Parts::rest`]: the model outputs
//! stored as points, and everything that is not a point). Every piece is read in its
//! trajectory's column of the markers ([`mocap_features::find_pieces`]): no frames x
//! pieces copy of the trial is made, and an owned input with no model outputs is not
//! copied at all.

use std::borrow::Cow;

use mocap_features::Piece;
use mocap_io::Trial;
use ndarray::{Array2, Array3};

/// An input trial split for labelling.
#[derive(Debug, Clone)]
pub(crate) struct Parts {
    /// The points the model labels (input points `kept`), with their coded gaps hidden
    /// ([`Trial::hide_coded_gaps`]); labels, descriptions, units and rate as in the
    /// input, nothing else.
    pub tracks: Trial,
    /// For each point of `tracks`, its index in the input.
    pub kept: Vec<usize>,
    /// The input without the points of `tracks`: its model outputs (in the order given)
    /// with their samples as stored, and every field that is not a point.
    pub rest: Trial,
    /// The subject prefix the input's labels share, with its colon (`Male:`).
    pub prefix: Option<String>,
}

/// Splits `trial` into the points `outputs` (model outputs) and the others. An owned
/// trial without outputs becomes `tracks` in place.
pub(crate) fn split(trial: Cow<'_, Trial>, outputs: &[usize]) -> Parts {
    let prefix = mocap_io::subject_prefix(&trial.labels).map(|p| format!("{p}:"));
    let kept: Vec<usize> = (0..trial.n_points())
        .filter(|p| !outputs.contains(p))
        .collect();
    let (mut tracks, rest) = match trial {
        Cow::Owned(mut t) if outputs.is_empty() => {
            let nf = t.frames();
            let rest = Trial {
                points: Array3::from_elem((nf, 0, 3), f32::NAN),
                residuals: Array2::from_elem((nf, 0), -1.0),
                camera_masks: Array2::zeros((nf, 0)),
                labels: Vec::new(),
                descriptions: Vec::new(),
                units: t.units.clone(),
                rate: t.rate,
                first_frame: t.first_frame,
                analog: std::mem::take(&mut t.analog),
                events: std::mem::take(&mut t.events),
                parameters: std::mem::take(&mut t.parameters),
                extra: std::mem::take(&mut t.extra),
            };
            (t, rest)
        }
        t => {
            let mut rest = Trial::select_points(&t, outputs);
            rest.first_frame = t.first_frame;
            rest.analog = t.analog.clone();
            rest.events = t.events.clone();
            rest.parameters = t.parameters.clone();
            rest.extra = t.extra.clone();
            (Trial::select_points(&t, &kept), rest)
        }
    };
    tracks.hide_coded_gaps();
    Parts {
        tracks,
        kept,
        rest,
        prefix,
    }
}

/// Where the pieces of each column are: pieces come grouped by column (their `source`
/// in the trial they were found in), then by first frame, as
/// [`mocap_features::find_pieces`] gives them.
#[derive(Debug, Clone, Default)]
pub(crate) struct PieceIndex {
    /// Column `c`'s pieces are `start[c]..start[c + 1]`.
    start: Vec<usize>,
    /// Every piece's first and last frame.
    spans: Vec<(usize, usize)>,
}

impl PieceIndex {
    /// The index of `pieces` (found in a trial of `columns` points).
    pub fn new(pieces: &[Piece], columns: usize) -> PieceIndex {
        let mut start = vec![0usize; columns + 1];
        for p in pieces {
            if p.source < columns {
                start[p.source + 1] += 1;
            }
        }
        for c in 0..columns {
            start[c + 1] += start[c];
        }
        PieceIndex {
            start,
            spans: pieces.iter().map(|p| (p.first, p.last)).collect(),
        }
    }

    /// The piece of column `col` that holds frame `f`, if one does.
    pub fn at(&self, col: usize, f: usize) -> Option<usize> {
        let (a, b) = (*self.start.get(col)?, *self.start.get(col + 1)?);
        let ps = self.spans.get(a..b)?;
        let k = ps.partition_point(|s| s.0 <= f);
        let i = k.checked_sub(1)?;
        (ps[i].1 >= f).then_some(a + i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial() -> Trial {
        let mut t = Trial::new(6, 3, 100.0);
        t.labels = vec!["S:A".into(), "S:LKneeAngles".into(), "S:B".into()];
        t.descriptions = vec!["a".into(), "angle".into(), "b".into()];
        for f in 0..6 {
            t.set_point(f, 0, Some([f as f32, 1.0, 2.0]));
            t.set_point(f, 1, Some([10.0, 20.0, 30.0]));
            t.set_point(f, 2, Some([0.0, 0.0, 0.0])); // a coded gap
        }
        t.events.push(mocap_io::Event {
            label: "Foot Strike".into(),
            context: "Left".into(),
            time: 0.01,
            description: String::new(),
        });
        t
    }

    /// Borrowed or owned, with outputs or none: the markers (coded gaps hidden) and the
    /// rest (outputs as stored, the fields that are not points).
    #[test]
    fn the_input_splits_into_markers_and_the_rest() {
        let t = trial();
        let p = split(Cow::Borrowed(&t), &[1]);
        assert_eq!(p.kept, vec![0, 2]);
        assert_eq!(p.tracks.labels, vec!["S:A", "S:B"]);
        assert_eq!(p.tracks.descriptions, vec!["a", "b"]);
        assert_eq!(p.tracks.point(3, 0), Some([3.0, 1.0, 2.0]));
        assert_eq!(p.tracks.point(3, 1), None, "coded gap hidden");
        assert!(p.tracks.events.is_empty());
        assert_eq!(p.rest.labels, vec!["S:LKneeAngles"]);
        assert_eq!(p.rest.point(2, 0), Some([10.0, 20.0, 30.0]));
        assert_eq!(p.rest.events, t.events);
        assert_eq!(p.prefix.as_deref(), Some("S:"));
        let o = split(Cow::Owned(t.clone()), &[]);
        assert_eq!(o.kept, vec![0, 1, 2]);
        assert_eq!(o.tracks.n_points(), 3);
        assert_eq!(o.tracks.point(3, 2), None);
        assert_eq!((o.rest.n_points(), o.rest.frames()), (0, 6));
        assert_eq!(o.rest.events, t.events);
        assert!(o.tracks.events.is_empty());
        let b = split(Cow::Borrowed(&t), &[]);
        let same = |x: &Trial, y: &Trial| {
            x.points
                .iter()
                .zip(&y.points)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        assert!(same(&b.tracks, &o.tracks));
        assert_eq!(b.rest.events, t.events);
    }

    #[test]
    fn pieces_are_found_by_column_and_frame() {
        let piece = |source, first, last| Piece {
            source,
            first,
            last,
        };
        let pieces = [piece(0, 0, 3), piece(0, 8, 9), piece(2, 2, 5)];
        let ix = PieceIndex::new(&pieces, 3);
        assert_eq!(ix.at(0, 0), Some(0));
        assert_eq!(ix.at(0, 3), Some(0));
        assert_eq!(ix.at(0, 5), None);
        assert_eq!(ix.at(0, 9), Some(1));
        assert_eq!(ix.at(1, 4), None);
        assert_eq!(ix.at(2, 4), Some(2));
        assert_eq!(ix.at(2, 1), None);
        assert_eq!(ix.at(3, 1), None);
    }
}
