//! Feature layout on hand-made trials with known answers, missing data, rate and point
//! order invariance, and the body-aligned variant.

use mocap_features::config::PER_NEIGHBOUR;
use mocap_features::{
    compute_array, prepare, windows, FeatureConfig, FeatureExtractor, Scales, Variant, Window,
};
use mocap_io::Trial;
use rand::{Rng, SeedableRng};

fn no_filter(variant: Variant, k: usize) -> FeatureConfig {
    let mut c = FeatureConfig {
        variant,
        neighbours: k,
        max_gap: 0,
        ..FeatureConfig::default()
    };
    c.filter.enabled = false;
    c
}

/// A moves at 1 m/s along x (10 mm per frame at 100 Hz) at z = 1 m; B = A + 100 mm x;
/// C = A + 300 mm y, missing at frame 3; D = A + 50 mm z but only from frame 20.
fn scene() -> Trial {
    let mut t = Trial::new(30, 4, 100.0);
    t.labels = vec!["A".into(), "B".into(), "C".into(), "D".into()];
    for f in 0..30 {
        let x = 10.0 * f as f32;
        t.set_point(f, 0, Some([x, 0.0, 1000.0]));
        t.set_point(f, 1, Some([x + 100.0, 0.0, 1000.0]));
        if f != 3 {
            t.set_point(f, 2, Some([x, 300.0, 1000.0]));
        }
        if f >= 20 {
            t.set_point(f, 3, Some([x, 0.0, 1050.0]));
        }
    }
    t
}

fn close(a: f32, b: f64) -> bool {
    (a as f64 - b).abs() < 1e-5
}

#[test]
fn relative_layout_known_answers() {
    let cfg = no_filter(Variant::Relative, 3);
    assert_eq!(cfg.n_features(), 2 + 3 * PER_NEIGHBOUR);
    let p = prepare(&scene(), &cfg);
    let w = [Window {
        trial: 0,
        marker: 0,
        first: 0,
        last: 9,
    }];
    let x = compute_array(&p, &w, &cfg).unwrap();
    let f = cfg.n_features();
    assert_eq!(x.shape(), &[1, 10, f]);
    for t in 0..10usize {
        let r: Vec<f32> = x.slice(ndarray::s![0, t, ..]).to_vec();
        assert!(close(r[0], 1.0), "own speed 1 m/s: {}", r[0]);
        assert!(close(r[1], 0.0));
        // Nearest: B at +0.1 m x, static relative to A.
        assert!(close(r[2], 0.1) && close(r[3], 0.0) && close(r[4], 0.0));
        assert!(close(r[5], 0.0) && close(r[6], 0.0) && r[7] == 1.0);
        // Then C at +0.3 m y, hidden at frame 3.
        let c = &r[8..14];
        if t == 3 {
            assert_eq!(c, &[0.0; 6]);
        } else {
            assert!(close(c[0], 0.0) && close(c[1], 0.3) && close(c[2], 0.0));
            assert_eq!(c[5], 1.0);
            // Speed is 0 everywhere it is defined (frames next to the gap give 0 too).
            assert!(close(c[3], 0.0) && close(c[4], 0.0));
        }
        // D is not visible in frames 0..=9: its slot is zero padding.
        assert_eq!(&r[14..20], &[0.0; 6]);
    }
    // In frames 20..=29, D (0.05 m) becomes the nearest.
    let w2 = [Window {
        trial: 0,
        marker: 0,
        first: 20,
        last: 29,
    }];
    let x2 = compute_array(&p, &w2, &cfg).unwrap();
    assert!(close(x2[[0, 0, 4]], 0.05) && close(x2[[0, 0, 2]], 0.0));
    assert!(close(x2[[0, 0, 8]], 0.1), "B second");
}

#[test]
fn partial_window_is_zero_padded_and_scales_divide() {
    let mut cfg = no_filter(Variant::Relative, 2);
    cfg.scales = Some(Scales {
        position: 0.1,
        velocity: 2.0,
        acceleration: 1.0,
        own_velocity: 4.0,
        own_acceleration: 1.0,
        windows: 1,
    });
    let p = prepare(&scene(), &cfg);
    let w = [Window {
        trial: 0,
        marker: 0,
        first: 26,
        last: 29,
    }];
    let x = compute_array(&p, &w, &cfg).unwrap();
    assert!(close(x[[0, 0, 0]], 0.25), "1 m/s / 4");
    assert!(close(x[[0, 0, 4]], 0.5), "D at 0.05 m / 0.1");
    for t in 4..10usize {
        assert!(x.slice(ndarray::s![0, t, ..]).iter().all(|v| *v == 0.0));
    }
}

