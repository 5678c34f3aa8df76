//! Memory of a label run, counted by a global allocator: the heap a `Labeler` needs to
//! label a trial and stream the labelled trial to a file grows with frames x points up to
//! a block (`blocks.frames`), by a bounded number of bytes per point-frame, and no longer
//! with the trial beyond it; it stays under 100 MB at 10,000 and 30,000 frames of the
//! 39-marker Plug-in Gait set.
//!
//! One test function only: the counter is process-wide, and tests of one binary run in
//! parallel threads.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use mocap_label::model::{LabelSettings, Labeler, Model};
use mocap_label::synth::{generate, SynthConfig, Task, TaskWeight};

/// The system allocator, counting the bytes held now and the most held since the last
/// [`Counting::reset_peak`].
struct Counting;

static NOW: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = NOW.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        NOW.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size > layout.size() {
                let grow = new_size - layout.size();
                let now = NOW.fetch_add(grow, Ordering::Relaxed) + grow;
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                NOW.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
        }
        p
    }
}

impl Counting {
    fn now() -> usize {
        NOW.load(Ordering::Relaxed)
    }

    fn reset_peak() {
        PEAK.store(Self::now(), Ordering::Relaxed);
    }

    fn peak() -> usize {
        PEAK.load(Ordering::Relaxed)
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The heap, in bytes above what was held before, that labelling a generated walk of
/// `frames` frames and writing the labelled trial takes; and the trial's points.
fn label_peak(labeler: &Labeler, frames: usize, dir: &std::path::Path) -> (usize, usize) {
    let cfg = SynthConfig {
        markerset: labeler.model().meta().markerset.clone(),
        tasks: vec![TaskWeight {
            task: Task::Gait,
            weight: 1.0,
        }],
        frames,
        frames_max: None,
        rate: 100.0,
        ..SynthConfig::default()
    };
    let trial = generate(&cfg, 31).expect("generate").trial;
    let points = trial.n_points();
    let out = dir.join(format!("walk{frames}.labelled.c3d"));
    let before = Counting::now();
    Counting::reset_peak();
    let labelled = labeler.label_owned(trial).expect("label");
    mocap_label::io::write_frames(&labelled.frames(), &out).expect("write");
    let peak = Counting::peak() - before;
    drop(labelled);
    assert!(std::fs::metadata(&out).expect("written").len() > 0);
    (peak, points)
}

#[test]
fn labelling_memory_grows_with_point_frames_and_stays_bounded() {
    let model = Model::builtin("plug-in-gait").expect("built in");
    let labeler = Labeler::new(model, LabelSettings::default().with_threads(1)).unwrap();
    let dir = tempfile_dir();
    let mut per_point_frame = Vec::new();
    let mut peaks = Vec::new();
    for frames in [2_500usize, 10_000, 30_000] {
        let (peak, points) = label_peak(&labeler, frames, &dir);
        let bytes = peak as f64 / (frames * points) as f64;
        eprintln!(
            "{frames} frames x {points} points: peak {:.1} MB above the trial, {bytes:.0} bytes per point-frame",
            peak as f64 / 1e6
        );
        per_point_frame.push(bytes);
        peaks.push(peak);
        if frames >= 10_000 {
            assert!(peak < 100_000_000, "peak {peak} bytes at {frames} frames");
        }
    }
    // Whole-trial arrays only (prepared points, probabilities, segments): a term in
    // frames x pieces (one column per piece, as before 2026-12-18) would be thousands of
    // bytes per point-frame and grow with the trial.
    for b in &per_point_frame {
        assert!(*b < 400.0, "{b} bytes per point-frame");
    }
    assert!(
        per_point_frame[1] < 1.5 * per_point_frame[0],
        "bytes per point-frame grow with the trial: {per_point_frame:?}"
    );
    // In blocks (10,000 frames are two, 30,000 five): three times the frames, about the
    // memory of one block more.
    assert!(
        (peaks[2] as f64) < 1.5 * peaks[1] as f64,
        "memory grows with the trial beyond a block: {peaks:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A fresh folder under the system's temporary folder.
fn tempfile_dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mocap-label-memory-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}
