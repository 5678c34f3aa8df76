//! [`FeatureConfig`]: every setting between a read trial and the network's input, in one
//! serialisable struct saved with every exported training set and every model.

use serde::{Deserialize, Serialize};

use crate::Error;

/// How the neighbour positions of a feature vector are expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// Neighbours' positions relative to the window's marker, in lab axes (the thesis's
    /// inter-distance variant, 5.3.5; the default).
    #[default]
    Relative,
    /// Neighbours' positions in the lab frame, plus the marker's own lab position
    /// (the thesis's first variant).
    Absolute,
    /// Relative positions expressed in a body-aligned frame (forward, left, up), with the
    /// vertical axis detected from the trial and the heading from the marker cloud's motion.
    Body,
}

/// Which lab axis points up (used by [`Variant::Body`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Vertical {
    /// Detected from the trial: the axis with the largest mean within-frame spread (median
    /// absolute deviation) of the
    /// marker cloud (a standing or walking body is taller than wide), pointing to the side
    /// where the cloud's mean coordinate lies (markers are above a floor at 0).
    #[default]
    Auto,
    /// +X is up.
    X,
    /// +Y is up.
    Y,
    /// +Z is up.
    Z,
}

/// The zero-phase Butterworth low-pass filter of preprocessing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FilterConfig {
    /// Whether the filter is applied at all.
    pub enabled: bool,
    /// Filter order of the single pass (filtfilt doubles the effective order), 1..=8.
    pub order: usize,
    /// Cut-off frequency in Hz. A cut-off at or above the trial's Nyquist frequency
    /// (rate / 2) leaves the data unfiltered.
    pub cutoff_hz: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        FilterConfig {
            enabled: true,
            order: 2,
            cutoff_hz: 6.0,
        }
    }
}

/// Dataset means used to scale the features (thesis 5.3.4), computed by
/// [`crate::export::export`] over a training set. Every scale is a positive divisor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scales {
    /// Mean absolute neighbour coordinate (metres) over visible neighbour samples.
    pub position: f64,
    /// Mean neighbour speed norm (metres per second, or per frame when not rate-scaled).
    pub velocity: f64,
    /// Mean neighbour acceleration norm.
    pub acceleration: f64,
    /// Mean speed of the window's own marker.
    pub own_velocity: f64,
    /// Mean acceleration norm of the window's own marker.
    pub own_acceleration: f64,
    /// Number of feature windows the means were computed from.
    #[serde(default)]
    pub windows: u64,
}

impl Scales {
    /// All scales 1 (no scaling).
    pub const ONE: Scales = Scales {
        position: 1.0,
        velocity: 1.0,
        acceleration: 1.0,
        own_velocity: 1.0,
        own_acceleration: 1.0,
        windows: 0,
    };
}