#[test]
fn absolute_layout_and_acceleration_units() {
    let mut t = Trial::new(12, 2, 100.0);
    for f in 0..12 {
        let x = (f * f) as f32; // mm: v = (2f - 1) mm/frame, a = 2 mm/frame^2
        t.set_point(f, 0, Some([x, 0.0, 0.0]));
        t.set_point(f, 1, Some([x, 200.0, 0.0]));
    }
    let cfg = no_filter(Variant::Absolute, 1);
    assert_eq!(cfg.n_features(), 5 + 6);
    let p = prepare(&t, &cfg);
    let w = [Window {
        trial: 0,
        marker: 0,
        first: 0,
        last: 9,
    }];
    let x = compute_array(&p, &w, &cfg).unwrap();
    for f in 0..10 {
        let v = if f == 0 {
            0.1
        } else {
            0.1 * (2 * f - 1) as f64
        };
        assert!(close(x[[0, f, 0]], (f * f) as f64 * 1e-3));
        assert!(close(x[[0, f, 3]], v), "frame {f}: {} vs {v}", x[[0, f, 3]]);
        assert!(close(x[[0, f, 4]], 20.0), "20 m/s^2");
        // Neighbour in lab coordinates, same speed.
        assert!(close(x[[0, f, 6]], 0.2));
        assert!(close(x[[0, f, 8]], v) && x[[0, f, 10]] == 1.0);
    }
}

/// The same motion sampled at 60 Hz and 500 Hz gives the same speed and acceleration.
#[test]
fn rate_scaled_derivatives_are_comparable() {
    let mut vals = Vec::new();
    for rate in [60.0f64, 500.0] {
        let n = 40;
        let mut t = Trial::new(n, 2, rate);
        for f in 0..n {
            let s = f as f64 / rate;
            let x = 1000.0 * (1.5 * s + 0.5 * 4.0 * s * s); // v = 1.5 + 4 s, a = 4 m/s^2
            t.set_point(f, 0, Some([x as f32, 0.0, 0.0]));
            t.set_point(f, 1, Some([x as f32, 100.0, 0.0]));
        }
        let cfg = no_filter(Variant::Relative, 1);
        let p = prepare(&t, &cfg);
        let w = [Window {
            trial: 0,
            marker: 0,
            first: 5,
            last: 14,
        }];
        let x = compute_array(&p, &w, &cfg).unwrap();
        let s5 = 5.0 / rate;
        assert!(
            (x[[0, 0, 1]] as f64 - 4.0).abs() < 0.05 * 4.0,
            "acc {}",
            x[[0, 0, 1]]
        );
        vals.push((x[[0, 0, 0]] as f64, 1.5 + 4.0 * s5));
    }
    for (v, expect) in &vals {
        assert!((v - expect).abs() < 0.05, "{v} vs {expect}");
    }
}

fn random_trial(seed: u64, points: usize, frames: usize, missing: f64) -> Trial {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut t = Trial::new(frames, points, 100.0);
    for p in 0..points {
        let o: [f32; 3] = [
            rng.random_range(-300.0..300.0),
            rng.random_range(-300.0..300.0),
            rng.random_range(0.0..1700.0),
        ];
        let ph: f32 = rng.random_range(0.0..6.0);
        let mut hidden = 0;
        for f in 0..frames {
            if hidden > 0 {
                hidden -= 1;
                continue;
            }
            if rng.random_bool(missing) {
                hidden = rng.random_range(0..12);
                continue;
            }
            let s = f as f32 / 100.0;
            t.set_point(
                f,
                p,
                Some([
                    o[0] + 1200.0 * s + 80.0 * (6.0 * s + ph).sin(),
                    o[1] + 30.0 * (3.0 * s + ph).cos(),
                    o[2] + 15.0 * (12.0 * s).sin(),
                ]),
            );
        }
    }
    t
}

