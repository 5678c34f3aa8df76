//! Extraneous points: what fills each extraneous column (a second person, static
//! objects and reflections, markers on the body outside the set), drawn once per
//! trial, and their positions frame by frame.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::config::SynthConfig;
use crate::fastrng::Fast;
use crate::markers::Placed;
use crate::truth::ExtraKind;

use super::interp::Interp;

/// What fills one extraneous column.
pub(super) struct ExtraSpec {
    /// The kind recorded in the truth.
    pub kind: ExtraKind,
    /// How the column is filled.
    pub fill: ExtraFill,
}

impl ExtraSpec {
    /// For a second person, the marker copied.
    pub fn source(&self) -> Option<usize> {
        match self.fill {
            ExtraFill::Person { src, .. } => Some(src),
            ExtraFill::Fixed { .. } | ExtraFill::Between { .. } => None,
        }
    }

    /// The sacrum marker that replaces the PSIS markers `a` and `b` (midway).
    pub fn sacrum(a: usize, b: usize) -> ExtraSpec {
        ExtraSpec {
            kind: ExtraKind::BodyMarker,
            fill: ExtraFill::Between {
                a,
                b,
                t: 0.5,
                out: 0.0,
                side: 0.0,
                sacrum: true,
            },
        }
    }
}

/// How an extraneous column is filled.
pub(super) enum ExtraFill {
    /// Marker `src`'s trajectory played backwards in time, turned by the angle (sin, cos)
    /// about the vertical and moved by the horizontal shift (mm).
    Person {
        src: usize,
        sin: f64,
        cos: f64,
        shift: [f64; 2],
    },
    /// The point `t` of the way from marker `a` to marker `b` (before noise and
    /// occlusion), moved `out` mm horizontally at right angles to a -> b, to the side
    /// `side` (+1 right, -1 left) of a line a -> b that points backwards (TOE -> HEE): a
    /// marker on the subject near two of the set's; `sacrum` for the SACR that replaces
    /// the PSIS.
    Between {
        a: usize,
        b: usize,
        t: f32,
        out: f32,
        side: f32,
        sacrum: bool,
    },
    /// A fixed point (mm, lab axes) with on/off switching probabilities per frame.
    Fixed {
        pos: [f64; 3],
        reflection: bool,
        p_on: f64,
        p_off: f64,
    },
}

/// A second person: a subset of this subject's markers, each an [`ExtraFill::Person`].
pub(super) fn plan_second_person(
    cfg: &SynthConfig,
    placed: &[Placed],
    rng: &mut ChaCha8Rng,
    out: &mut Vec<ExtraSpec>,
) {
    let e = &cfg.extraneous;
    if placed.is_empty() || !rng.random_bool(e.second_person_prob.clamp(0.0, 1.0)) {
        return;
    }
    let n = rng
        .random_range(e.second_person_markers[0]..=e.second_person_markers[1])
        .min(placed.len());
    let mut idx: Vec<usize> = (0..placed.len()).collect();
    for i in 0..n {
        let j = rng.random_range(i..idx.len());
        idx.swap(i, j);
    }
    let ang = rng.random_range(0.0..std::f64::consts::TAU);
    let dist = rng.random_range(2000.0..4000.0);
    let dir: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let (sin, cos) = ang.sin_cos();
    let shift = [dist * dir.cos(), dist * dir.sin()];
    for &j in &idx[..n] {
        out.push(ExtraSpec {
            kind: ExtraKind::SecondPerson,
            fill: ExtraFill::Person {
                src: j,
                sin,
                cos,
                shift,
            },
        });
    }
}

/// Markers on the body outside the set: (from, to, fraction of the way, outward offset
/// in mm) with the side prefix left off (Plug-in Gait names; recipes whose markers the
/// set lacks are skipped). The first, the fifth metatarsal head, is placed on both feet.
const BODY_MARKERS: &[(&str, &str, [f32; 2], [f32; 2])] = &[
    // Fifth metatarsal head: behind the toe marker and lateral to it (test1.c3d: 25 mm
    // behind, 59 mm lateral, at its height).
    ("TOE", "HEE", [0.08, 0.3], [35.0, 70.0]),
    ("ANK", "TOE", [0.3, 0.6], [0.0, 0.0]), // midfoot
    ("THI", "KNE", [0.3, 0.7], [0.0, 0.0]), // thigh cluster
    ("TIB", "ANK", [0.3, 0.7], [0.0, 0.0]), // shank cluster
    ("KNE", "TIB", [0.3, 0.7], [0.0, 0.0]), // tibial tuberosity
    ("UPA", "ELB", [0.3, 0.7], [0.0, 0.0]), // upper-arm cluster
    ("FRM", "WRA", [0.3, 0.7], [0.0, 0.0]), // forearm cluster
];