/// Every setting of preprocessing, windowing and feature computation.
///
/// `Default` gives the thesis's defaults: gaps of at most 3 frames interpolated, 2nd-order
/// 6 Hz Butterworth filtfilt, 10-frame windows with step 5, the relative (inter-distance)
/// variant, 10 neighbours, derivatives per second, no scales yet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FeatureConfig {
    /// How neighbour positions are expressed.
    pub variant: Variant,
    /// Number of neighbours K per window (zero-padded when fewer exist).
    pub neighbours: usize,
    /// Window length T in frames.
    pub window: usize,
    /// Step between window starts in frames.
    pub step: usize,
    /// Interior gaps of at most this many missing frames are linearly interpolated.
    pub max_gap: usize,
    /// The low-pass filter.
    pub filter: FilterConfig,
    /// Dataset means (None until an export computed them; then no scaling is applied).
    pub scales: Option<Scales>,
    /// Whether extraneous trajectories (labels unknown to the marker set) get the extra
    /// class "unlabelled" (index = marker-set length) instead of being left out.
    pub unlabelled_class: bool,
    /// Name of the marker set the classes come from.
    pub markerset: String,
    /// Whether finite differences are scaled by the frame rate (units per second), so
    /// that trials at 60 Hz and 500 Hz give comparable numbers. False = per frame
    /// (the thesis's and auto-marker-label's behaviour).
    pub rate_scaled: bool,
    /// Which lab axis points up (only used by [`Variant::Body`]).
    pub vertical: Vertical,
    /// Minimum horizontal speed of the marker cloud, in metres per second, for its
    /// direction of motion to define the heading of [`Variant::Body`].
    pub heading_min_speed: f64,
    /// Whether model outputs stored as points (angles, forces, Plug-in Gait segment
    /// frames, ...; see [`crate::reorder::model_output_points`]) are removed before
    /// anything else, so that they are neither classes, "unlabelled" windows nor
    /// neighbours.
    pub exclude_model_outputs: bool,
    /// With [`Variant::Body`]: each window's forward axis is the horizontal direction from
    /// the window's marker to the centroid of its neighbours (mean offsets over the
    /// window) instead of the body frame's heading, so the features do not change when
    /// the subject turns about the vertical and need no motion (static trials, treadmill).
    /// Left = up x forward keeps the handedness: a left marker's features are not a right
    /// marker's. The "local" variant of `mocap-label windows`. False in older models.
    pub local_heading: bool,
    /// With [`Variant::Body`]: the own block starts with the window's marker's height
    /// above the trial's floor level ([`crate::body::BodyFrame::floor`]), in metres and
    /// unscaled (it is of order 1). Relative positions alone cannot tell a leg from an
    /// arm (both are chains of markers); the height can. `mocap-label windows
    /// --own-height`. False in older models.
    pub own_height: bool,
    /// With [`Variant::Body`]: the own block gets two values after the height, the mean
    /// over the window of the direction the subject faces
    /// ([`crate::body::BodyFrame::mean_motion`]) along the window's forward and left
    /// axes. With [`FeatureConfig::local_heading`] a marker at the front of the trunk
    /// sees its neighbours as one at the back does, mirrored, and the four head markers
    /// look alike turned by half a turn; the direction faced tells them apart. It is the
    /// direction of the marker cloud's motion where it moves; still frames have none
    /// (zero) unless labels give one ([`crate::facing`]): the truth's for half the
    /// trials of an export, the first labelling pass's when labelling.
    /// `mocap-label windows --facing`. False in older models.
    pub facing: bool,
}

impl Default for FeatureConfig {
    fn default() -> Self {
        FeatureConfig {
            variant: Variant::Relative,
            neighbours: 10,
            window: 10,
            step: 5,
            max_gap: 3,
            filter: FilterConfig::default(),
            scales: None,
            unlabelled_class: false,
            markerset: String::new(),
            rate_scaled: true,
            vertical: Vertical::Auto,
            heading_min_speed: 0.2,
            exclude_model_outputs: true,
            local_heading: false,
            own_height: false,
            facing: false,
        }
    }
}

/// The `heading_min_speed` (m/s) that no marker cloud reaches: [`Variant::Body`] with it
/// keeps the lab's horizontal axes (the "upright" variant of `mocap-label windows`).
pub const UPRIGHT_HEADING_SPEED: f64 = 1e9;

/// Values per neighbour in a frame's feature vector: 3 coordinates, speed, acceleration,
/// visibility flag.
pub const PER_NEIGHBOUR: usize = 6;

impl FeatureConfig {
    /// Number of values of the per-frame block of the window's own marker:
    /// 2 (speed, acceleration) for [`Variant::Relative`], 5 for [`Variant::Absolute`]
    /// (x, y, z, speed, acceleration), and for [`Variant::Body`] 2 plus 1 with
    /// [`FeatureConfig::own_height`] (the height comes first) plus 2 with
    /// [`FeatureConfig::facing`] (after the height).
    pub fn own_features(&self) -> usize {
        match self.variant {
            Variant::Absolute => 5,
            Variant::Body => 2 + usize::from(self.own_height) + 2 * usize::from(self.facing),
            Variant::Relative => 2,
        }
    }

