//! [`FeatureConfig`]: every setting between a read trial and the network's input, in one
//! serialisable struct saved with every exported training set and every model.

use serde::{Deserialize, Serialize};

use crate::Error;

/// How the neighbour positions of a feature vector are expressed.
///
/// Stored lower-case (`"local"`). Files written before the variant was one enum say
/// `"body"` plus `local_heading: true` for [`Variant::Local`] and `"body"` plus a
/// `heading_min_speed` of at least 1e9 m/s for [`Variant::Upright`]; they still load
/// (see [`FeatureConfig`]'s deserialiser).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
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
    /// vertical axis detected from the trial and the heading from the marker cloud's motion
    /// (where it moves at least [`FeatureConfig::heading_min_speed`]).
    Body,
    /// [`Variant::Body`] without the heading: the detected vertical is the third
    /// coordinate, the horizontal axes stay the lab's.
    Upright,
    /// [`Variant::Upright`] with each window turned about the vertical so that its
    /// neighbours' centroid lies ahead: forward is the horizontal direction from the
    /// window's marker to the centroid of its neighbours (mean offsets over the window),
    /// so the features do not change when the subject turns and need no motion (static
    /// trials, treadmill). Left = up x forward keeps the handedness: a left marker's
    /// features are not a right marker's. A window whose neighbours are all straight
    /// above or below keeps the upright axes.
    Local,
}

impl Variant {
    /// Every variant, in the order of their names in help texts.
    pub const ALL: [Variant; 5] = [
        Variant::Relative,
        Variant::Absolute,
        Variant::Body,
        Variant::Upright,
        Variant::Local,
    ];

    /// The variant's name, as stored and as `mocap-label windows --variant` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Relative => "relative",
            Variant::Absolute => "absolute",
            Variant::Body => "body",
            Variant::Upright => "upright",
            Variant::Local => "local",
        }
    }

    /// Whether the features use the body-aligned frame (detected vertical, floor, the
    /// direction of motion): [`Variant::Body`], [`Variant::Upright`] and
    /// [`Variant::Local`], the only variants that take [`FeatureConfig::own_height`] and
    /// [`FeatureConfig::facing`].
    pub fn uses_body_frame(self) -> bool {
        matches!(self, Variant::Body | Variant::Upright | Variant::Local)
    }

    /// The least speed (m/s) of the marker cloud for its direction of motion to be the
    /// heading of the body frame: `heading_min_speed` for [`Variant::Body`], `None` for
    /// the variants whose heading never follows the motion.
    pub fn heading_speed(self, heading_min_speed: f64) -> Option<f64> {
        match self {
            Variant::Body => Some(heading_min_speed),
            _ => None,
        }
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Variant {
    type Err = Error;

    /// Parses a [`Variant::name`].
    fn from_str(s: &str) -> Result<Variant, Error> {
        Variant::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Variant::ALL.iter().map(|v| v.name()).collect();
                Error::Config(format!(
                    "unknown variant {s:?} (expected one of {})",
                    names.join(", ")
                ))
            })
    }
}

/// Which lab axis points up (used by the variants of the body frame).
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
///
/// Serialised as its fields (missing ones take the defaults when read). Files written
/// before [`Variant`] had five values still load: `"variant": "body"` with
/// `"local_heading": true` reads as [`Variant::Local`], and with a `heading_min_speed` of
/// at least 1e9 m/s (a speed no marker cloud reaches) as [`Variant::Upright`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StoredFeatureConfig")]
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
    /// Which lab axis points up (used by the variants of the body frame,
    /// [`Variant::uses_body_frame`]).
    pub vertical: Vertical,
    /// Minimum horizontal speed of the marker cloud, in metres per second, for its
    /// direction of motion to define the heading of [`Variant::Body`] (the other variants
    /// do not use it).
    pub heading_min_speed: f64,
    /// Whether model outputs stored as points (angles, forces, Plug-in Gait segment
    /// frames, ...; see [`crate::reorder::model_output_points`]) are removed before
    /// anything else, so that they are neither classes, "unlabelled" windows nor
    /// neighbours.
    pub exclude_model_outputs: bool,
    /// With a variant of the body frame ([`Variant::uses_body_frame`]): the own block
    /// starts with the window's marker's height
    /// above the trial's floor level ([`crate::body::BodyFrame::floor`]), in metres and
    /// unscaled (it is of order 1). Relative positions alone cannot tell a leg from an
    /// arm (both are chains of markers); the height can. `mocap-label windows
    /// --own-height`. False in older models.
    pub own_height: bool,
    /// Length of the window, in seconds, centred on each frame, over which the floor
    /// level of [`FeatureConfig::own_height`] is the median of the frames' low heights
    /// ([`crate::body::BodyFrame::floors`]): a subject going down stairs or a ramp keeps
    /// the floor under their feet. 0 takes one level for the whole trial (the built-in
    /// models were trained with it; on a level floor the two agree). Files without the
    /// key read 4 s.
    pub floor_window_s: f64,
    /// Least difference, in metres, between the floor under a frame (the median over
    /// [`FeatureConfig::floor_window_s`]) and the trial's level for the frame to take
    /// its own: smaller differences are the body's own motion (a crouch, a flip, a roll
    /// on the floor), not a floor of another height. Less than a stair's riser.
    pub floor_min_change_m: f64,
    /// With a variant of the body frame: the own block gets two values after the height,
    /// the mean over the window of the direction the subject faces
    /// ([`crate::body::BodyFrame::mean_motion`]) along the window's forward and left
    /// axes. With [`Variant::Local`] a marker at the front of the trunk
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
            own_height: false,
            floor_window_s: 4.0,
            floor_min_change_m: 0.1,
            facing: false,
        }
    }
}

