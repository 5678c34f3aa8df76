//! Markers outside the set, added to a labelled trial: what labs add to a protocol
//! (cluster plates, medial markers, a multi-segment foot model), made from the trial's
//! own motion.
//!
//! The truth's markers that keep their distances to one another are the segments of the
//! trial: every three markers whose pairwise distances vary by at most
//! [`RIGID_SPREAD_MM`] (robust spread over the trial) and lie within [`MAX_SPAN_MM`] of
//! each other form a *rigid triad* (a foot's heel, toe and ankle; the pelvis's four
//! markers; the head's). An added marker is fixed in one triad's frame on one of its
//! triangle's two shorter sides (the longest runs through the body: a pelvis's diagonal,
//! a head's), [`EDGE_SPAN`] of the way along it, up to [`ACROSS_MM`] across it in the
//! triad's plane and [`OFF_PLANE_MM`] off it, at least [`CLEARANCE_MM`] from every marker
//! where it is placed: on the skin between two markers of a segment, as a lab's iliac
//! crest, sacrum, foot-model, thigh or medial markers are. It is seen wherever the three
//! are. Nothing here knows a marker set: any labelled trial works.

use mocap_io::Trial;
use ndarray::Array2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Largest robust spread (median absolute deviation x 1.4826) of a pair's distance over
/// the trial for the pair to move as one segment, mm. Markers on one bone spread by a few
/// millimetres with skin motion; across a joint by centimetres.
pub const RIGID_SPREAD_MM: f64 = 8.0;

/// Largest median distance between two markers of a triad, mm (a segment's size).
pub const MAX_SPAN_MM: f64 = 350.0;

/// Least height of a triad's triangle (its smallest altitude), mm: three markers nearly
/// on a line give no orientation about it.
pub const MIN_ALTITUDE_MM: f64 = 25.0;

/// Where along its side of the triangle an added marker lies (share of the side).
pub const EDGE_SPAN: [f64; 2] = [0.25, 0.75];

/// Largest distance of an added marker from its side, across it in the triad's plane, mm.
pub const ACROSS_MM: f64 = 15.0;

/// Largest distance of an added marker from its triad's plane, mm (either side).
pub const OFF_PLANE_MM: f64 = 10.0;

/// Least distance from an added marker to every marker and every other added marker at
/// the frame where it is placed, mm (real markers are at least a marker's width apart).
pub const CLEARANCE_MM: f64 = 25.0;

/// Frames sampled evenly over the trial for the pairs' distances.
const PAIR_FRAMES: usize = 200;

/// Least sampled frames with both markers for a pair to have a distance.
const MIN_PAIR_FRAMES: usize = 20;

/// Tries to place one added marker before it is left out.
const PLACE_TRIES: usize = 50;

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