#[test]
fn never_nan_with_missing_data() {
    for variant in Variant::ALL {
        let mut t = random_trial(7, 15, 300, 0.08);
        // Points with no data, and a huge coordinate, are fine too.
        t.set_point(0, 3, Some([1e30, 0.0, 0.0]));
        let cfg = FeatureConfig {
            variant,
            neighbours: 20,
            ..FeatureConfig::default()
        };
        let p = prepare(&t, &cfg);
        let w = windows(&p, 0, &cfg);
        assert!(w.len() > 100);
        let x = compute_array(&p, &w, &cfg).unwrap();
        assert!(x.iter().all(|v| v.is_finite()), "{variant:?}");
        // Windows never contain missing frames of their own marker.
        for win in &w {
            for f in win.first..=win.last {
                assert!(p.pos(f as usize, win.marker as usize).is_some());
            }
        }
    }
}

#[test]
fn invariant_to_point_order() {
    for variant in Variant::ALL {
        let t = random_trial(11, 12, 200, 0.03);
        let np = t.n_points();
        let perm: Vec<usize> = (0..np).map(|i| (i * 5 + 3) % np).collect(); // 5 coprime to 12
        let mut u = Trial::new(t.frames(), np, t.rate);
        for (new, &old) in perm.iter().enumerate() {
            for f in 0..t.frames() {
                u.set_point(f, new, t.point(f, old));
            }
        }
        let cfg = FeatureConfig {
            variant,
            neighbours: 6,
            ..FeatureConfig::default()
        };
        let (pt, pu) = (prepare(&t, &cfg), prepare(&u, &cfg));
        let wt = windows(&pt, 0, &cfg);
        let mut fx = FeatureExtractor::new(&cfg);
        let ws = fx.window_size();
        let mut a = vec![0.0f32; wt.len() * ws];
        fx.compute(&pt, &wt, &mut a).unwrap();
        // The same windows addressed by the permuted point index.
        let inv: Vec<usize> = {
            let mut v = vec![0; np];
            for (new, &old) in perm.iter().enumerate() {
                v[old] = new;
            }
            v
        };
        let wu: Vec<Window> = wt
            .iter()
            .map(|w| Window {
                marker: inv[w.marker as usize] as u32,
                ..*w
            })
            .collect();
        let mut b = vec![0.0f32; wu.len() * ws];
        fx.compute(&pu, &wu, &mut b).unwrap();
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "{variant:?}: worst difference {worst}");
    }
}

/// Rotating a walking scene about the vertical (and switching Z-up to Y-up) leaves the
/// body variant's features unchanged.
#[test]
fn body_variant_is_heading_invariant() {
    let base = random_trial(3, 10, 150, 0.0);
    let rotate = |ang: f64, y_up: bool| {
        let mut u = Trial::new(base.frames(), base.n_points(), base.rate);
        let (c, s) = (ang.cos(), ang.sin());
        for f in 0..base.frames() {
            for p in 0..base.n_points() {
                let v = base.point(f, p).map(|v| {
                    let (x, y, z) = (v[0] as f64, v[1] as f64, v[2] as f64);
                    let (x2, y2) = (c * x - s * y, s * x + c * y);
                    if y_up {
                        // Z-up (x, y, z) -> Y-up (y, z, x) keeps handedness.
                        [y2 as f32, z as f32, x2 as f32]
                    } else {
                        [x2 as f32, y2 as f32, z as f32]
                    }
                });
                u.set_point(f, p, v);
            }
        }
        u
    };
    let cfg = FeatureConfig {
        variant: Variant::Body,
        neighbours: 5,
        ..FeatureConfig::default()
    };
    let feats = |t: &Trial| {
        let p = prepare(t, &cfg);
        let w = windows(&p, 0, &cfg);
        compute_array(&p, &w, &cfg).unwrap()
    };
    let a = feats(&base);
    for (ang, yup) in [(1.0, false), (2.5, false), (0.7, true)] {
        let b = feats(&rotate(ang, yup));
        assert_eq!(a.shape(), b.shape());
        let worst = a
            .iter()
            .zip(b.iter())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-3, "angle {ang} y-up {yup}: {worst}");
    }
    // The relative variant is not heading invariant (sanity check of the test).
    let rel = FeatureConfig {
        variant: Variant::Relative,
        ..cfg.clone()
    };
    let pa = prepare(&base, &rel);
    let pb = prepare(&rotate(1.0, false), &rel);
    let w = windows(&pa, 0, &rel);
    let (xa, xb) = (
        compute_array(&pa, &w, &rel).unwrap(),
        compute_array(&pb, &w, &rel).unwrap(),
    );
    assert!(xa.iter().zip(xb.iter()).any(|(x, y)| (x - y).abs() > 0.01));
}

