//! Labelling reads the pieces of a trajectory in their source point: preparing the
//! unsplit trial gives every piece exactly the samples it gets in the split trial, its
//! labelling windows are the same, and with `split_runs` the features and the direction
//! faced are bit for bit those of the split trial.

use mocap_features::facing::{facing_from_labels, facing_from_labels_at};
use mocap_features::{
    find_pieces, labelling_windows, prepare, split_pieces_with_gap, FeatureConfig,
    FeatureExtractor, Piece, Variant,
};
use mocap_io::Trial;
use rand::{Rng, SeedableRng};

/// The Plug-in Gait model's feature settings (local variant, own height, facing), with
/// four neighbours.
fn cfg() -> FeatureConfig {
    FeatureConfig {
        variant: Variant::Local,
        own_height: true,
        facing: true,
        neighbours: 4,
        window: 10,
        max_gap: 3,
        ..FeatureConfig::default()
    }
}

/// Eight markers walking (and standing still for frames 150-229), each with gaps of 1 to
/// 14 frames: bridged ones, ones that leave two pieces in one window, long ones.
fn trial(seed: u64) -> Trial {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (nf, np) = (300, 8);
    let mut t = Trial::new(nf, np, 100.0);
    let offsets: Vec<[f32; 3]> = (0..np)
        .map(|_| {
            [
                rng.random_range(-200.0..200.0),
                rng.random_range(-200.0..200.0),
                rng.random_range(100.0..1600.0),
            ]
        })
        .collect();
    for (p, o) in offsets.iter().enumerate() {
        let mut f = rng.random_range(0..20);
        while f < nf {
            let run = rng.random_range(3..40);
            for g in f..(f + run).min(nf) {
                let x = 12.0 * g.min(150) as f32 + 4.0 * (g.max(230) - 230) as f32;
                let wobble = 3.0 * ((g as f32) * 0.3 + p as f32).sin();
                t.set_point(g, p, Some([x + o[0] + wobble, o[1], o[2] + wobble]));
            }
            f += run + rng.random_range(1..15);
        }
    }
    t
}

/// The piece of column `col` holding frame `f`.
fn piece_at(pieces: &[Piece], col: usize, f: usize) -> Option<usize> {
    pieces
        .iter()
        .position(|p| p.source == col && p.first <= f && f <= p.last)
}

#[test]
fn pieces_read_in_their_points_equal_the_split_trial() {
    let cfg = cfg();
    let mut faced = 0;
    for seed in 0..6 {
        let t = trial(seed);
        let (split, pieces) = split_pieces_with_gap(&t, cfg.max_gap);
        assert_eq!(find_pieces(&t, cfg.max_gap), pieces);
        let whole = prepare(&t, &cfg);
        let parts = prepare(&split, &cfg);
        // Every piece's prepared samples, bit for bit; nothing outside the pieces.
        for f in 0..t.frames() {
            for col in 0..t.n_points() {
                let i = piece_at(&pieces, col, f);
                for c in 0..3 {
                    let v = whole.points[[f, col, c]];
                    match i {
                        Some(i) => assert_eq!(v.to_bits(), parts.points[[f, i, c]].to_bits()),
                        None => assert!(v.is_nan(), "seed {seed}: frame {f} point {col}"),
                    }
                }
            }
        }
        assert_eq!(whole.body, parts.body, "seed {seed}: body frame");
        // The same windows, in the same order, a piece's windows in its point.
        let step = 15;
        let ww = labelling_windows(&whole, &cfg, step);
        let wp = labelling_windows(&parts, &cfg, step);
        assert_eq!(ww.len(), wp.len());
        for (a, b) in ww.iter().zip(&wp) {
            assert_eq!((a.first, a.last), (b.first, b.last));
            let i = piece_at(&pieces, a.marker as usize, a.first as usize);
            assert_eq!(i, Some(b.marker as usize));
        }
        // Features with one candidate per run equal those of the split trial.
        let n = ww.len() * cfg.window * cfg.n_features();
        let (mut xw, mut xp) = (vec![0f32; n], vec![0f32; n]);
        FeatureExtractor::new(&cfg)
            .split_runs(true)
            .compute(&whole, &ww, &mut xw)
            .unwrap();
        FeatureExtractor::new(&cfg)
            .compute(&parts, &wp, &mut xp)
            .unwrap();
        let differ = xw
            .iter()
            .zip(&xp)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(
            differ, 0,
            "seed {seed}: {differ} of {n} feature values differ"
        );
        // Without split runs a point with two pieces in a window is one candidate: the
        // test trials have such windows.
        let mut xm = vec![0f32; n];
        FeatureExtractor::new(&cfg)
            .compute(&whole, &ww, &mut xm)
            .unwrap();
        assert_ne!(xm, xp, "seed {seed}: no window sees two pieces of a point");
        // The direction faced from per-piece labels, read through the points.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed + 100);
        let class: Vec<Option<usize>> = (0..pieces.len())
            .map(|_| rng.random_bool(0.9).then(|| rng.random_range(0..4)))
            .collect();
        let pairs = [(0, 1), (2, 3)];
        let by_piece = facing_from_labels(&parts, &class, &pairs);
        let by_point = facing_from_labels_at(
            &whole,
            |f, col| piece_at(&pieces, col, f).and_then(|i| class[i]),
            &pairs,
        );
        assert_eq!(by_piece, by_point, "seed {seed}: direction faced");
        faced += usize::from(by_piece.is_some());
    }
    assert!(faced > 0, "no trial gave a direction faced");
}
