//! Stage 3, the corruption plan: every random draw of the corruption's shape (protocol,
//! extraneous columns, noise level, occlusion shadow, ghost events), made before any
//! frame is built so that the trial's arrays are allocated once.

use rand_chacha::ChaCha8Rng;

use crate::config::SynthConfig;
use crate::subject::uniform;

use super::extras::{self, ExtraSpec};
use super::ghosts::{draw_ghosts, GhostEvent};
use super::occlusion::{Protocol, Shadow};
use super::scene::Scene;

/// What corrupts a trial, drawn once per trial.
pub(super) struct Corruption {
    /// The markers the protocol leaves off (none when occlusion is off).
    pub protocol: Protocol,
    /// The extraneous columns, in column order.
    pub extras: Vec<ExtraSpec>,
    /// Noise standard deviation (mm; 0 when noise is off).
    pub noise_sd: f64,
    /// The occlusion shadow, when occlusion is on.
    pub shadow: Option<Shadow>,
    /// The ghost events, sorted by first frame.
    pub ghosts: Vec<GhostEvent>,
}

/// The trial's columns: markers, then ghost pools, then extraneous points.
#[derive(Clone, Copy)]
pub(super) struct Columns {
    /// Markers (columns `0..m`).
    pub m: usize,
    /// First ghost column.
    pub g0: usize,
    /// First extraneous column.
    pub e0: usize,
    /// All columns.
    pub total: usize,
}

impl Corruption {
    /// Draws the plan from `rng`, in this order: protocol (occlusion on), second person,
    /// static objects and reflections, body markers (extraneous on; the sacrum marker
    /// replacing the PSIS comes before the body markers), noise level, shadow (occlusion
    /// on), ghosts (ghosts on).
    pub fn draw(cfg: &SynthConfig, scene: &Scene, rng: &mut ChaCha8Rng) -> Corruption {
        let placed = &scene.placed;
        let protocol = if cfg.occlusion.enabled {
            Protocol::draw(cfg, placed, rng)
        } else {
            Protocol::full(placed)
        };
        let mut extras: Vec<ExtraSpec> = Vec::new();
        if cfg.extraneous.enabled {
            extras::plan_second_person(cfg, placed, rng, &mut extras);
            extras::plan_static_and_reflections(cfg, scene.rate, scene.z_up, rng, &mut extras);
            if let Some((a, b)) = protocol.sacrum {
                extras.push(ExtraSpec::sacrum(a, b));
            }
            extras::plan_body_markers(cfg, placed, rng, &mut extras);
        }
        let noise_sd = if cfg.noise.enabled {
            uniform(rng, cfg.noise.sigma_mm)
        } else {
            0.0
        };
        let shadow = if cfg.occlusion.enabled {
            Some(Shadow::draw(rng))
        } else {
            None
        };
        let ghosts = if cfg.ghosts.enabled {
            draw_ghosts(cfg, scene.frames, scene.rate, scene.markers(), rng)
        } else {
            Vec::new()
        };
        Corruption {
            protocol,
            extras,
            noise_sd,
            shadow,
            ghosts,
        }
    }

    /// The column layout of a trial of `m` markers under this plan (one ghost column per
    /// pool).
    pub fn columns(&self, m: usize) -> Columns {
        let n_pools = self.ghosts.iter().map(|e| e.pool + 1).max().unwrap_or(0);
        let (g0, e0) = (m, m + n_pools);
        Columns {
            m,
            g0,
            e0,
            total: e0 + self.extras.len(),
        }
    }
}
