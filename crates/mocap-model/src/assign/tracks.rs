//! The pieces' samples, read through the columns of the trial that holds them.

use ndarray::ArrayView3;

use super::Span;

/// The samples of every piece: piece `p` is column `column[p]` of `points` (frames x
/// columns x 3, NaN = missing) over its span `spans[p]`, and has no sample outside it.
/// The pieces of one trajectory share its column ([`mocap_features::find_pieces`]), so
/// a trial's pieces need no frames x pieces array; [`Tracks::dense`] reads an array with
/// one column per piece.
#[derive(Debug, Clone, Copy)]
pub struct Tracks<'a> {
    points: ArrayView3<'a, f32>,
    column: Option<&'a [usize]>,
    spans: &'a [Span],
}

impl<'a> Tracks<'a> {
    /// Piece `p` in column `column[p]` of `points`. `None` when `column` and `spans` differ
    /// in length, `points` is not frames x columns x 3, or a column is out of range.
    pub fn new(
        points: ArrayView3<'a, f32>,
        column: &'a [usize],
        spans: &'a [Span],
    ) -> Option<Tracks<'a>> {
        let cols = points.shape()[1];
        let ok = column.len() == spans.len()
            && points.shape()[2] == 3
            && column.iter().all(|&c| c < cols);
        ok.then_some(Tracks {
            points,
            column: Some(column),
            spans,
        })
    }

    /// Piece `p` in column `p` of `points` (frames x pieces x 3, the split trial); a piece
    /// beyond the array's columns has no sample.
    pub fn dense(points: ArrayView3<'a, f32>, spans: &'a [Span]) -> Tracks<'a> {
        Tracks {
            points,
            column: None,
            spans,
        }
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.points.shape()[0]
    }

    /// Number of pieces.
    pub fn pieces(&self) -> usize {
        self.spans.len()
    }

    /// The pieces' spans.
    pub fn spans(&self) -> &'a [Span] {
        self.spans
    }

    /// The column holding piece `p`, when it has one in range.
    pub fn column(&self, p: usize) -> Option<usize> {
        let c = match self.column {
            Some(cols) => *cols.get(p)?,
            None => p,
        };
        (c < self.points.shape()[1] && self.points.shape()[2] == 3).then_some(c)
    }

    /// The stored sample of piece `p` at frame `f` as it is (a coordinate may be NaN),
    /// or `None` outside the piece's span or the array.
    pub fn raw(&self, f: usize, p: usize) -> Option<[f32; 3]> {
        let s = self.spans.get(p)?;
        if f < s.first || f > s.last || f >= self.frames() {
            return None;
        }
        let c = self.column(p)?;
        Some([
            self.points[[f, c, 0]],
            self.points[[f, c, 1]],
            self.points[[f, c, 2]],
        ])
    }

    /// The point of piece `p` at frame `f`, when it has a finite one there.
    pub fn get(&self, f: usize, p: usize) -> Option<[f64; 3]> {
        let v = self.raw(f, p)?;
        v.iter()
            .all(|x| x.is_finite())
            .then(|| [v[0] as f64, v[1] as f64, v[2] as f64])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array3;

    /// Two pieces in one column read only inside their spans; a dense array reads piece
    /// p from column p.
    #[test]
    fn pieces_read_through_their_columns() {
        let mut pts = Array3::from_elem((10, 2, 3), f32::NAN);
        for f in 0..10 {
            pts[[f, 0, 0]] = f as f32;
            pts[[f, 0, 1]] = 0.0;
            pts[[f, 0, 2]] = 0.0;
        }
        let spans = [Span { first: 0, last: 3 }, Span { first: 6, last: 9 }];
        let column = [0, 0];
        let t = Tracks::new(pts.view(), &column, &spans).unwrap();
        assert_eq!(t.get(2, 0), Some([2.0, 0.0, 0.0]));
        assert_eq!(t.get(5, 0), None, "outside the span");
        assert_eq!(t.get(5, 1), None);
        assert_eq!(t.get(7, 1), Some([7.0, 0.0, 0.0]));
        assert_eq!(t.get(7, 2), None, "no such piece");
        assert!(Tracks::new(pts.view(), &[0, 2], &spans).is_none());
        assert!(Tracks::new(pts.view(), &[0], &spans).is_none());
        let d = Tracks::dense(pts.view(), &spans);
        assert_eq!(d.get(2, 0), Some([2.0, 0.0, 0.0]));
        assert_eq!(d.get(7, 1), None, "column 1 is empty");
        assert_eq!(d.raw(7, 1).map(|v| v[0].is_nan()), Some(true));
        assert_eq!((d.frames(), d.pieces()), (10, 2));
    }
}
