//! Which windows the network runs on, and when: subsets of a trial's labelling windows
//! as ascending index lists, and the first pass over still frames.

use crate::assign::WindowRef;

/// The window references and probability rows (`classes` wide) of the windows `which`.
pub(super) fn subset(
    which: &[usize],
    refs: &[WindowRef],
    probs: &[f32],
    classes: usize,
) -> (Vec<WindowRef>, Vec<f32>) {
    if which.len() == refs.len() {
        return (refs.to_vec(), probs.to_vec());
    }
    let mut rows = Vec::with_capacity(which.len() * classes);
    for &i in which {
        rows.extend_from_slice(&probs[i * classes..(i + 1) * classes]);
    }
    (which.iter().map(|&i| refs[i]).collect(), rows)
}

/// The sorted union of two ascending index lists.
pub(super) fn union(a: &[usize], b: &[usize]) -> Vec<usize> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let next = match (a.get(i), b.get(j)) {
            (Some(&x), Some(&y)) if x == y => {
                i += 1;
                j += 1;
                x
            }
            (Some(&x), Some(&y)) if x < y => {
                i += 1;
                x
            }
            (Some(_), Some(&y)) => {
                j += 1;
                y
            }
            (Some(&x), None) => {
                i += 1;
                x
            }
            (None, Some(&y)) => {
                j += 1;
                y
            }
            (None, None) => break,
        };
        out.push(next);
    }
    out
}

/// Which frames have no direction of motion, when some have none.
pub(super) fn still_frames(body: &mocap_features::body::BodyFrame) -> Option<Vec<bool>> {
    let m: Vec<bool> = (0..body.motion.len()).map(|f| body.is_still(f)).collect();
    m.iter().any(|&x| x).then_some(m)
}

/// Whether window `w` covers a frame that `mask` marks.
pub(super) fn touches(mask: &[bool], w: &WindowRef) -> bool {
    mask[w.first..=w.last].iter().any(|&x| x)
}

/// The windows of the first pass, ascending: every window of moving frames, and of each
/// piece's windows over still frames the first and then one in `stride`
/// ([`crate::settings::StillSettings::first_pass_stride`]; windows come grouped by piece).
pub(super) fn first_pass_windows(wins: &[WindowRef], still: &[bool], stride: usize) -> Vec<usize> {
    let (mut piece, mut k) = (usize::MAX, 0usize);
    (0..wins.len())
        .filter(|&i| {
            let w = &wins[i];
            if !touches(still, w) {
                return true;
            }
            if w.piece != piece {
                (piece, k) = (w.piece, 0);
            }
            k += 1;
            (k - 1) % stride.max(1) == 0
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two pieces of 20 windows each over frames 0-199; frames 50-199 are still. The
    /// first pass keeps every window over moving frames, and of each piece's still
    /// windows the first and every eighth after it.
    #[test]
    fn the_first_pass_samples_still_windows_per_piece() {
        let still: Vec<bool> = (0..200).map(|f| f >= 50).collect();
        let wins: Vec<WindowRef> = (0..2)
            .flat_map(|p| {
                (0..20).map(move |k| WindowRef {
                    piece: p,
                    first: 10 * k,
                    last: 10 * k + 9,
                })
            })
            .collect();
        let first = first_pass_windows(&wins, &still, 8);
        // Moving: windows 0-4 of each piece (frames 0-49); still: 5, 13 of piece 0 and
        // 25, 33 of piece 1 (the 1st and 9th still window of each).
        assert_eq!(
            first,
            vec![0, 1, 2, 3, 4, 5, 13, 20, 21, 22, 23, 24, 25, 33]
        );
        assert!(touches(&still, &wins[5]) && !touches(&still, &wins[4]));
        assert_eq!(
            still_frames(&mocap_features::body::BodyFrame {
                up_axis: 2,
                up_sign: 1.0,
                forward: vec![[1.0, 0.0, 0.0]; 3],
                moving: true,
                floor: 0.0,
                floors: vec![0.0; 3],
                motion: vec![[1.0, 0.0, 0.0]; 3],
            }),
            None
        );
    }
}
