//! Butterworth design and filtfilt against scipy reference vectors
//! (tests/reference/make_reference.py -> butter_filtfilt.json), signals in metres as
//! `prepare` filters them. Absolute tolerance 1e-9; the residual differences come from
//! the ill-conditioned `lfilter_zi` solve at high order and low cut-off (condition ~2e6
//! for order 4 at 6 Hz / 500 Hz), so they grow with the signal magnitude.

use mocap_features::preprocess::{butter_lowpass, filter_for, FiltScratch};
use mocap_features::FeatureConfig;

#[derive(serde::Deserialize)]
struct Case {
    order: usize,
    rate: f64,
    cutoff: f64,
    b: Vec<f64>,
    a: Vec<f64>,
    zi: Vec<f64>,
    padlen: usize,
    x: Vec<f64>,
    y: Vec<f64>,
}

#[derive(serde::Deserialize)]
struct Reference {
    cases: Vec<Case>,
}

fn reference() -> Reference {
    let text = include_str!("reference/butter_filtfilt.json");
    serde_json::from_str(text).expect("reference JSON parses")
}

#[test]
fn matches_scipy_to_1e9() {
    let r = reference();
    assert!(r.cases.len() >= 100);
    let mut worst = 0.0f64;
    let mut short = 0;
    for c in &r.cases {
        let iir = butter_lowpass(c.order, c.cutoff / (c.rate / 2.0)).expect("design");
        for (ours, theirs) in iir.b.iter().zip(&c.b).chain(iir.a.iter().zip(&c.a)) {
            assert!(
                (ours - theirs).abs() <= 1e-12 * theirs.abs().max(1.0),
                "order {} wn {}: coefficient {ours} vs {theirs}",
                c.order,
                c.cutoff / (c.rate / 2.0)
            );
        }
        for (ours, theirs) in iir.lfilter_zi().iter().zip(&c.zi) {
            assert!((ours - theirs).abs() <= 1e-10 * theirs.abs().max(1.0));
        }
        // The config path designs the same filter.
        let cfg = FeatureConfig {
            filter: mocap_features::FilterConfig {
                enabled: true,
                order: c.order,
                cutoff_hz: c.cutoff,
            },
            ..FeatureConfig::default()
        };
        assert_eq!(filter_for(&cfg, c.rate).unwrap(), iir);
        // We always pass the default pad; filtfilt_in_place clamps it to len - 1.
        if c.padlen < iir.default_padlen() {
            short += 1;
        }
        let mut x = c.x.clone();
        let mut s = FiltScratch::new(&iir);
        iir.filtfilt_in_place(&mut x, iir.default_padlen(), &mut s);
        assert_eq!(x.len(), c.y.len());
        for (i, (ours, theirs)) in x.iter().zip(&c.y).enumerate() {
            let e = (ours - theirs).abs();
            worst = worst.max(e);
            assert!(
                e <= 1e-9,
                "order {} rate {} cutoff {} len {} sample {i}: {ours} vs {theirs}",
                c.order,
                c.rate,
                c.cutoff,
                c.x.len()
            );
        }
    }
    assert!(short > 20, "short runs are covered ({short})");
    eprintln!("worst filtfilt difference vs scipy: {worst:e}");
}

#[test]
fn nyquist_and_bad_cutoffs_skip_the_filter() {
    let mut cfg = FeatureConfig::default();
    assert!(filter_for(&cfg, 100.0).is_some());
    assert!(filter_for(&cfg, 12.0).is_none(), "6 Hz at 12 Hz is Nyquist");
    assert!(filter_for(&cfg, 0.0).is_none());
    assert!(filter_for(&cfg, f64::NAN).is_none());
    cfg.filter.cutoff_hz = -1.0;
    assert!(filter_for(&cfg, 100.0).is_none());
    cfg.filter.cutoff_hz = 6.0;
    cfg.filter.enabled = false;
    assert!(filter_for(&cfg, 100.0).is_none());
}
