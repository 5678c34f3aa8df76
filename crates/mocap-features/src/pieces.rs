//! Splitting trajectories into pieces at their gaps: how the raw output of a tracker
//! looks (every continuous run is an unidentified trajectory), used by inference and by
//! the evaluation protocol.

use mocap_io::Trial;

use crate::gaps::piece_spans;

/// One piece of a trajectory: point `source` of the input trial over frames
/// `first..=last` (inclusive, 0-based frame indices of the trial).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Piece {
    /// Index of the point in the input trial.
    pub source: usize,
    /// First frame of the piece.
    pub first: usize,
    /// Last frame of the piece (inclusive).
    pub last: usize,
}

impl Piece {
    /// Number of frames the piece spans.
    pub fn len(&self) -> usize {
        self.last + 1 - self.first
    }

    /// Always false (a piece has at least one frame).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// Splits every trajectory at every gap (any missing frame ends a piece), keeping the
/// source index. Equals [`split_pieces_with_gap`] with `max_gap = 0`.
pub fn split_pieces(trial: &Trial) -> (Trial, Vec<Piece>) {
    split_pieces_with_gap(trial, 0)
}

/// The pieces of every trajectory of `trial`: each point's samples cut at its gaps longer
/// than `max_gap` frames ([`crate::gaps::piece_spans`]; shorter gaps stay inside a
/// piece), ordered by source point, then by first frame. The pieces of one point never
/// share a frame and are more than `max_gap` frames apart, so after
/// [`crate::preprocess::prepare`] (which fills exactly the gaps inside pieces) each piece
/// is one continuous run of its point's prepared samples. This is the order of
/// [`split_pieces_with_gap`]'s points.
pub fn find_pieces(trial: &Trial, max_gap: usize) -> Vec<Piece> {
    let nf = trial.frames();
    let mut pieces = Vec::new();
    for p in 0..trial.n_points() {
        let spans = piece_spans((0..nf).map(|f| trial.is_visible(f, p)), max_gap);
        pieces.extend(spans.into_iter().map(|(first, last)| Piece {
            source: p,
            first,
            last,
        }));
    }
    pieces
}

/// Splits every trajectory at its gaps longer than `max_gap` frames;
/// shorter gaps stay inside a piece (as NaN samples, which [`crate::preprocess::prepare`]
/// then fills). The pieces are those of [`find_pieces`].
///
/// Returns a trial of the same frames with one point per piece (data only inside the
/// piece; label = the source label, `#k` appended for the k-th piece of a source with
/// several pieces, descriptions, residuals and camera masks copied) and the pieces in
/// the same order: by source point, then by first frame. It holds frames x pieces
/// samples; labelling reads the pieces in their source points instead.
pub fn split_pieces_with_gap(trial: &Trial, max_gap: usize) -> (Trial, Vec<Piece>) {
    let nf = trial.frames();
    let pieces = find_pieces(trial, max_gap);
    let mut out = Trial::new(nf, pieces.len(), trial.rate);
    out.units = trial.units.clone();
    out.first_frame = trial.first_frame;
    out.analog = trial.analog.clone();
    out.events = trial.events.clone();
    out.parameters = trial.parameters.clone();
    let mut per_source = vec![0usize; trial.n_points()];
    for pc in &pieces {
        per_source[pc.source] += 1;
    }
    let mut k = 0usize;
    for (i, pc) in pieces.iter().enumerate() {
        // Pieces are grouped by source: k counts within the current source.
        if i > 0 && pieces[i - 1].source != pc.source {
            k = 0;
        }
        let count = per_source[pc.source];
        let label = trial.labels.get(pc.source).cloned().unwrap_or_default();
        out.labels[i] = if count > 1 {
            format!("{label}#{}", k + 1)
        } else {
            label
        };
        k += 1;
        out.descriptions[i] = trial
            .descriptions
            .get(pc.source)
            .cloned()
            .unwrap_or_default();
        for f in pc.first..=pc.last {
            for c in 0..3 {
                out.points[[f, i, c]] = trial.points[[f, pc.source, c]];
            }
            out.residuals[[f, i]] = trial.residuals[[f, pc.source]];
            out.camera_masks[[f, i]] = trial.camera_masks[[f, pc.source]];
        }
    }
    (out, pieces)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_at_gaps() {
        let mut t = Trial::new(10, 2, 100.0);
        t.labels = vec!["A".into(), "B".into()];
        for f in [0, 1, 2, 4, 5, 9] {
            t.set_point(f, 0, Some([f as f32, 0.0, 0.0]));
        }
        for f in 3..7 {
            t.set_point(f, 1, Some([0.0, f as f32, 0.0]));
        }
        let (s, p) = split_pieces(&t);
        assert_eq!(
            p,
            vec![
                Piece {
                    source: 0,
                    first: 0,
                    last: 2
                },
                Piece {
                    source: 0,
                    first: 4,
                    last: 5
                },
                Piece {
                    source: 0,
                    first: 9,
                    last: 9
                },
                Piece {
                    source: 1,
                    first: 3,
                    last: 6
                },
            ]
        );
        assert_eq!(s.n_points(), 4);
        assert_eq!(s.labels, vec!["A#1", "A#2", "A#3", "B"]);
        assert_eq!(s.point(4, 1), Some([4.0, 0.0, 0.0]));
        assert_eq!(s.point(2, 1), None);
        assert_eq!(s.point(9, 2), Some([9.0, 0.0, 0.0]));
        assert_eq!(p[3].len(), 4);
        s.validate().unwrap();
        let (s2, p2) = split_pieces_with_gap(&t, 1);
        assert_eq!(
            p2[0],
            Piece {
                source: 0,
                first: 0,
                last: 5
            }
        );
        assert_eq!(p2.len(), 3);
        assert_eq!(
            s2.point(3, 0),
            None,
            "the short gap stays NaN inside the piece"
        );
    }
}