fn unit(a: V3) -> Option<V3> {
    let n = norm(a);
    (n > 1e-9 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The position of point `p` at frame `f` where `vis` says it is seen.
fn at(truth: &Trial, vis: &Array2<bool>, f: usize, p: usize) -> Option<V3> {
    if !vis[[f, p]] {
        return None;
    }
    truth
        .point(f, p)
        .map(|v| [v[0] as f64, v[1] as f64, v[2] as f64])
}

/// The triad's frame at frame `f`: centroid and (x, y, z) unit axes, x from its first
/// marker to its second, z normal to its plane.
fn frame_of(truth: &Trial, vis: &Array2<bool>, f: usize, t: [usize; 3]) -> Option<(V3, [V3; 3])> {
    let (a, b, c) = (
        at(truth, vis, f, t[0])?,
        at(truth, vis, f, t[1])?,
        at(truth, vis, f, t[2])?,
    );
    let x = unit(sub(b, a))?;
    let z = unit(cross(x, sub(c, a)))?;
    let y = cross(z, x);
    let o = [
        (a[0] + b[0] + c[0]) / 3.0,
        (a[1] + b[1] + c[1]) / 3.0,
        (a[2] + b[2] + c[2]) / 3.0,
    ];
    Some((o, [x, y, z]))
}

/// The rigid triads among `points` (module docs), each ascending; `mm` is one
/// millimetre in the trial's units.
pub fn rigid_triads(
    truth: &Trial,
    vis: &Array2<bool>,
    points: &[usize],
    mm: f64,
) -> Vec<[usize; 3]> {
    let nf = truth.frames();
    let n = points.len();
    if nf == 0 || n < 3 {
        return Vec::new();
    }
    let step = nf.div_ceil(PAIR_FRAMES).max(1);
    let frames: Vec<usize> = (0..nf).step_by(step).collect();
    // Median distance of each pair, when rigid.
    let mut rigid = vec![None::<f64>; n * n];
    let mut d = Vec::with_capacity(frames.len());
    for i in 0..n {
        for j in i + 1..n {
            d.clear();
            for &f in &frames {
                if let (Some(a), Some(b)) =
                    (at(truth, vis, f, points[i]), at(truth, vis, f, points[j]))
                {
                    d.push(norm(sub(a, b)));
                }
            }
            if d.len() < MIN_PAIR_FRAMES {
                continue;
            }
            let m = median(&mut d);
            for v in d.iter_mut() {
                *v = (*v - m).abs();
            }
            let spread = 1.4826 * median(&mut d);
            if m <= MAX_SPAN_MM * mm && spread <= RIGID_SPREAD_MM * mm {
                rigid[i * n + j] = Some(m);
            }
        }
    }
    let mut out = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let Some(dij) = rigid[i * n + j] else {
                continue;
            };
            for k in j + 1..n {
                let (Some(dik), Some(djk)) = (rigid[i * n + k], rigid[j * n + k]) else {
                    continue;
                };
                // Heron: area, then the smallest altitude (over the longest side).
                let s = 0.5 * (dij + dik + djk);
                let area2 = s * (s - dij) * (s - dik) * (s - djk);
                let longest = dij.max(dik).max(djk);
                if area2 > 0.0 && 2.0 * area2.sqrt() / longest >= MIN_ALTITUDE_MM * mm {
                    out.push([points[i], points[j], points[k]]);
                }
            }
        }
    }
    out
}

