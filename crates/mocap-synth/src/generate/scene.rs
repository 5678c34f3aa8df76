//! Stage 1, the trial-level draws: task, side, length, rate, vertical axis, subject,
//! marker placement, motion and start position.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::body::Body;
use crate::config::{Side, SynthConfig, Task, Vertical, TASKS};
use crate::markers::{self, Placed};
use crate::mot::MotData;
use crate::motion::Motion;
use crate::subject::{uniform, Subject};
use crate::{Error, Result};

/// What a trial is of: drawn once from the trial's stream before anything moves.
pub(super) struct Scene {
    /// The task performed.
    pub task: Task,
    /// The side of a one-sided task ([`Side::Both`] for the two-sided ones).
    pub side: Side,
    /// Frames of the trial.
    pub frames: usize,
    /// Point rate (Hz).
    pub rate: f64,
    /// Lab vertical axis: Z (true) or Y.
    pub z_up: bool,
    /// The subject.
    pub subject: Subject,
    /// The subject's body model.
    pub body: Body,
    /// The marker set as placed on this subject, then the markers worn outside the set
    /// ([`crate::worn`]; from index `n_set`).
    pub placed: Vec<Placed>,
    /// Number of the set's markers (the first of `placed`).
    pub n_set: usize,
    /// The task's motion.
    pub motion: Motion,
    /// The pelvis's horizontal start position (OpenSim ground x, z; metres).
    pub start: [f64; 2],
}

impl Scene {
    /// Draws the scene from `rng`, in this order: task, side, frames, rate, vertical,
    /// subject, marker placement, motion, start, markers worn outside the set (only when
    /// their probability is above 0, so that trials without them stay as they were).
    /// `mot` is the motion replayed when the task drawn is [`Task::Replay`] (an error
    /// when that task is drawn without one).
    pub fn draw(cfg: &SynthConfig, mot: Option<&MotData>, rng: &mut ChaCha8Rng) -> Result<Scene> {
        let task = pick_task(cfg, mot.is_some(), rng);
        if task == Task::Replay && mot.is_none() {
            return Err(Error::Config("task 'replay' needs a .mot motion".into()));
        }
        let side = match (task, cfg.side) {
            (Task::Gait | Task::Run | Task::Static | Task::Replay, _) => Side::Both,
            (_, Some(s)) => s,
            (_, None) => [Side::Left, Side::Right, Side::Both][rng.random_range(0..3)],
        };
        let frames = match cfg.frames_max {
            Some(m) => rng.random_range(cfg.frames..=m),
            None => cfg.frames,
        };
        let rate = if cfg.rate_choices.is_empty() {
            cfg.rate
        } else {
            cfg.rate_choices[rng.random_range(0..cfg.rate_choices.len())]
        };
        let z_up = match cfg.vertical {
            Vertical::Z => true,
            Vertical::Y => false,
            Vertical::Random => rng.random_bool(0.5),
        };
        let subject = Subject::random(&cfg.subject, rng);
        let body = subject.body();
        let mut placed = markers::place(
            &cfg.markerset,
            &subject,
            cfg.subject.marker_diameter_mm,
            rng,
        )?;
        let motion = Motion::new(task, side, mot.cloned(), rng);
        let start = [
            uniform(rng, [-cfg.volume[0], cfg.volume[0]]) * 0.5,
            uniform(rng, [-cfg.volume[1], cfg.volume[1]]) * 0.5,
        ];
        let n_set = placed.len();
        let e = &cfg.extraneous;
        if e.enabled && e.worn_prob > 0.0 && e.worn_max > 0 && rng.random_bool(e.worn_prob) {
            let n = rng.random_range(1..=e.worn_max);
            let worn = crate::worn::worn_markers(&placed, n, rng);
            placed.extend(worn);
        }
        Ok(Scene {
            task,
            side,
            frames,
            rate,
            z_up,
            subject,
            body,
            placed,
            n_set,
            motion,
            start,
        })
    }

    /// Number of placed markers (the first columns of the trial).
    pub fn markers(&self) -> usize {
        self.placed.len()
    }
}

/// The task of a trial: weighted by the configuration's mix; with an empty mix, the
/// replay when there is a motion, else any task of [`TASKS`].
fn pick_task<R: Rng>(cfg: &SynthConfig, have_mot: bool, rng: &mut R) -> Task {
    if cfg.tasks.is_empty() {
        if have_mot {
            return Task::Replay;
        }
        return TASKS[rng.random_range(0..TASKS.len())];
    }
    let total: f64 = cfg.tasks.iter().map(|t| t.weight).sum();
    let mut x = rng.random_range(0.0..total);
    for t in &cfg.tasks {
        if x < t.weight {
            return t.task;
        }
        x -= t.weight;
    }
    cfg.tasks[cfg.tasks.len() - 1].task
}