#[test]
fn bad_windows_and_buffers_are_errors() {
    let cfg = no_filter(Variant::Relative, 2);
    let p = prepare(&scene(), &cfg);
    let mut fx = FeatureExtractor::new(&cfg);
    let ws = fx.window_size();
    let mut out = vec![0.0f32; ws];
    for w in [
        Window {
            trial: 0,
            marker: 9,
            first: 0,
            last: 3,
        },
        Window {
            trial: 0,
            marker: 0,
            first: 25,
            last: 35,
        },
        Window {
            trial: 0,
            marker: 0,
            first: 5,
            last: 4,
        },
        Window {
            trial: 0,
            marker: 0,
            first: 0,
            last: 10,
        },
    ] {
        assert!(fx.compute(&p, &[w], &mut out).is_err(), "{w:?}");
    }
    let ok = Window {
        trial: 0,
        marker: 0,
        first: 0,
        last: 9,
    };
    assert!(fx.compute(&p, &[ok], &mut out[..ws - 1]).is_err());
    fx.compute(&p, &[ok], &mut out).unwrap();
    // Body variant on a trial prepared without the body frame.
    let body = FeatureConfig {
        variant: Variant::Body,
        ..cfg
    };
    assert!(FeatureExtractor::new(&body)
        .compute(&p, &[ok], &mut out)
        .is_err());
}

#[test]
fn windows_counts() {
    let cfg = no_filter(Variant::Relative, 2);
    let p = prepare(&scene(), &cfg);
    let w = windows(&p, 4, &cfg);
    // A, B: 0..=29 -> starts 0, 5, 10, 15, 20 (20..=29 reaches the end): 5 each.
    // C: runs 0..=2 and 4..=29: 1 + (4..=13, 9.., 14.., 19.., 24..=29 -> 5) = 6.
    // D: 20..=29: 1.
    let count = |m: u32| w.iter().filter(|x| x.marker == m).count();
    assert_eq!((count(0), count(1), count(2), count(3)), (5, 5, 6, 1));
    assert!(w.iter().all(|x| x.trial == 4 && x.len() <= 10));
    let c: Vec<(u32, u32)> = w
        .iter()
        .filter(|x| x.marker == 2)
        .map(|x| (x.first, x.last))
        .collect();
    assert_eq!(
        c,
        vec![(0, 2), (4, 13), (9, 18), (14, 23), (19, 28), (24, 29)]
    );
    // With gap filling (max_gap 3) C is one run again.
    let filled = FeatureConfig { max_gap: 3, ..cfg };
    let pf = prepare(&scene(), &filled);
    assert_eq!(
        windows(&pf, 0, &filled)
            .iter()
            .filter(|x| x.marker == 2)
            .count(),
        5
    );
}