    /// The variant's name as `mocap-label windows --variant` takes it: `relative`,
    /// `absolute`, `body`, `local` for [`Variant::Body`] with
    /// [`FeatureConfig::local_heading`], or `upright` for [`Variant::Body`] without a
    /// heading (`heading_min_speed` at least [`UPRIGHT_HEADING_SPEED`]).
    pub fn variant_name(&self) -> &'static str {
        match self.variant {
            Variant::Relative => "relative",
            Variant::Absolute => "absolute",
            Variant::Body if self.local_heading => "local",
            Variant::Body if self.heading_min_speed >= UPRIGHT_HEADING_SPEED => "upright",
            Variant::Body => "body",
        }
    }

    /// Number of values per frame, F = own block + 6 K (see the crate docs for the layout).
    pub fn n_features(&self) -> usize {
        self.own_features() + PER_NEIGHBOUR * self.neighbours
    }

    /// The scales in use (all 1 when none were computed).
    pub fn scales_or_one(&self) -> Scales {
        self.scales.unwrap_or(Scales::ONE)
    }

    /// Checks the settings: window >= 1, step >= 1, filter order 1..=8, finite positive
    /// cut-off, finite positive scales, `own_height`, `local_heading` and `facing` only
    /// with [`Variant::Body`].
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |s: String| Err(Error::Config(s));
        if self.window == 0 {
            return bad("window must be at least 1 frame".into());
        }
        if self.step == 0 {
            return bad("step must be at least 1 frame".into());
        }
        if self.window > 100_000 {
            return bad(format!("window of {} frames is unreasonable", self.window));
        }
        if self.neighbours > 10_000 {
            return bad(format!("{} neighbours is unreasonable", self.neighbours));
        }
        if self.filter.enabled {
            if !(1..=8).contains(&self.filter.order) {
                return bad(format!("filter order {} outside 1..=8", self.filter.order));
            }
            if !(self.filter.cutoff_hz.is_finite() && self.filter.cutoff_hz > 0.0) {
                return bad(format!("filter cut-off {} Hz", self.filter.cutoff_hz));
            }
        }
        for (on, name) in [
            (self.own_height, "own_height"),
            (self.local_heading, "local_heading"),
            (self.facing, "facing"),
        ] {
            if on && self.variant != Variant::Body {
                return bad(format!(
                    "{name} needs the body variant (it uses the detected vertical), not {}",
                    self.variant_name()
                ));
            }
        }
        if !(self.heading_min_speed.is_finite() && self.heading_min_speed >= 0.0) {
            return bad(format!("heading_min_speed {}", self.heading_min_speed));
        }
        if let Some(s) = &self.scales {
            for (n, v) in [
                ("position", s.position),
                ("velocity", s.velocity),
                ("acceleration", s.acceleration),
                ("own_velocity", s.own_velocity),
                ("own_acceleration", s.own_acceleration),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return bad(format!("scale {n} = {v} (must be finite and > 0)"));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_json() {
        let c = FeatureConfig::default();
        assert_eq!(c.n_features(), 2 + 6 * 10);
        c.validate().unwrap();
        let s = serde_json::to_string(&c).unwrap();
        let back: FeatureConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(back, c);
        // Missing fields take defaults.
        let part: FeatureConfig =
            serde_json::from_str(r#"{"variant":"absolute","neighbours":3}"#).unwrap();
        assert_eq!(part.n_features(), 5 + 18);
        assert_eq!(part.window, 10);
        assert_eq!(part.variant_name(), "absolute");
        let upright = FeatureConfig {
            variant: Variant::Body,
            heading_min_speed: UPRIGHT_HEADING_SPEED,
            ..FeatureConfig::default()
        };
        assert_eq!(upright.variant_name(), "upright");
        let local = FeatureConfig {
            local_heading: true,
            ..upright.clone()
        };
        assert_eq!(local.variant_name(), "local");
        // Older configs (no local_heading key) keep the body frame's heading.
        let old: FeatureConfig = serde_json::from_str(r#"{"variant":"body"}"#).unwrap();
        assert!(!old.local_heading);
        let mut bad = c.clone();
        bad.step = 0;
        assert!(bad.validate().is_err());
        bad = c.clone();
        bad.scales = Some(Scales {
            position: 0.0,
            ..Scales::ONE
        });
        assert!(bad.validate().is_err());
    }
}
