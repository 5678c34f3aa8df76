//! A generated labelled trial.

use mocap_io::Trial;

use crate::Rng;

/// A generated trial: `markers` points at mm scale moving together (a walking-like drift
/// plus per-marker sway) at 100 Hz over `frames` frames, labelled `M0..`; every third
/// marker has a 15-frame gap in the middle.
pub fn moving_trial(markers: usize, frames: usize, seed: u64) -> Trial {
    let mut rng = Rng::new(seed);
    let mut t = Trial::new(frames, markers, 100.0);
    let offsets: Vec<[f32; 3]> = (0..markers)
        .map(|_| {
            [
                rng.range(-300.0, 300.0) as f32,
                rng.range(-200.0, 200.0) as f32,
                rng.range(0.0, 1700.0) as f32,
            ]
        })
        .collect();
    for (m, off) in offsets.iter().enumerate() {
        t.labels[m] = format!("M{m}");
        for f in 0..frames {
            if m % 3 == 0 && f >= frames / 2 && f < frames / 2 + 15 {
                continue;
            }
            let s = f as f32 / 100.0;
            let sway = (s * 6.0 + m as f32).sin() * 15.0;
            t.set_point(
                f,
                m,
                Some([
                    off[0] + 1200.0 * s + sway,
                    off[1] + sway * 0.5,
                    off[2] + (s * 12.0).sin() * 20.0,
                ]),
            );
        }
    }
    t
}