/// The local heading: a static scene (no motion, so no body heading) gives the same
/// features however it is turned about the vertical, and its mirror image gives the
/// features with every neighbour's left coordinate negated (handedness is kept).
#[test]
fn local_heading_is_turn_invariant_and_keeps_handedness() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let (nf, np) = (60, 12);
    let mut base = Trial::new(nf, np, 100.0);
    for p in 0..np {
        let o: [f64; 3] = [
            rng.random_range(-300.0..300.0),
            rng.random_range(-300.0..300.0),
            rng.random_range(0.0..1700.0),
        ];
        for f in 0..nf {
            // A slow sway so that speeds are not all zero.
            let s = 5.0 * (f as f64 * 0.1 + p as f64).sin();
            base.set_point(
                f,
                p,
                Some([(o[0] + s) as f32, o[1] as f32, (o[2] + s) as f32]),
            );
        }
    }
    let transform = |m: &dyn Fn([f64; 3]) -> [f64; 3]| {
        let mut u = Trial::new(nf, np, 100.0);
        for f in 0..nf {
            for p in 0..np {
                let v = base.point(f, p).map(|v| {
                    let w = m([v[0] as f64, v[1] as f64, v[2] as f64]);
                    [w[0] as f32, w[1] as f32, w[2] as f32]
                });
                u.set_point(f, p, v);
            }
        }
        u
    };
    let turn = |ang: f64| {
        let (c, s) = (ang.cos(), ang.sin());
        move |v: [f64; 3]| [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
    };
    let mut cfg = FeatureConfig {
        variant: Variant::Local,
        neighbours: 5,
        ..FeatureConfig::default()
    };
    let feats = |t: &Trial, cfg: &FeatureConfig| {
        let p = prepare(t, cfg);
        let w = windows(&p, 0, cfg);
        compute_array(&p, &w, cfg).unwrap()
    };
    let worst = |a: &ndarray::Array3<f32>, b: &ndarray::Array3<f32>| {
        assert_eq!(a.shape(), b.shape());
        a.iter()
            .zip(b.iter())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max)
    };
    let a = feats(&base, &cfg);
    assert!(a.shape()[0] > 50);
    for ang in [0.4, 1.9, 3.0] {
        let b = feats(&transform(&turn(ang)), &cfg);
        let w = worst(&a, &b);
        assert!(w < 1e-3, "turned by {ang}: worst difference {w}");
    }
    // Mirror image (y -> -y): the left coordinate of every neighbour changes sign.
    let mut m = feats(&transform(&|v| [v[0], -v[1], v[2]]), &cfg);
    let own = cfg.own_features();
    for mut row in m.rows_mut() {
        for k in 0..cfg.neighbours {
            row[own + k * PER_NEIGHBOUR + 1] *= -1.0;
        }
    }
    let w = worst(&a, &m);
    assert!(w < 1e-3, "mirror: worst difference {w}");
    // Without the local heading, turning changes the features (the test can fail).
    cfg.variant = Variant::Upright;
    let a = feats(&base, &cfg);
    let b = feats(&transform(&turn(1.9)), &cfg);
    assert!(worst(&a, &b) > 0.01);
}

/// The "local" variant with the own height and `neighbours` neighbours.
fn local_with_height(neighbours: usize) -> FeatureConfig {
    FeatureConfig {
        variant: Variant::Local,
        neighbours,
        own_height: true,
        ..FeatureConfig::default()
    }
}

/// The features of the one 10-frame window of point `p` starting at frame `first`.
fn one_window(t: &Trial, cfg: &FeatureConfig, p: u32, first: u32) -> ndarray::Array3<f32> {
    let w = [Window {
        trial: 0,
        marker: p,
        first,
        last: first + 9,
    }];
    compute_array(&prepare(t, cfg), &w, cfg).unwrap()
}

