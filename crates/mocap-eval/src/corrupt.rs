//! Turning a labelled trial into a shuffled, unlabelled, optionally corrupted one.

use mocap_io::markerset::MarkerSet;
use mocap_io::{is_generic_label, Trial};
use ndarray::Array2;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Corruption added on top of the truth trial's own gaps.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Corruption {
    /// Mean number of markers occluded at any frame by added occlusions. Occlusions are
    /// gaps of 3 to 40 frames (geometric, mean about 12), placed at random markers and
    /// frames until the expected number of occluded markers per frame is reached.
    pub occlusions: f64,
    /// Mean number of ghost markers present at any frame. A ghost follows a real marker at
    /// an offset of 5-25 mm with its own 1 mm jitter, for 5 to 40 frames.
    pub ghosts: f64,
    /// Standard deviation of added Gaussian noise per coordinate, in mm (0 = none).
    pub noise_mm: f64,
    /// Seed of every random choice (the shuffle included).
    pub seed: u64,
    /// Pieces share points: several pieces of one subject go into one point of the case,
    /// at least this many missing frames apart (more than the labeller's gap fill, so
    /// that it finds them as pieces of their own). 0 gives every piece its own point, the
    /// case's memory then growing with frames x pieces.
    #[serde(default)]
    pub pack_gap: usize,
    /// Markers outside the set added on the body: each fixed to three of the truth's set
    /// markers that move as one segment ([`crate::extras`]), seen wherever they are.
    #[serde(default)]
    pub extras: usize,
}

impl Default for Corruption {
    fn default() -> Self {
        Corruption {
            occlusions: 0.0,
            ghosts: 0.0,
            noise_mm: 0.0,
            seed: 0,
            pack_gap: 0,
            extras: 0,
        }
    }
}

/// What a piece of the prepared trial truly is.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PieceTruth {
    /// Class index of the true marker in the marker set, or `None` for a ghost, an
    /// extraneous marker or a marker whose label the set does not know.
    pub class: Option<usize>,
    /// Index of the point of the truth trial the piece comes from (`None` for an added
    /// ghost).
    pub source: Option<usize>,
    /// First frame (inclusive) of the piece.
    pub first: usize,
    /// Last frame (inclusive) of the piece.
    pub last: usize,
}

/// A prepared evaluation case: the unlabelled trial to label, and the truth per piece.
#[derive(Debug, Clone)]
pub struct EvalCase {
    /// The unlabelled, shuffled trial: generic labels `*0`, `*1`, ...; one point per piece,
    /// or, with [`Corruption::pack_gap`], several pieces per point.
    pub trial: Trial,
    /// Truth for each piece.
    pub truth: Vec<PieceTruth>,
    /// Per point of `trial`, the pieces it holds (indices in `truth`), by first frame.
    pub points: Vec<Vec<usize>>,
}

impl EvalCase {
    /// The truth of the piece of point `point` that holds frame `frame`.
    pub fn truth_at(&self, point: usize, frame: usize) -> Option<&PieceTruth> {
        let ps = self.points.get(point)?;
        let k = ps.partition_point(|&i| self.truth[i].first <= frame);
        let t = &self.truth[ps[k.checked_sub(1)?]];
        (t.last >= frame).then_some(t)
    }
}

/// A point of a packed case: the group (subject) of its runs, and their (first, last)
/// frames, sorted.
struct PackedPoint {
    group: Option<usize>,
    runs: Vec<(usize, usize)>,
}

/// The point of the case each run goes into: its own (`gap` 0), or the first point of its
/// group (subject) where it keeps `gap` missing frames from the runs already there.
fn pack(spans: &[(usize, usize, Option<usize>)], gap: usize) -> (Vec<usize>, usize) {
    if gap == 0 {
        return ((0..spans.len()).collect(), spans.len());
    }
    let mut points: Vec<PackedPoint> = Vec::new();
    let mut at = Vec::with_capacity(spans.len());
    for &(first, last, group) in spans {
        let fits = |runs: &Vec<(usize, usize)>| {
            let k = runs.partition_point(|r| r.0 <= first);
            let before = k.checked_sub(1).map(|j| runs[j]);
            let after = runs.get(k);
            before.is_none_or(|b| b.1 + gap < first) && after.is_none_or(|a| last + gap < a.0)
        };
        let i = match points
            .iter()
            .position(|p| p.group == group && fits(&p.runs))
        {
            Some(i) => i,
            None => {
                points.push(PackedPoint {
                    group,
                    runs: Vec::new(),
                });
                points.len() - 1
            }
        };
        let runs = &mut points[i].runs;
        let k = runs.partition_point(|r| r.0 <= first);
        runs.insert(k, (first, last));
        at.push(i);
    }
    let n = points.len();
    (at, n)
}

