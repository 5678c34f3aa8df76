//! The generator, stage by stage, each in its own file:
//!
//! 1. [`scene`]: the trial-level draws (task, side, length, rate, vertical axis,
//!    subject, marker placement, motion, start position);
//! 2. [`kinematics`]: the body model at key frames (skin motion, no-slip floor contact,
//!    still stance feet), interpolated to the trial's rate by [`interp`];
//! 3. [`plan`]: the shape of the corruption (protocol, [`extras`], noise level,
//!    [`occlusion`] shadow, [`ghosts`]), drawn before any frame is built;
//! 4. [`render`]: the frames, with noise, occlusion gaps and ghosts, in one pass;
//! 5. [`assemble`]: the labelled [`Trial`], its labels and the truth of every point;
//! 6. [`tracker`]: the tracker view (fragments and swaps).
//!
//! Every random draw comes from one ChaCha stream seeded by the trial's seed, in the
//! order of the stages (the per-sample draws of stage 4 from a fast generator seeded
//! from that stream between stages 2 and 3), so the output is bit for bit the same for
//! a configuration and seed.

mod assemble;
mod crowd;
mod extras;
mod ghosts;
mod interp;
mod kinematics;
mod occlusion;
mod plan;
mod render;
mod scene;
mod tracker;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use mocap_io::Trial;

use crate::config::{Layout, SynthConfig};
use crate::fastrng::Fast;
use crate::mot::MotData;
use crate::truth::{self, Truth};
use crate::Result;

use kinematics::KeyPostures;
use plan::Corruption;
use scene::Scene;

pub use crowd::{generate_crowd, Crowd};

/// A generated trial with its ground truth.
#[derive(Debug, Clone)]
pub struct Synthetic {
    /// The labelled layout (see [`crate::truth`]).
    pub trial: Trial,
    /// The tracker layout, when the configuration asks for it.
    pub tracker: Option<Trial>,
    /// Ground truth (the sidecar).
    pub truth: Truth,
}

/// Generates one trial from `cfg` and `seed`. Deterministic: the same configuration and
/// seed give the same trial, bit for bit. [`crate::Task::Replay`] needs
/// [`generate_with_motion`].
pub fn generate(cfg: &SynthConfig, seed: u64) -> Result<Synthetic> {
    generate_with_motion(cfg, seed, None)
}

/// Like [`generate`], with an OpenSim motion to replay (used when the task drawn is
/// [`crate::Task::Replay`]; a configuration whose task mix is empty replays it always).
pub fn generate_with_motion(
    cfg: &SynthConfig,
    seed: u64,
    mot: Option<&MotData>,
) -> Result<Synthetic> {
    cfg.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scene = Scene::draw(cfg, mot, &mut rng)?;
    let keys = KeyPostures::compute(cfg, &scene);
    let mut fast = Fast::new(rng.random());
    let plan = Corruption::draw(cfg, &scene, &mut rng);
    let frames = render::render(cfg, &scene, &keys, &plan, &mut fast);
    let (mut trial, points) =
        assemble::labelled_trial(frames, scene.rate, &scene.placed, scene.n_set, &plan.extras)?;
    let tracks = tracker::fragment(cfg, &keys, &points, &mut rng);
    let mut tracker = if matches!(cfg.layout, Layout::Tracker | Layout::Both) {
        Some(tracker::tracker_trial(&trial, &tracks))
    } else {
        None
    };
    let Scene {
        task,
        side,
        frames,
        rate,
        z_up,
        subject,
        motion,
        ..
    } = scene;
    for t in std::iter::once(&mut trial).chain(tracker.as_mut()) {
        assemble::set_parameters(t, z_up, seed, task, side);
    }
    let truth = Truth {
        format: truth::FORMAT.into(),
        seed,
        task,
        side,
        frames,
        rate,
        vertical: if z_up { "z" } else { "y" }.into(),
        units: "mm".into(),
        markerset: cfg.markerset.name.clone(),
        subject,
        motion: motion.params(),
        noise_sd_mm: plan.noise_sd,
        points,
        tracks: tracker::track_truth(&tracks),
        config: cfg.clone(),
    };
    Ok(Synthetic {
        trial,
        tracker,
        truth,
    })
}