/// The own height: the first value of the own block is the marker's height above the
/// trial's floor level (the foot-marker level, here 20 mm), whatever the lab's vertical
/// axis and wherever the floor plane lies; a stray point far below does not move it,
/// and the rest of the window is the same as without the height.
#[test]
fn own_height_is_the_height_above_the_floor_level() {
    let (nf, np) = (40, 12);
    // Four "foot" markers at 20 mm and eight up to a head at 1.60 m (mm); the marker
    // at 0.90 m is a hand.
    let heights = [
        20.0, 20.0, 20.0, 20.0, 300.0, 500.0, 700.0, 1000.0, 1200.0, 1400.0, 1600.0, 900.0,
    ];
    let build = |up: usize, lift: f64, stray: bool| {
        let mut t = Trial::new(nf, np + stray as usize, 100.0);
        for f in 0..nf {
            for (p, h) in heights.iter().enumerate() {
                let s = 3.0 * (f as f64 * 0.2 + p as f64).sin();
                let mut v = [
                    100.0 * (p % 4) as f64 + s,
                    80.0 * (p / 4) as f64,
                    100.0 * (p % 4) as f64,
                ];
                v[up] = h + lift + s;
                t.set_point(f, p, Some([v[0] as f32, v[1] as f32, v[2] as f32]));
            }
            if stray {
                let mut v = [0.0f32; 3];
                v[up] = (lift - 2000.0) as f32;
                t.set_point(f, np, Some(v));
            }
        }
        t
    };
    let cfg = local_with_height(4);
    assert_eq!(cfg.own_features(), 3);
    assert_eq!(cfg.n_features(), 3 + 4 * PER_NEIGHBOUR);
    let height_of = |t: &Trial, p: u32| one_window(t, &cfg, p, 10)[[0, 5, 0]] as f64;
    for (up, lift, stray) in [
        (2, 0.0, false),
        (1, 0.0, false),
        (2, 750.0, false),
        (2, 0.0, true),
    ] {
        let t = build(up, lift, stray);
        let head = height_of(&t, 10);
        let hand = height_of(&t, 11);
        assert!(
            (head - 1.58).abs() < 0.01,
            "up {up} lift {lift} stray {stray}: head {head}"
        );
        assert!(
            (hand - 0.88).abs() < 0.01,
            "up {up} lift {lift} stray {stray}: hand {hand}"
        );
    }
    // Everything after the height is the window without it.
    let t = build(2, 0.0, false);
    let mut plain = cfg.clone();
    plain.own_height = false;
    let pr = prepare(&t, &cfg);
    let w = windows(&pr, 0, &cfg);
    let a = compute_array(&pr, &w, &cfg).unwrap();
    let b = compute_array(&prepare(&t, &plain), &w, &plain).unwrap();
    let worst = a
        .slice(ndarray::s![.., .., 1..])
        .iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-6, "{worst}");
    // Only the body variants know the vertical.
    let rel = FeatureConfig {
        own_height: true,
        ..FeatureConfig::default()
    };
    let e = rel.validate().unwrap_err().to_string();
    assert!(e.contains("own_height"), "{e}");
    let rel = FeatureConfig {
        facing: true,
        ..FeatureConfig::default()
    };
    let e = rel.validate().unwrap_err().to_string();
    assert!(e.contains("facing"), "{e}");
}

/// `facing`: a Z-up "body" of a front column and a back column of markers walking at
/// 1.2 m/s along +Y. The local frame of a front marker looks back into the body and the
/// one of a back marker looks ahead, so the walking direction is behind the first
/// (g_f = -1) and ahead of the second (g_f = +1), with nothing sideways; standing still
/// gives (0, 0); and everything else in the window is what it is without `facing`.
#[test]
fn facing_tells_the_front_of_the_body_from_the_back() {
    let (nf, np) = (120, 8);
    let build = |speed: f64| {
        let mut t = Trial::new(nf, np, 100.0);
        for f in 0..nf {
            let y = speed * f as f64 * 10.0; // mm per frame at 100 Hz
            for p in 0..np {
                // Points 0-3 at the front (y + 100 mm), 4-7 at the back, 150 mm apart in
                // height.
                let front = p < 4;
                let v = [
                    0.0,
                    y + if front { 100.0 } else { -100.0 },
                    900.0 + 150.0 * (p % 4) as f64,
                ];
                t.set_point(f, p, Some([v[0] as f32, v[1] as f32, v[2] as f32]));
            }
        }
        t
    };
    let cfg = FeatureConfig {
        facing: true,
        ..local_with_height(4)
    };
    cfg.validate().unwrap();
    assert_eq!(cfg.own_features(), 5);
    assert_eq!(cfg.n_features(), 5 + 4 * PER_NEIGHBOUR);
    let facing_of = |t: &Trial, p: u32| {
        let x = one_window(t, &cfg, p, 50);
        (x[[0, 0, 1]], x[[0, 0, 2]], x[[0, 9, 1]])
    };
    // Marker 3 (front, top) has its nearest neighbours 2 and 1 below it in the front
    // column and 7 and 6 behind: their centroid is behind it. Marker 4 (back, bottom)
    // is the mirror image.
    let walk = build(1.2);
    let (gf, gl, last) = facing_of(&walk, 3);
    assert!(
        (gf + 1.0).abs() < 1e-3 && gl.abs() < 1e-3 && last == gf,
        "front {gf} {gl}"
    );
    let (gf, gl, _) = facing_of(&walk, 4);
    assert!((gf - 1.0).abs() < 1e-3 && gl.abs() < 1e-3, "back {gf} {gl}");
    let still = build(0.0);
    assert_eq!(facing_of(&still, 3), (0.0, 0.0, 0.0));
    // Everything but the pair is the window without `facing`.
    let plain = FeatureConfig {
        facing: false,
        ..cfg.clone()
    };
    let pr = prepare(&walk, &cfg);
    let w = windows(&pr, 0, &cfg);
    let a = compute_array(&pr, &w, &cfg).unwrap();
    let b = compute_array(&prepare(&walk, &plain), &w, &plain).unwrap();
    let keep =
        |x: &ndarray::Array3<f32>, from: usize| x.slice(ndarray::s![.., .., from..]).to_owned();
    let worst = keep(&a, 3)
        .iter()
        .zip(keep(&b, 1).iter())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-6, "{worst}");
    assert_eq!(
        a.slice(ndarray::s![.., .., 0]),
        b.slice(ndarray::s![.., .., 0])
    );
    // Only the body variants know the vertical.
    let rel = FeatureConfig {
        facing: true,
        ..FeatureConfig::default()
    };
    let e = rel.validate().unwrap_err().to_string();
    assert!(e.contains("facing"), "{e}");
}