fn geometric(rng: &mut ChaCha8Rng, mean: f64, lo: usize, hi: usize) -> usize {
    let p = 1.0 / mean.max(1.0);
    let mut n = lo;
    while n < hi && !rng.random_bool(p) {
        n += 1;
    }
    n
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller; both uniforms in (0, 1].
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Builds the evaluation case of `truth` for `set` (see the crate documentation).
///
/// Points whose labels the set does not know (or generic labels) are kept as extraneous
/// trajectories. The unit of `noise_mm` and of the ghost offsets follows the trial's
/// units (metres are handled by scaling).
pub fn prepare(truth: &Trial, set: &MarkerSet, c: &Corruption) -> EvalCase {
    let mut rng = ChaCha8Rng::seed_from_u64(c.seed);
    let nf = truth.frames();
    let np = truth.n_points();
    let mm = if truth.units.trim().eq_ignore_ascii_case("m") {
        0.001
    } else if truth.units.trim().eq_ignore_ascii_case("cm") {
        0.1
    } else {
        1.0
    };
    // Visibility and positions in f64, with class of every source point. Gaps coded by
    // value ((0,0,0), Vicon's unsigned -1 word) are gaps, as the labeller reads them.
    let mut vis: Array2<bool> = truth.visibility();
    for ((f, p), v) in vis.indexed_iter_mut() {
        if *v && truth.is_coded_gap(f, p) {
            *v = false;
        }
    }
    let classes: Vec<Option<usize>> = truth
        .labels
        .iter()
        .map(|l| {
            if is_generic_label(l) {
                None
            } else {
                set.index_of(l)
            }
        })
        .collect();

    // Added occlusions.
    if c.occlusions > 0.0 && nf > 0 && np > 0 {
        let mean_len = 12.0;
        let events = (c.occlusions * nf as f64 / mean_len).round() as usize;
        for _ in 0..events {
            let p = rng.random_range(0..np);
            let start = rng.random_range(0..nf);
            let len = geometric(&mut rng, mean_len - 2.0, 3, 40);
            for f in start..(start + len).min(nf) {
                vis[[f, p]] = false;
            }
        }
    }

    // Pieces of the truth points: runs of visible frames.
    struct Run {
        source: Option<usize>,
        first: usize,
        last: usize,
        ghost_of: Option<(usize, [f64; 3])>,
        /// An added marker outside the set: its index in `added`.
        added: Option<usize>,
    }
    let mut runs: Vec<Run> = Vec::new();
    for p in 0..np {
        let mut f = 0;
        while f < nf {
            if !vis[[f, p]] {
                f += 1;
                continue;
            }
            let first = f;
            while f < nf && vis[[f, p]] {
                f += 1;
            }
            runs.push(Run {
                source: Some(p),
                first,
                last: f - 1,
                ghost_of: None,
                added: None,
            });
        }
    }
    // Ghosts: short duplicates near a visible real marker.
    if c.ghosts > 0.0 && nf > 0 && np > 0 {
        let mean_len = 15.0;
        let events = (c.ghosts * nf as f64 / mean_len).round() as usize;
        let mut tries = 0;
        let mut made = 0;
        while made < events && tries < events * 20 {
            tries += 1;
            let p = rng.random_range(0..np);
            let start = rng.random_range(0..nf);
            if !vis[[start, p]] {
                continue;
            }
            let len = geometric(&mut rng, mean_len - 4.0, 5, 40);
            let mut last = start;
            while last + 1 < nf && last + 1 < start + len && vis[[last + 1, p]] {
                last += 1;
            }
            let dist = rng.random_range(5.0..25.0) * mm;
            let mut dir = [gauss(&mut rng), gauss(&mut rng), gauss(&mut rng)];
            let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2])
                .sqrt()
                .max(1e-9);
            for d in &mut dir {
                *d *= dist / n;
            }
            runs.push(Run {
                source: None,
                first: start,
                last,
                ghost_of: Some((p, dir)),
                added: None,
            });
            made += 1;
        }
    }
    // Markers outside the set, rigid with segments of the truth (after the occlusions:
    // one is seen where its segment's three markers are).
    let added = if c.extras > 0 {
        let set_points: Vec<usize> = (0..np).filter(|&p| classes[p].is_some()).collect();
        crate::extras::add(truth, &vis, &set_points, c.extras, mm, &mut rng)
    } else {
        Vec::new()
    };
    for (k, e) in added.iter().enumerate() {
        let mut f = 0;
        while f < nf {
            if e[f].is_none() {
                f += 1;
                continue;
            }
            let first = f;
            while f < nf && e[f].is_some() {
                f += 1;
            }
            runs.push(Run {
                source: None,
                first,
                last: f - 1,
                ghost_of: None,
                added: Some(k),
            });
        }
    }
    runs.shuffle(&mut rng);

    // Every piece becomes a point of the case, or shares one with others of its subject
    // and kind (`pack_gap`): a set marker's pieces with set markers' pieces, ghosts' and
    // extraneous points' with their own kind, so that no point of the case runs from a
    // subject's marker to a bystander's or a prop's, as no tracker's does. The arrays are
    // made once (pushing point by point would copy the trial once per piece).
    let prefixes: Vec<Option<&str>> = truth
        .labels
        .iter()
        .map(|l| mocap_io::label_prefix(l))
        .collect();
    let mut groups: Vec<(Option<&str>, bool)> = Vec::new();
    let spans: Vec<(usize, usize, Option<usize>)> = runs
        .iter()
        .map(|r| {
            let p = r.source.or(r.ghost_of.map(|g| g.0));
            let marker = r.source.is_some_and(|s| classes[s].is_some());
            let prefix = (p.and_then(|p| prefixes[p]), marker);
            let g = match groups.iter().position(|x| *x == prefix) {
                Some(g) => g,
                None => {
                    groups.push(prefix);
                    groups.len() - 1
                }
            };
            (r.first, r.last, Some(g))
        })
        .collect();
    let (at, n_points) = pack(&spans, c.pack_gap);
    let mut out = Trial::new(nf, n_points, truth.rate);
    out.units = truth.units.clone();
    out.first_frame = truth.first_frame;
    for (i, l) in out.labels.iter_mut().enumerate() {
        *l = format!("*{i}");
    }
    let mut points = vec![Vec::new(); n_points];
    let mut truth_out = Vec::with_capacity(runs.len());
    for (r, &i) in runs.iter().zip(&at) {
        points[i].push(truth_out.len());
        for f in r.first..=r.last {
            let (v, off, jitter) = match (r.source, r.ghost_of, r.added) {
                (Some(p), _, _) => (truth.point(f, p), [0.0; 3], c.noise_mm * mm),
                (None, Some((p, off)), _) => {
                    (truth.point(f, p), off, (1.0f64).max(c.noise_mm) * mm)
                }
                (None, None, Some(k)) => (
                    added[k]
                        .get(f)
                        .copied()
                        .flatten()
                        .map(|x| [x[0] as f32, x[1] as f32, x[2] as f32]),
                    [0.0; 3],
                    c.noise_mm * mm,
                ),
                (None, None, None) => continue,
            };
            let Some(v) = v else { continue };
            let mut sample = [0.0f32; 3];
            for k in 0..3 {
                let noise = if jitter > 0.0 {
                    gauss(&mut rng) * jitter
                } else {
                    0.0
                };
                sample[k] = (v[k] as f64 + off[k] + noise) as f32;
            }
            out.set_point(f, i, Some(sample));
        }
        truth_out.push(PieceTruth {
            class: r.source.and_then(|p| classes[p]),
            source: r.source,
            first: r.first,
            last: r.last,
        });
    }
    for ps in &mut points {
        ps.sort_by_key(|&k| truth_out[k].first);
    }
    EvalCase {
        trial: out,
        truth: truth_out,
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth() -> Trial {
        let mut t = Trial::new(100, 0, 100.0);
        let set = MarkerSet::builtin("plug-in-gait").unwrap();
        for (i, l) in set.labels().iter().take(5).enumerate() {
            let mut d = Array2::from_elem((100, 3), f32::NAN);
            for f in 0..100 {
                if !(i == 0 && (40..50).contains(&f)) {
                    d[[f, 0]] = i as f32 * 100.0 + f as f32;
                    d[[f, 1]] = 0.0;
                    d[[f, 2]] = 1000.0;
                }
            }
            t.push_point(*l, d.view()).unwrap();
        }
        let d = Array2::from_elem((100, 3), 5.0f32);
        t.push_point("*99", d.view()).unwrap();
        t
    }

    #[test]
    fn pieces_and_truth() {
        let set = MarkerSet::builtin("plug-in-gait").unwrap();
        let case = prepare(&truth(), &set, &Corruption::default());
        // 5 markers + 1 extraneous, marker 0 split in two by its gap.
        assert_eq!(case.trial.n_points(), 7);
        assert_eq!(case.truth.len(), 7);
        assert_eq!(case.truth.iter().filter(|t| t.class.is_none()).count(), 1);
        let lfhd: Vec<_> = case.truth.iter().filter(|t| t.class == Some(0)).collect();
        assert_eq!(lfhd.len(), 2);
        assert!(case.trial.labels.iter().all(|l| is_generic_label(l)));
        // Values are copied exactly without noise.
        for (p, t) in case.truth.iter().enumerate() {
            let src = t.source.unwrap();
            assert_eq!(case.trial.point(t.first, p), truth().point(t.first, src));
            assert_eq!(case.truth_at(p, t.first), Some(t));
        }
    }

    /// Packed, the pieces share points, each found where its truth says, at least the
    /// gap apart, with the same samples.
    #[test]
    fn packed_pieces_share_points() {
        let set = MarkerSet::builtin("plug-in-gait").unwrap();
        let c = Corruption {
            occlusions: 2.0,
            seed: 3,
            ..Corruption::default()
        };
        let one = prepare(&truth(), &set, &c);
        let packed = prepare(&truth(), &set, &Corruption { pack_gap: 4, ..c });
        assert_eq!(one.truth.len(), packed.truth.len());
        assert!(packed.trial.n_points() < one.trial.n_points());
        for (p, ps) in packed.points.iter().enumerate() {
            for w in ps.windows(2) {
                let (a, b) = (&packed.truth[w[0]], &packed.truth[w[1]]);
                assert!(a.last + 4 < b.first, "{a:?} {b:?}");
            }
            for &k in ps {
                let t = &packed.truth[k];
                assert_eq!(packed.truth_at(p, t.last), Some(t));
                for f in t.first..=t.last {
                    assert_eq!(
                        packed.trial.point(f, p),
                        truth().point(f, t.source.unwrap())
                    );
                }
                assert!(t.first == 0 || packed.trial.point(t.first - 1, p).is_none());
            }
        }
    }

    #[test]
    fn corruption_is_seeded() {
        let set = MarkerSet::builtin("plug-in-gait").unwrap();
        let c = Corruption {
            occlusions: 1.0,
            ghosts: 1.0,
            noise_mm: 0.5,
            seed: 7,
            ..Corruption::default()
        };
        let a = prepare(&truth(), &set, &c);
        let b = prepare(&truth(), &set, &c);
        assert_eq!(a.truth, b.truth);
        assert_eq!(a.trial.n_points(), b.trial.n_points());
        assert!(
            a.truth.iter().any(|t| t.source.is_none()),
            "ghosts were added"
        );
        assert!(a.trial.n_points() > 7, "occlusions split pieces");
        let c2 = Corruption { seed: 8, ..c };
        assert_ne!(prepare(&truth(), &set, &c2).truth, a.truth);
    }
}
