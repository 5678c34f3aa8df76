//! One trial of an export: loaded, reordered into the marker set, prepared, and cut into
//! windows with their classes.

use mocap_io::markerset::MarkerSet;

use crate::config::FeatureConfig;
use crate::preprocess::{prepare, Prepared};
use crate::reorder::{model_output_points, reorder, without_points};
use crate::windows::{windows_of_point, Window};
use crate::Error;

use super::source::TrialSource;

/// One loaded, prepared trial with its windows and their classes.
pub(super) struct Loaded {
    /// The reordered trial, prepared.
    pub prepared: Prepared,
    /// Every window of its classed points, point by point.
    pub windows: Vec<Window>,
    /// The class of each window.
    pub classes: Vec<i64>,
    /// Frames of the trial as read.
    pub frames: usize,
    /// Its rate (Hz).
    pub rate: f64,
}

/// Loads trial `i` of `src`: coded gaps hidden, model outputs dropped (when
/// `cfg.exclude_model_outputs`), reordered into `set`, prepared (with the labels'
/// facing direction for its still frames when `cfg.facing` and
/// [`still_facing_from_truth`]), and its windows: every set marker's (class = set
/// index) and, with `cfg.unlabelled_class`, every extraneous trajectory's (class = set
/// length).
pub(super) fn load_one(
    src: &mut dyn TrialSource,
    i: usize,
    set: &MarkerSet,
    cfg: &FeatureConfig,
) -> Result<Loaded, mocap_io::Error> {
    let mut trial = src.load(i)?;
    trial.hide_coded_gaps();
    if cfg.exclude_model_outputs {
        let drop = model_output_points(&trial);
        if !drop.is_empty() {
            trial = without_points(&trial, &drop).0;
        }
    }
    let r = reorder(&trial, set);
    let mut prepared = prepare(&r.trial, cfg);
    if cfg.facing && still_facing_from_truth(i) {
        let class: Vec<Option<usize>> = (0..prepared.n_points()).map(|p| r.class_of(p)).collect();
        let labels: Vec<&str> = set.markers.iter().map(|m| m.label.as_str()).collect();
        let pairs = crate::facing::bilateral_pairs(&labels);
        if let Some(dir) = crate::facing::facing_from_labels(&prepared, &class, &pairs) {
            if let Some(body) = prepared.body.as_mut() {
                body.fill_still(dir);
            }
        }
    }
    let mut windows = Vec::new();
    let mut classes = Vec::new();
    for p in 0..prepared.n_points() {
        let class = match r.class_of(p) {
            Some(c) => c as i64,
            None if cfg.unlabelled_class => r.n_set as i64,
            None => continue,
        };
        let before = windows.len();
        windows_of_point(&prepared, i as u32, p, cfg, &mut windows);
        classes.resize(windows.len().max(before), class);
    }
    Ok(Loaded {
        prepared,
        windows,
        classes,
        frames: trial.frames(),
        rate: trial.rate,
    })
}

/// What an export does with a trial that fails to load: skip it (recorded, with the
/// error, for the manifest's `skipped`) or fail.
pub(super) struct Unreadable {
    /// Skip instead of failing.
    pub skip: bool,
    /// Per trial: skipped in the first pass (not loaded again).
    pub failed: Vec<bool>,
    /// Trials skipped: (path, error).
    pub skipped: Vec<(String, String)>,
}

impl Unreadable {
    /// For `n` trials, skipping them when `skip`.
    pub fn new(n: usize, skip: bool) -> Unreadable {
        Unreadable {
            skip,
            failed: vec![false; n],
            skipped: Vec::new(),
        }
    }

    /// Trial `i` of `src` failed with `e`: recorded when skipping, else the error (naming
    /// the trial's path).
    pub fn fail(
        &mut self,
        src: &dyn TrialSource,
        i: usize,
        e: mocap_io::Error,
    ) -> Result<(), Error> {
        if !self.skip {
            return Err(Error::Trial(e.in_file(src.path(i))));
        }
        if let Some(f) = self.failed.get_mut(i) {
            *f = true;
        }
        self.skipped.push((src.path(i), e.to_string()));
        Ok(())
    }
}

/// Whether trial `i` of an export with [`FeatureConfig::facing`] gets the direction its
/// labels give for its still frames ([`crate::facing::facing_from_labels`]): half the
/// trials, chosen by a hash of the index (not its parity, which a caller's ordering of
/// trials could correlate with anything), so that the network learns still frames both
/// with the direction (the labelling pass that has one) and without (the first pass).
pub fn still_facing_from_truth(i: usize) -> bool {
    let mut z = (i as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) & 1 == 1
}

#[cfg(test)]
mod tests {
    use super::still_facing_from_truth;

    /// Half the trials (within a few per cent over 10,000), not in runs of parity.
    #[test]
    fn still_facing_goes_to_half_the_trials() {
        let n = (0..10_000).filter(|&i| still_facing_from_truth(i)).count();
        assert!((4_800..5_200).contains(&n), "{n}");
        let even = (0..10_000)
            .step_by(2)
            .filter(|&i| still_facing_from_truth(i))
            .count();
        assert!((2_350..2_650).contains(&even), "{even}");
    }
}
