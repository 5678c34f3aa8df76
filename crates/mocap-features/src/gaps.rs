//! The one rule of which gaps a trajectory bridges: a gap of at most `max_gap` missing
//! frames between two runs of samples joins them into one piece, which preprocessing
//! fills ([`crate::preprocess::fill_gaps`]); a longer gap ends the piece
//! ([`crate::pieces::split_pieces_with_gap`]). Both read it from here, so the pieces of a
//! point are exactly the runs of its prepared samples.

/// Runs of consecutive `true` values of `x` (a sample is present), as `(first, last)`
/// inclusive index pairs, ascending.
pub fn runs(x: impl IntoIterator<Item = bool>) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    let mut n = 0;
    for (i, v) in x.into_iter().enumerate() {
        match (v, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((s, i - 1));
                start = None;
            }
            _ => {}
        }
        n = i + 1;
    }
    if let Some(s) = start {
        out.push((s, n - 1));
    }
    out
}

/// Whether a gap of `gap` missing frames between two runs is bridged (`gap <= max_gap`).
pub fn bridged(gap: usize, max_gap: usize) -> bool {
    gap <= max_gap
}

/// The pieces of one series: its runs of present samples (`x`, see [`runs`]) joined
/// across every gap that is [`bridged`], as `(first, last)` inclusive pairs, ascending.
/// Consecutive pieces are more than `max_gap` frames apart; a piece starts and ends with
/// a present sample.
pub fn piece_spans(x: impl IntoIterator<Item = bool>, max_gap: usize) -> Vec<(usize, usize)> {
    let mut merged: Vec<(usize, usize)> = Vec::new();
    for (a, b) in runs(x) {
        match merged.last_mut() {
            Some(last) if bridged(a - last.1 - 1, max_gap) => last.1 = b,
            _ => merged.push((a, b)),
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_found() {
        let v = [false, true, true, false, true, false, false, true];
        assert_eq!(runs(v), vec![(1, 2), (4, 4), (7, 7)]);
        assert_eq!(runs([true; 3]), vec![(0, 2)]);
        assert!(runs([false; 3]).is_empty());
    }

    #[test]
    fn pieces_join_runs_across_short_gaps_only() {
        // Runs 0-1, 3-3, 7-8: gaps of 1 and 3 frames.
        let v = [true, true, false, true, false, false, false, true, true];
        assert_eq!(piece_spans(v, 0), vec![(0, 1), (3, 3), (7, 8)]);
        assert_eq!(piece_spans(v, 1), vec![(0, 3), (7, 8)]);
        assert_eq!(piece_spans(v, 2), vec![(0, 3), (7, 8)]);
        assert_eq!(piece_spans(v, 3), vec![(0, 8)]);
        assert!(piece_spans([false; 4], 3).is_empty());
        assert!(bridged(3, 3) && !bridged(4, 3));
    }
}
