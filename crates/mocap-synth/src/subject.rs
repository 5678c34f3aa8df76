//! Random subjects: height, segment proportions, soft tissue, asymmetry, placement error.

use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::body::{self, seg, Body, N_SEG};
use crate::config::SubjectConfig;

/// The drawn parameters of one subject (recorded in the sidecar).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Subject {
    /// Height, metres.
    pub height: f64,
    /// Segment scale factors (x, y, z) in model order (see [`body::SEGMENTS`]).
    pub scales: Vec<[f64; 3]>,
    /// Soft-tissue factor (multiplies nominal tissue thickness).
    pub tissue: f64,
    /// Standard deviation of this subject's marker placement error, millimetres.
    pub placement_sd_mm: f64,
    /// Skin-motion scale.
    pub skin_motion: f64,
}

impl Subject {
    /// Draws a subject.
    pub fn random<R: Rng>(cfg: &SubjectConfig, rng: &mut R) -> Subject {
        let height = uniform(rng, cfg.height);
        let base = height / body::GENERIC_HEIGHT;
        let n = |sd: f64, rng: &mut R| -> f64 {
            Normal::new(0.0, sd.max(0.0))
                .map(|d| d.sample(rng))
                .unwrap_or(0.0)
                .clamp(-3.0 * sd, 3.0 * sd)
        };
        // Group proportions: legs, trunk, arms, head, pelvis width, foot.
        let leg = 1.0 + n(cfg.proportion_sd, rng);
        let trunk = 1.0 + n(cfg.proportion_sd, rng);
        let arm = 1.0 + n(cfg.proportion_sd, rng);
        let head = 1.0 + n(cfg.proportion_sd * 0.5, rng);
        let width = 1.0 + n(cfg.proportion_sd * 1.5, rng);
        let foot = 1.0 + n(cfg.proportion_sd, rng);
        let asym = n(cfg.asymmetry_sd, rng);
        let mut scales = vec![[base; 3]; N_SEG];
        for (s, sc) in scales.iter_mut().enumerate() {
            let side = body::side_of(s) as f64;
            let a = 1.0 + 0.5 * side * asym;
            let (along, across) = match s {
                seg::PELVIS => (trunk, width),
                seg::FEMUR_R | seg::TIBIA_R | seg::FEMUR_L | seg::TIBIA_L => (leg * a, width),
                seg::TALUS_R | seg::TALUS_L => (leg * a, 1.0),
                seg::CALCN_R | seg::TOES_R | seg::CALCN_L | seg::TOES_L => (foot * a, foot),
                seg::TORSO => (trunk, width),
                seg::HEAD => (head, head),
                _ => (arm * a, 1.0),
            };
            *sc = match s {
                // Feet: length along x.
                seg::CALCN_R | seg::TOES_R | seg::CALCN_L | seg::TOES_L => {
                    [base * along, base, base * across]
                }
                _ => [base * across.sqrt(), base * along, base * across],
            };
        }
        Subject {
            height,
            scales,
            tissue: uniform(rng, cfg.tissue),
            placement_sd_mm: uniform(rng, cfg.placement_error_mm),
            skin_motion: cfg.skin_motion,
        }
    }

    /// The body model of this subject.
    pub fn body(&self) -> Body {
        let mut s = [[1.0; 3]; N_SEG];
        for (d, v) in s.iter_mut().zip(&self.scales) {
            *d = *v;
        }
        Body::new(s)
    }
}

/// Uniform draw in `[a, b]` (a when the range is empty).
pub(crate) fn uniform<R: Rng>(rng: &mut R, [a, b]: [f64; 2]) -> f64 {
    if b > a {
        rng.random_range(a..=b)
    } else {
        a
    }
}