/// With probability `body_markers_prob`, 1 to `body_markers_max` (default 3, at most 21)
/// recipes of [`BODY_MARKERS`] (different ones up to 7; beyond, each recipe may repeat up
/// to three times), each on a random side or, with probability
/// `body_markers_both_sides`, on both (the fifth metatarsal always on both).
pub(super) fn plan_body_markers(
    cfg: &SynthConfig,
    placed: &[Placed],
    rng: &mut ChaCha8Rng,
    out: &mut Vec<ExtraSpec>,
) {
    if !rng.random_bool(cfg.extraneous.body_markers_prob.clamp(0.0, 1.0)) {
        return;
    }
    let find = |l: String| placed.iter().position(|m| m.label == l);
    // Beyond the 7 recipes, each may be worn up to three times (a cluster of three on
    // one segment, each at its own place on the line).
    const MOST: usize = 3 * BODY_MARKERS.len();
    let most = cfg.extraneous.body_markers_max.clamp(1, MOST);
    let pool = if most > BODY_MARKERS.len() {
        MOST
    } else {
        BODY_MARKERS.len()
    };
    let n = rng.random_range(1..=most);
    let mut chosen = [usize::MAX; MOST];
    for i in 0..n {
        let mut r = rng.random_range(0..pool);
        while chosen[..i].contains(&r) {
            r = rng.random_range(0..pool);
        }
        chosen[i] = r;
        let r = r % BODY_MARKERS.len();
        let (from, to, t, o) = BODY_MARKERS[r];
        // (The draw for both sides is made only when asked for, so that trials
        // generated without it stay as they were.)
        let both = cfg.extraneous.body_markers_both_sides > 0.0
            && rng.random_bool(cfg.extraneous.body_markers_both_sides.clamp(0.0, 1.0));
        let sides: &[&str] = match (r, both, rng.random_bool(0.5)) {
            (0, _, _) | (_, true, _) => &["L", "R"],
            (_, _, true) => &["L"],
            (_, _, false) => &["R"],
        };
        let t = rng.random_range(t[0]..=t[1]);
        let o = if o[1] > o[0] {
            rng.random_range(o[0]..=o[1])
        } else {
            o[0]
        };
        for side in sides {
            if let (Some(a), Some(b)) = (find(format!("{side}{from}")), find(format!("{side}{to}")))
            {
                out.push(ExtraSpec {
                    kind: ExtraKind::BodyMarker,
                    fill: ExtraFill::Between {
                        a,
                        b,
                        t,
                        out: o,
                        side: if *side == "R" { 1.0 } else { -1.0 },
                        sacrum: false,
                    },
                });
            }
        }
    }
}

/// Static objects (always visible but for rare drop-outs) and reflections (bursts).
pub(super) fn plan_static_and_reflections(
    cfg: &SynthConfig,
    rate: f64,
    z_up: bool,
    rng: &mut ChaCha8Rng,
    out: &mut Vec<ExtraSpec>,
) {
    let e = &cfg.extraneous;
    let ns = rng.random_range(0..=e.static_max);
    let nr = rng.random_range(0..=e.reflections_max);
    for i in 0..ns + nr {
        let reflection = i >= ns;
        let h = [
            rng.random_range(-3000.0..3000.0f64),
            rng.random_range(-2000.0..2000.0f64),
        ];
        let height = if reflection || rng.random_bool(0.5) {
            rng.random_range(0.0..60.0)
        } else {
            rng.random_range(200.0..2200.0)
        };
        let pos = if z_up {
            [h[0], h[1], height]
        } else {
            [h[0], height, h[1]]
        };
        let (p_on, p_off) = if reflection {
            (
                1.0 / (rng.random_range(0.5..3.0) * rate),
                1.0 / (rng.random_range(0.05..0.5) * rate),
            )
        } else {
            (1.0, 0.05 / rate)
        };
        out.push(ExtraSpec {
            kind: if reflection {
                ExtraKind::Reflection
            } else {
                ExtraKind::Static
            },
            fill: ExtraFill::Fixed {
                pos,
                reflection,
                p_on,
                p_off,
            },
        });
    }
}

