//! The first pass of an export: the feature scales (thesis 5.3.4: means of absolute
//! relative coordinates, speeds and accelerations) over a sample of every trial's
//! windows.

use mocap_io::markerset::MarkerSet;

use crate::config::{FeatureConfig, Scales};
use crate::features::{FeatureExtractor, ScaleAccumulator};
use crate::windows::Window;
use crate::Error;

use super::load::{load_one, Unreadable};
use super::source::TrialSource;

/// Windows whose features are computed at once.
const CHUNK: usize = 1024;

/// The scales for `cfg` (its own scales ignored) from at most `sample` windows per
/// trial of `src` (evenly spread over its windows), in trial and window order; the
/// trials that fail to load go to `unreadable` (and are left out). Memory: one
/// prepared trial and the features of [`CHUNK`] windows.
pub(super) fn scale_pass(
    src: &mut dyn TrialSource,
    set: &MarkerSet,
    cfg: &FeatureConfig,
    sample: usize,
    unreadable: &mut Unreadable,
) -> Result<Scales, Error> {
    let mut raw = cfg.clone();
    raw.scales = None;
    let mut fx = FeatureExtractor::new(&raw);
    let ws = fx.window_size();
    let mut buf = vec![0.0f32; CHUNK * ws];
    let mut acc = ScaleAccumulator::default();
    let mut pick: Vec<Window> = Vec::with_capacity(CHUNK);
    for i in 0..src.count() {
        let l = match load_one(src, i, set, &raw) {
            Ok(l) => l,
            Err(e) => {
                unreadable.fail(src, i, e)?;
                continue;
            }
        };
        let total = l.windows.len();
        let take = total.min(sample.max(1));
        let mut j = 0;
        while j < take {
            pick.clear();
            while pick.len() < CHUNK && j < take {
                pick.push(l.windows[j * total / take]);
                j += 1;
            }
            let b = &mut buf[..pick.len() * ws];
            fx.compute(&l.prepared, &pick, b)?;
            for (w, x) in pick.iter().zip(b.chunks_exact(ws)) {
                acc.add(&raw, x, w.len());
            }
        }
    }
    Ok(acc.finish())
}

/// The scales an export would compute for `src` (pass 1 only, at most `sample` windows
/// per trial), without writing anything. Errors: a trial that fails to load, or a
/// feature computation that fails.
pub fn compute_scales(
    src: &mut dyn TrialSource,
    set: &MarkerSet,
    cfg: &FeatureConfig,
    sample: usize,
) -> Result<Scales, Error> {
    let mut unreadable = Unreadable::new(src.count(), false);
    scale_pass(src, set, cfg, sample, &mut unreadable)
}

#[cfg(test)]
mod tests {
    use mocap_io::markerset::{MarkerDef, MarkerSet};
    use mocap_io::Trial;

    use super::*;
    use crate::export::{export, ExportOptions, MemorySource};
    use crate::preprocess::prepare;
    use crate::reorder::reorder;
    use crate::windows::windows;

    fn set() -> MarkerSet {
        MarkerSet::new(
            "tiny",
            ["A", "B", "C"]
                .iter()
                .map(|l| MarkerDef::new(l, ""))
                .collect(),
        )
    }

    /// Markers A, B, C moving apart, B with a gap: more than [`CHUNK`] windows.
    fn trial(frames: usize) -> Trial {
        let mut t = Trial::new(frames, 3, 100.0);
        t.labels = vec!["A".into(), "B".into(), "C".into()];
        for f in 0..frames {
            let s = f as f32 / 100.0;
            let x = 1000.0 * s;
            t.set_point(f, 0, Some([x, 200.0, 900.0 + 10.0 * (5.0 * s).sin()]));
            if !(40..90).contains(&f) {
                t.set_point(f, 1, Some([x + 80.0, 30.0 * s, 1000.0]));
            }
            t.set_point(f, 2, Some([x - 50.0 * s * s, -150.0, 950.0]));
        }
        t
    }

    /// The scales of every window computed in one batch, as the pass computed them
    /// before it worked in chunks, equal the chunked pass's, and the export's.
    #[test]
    fn chunked_scales_equal_one_batch_and_the_export() {
        let (set, cfg) = (set(), FeatureConfig::default());
        let t = trial(4000);
        let prepared = prepare(&reorder(&t, &set).trial, &cfg);
        let all = windows(&prepared, 0, &cfg);
        assert!(all.len() > 2 * CHUNK, "{}", all.len());
        let mut fx = FeatureExtractor::new(&cfg);
        let ws = fx.window_size();
        let mut x = vec![0.0; all.len() * ws];
        fx.compute(&prepared, &all, &mut x).unwrap();
        let mut acc = ScaleAccumulator::default();
        for (w, v) in all.iter().zip(x.chunks_exact(ws)) {
            acc.add(&cfg, v, w.len());
        }
        let one_batch = acc.finish();
        let mut src = MemorySource {
            trials: vec![("t.c3d".into(), t)],
        };
        let chunked = compute_scales(&mut src, &set, &cfg, usize::MAX).unwrap();
        assert_eq!(chunked, one_batch);
        let dir = tempfile::tempdir().unwrap();
        let opts = ExportOptions {
            scale_sample: usize::MAX,
            ..ExportOptions::default()
        };
        let sum = export(&mut src, &set, &cfg, dir.path(), &opts).unwrap();
        assert_eq!(sum.config.scales, Some(one_batch));
    }
}