/// Up to `count` added markers on the rigid triads of `points` (module docs), each as
/// its position per frame (`None` where a marker of its triad is not seen), in the
/// trial's units (`mm` is one millimetre in them). Fewer come back when the trial has no
/// rigid triad or a marker finds no clear place.
pub fn add(
    truth: &Trial,
    vis: &Array2<bool>,
    points: &[usize],
    count: usize,
    mm: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<Option<[f64; 3]>>> {
    let triads = rigid_triads(truth, vis, points, mm);
    let nf = truth.frames();
    let mut out: Vec<Vec<Option<V3>>> = Vec::new();
    if triads.is_empty() {
        return out;
    }
    for _ in 0..count {
        let t = triads[rng.random_range(0..triads.len())];
        // Placed at a frame where the triad is seen, near the middle of those.
        let seen: Vec<usize> = (0..nf)
            .filter(|&f| t.iter().all(|&p| vis[[f, p]]))
            .collect();
        let Some(&f0) = seen.get(seen.len() / 2) else {
            continue;
        };
        let Some((o, ax)) = frame_of(truth, vis, f0, t) else {
            continue;
        };
        let Some(corners) = t
            .iter()
            .map(|&p| at(truth, vis, f0, p).map(|v| sub(v, o)))
            .collect::<Option<Vec<V3>>>()
        else {
            continue;
        };
        // The two shorter sides, as (from, to) corners.
        let mut sides = [(0usize, 1usize), (0, 2), (1, 2)];
        sides.sort_by(|a, b| {
            norm(sub(corners[a.0], corners[a.1])).total_cmp(&norm(sub(corners[b.0], corners[b.1])))
        });
        let mut placed = None;
        for _ in 0..PLACE_TRIES {
            let (i, j) = sides[rng.random_range(0..2)];
            let u = rng.random_range(EDGE_SPAN[0]..=EDGE_SPAN[1]);
            let along = sub(corners[j], corners[i]);
            let Some(across) = unit(cross(ax[2], along)) else {
                continue;
            };
            let a = rng.random_range(-ACROSS_MM..=ACROSS_MM) * mm;
            let n = rng.random_range(-OFF_PLANE_MM..=OFF_PLANE_MM) * mm;
            let mut rel = [0.0; 3];
            for c in 0..3 {
                rel[c] = corners[i][c] + u * along[c] + a * across[c] + n * ax[2][c];
            }
            let local = [dot(rel, ax[0]), dot(rel, ax[1]), dot(rel, ax[2])];
            let g = place(o, ax, local);
            let clear = (0..truth.n_points())
                .filter_map(|p| at(truth, vis, f0, p))
                .chain(out.iter().filter_map(|e| e[f0]))
                .all(|q| norm(sub(q, g)) >= CLEARANCE_MM * mm);
            if clear {
                placed = Some(local);
                break;
            }
        }
        let Some(local) = placed else { continue };
        out.push(
            (0..nf)
                .map(|f| frame_of(truth, vis, f, t).map(|(o, ax)| place(o, ax, local)))
                .collect(),
        );
    }
    out
}

/// The lab position of `local` in the frame (`o`, `ax`).
fn place(o: V3, ax: [V3; 3], local: V3) -> V3 {
    let mut g = o;
    for (a, l) in ax.iter().zip(local) {
        for c in 0..3 {
            g[c] += a[c] * l;
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Two rigid bodies of three markers each (a triangle turning about the vertical, one
    /// rising and falling), and a seventh marker moving on its own.
    fn trial() -> Trial {
        let nf = 300;
        let mut t = Trial::new(nf, 7, 100.0);
        for f in 0..nf {
            let a = f as f32 * 0.02;
            let (s, c) = a.sin_cos();
            let tri = [[0.0f32, 0.0], [120.0, 0.0], [40.0, 90.0]];
            for (i, p) in tri.iter().enumerate() {
                t.set_point(
                    f,
                    i,
                    Some([c * p[0] - s * p[1], s * p[0] + c * p[1], 1000.0]),
                );
                t.set_point(
                    f,
                    3 + i,
                    Some([500.0 + p[0], p[1], 200.0 + 100.0 * s + 0.5 * p[0]]),
                );
            }
            t.set_point(f, 6, Some([f as f32 * 3.0, 800.0, 500.0 + 200.0 * c]));
        }
        t
    }

    #[test]
    fn triads_are_the_rigid_bodies_only() {
        let t = trial();
        let vis = t.visibility();
        let all: Vec<usize> = (0..7).collect();
        assert_eq!(
            rigid_triads(&t, &vis, &all, 1.0),
            vec![[0, 1, 2], [3, 4, 5]]
        );
        // In metres the same.
        let mut m = t.clone();
        m.points.mapv_inplace(|v| v / 1000.0);
        assert_eq!(rigid_triads(&m, &vis, &all, 0.001).len(), 2);
    }

    #[test]
    fn added_markers_move_with_their_triad_and_keep_clear() {
        let t = trial();
        let vis = t.visibility();
        let all: Vec<usize> = (0..7).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let extras = add(&t, &vis, &all, 6, 1.0, &mut rng);
        assert_eq!(extras.len(), 6);
        for e in &extras {
            // Rigid with one of the triads: its distances to that triad's markers are
            // constant to rounding.
            let body = [[0usize, 1, 2], [3, 4, 5]]
                .into_iter()
                .find(|b| {
                    b.iter().all(|&p| {
                        let d = |f: usize| {
                            let q = t.point(f, p).unwrap();
                            let x = e[f].unwrap();
                            norm(sub(x, [q[0] as f64, q[1] as f64, q[2] as f64]))
                        };
                        (0..300).all(|f| (d(f) - d(0)).abs() < 0.05)
                    })
                })
                .expect("rigid with a triad");
            let q = t.point(150, body[0]).unwrap();
            assert!(
                norm(sub(
                    e[150].unwrap(),
                    [q[0] as f64, q[1] as f64, q[2] as f64]
                )) >= 25.0
            );
        }
    }

    #[test]
    fn no_triad_no_marker() {
        let t = trial();
        let vis = t.visibility();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert!(add(&t, &vis, &[0, 1, 6], 5, 1.0, &mut rng).is_empty());
    }
}