/// The lab's horizontal axes and vertical axis, as indices into a point.
#[derive(Clone, Copy)]
pub(super) struct Axes {
    /// First horizontal axis.
    pub h1: usize,
    /// Second horizontal axis (`h1`, `h2`, `v` right-handed).
    pub h2: usize,
    /// The vertical.
    pub v: usize,
}

impl Axes {
    /// (X, Y, Z) with Z up, (Z, X, Y) with Y up.
    pub fn of(z_up: bool) -> Axes {
        let (h1, h2, v) = if z_up { (0, 1, 2) } else { (2, 0, 1) };
        Axes { h1, h2, v }
    }
}

/// The extraneous points of a trial frame by frame (before noise and occlusion): the
/// second person is a clean copy; fixed points switch on and off.
pub(super) struct ExtraPoints<'a> {
    specs: &'a [ExtraSpec],
    /// Per column: a fixed point is on (reflections start off).
    on: Vec<bool>,
    axes: Axes,
    frames: usize,
}

impl<'a> ExtraPoints<'a> {
    /// The points of `specs` in a trial of `frames` frames.
    pub fn new(specs: &'a [ExtraSpec], axes: Axes, frames: usize) -> ExtraPoints<'a> {
        let on = specs
            .iter()
            .map(|x| {
                !matches!(
                    x.fill,
                    ExtraFill::Fixed {
                        reflection: true,
                        ..
                    }
                )
            })
            .collect();
        ExtraPoints {
            specs,
            on,
            axes,
            frames,
        }
    }

    /// Writes every extraneous point at frame `f` to `out` (3 values each; NaN when
    /// off), the markers they follow taken from `interp`; a fixed point's switching is
    /// drawn from `fast` (one draw per fixed point and frame).
    #[inline]
    pub fn frame(&mut self, f: usize, interp: &Interp, fast: &mut Fast, out: &mut [f32]) {
        let Axes { h1, h2, v } = self.axes;
        for ((x, o), on) in self
            .specs
            .iter()
            .zip(out.chunks_exact_mut(3))
            .zip(self.on.iter_mut())
        {
            match x.fill {
                ExtraFill::Person {
                    src,
                    sin,
                    cos,
                    shift,
                } => {
                    let p = interp.point(self.frames - 1 - f, src);
                    let (a, b) = (p[h1] as f64, p[h2] as f64);
                    o[h1] = (cos * a - sin * b + shift[0]) as f32;
                    o[h2] = (sin * a + cos * b + shift[1]) as f32;
                    o[v] = p[v];
                }
                ExtraFill::Between {
                    a, b, t, out, side, ..
                } => {
                    let (pa, pb) = (interp.point(f, a), interp.point(f, b));
                    for c in 0..3 {
                        o[c] = pa[c] + t * (pb[c] - pa[c]);
                    }
                    if out != 0.0 {
                        // up x (b - a), horizontal: the right of a backward line.
                        // With (h1, h2, v) right-handed, up x d = (-d_h2, d_h1).
                        let (d1, d2) = (pb[h1] - pa[h1], pb[h2] - pa[h2]);
                        let n = (d1 * d1 + d2 * d2).sqrt();
                        if n > 1.0 {
                            let k = side * out / n;
                            o[h1] -= k * d2;
                            o[h2] += k * d1;
                        }
                    }
                }
                ExtraFill::Fixed {
                    pos, p_on, p_off, ..
                } => {
                    o.fill(f32::NAN);
                    if *on {
                        o.copy_from_slice(&[pos[0] as f32, pos[1] as f32, pos[2] as f32]);
                        if fast.unit() < p_off {
                            *on = false;
                        }
                    } else if fast.unit() < p_on.min(1.0) {
                        *on = true;
                    }
                }
            }
        }
    }
}
