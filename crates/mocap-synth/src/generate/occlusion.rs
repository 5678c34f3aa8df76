//! Occlusion: the markers a trial's protocol leaves off, the shadow each body side is
//! in, and the gaps of every marker.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::config::SynthConfig;
use crate::fastrng::Fast;
use crate::landmarks::Region;
use crate::markers::Placed;
use crate::math;

use super::kinematics::KeyPostures;
use super::scene::Scene;

/// The slowly varying occlusion shadow of each body side: frequency (Hz) and phase.
pub(super) struct Shadow {
    freq: [f64; 2],
    phase: [f64; 2],
}

/// Which of the set's markers a trial's protocol leaves off (drawn when occlusion is on).
pub(super) struct Protocol {
    /// Per placed marker: absent for the whole trial.
    pub absent: Vec<bool>,
    /// The two PSIS markers replaced by a sacrum marker midway between them.
    pub sacrum: Option<(usize, usize)>,
}

impl Protocol {
    /// Every marker worn.
    pub fn full(placed: &[Placed]) -> Protocol {
        Protocol {
            absent: vec![false; placed.len()],
            sacrum: None,
        }
    }

    /// A sacrum marker for the PSIS with probability `sacrum_prob` (when the set has
    /// LPSI and RPSI and no SACR), no heel markers with probability `no_heels_prob`, no
    /// upper-arm and forearm wands with probability `no_arm_wands_prob`, no RBAK with
    /// probability `no_rbak_prob`.
    pub fn draw(cfg: &SynthConfig, placed: &[Placed], rng: &mut ChaCha8Rng) -> Protocol {
        let o = &cfg.occlusion;
        let mut p = Protocol::full(placed);
        let find = |l: &str| placed.iter().position(|m| m.label == l);
        let (u_sacrum, u_heels) = (rng.random::<f64>(), rng.random::<f64>());
        if let (Some(a), Some(b), None) = (find("LPSI"), find("RPSI"), find("SACR")) {
            if u_sacrum < o.sacrum_prob {
                p.absent[a] = true;
                p.absent[b] = true;
                p.sacrum = Some((a, b));
            }
        }
        // The wand and RBAK draws are the heel and sacrum draws' low-order digits (uniform
        // and independent of their high-order ones), so that every other draw of a trial
        // stays what it was before these options existed.
        let low_digits = |u: f64| (u * 1_048_576.0).fract();
        let mut leave_off = |absent: bool, off: &dyn Fn(&str) -> bool| {
            if absent {
                for (m, a) in placed.iter().zip(p.absent.iter_mut()) {
                    if off(&m.label) {
                        *a = true;
                    }
                }
            }
        };
        leave_off(u_heels < o.no_heels_prob, &|l| l.ends_with("HEE"));
        leave_off(low_digits(u_heels) < o.no_arm_wands_prob, &|l| {
            l.ends_with("UPA") || l.ends_with("FRM")
        });
        leave_off(low_digits(u_sacrum) < o.no_rbak_prob, &|l| l == "RBAK");
        p
    }
}

impl Shadow {
    /// Frequencies in 0.08..0.3 Hz and phases (right side, then left).
    pub fn draw(rng: &mut ChaCha8Rng) -> Shadow {
        Shadow {
            freq: [rng.random_range(0.08..0.3), rng.random_range(0.08..0.3)],
            phase: [
                rng.random_range(0.0..std::f64::consts::TAU),
                rng.random_range(0.0..std::f64::consts::TAU),
            ],
        }
    }