/// Values per neighbour in a frame's feature vector: 3 coordinates, speed, acceleration,
/// visibility flag.
pub const PER_NEIGHBOUR: usize = 6;

impl FeatureConfig {
    /// Number of values of the per-frame block of the window's own marker:
    /// 2 (speed, acceleration) for [`Variant::Relative`], 5 for [`Variant::Absolute`]
    /// (x, y, z, speed, acceleration), and for the variants of the body frame 2 plus 1
    /// with [`FeatureConfig::own_height`] (the height comes first) plus 2 with
    /// [`FeatureConfig::facing`] (after the height).
    pub fn own_features(&self) -> usize {
        match self.variant {
            Variant::Absolute => 5,
            Variant::Body | Variant::Upright | Variant::Local => {
                2 + usize::from(self.own_height) + 2 * usize::from(self.facing)
            }
            Variant::Relative => 2,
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
    /// cut-off, finite positive scales, `own_height` and `facing` only with a variant of
    /// the body frame ([`Variant::uses_body_frame`]).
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
        if !(self.floor_window_s.is_finite() && (0.0..=3600.0).contains(&self.floor_window_s)) {
            return bad(format!(
                "floor_window_s = {} (seconds, 0 for one floor level per trial, at most 3600)",
                self.floor_window_s
            ));
        }
        if !(self.floor_min_change_m.is_finite() && self.floor_min_change_m >= 0.0) {
            return bad(format!(
                "floor_min_change_m = {} (metres, at least 0)",
                self.floor_min_change_m
            ));
        }
        for (on, name) in [(self.own_height, "own_height"), (self.facing, "facing")] {
            if on && !self.variant.uses_body_frame() {
                return bad(format!(
                    "{name} needs a variant of the body frame (body, upright or local: it \
                     uses the detected vertical), not {}",
                    self.variant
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

/// The least `heading_min_speed` (m/s) with which files written before [`Variant`] had
/// five values stored [`Variant::Upright`] (as [`Variant::Body`] with a heading no marker
/// cloud reaches). Only read, never written.
const LEGACY_UPRIGHT_SPEED: f64 = 1e9;

/// [`FeatureConfig`] as stored: its fields, each defaulted, plus the `local_heading` of
/// files written before [`Variant::Local`] existed.
#[derive(Deserialize)]
#[serde(default)]
struct StoredFeatureConfig {
    variant: Variant,
    neighbours: usize,
    window: usize,
    step: usize,
    max_gap: usize,
    filter: FilterConfig,
    scales: Option<Scales>,
    unlabelled_class: bool,
    markerset: String,
    rate_scaled: bool,
    vertical: Vertical,
    heading_min_speed: f64,
    exclude_model_outputs: bool,
    /// Old form of [`Variant::Local`]: `"variant": "body"` with this true.
    local_heading: bool,
    own_height: bool,
    floor_window_s: f64,
    floor_min_change_m: f64,
    facing: bool,
}

impl Default for StoredFeatureConfig {
    fn default() -> Self {
        let d = FeatureConfig::default();
        StoredFeatureConfig {
            variant: d.variant,
            neighbours: d.neighbours,
            window: d.window,
            step: d.step,
            max_gap: d.max_gap,
            filter: d.filter,
            scales: d.scales,
            unlabelled_class: d.unlabelled_class,
            markerset: d.markerset,
            rate_scaled: d.rate_scaled,
            vertical: d.vertical,
            heading_min_speed: d.heading_min_speed,
            exclude_model_outputs: d.exclude_model_outputs,
            local_heading: false,
            own_height: d.own_height,
            floor_window_s: d.floor_window_s,
            floor_min_change_m: d.floor_min_change_m,
            facing: d.facing,
        }
    }
}

impl TryFrom<StoredFeatureConfig> for FeatureConfig {
    type Error = String;

    /// Maps the old forms: `body` + `local_heading` is [`Variant::Local`], `body` with a
    /// `heading_min_speed` of at least 1e9 m/s is [`Variant::Upright`] (their
    /// `heading_min_speed`, which they do not use, becomes the default).
    fn try_from(s: StoredFeatureConfig) -> Result<FeatureConfig, String> {
        let legacy_upright = s.heading_min_speed >= LEGACY_UPRIGHT_SPEED;
        let variant = match (s.variant, s.local_heading) {
            (Variant::Body | Variant::Upright | Variant::Local, true) => Variant::Local,
            (v, true) => {
                return Err(format!(
                    "local_heading needs the body variant, not {v} (write \"variant\": \"local\")"
                ))
            }
            (Variant::Body, false) if legacy_upright => Variant::Upright,
            (v, false) => v,
        };
        let heading_min_speed = if legacy_upright && variant != Variant::Body {
            FeatureConfig::default().heading_min_speed
        } else {
            s.heading_min_speed
        };
        Ok(FeatureConfig {
            variant,
            neighbours: s.neighbours,
            window: s.window,
            step: s.step,
            max_gap: s.max_gap,
            filter: s.filter,
            scales: s.scales,
            unlabelled_class: s.unlabelled_class,
            markerset: s.markerset,
            rate_scaled: s.rate_scaled,
            vertical: s.vertical,
            heading_min_speed,
            exclude_model_outputs: s.exclude_model_outputs,
            own_height: s.own_height,
            floor_window_s: s.floor_window_s,
            floor_min_change_m: s.floor_min_change_m,
            facing: s.facing,
        })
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
        assert_eq!(part.variant, Variant::Absolute);
        let mut bad = c.clone();
        bad.step = 0;
        assert!(bad.validate().is_err());
        bad = c.clone();
        bad.scales = Some(Scales {
            position: 0.0,
            ..Scales::ONE
        });
        assert!(bad.validate().is_err());
        bad = FeatureConfig {
            own_height: true,
            ..FeatureConfig::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("own_height"));
    }

    #[test]
    fn every_variant_round_trips_by_its_name() {
        for v in Variant::ALL {
            assert_eq!(v.name().parse::<Variant>().unwrap(), v);
            let c = FeatureConfig {
                variant: v,
                own_height: v.uses_body_frame(),
                ..FeatureConfig::default()
            };
            let text = serde_json::to_string(&c).unwrap();
            assert!(text.contains(&format!("\"variant\":\"{v}\"")), "{text}");
            assert!(!text.contains("local_heading"), "{text}");
            assert_eq!(serde_json::from_str::<FeatureConfig>(&text).unwrap(), c);
        }
        assert!("sideways".parse::<Variant>().is_err());
    }

    #[test]
    fn the_old_forms_of_upright_and_local_load() {
        let read = |s: &str| serde_json::from_str::<FeatureConfig>(s).unwrap();
        let upright = read(r#"{"variant":"body","heading_min_speed":1000000000.0}"#);
        assert_eq!(upright.variant, Variant::Upright);
        assert_eq!(upright, read(r#"{"variant":"upright"}"#));
        let local = read(
            r#"{"variant":"body","heading_min_speed":1e9,"local_heading":true,"own_height":true}"#,
        );
        assert_eq!(local.variant, Variant::Local);
        assert_eq!(local, read(r#"{"variant":"local","own_height":true}"#));
        assert_eq!(local.n_features(), 3 + 6 * 10);
        // Older configs (no local_heading key) keep the body frame's heading.
        let body = read(r#"{"variant":"body","heading_min_speed":0.5}"#);
        assert_eq!(body.variant, Variant::Body);
        assert_eq!(body.heading_min_speed, 0.5);
        assert_eq!(
            body.variant.heading_speed(body.heading_min_speed),
            Some(0.5)
        );
        assert_eq!(
            upright.variant.heading_speed(upright.heading_min_speed),
            None
        );
        let e =
            serde_json::from_str::<FeatureConfig>(r#"{"variant":"relative","local_heading":true}"#)
                .unwrap_err()
                .to_string();
        assert!(e.contains("local_heading"), "{e}");
    }
}
