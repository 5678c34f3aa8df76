//! Step 9: the pieces of each label joined into one trajectory.

use ndarray::{Array2, Array3, ArrayView3};

use super::{Assignment, GhostPolicy, Span, Tracks};

/// Joined trajectories, one per label.
#[derive(Debug, Clone)]
pub struct Joined {
    /// Positions, frames x labels x 3 (NaN where no piece of the label has data).
    pub points: Array3<f32>,
    /// The piece each sample comes from (the most confident one when several), frames x
    /// labels, -1 where none.
    pub source: Array2<i64>,
}

/// Joins labelled pieces into one trajectory per label. Where several pieces of a label
/// have data in one frame (ghost pairs kept labelled), [`GhostPolicy::KeepBoth`] takes
/// the most confident piece's sample (the first piece of those as confident) and
/// [`GhostPolicy::Merge`] their mean. `points` is frames x pieces x 3 (one column per
/// piece, [`Tracks::dense`]).
pub fn join(
    points: ArrayView3<f32>,
    spans: &[Span],
    a: &Assignment,
    n_labels: usize,
    policy: GhostPolicy,
) -> Joined {
    join_tracks(&Tracks::dense(points, spans), a, n_labels, policy)
}

/// [`join`] with the pieces read through `tracks`.
pub fn join_tracks(
    tracks: &Tracks,
    a: &Assignment,
    n_labels: usize,
    policy: GhostPolicy,
) -> Joined {
    let frames = tracks.frames();
    let mut out = Array3::from_elem((frames, n_labels, 3), f32::NAN);
    let mut source = Array2::<i64>::from_elem((frames, n_labels), -1);
    let mut sweep = JoinFrames::new(*tracks, a, n_labels, policy);
    let mut row = vec![JoinedSample::default(); n_labels];
    for f in 0..frames {
        sweep.next_frame(&mut row);
        for (l, s) in row.iter().enumerate() {
            for c in 0..3 {
                out[[f, l, c]] = s.point[c];
            }
            source[[f, l]] = s.source.map_or(-1, |p| p as i64);
        }
    }
    Joined {
        points: out,
        source,
    }
}

/// One label's joined sample at one frame ([`JoinFrames`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JoinedSample {
    /// The position (NaN where no piece of the label has data).
    pub point: [f32; 3],
    /// The piece the sample comes from (the most confident one when several).
    pub source: Option<usize>,
}

impl Default for JoinedSample {
    fn default() -> Self {
        JoinedSample {
            point: [f32::NAN; 3],
            source: None,
        }
    }
}

/// [`join`] one frame at a time, frames in order: what a labelled trial is written from
/// without its frames x labels arrays (memory grows with the pieces, not the frames).
/// Frame `f`'s samples equal row `f` of [`join_tracks`].
#[derive(Debug, Clone)]
pub struct JoinFrames<'a, 't> {
    tracks: Tracks<'t>,
    a: &'a Assignment,
    policy: GhostPolicy,
    /// Per label, its pieces by first frame.
    queue: Vec<Vec<usize>>,
    /// Per label, how many of `queue` have started.
    started: Vec<usize>,
    /// Per label, the pieces over the current frame, ascending.
    active: Vec<Vec<usize>>,
    frame: usize,
}

impl<'a, 't> JoinFrames<'a, 't> {
    /// The joined trajectories of the `n_labels` labels of `a`, from frame 0.
    pub fn new(
        tracks: Tracks<'t>,
        a: &'a Assignment,
        n_labels: usize,
        policy: GhostPolicy,
    ) -> JoinFrames<'a, 't> {
        let mut queue = vec![Vec::new(); n_labels];
        for (p, span) in tracks.spans().iter().enumerate() {
            if let Some(l) = a.label.get(p).copied().flatten().filter(|&l| l < n_labels) {
                if tracks.column(p).is_some() && !span.is_empty() {
                    queue[l].push(p);
                }
            }
        }
        let spans = tracks.spans();
        for q in &mut queue {
            q.sort_by_key(|&p| (spans[p].first, p));
        }
        JoinFrames {
            tracks,
            a,
            policy,
            queue,
            started: vec![0; n_labels],
            active: vec![Vec::new(); n_labels],
            frame: 0,
        }
    }

    /// Writes the next frame's sample of every label into `out` (one per label; labels
    /// beyond `out` are skipped) and moves on. Past the last frame every sample is
    /// empty.
    pub fn next_frame(&mut self, out: &mut [JoinedSample]) {
        let f = self.frame;
        self.frame += 1;
        let spans = self.tracks.spans();
        for (l, o) in out.iter_mut().enumerate().take(self.queue.len()) {
            let (queue, active) = (&self.queue[l], &mut self.active[l]);
            active.retain(|&p| spans[p].last >= f);
            while let Some(&p) = queue.get(self.started[l]) {
                if spans[p].first > f {
                    break;
                }
                let at = active.partition_point(|&q| q < p);
                active.insert(at, p);
                self.started[l] += 1;
            }
            *o = JoinedSample::default();
            let (mut best, mut count) = (f32::NEG_INFINITY, 0u32);
            for &p in active.iter() {
                let Some(v) = self.tracks.raw(f, p) else {
                    continue;
                };
                if !v.iter().all(|x| x.is_finite()) {
                    continue;
                }
                let conf = self.a.confidence.get(p).copied().unwrap_or(f32::NAN);
                let wins = conf > best;
                if wins {
                    best = conf;
                    o.source = Some(p);
                }
                match self.policy {
                    GhostPolicy::KeepBoth | GhostPolicy::Drop => {
                        if wins {
                            o.point = v;
                        }
                    }
                    GhostPolicy::Merge => {
                        let k = count as f32;
                        for (o, &v) in o.point.iter_mut().zip(&v) {
                            *o = if k == 0.0 {
                                v
                            } else {
                                (*o * k + v) / (k + 1.0)
                            };
                        }
                        count += 1;
                    }
                }
            }
        }
    }
}