    /// Occlusion: per marker a gap process. Gap onsets have a hazard `rate_per_s` times
    /// the marker's exposure: foot markers near the floor (`foot_factor`, from the key
    /// postures' `low`), medial markers (`medial_factor`), and this shadow shared by the
    /// markers of each body side (`side_correlation`); gap lengths are log-normal (many
    /// short, a few long). With probability `reduced_protocol_prob` whole regions are
    /// left out (one gap over the trial), and so are the protocol's `absent` markers.
    /// Returns the gaps as `(first, end, marker)` (end exclusive) sorted by first
    /// frame; a marker's gaps never overlap.
    pub fn gaps(
        &self,
        cfg: &SynthConfig,
        scene: &Scene,
        keys: &KeyPostures,
        absent: &[bool],
        fast: &mut Fast,
    ) -> Vec<(usize, usize, usize)> {
        let (placed, frames, rate) = (&scene.placed, scene.frames, scene.rate);
        let o = &cfg.occlusion;
        let m = placed.len();
        let base = o.rate_per_s / rate;
        let ln_med = o.median_s.max(1e-4).ln();
        let max_len = ((o.max_s * rate).round() as usize).max(1);
        // Per marker: base hazard, and which shadow applies (0, 1, or none).
        let hazard: Vec<(f64, usize)> = placed
            .iter()
            .map(|p| {
                let h = base * if p.medial { o.medial_factor } else { 1.0 };
                let s = match p.side {
                    1 => 0,
                    -1 => 1,
                    _ => 2,
                };
                (h, s)
            })
            .collect();
        // Thinning: candidate onsets at the largest hazard any frame can have (geometric
        // gaps between candidates), each kept with probability hazard / bound. The cost
        // is per candidate, not per frame.
        let shadow_max = 1.0 + 3.0 * o.side_correlation.max(0.0);
        let tau = std::f64::consts::TAU;
        let mut gaps = Vec::new();
        let dropped = dropped_markers(cfg, placed, absent, fast);
        for (j, &(h0, s)) in hazard.iter().enumerate() {
            if dropped[j] {
                gaps.push((0, frames, j));
                continue;
            }
            let foot = placed[j].region == Region::Foot;
            let bound = h0
                * if s < 2 { shadow_max } else { 1.0 }
                * if foot { o.foot_factor.max(1.0) } else { 1.0 };
            if bound.is_nan() || bound <= 0.0 {
                continue;
            }
            let ln_keep = (1.0 - bound.min(1.0)).ln(); // -inf when bound >= 1: every frame
            let mut f = 0usize;
            loop {
                if ln_keep.is_finite() {
                    let u = 1.0 - fast.unit(); // (0, 1]
                    let skip = (u.ln() / ln_keep).floor();
                    if skip.is_nan() || skip >= frames as f64 {
                        break;
                    }
                    f += skip as usize;
                }
                if f >= frames {
                    break;
                }
                let mut h = h0;
                if s < 2 {
                    let t = f as f64 / rate;
                    let (sin, _) = math::sin_cos(tau * self.freq[s] * t + self.phase[s]);
                    h *= 1.0 + 3.0 * o.side_correlation * sin.max(0.0);
                }
                if foot && keys.low[keys.key_of(f) * m + j] {
                    h *= o.foot_factor;
                }
                if fast.unit() * bound.max(h) < h {
                    let len = (ln_med + o.log_sigma * fast.normal()).exp() * rate;
                    let len = (len.round() as usize).clamp(1, max_len);
                    let end = (f + len).min(frames);
                    gaps.push((f, end, j));
                    f = end;
                } else {
                    f += 1;
                }
            }
        }
        gaps.sort_unstable();
        gaps
    }
}

/// The markers absent for the whole trial: with probability `reduced_protocol_prob` a
/// reduced protocol (whole regions absent, never all the markers), and the protocol's
/// `absent` markers (a sacrum marker for the PSIS, no heels), unless that would leave no
/// marker at all.
fn dropped_markers(
    cfg: &SynthConfig,
    placed: &[Placed],
    absent: &[bool],
    fast: &mut Fast,
) -> Vec<bool> {
    let dropped: Vec<bool> = if fast.unit() < cfg.occlusion.reduced_protocol_prob {
        let kind = (fast.unit() * 3.0) as usize;
        let drop: Vec<bool> = placed
            .iter()
            .map(|p| match kind {
                0 => matches!(p.region, Region::Trunk | Region::Head | Region::Arm),
                1 => matches!(p.region, Region::Head | Region::Arm),
                _ => p.region == Region::Arm,
            })
            .collect();
        if drop.iter().all(|&d| d) {
            vec![false; placed.len()]
        } else {
            drop
        }
    } else {
        vec![false; placed.len()]
    };
    if dropped.iter().zip(absent).all(|(&d, &a)| d || a) {
        dropped
    } else {
        dropped.iter().zip(absent).map(|(&d, &a)| d || a).collect()
    }
}
