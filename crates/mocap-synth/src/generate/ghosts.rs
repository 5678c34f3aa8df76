//! Ghost markers: short-lived duplicates of the set's markers, drawn per trial and
//! packed into as few columns as their times allow.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};

use crate::config::SynthConfig;
use crate::subject::uniform;

/// One ghost event: a short-lived duplicate of marker `src` at offset `off` (mm), in
/// frames `first..=last`, written to ghost column `pool` (events of one pool never
/// overlap in time).
pub(super) struct GhostEvent {
    /// The marker duplicated.
    pub src: usize,
    /// First frame.
    pub first: usize,
    /// Last frame (inclusive).
    pub last: usize,
    /// Offset from the marker (mm, lab axes).
    pub off: [f32; 3],
    /// Ghost column (0-based among the ghost columns).
    pub pool: usize,
}

/// Draws the ghost events of a trial of `frames` frames at `rate` with `m` markers
/// (Poisson count, exponential lengths, random direction and distance) and packs them
/// into pools by time, sorted by first frame.
pub(super) fn draw_ghosts(
    cfg: &SynthConfig,
    frames: usize,
    rate: f64,
    m: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<GhostEvent> {
    let g = &cfg.ghosts;
    if m == 0 || frames == 0 {
        return Vec::new();
    }
    let lambda = g.per_min * frames as f64 / rate / 60.0;
    let n = if lambda > 0.0 {
        Poisson::new(lambda)
            .map(|p| p.sample(rng) as usize)
            .unwrap_or(0)
            .min(100_000)
    } else {
        0
    };
    let max_len = ((g.max_s * rate).round() as usize).max(1);
    let mut events: Vec<GhostEvent> = (0..n)
        .map(|_| {
            let src = rng.random_range(0..m);
            let first = rng.random_range(0..frames);
            let mean = (max_len as f64 / 3.0).max(1.0);
            let len = ((-mean * (1.0 - rng.random_range(0.0..1.0f64)).ln()).ceil() as usize)
                .clamp(1, max_len);
            let dir: [f64; 3] = rand_distr::UnitSphere.sample(rng);
            let dist = uniform(rng, g.distance_mm);
            GhostEvent {
                src,
                first,
                last: (first + len - 1).min(frames - 1),
                off: [
                    (dir[0] * dist) as f32,
                    (dir[1] * dist) as f32,
                    (dir[2] * dist) as f32,
                ],
                pool: 0,
            }
        })
        .collect();
    events.sort_by_key(|e| e.first);
    // First-fit packing: a pool is free once its last event ended a frame earlier.
    let mut ends: Vec<usize> = Vec::new();
    for e in events.iter_mut() {
        e.pool = match ends.iter().position(|&end| end + 1 < e.first) {
            Some(i) => i,
            None => {
                ends.push(0);
                ends.len() - 1
            }
        };
        ends[e.pool] = e.last;
    }
    events
}