/// Features among a copy with some points hidden: a window whose chosen neighbours are all
/// kept is unchanged, one that chose a hidden point reads the next nearest instead, and a
/// hidden point's own window still has its own block (it is read from the trial itself).
#[test]
fn features_among_a_copy_with_points_hidden() {
    let t = random_trial(11, 14, 60, 0.0);
    let cfg = local_with_height(4);
    let p = prepare(&t, &cfg);
    let hidden_point = 5usize;
    let mut among = p.clone();
    for f in 0..among.frames() {
        for k in 0..3 {
            among.points[[f, hidden_point, k]] = f64::NAN;
        }
    }
    let mut fx = FeatureExtractor::new(&cfg);
    let size = fx.window_size();
    let (mut changed, mut unchanged) = (0, 0);
    let mut chosen = Vec::new();
    for m in 0..14u32 {
        let w = [Window {
            trial: 0,
            marker: m,
            first: 20,
            last: 29,
        }];
        let (mut all, mut some) = (vec![0f32; size], vec![0f32; size]);
        fx.compute(&p, &w, &mut all).unwrap();
        fx.compute_among(&p, &among, &w, &mut some).unwrap();
        fx.neighbours(&p, &w[0], &mut chosen).unwrap();
        assert_eq!(chosen.len(), 4, "point {m}");
        assert!(chosen
            .iter()
            .all(|&(q, a, b)| q != m as usize && (a, b) == (20, 29)));
        let chose_hidden = chosen.iter().any(|&(q, _, _)| q == hidden_point);
        // Among the copy, the neighbours differ exactly when the hidden point was chosen.
        let mut among_chosen = Vec::new();
        fx.neighbours_among(&p, &among, &w[0], &mut among_chosen)
            .unwrap();
        assert_eq!(among_chosen != chosen, chose_hidden, "point {m}");
        assert!(among_chosen.iter().all(|&(q, _, _)| q != hidden_point));
        let own = cfg.own_features();
        if m as usize == hidden_point {
            // Its own block is there (height, speed, acceleration), its neighbours too.
            assert_eq!(all[..own], some[..own]);
            assert!(some[0] != 0.0);
        } else if chose_hidden {
            assert_ne!(all, some, "point {m} chose the hidden point");
            changed += 1;
        } else {
            assert_eq!(all, some, "point {m} did not choose the hidden point");
            unchanged += 1;
        }
        // No neighbour slot of the window among the copy reads the hidden point: every
        // slot is full (13 points left for 4 slots).
        for f in 0..10 {
            for slot in 0..4 {
                assert_eq!(
                    some[f * cfg.n_features() + own + slot * PER_NEIGHBOUR + 5],
                    1.0
                );
            }
        }
    }
    assert!(
        changed > 0 && unchanged > 0,
        "{changed} changed, {unchanged} unchanged"
    );
    // A copy of another shape is an error.
    let mut small = p.clone();
    small.points = ndarray::Array3::zeros((10, 14, 3));
    let w = [Window {
        trial: 0,
        marker: 0,
        first: 0,
        last: 9,
    }];
    assert!(fx
        .compute_among(&p, &small, &w, &mut vec![0f32; size])
        .is_err());
}
