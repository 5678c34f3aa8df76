//! Mutation test (stable Rust, no fuzzing dependencies): deterministic truncations, bit
//! flips and header/parameter lies over the committed samples and the real-data corpus.
//! Every case must return (Ok or a clean error) without panicking, and the reader's peak
//! heap use must stay within a small multiple of the input's size (a counting global
//! allocator tracks it).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use mocap_io::c3d;
use mocap_testkit::Rng;

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        CURRENT.fetch_sub(l.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            if new >= l.size() {
                let now = CURRENT.fetch_add(new - l.size(), Ordering::Relaxed) + new - l.size();
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                CURRENT.fetch_sub(l.size() - new, Ordering::Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Allowed peak heap growth while reading `len` input bytes: the decoded trial may hold
/// f32 coordinates + residual + mask per 2-byte integer sample word, i.e. a little over
/// 2x an integer file, plus labels and parameter strings.
fn budget(len: usize) -> usize {
    8 * len + 256 * 1024
}

const LIES: [u16; 8] = [0, 1, 2, 255, 256, 32767, 32768, 65535];

/// The `k`-th deterministic mutation of `orig` (with a description for failures).
fn mutate(orig: &[u8], k: usize, rng: &mut Rng) -> (Vec<u8>, String) {
    let len = orig.len();
    let pblock = orig.first().copied().unwrap_or(2).max(1) as usize;
    let pstart = (pblock - 1) * 512;
    // Where the header and the parameter section live: mutate them most.
    let meta_end = {
        let ds = u16::from_le_bytes([orig[16], orig[17]]) as usize;
        (ds.max(pblock + 1).saturating_sub(1) * 512).clamp(512, len)
    };
    let mut m = orig.to_vec();
    let desc;
    match k % 6 {
        0 => {
            // Truncation: near the start, at block edges, or anywhere.
            let at = match rng.below_by_remainder(3) {
                0 => rng.below_by_remainder(meta_end + 1),
                1 => (rng.below_by_remainder(len / 512 + 1) * 512).min(len),
                _ => rng.below_by_remainder(len + 1),
            };
            m.truncate(at);
            desc = format!("truncate at {at}");
        }
        1 | 2 => {
            // Bit flips, mostly in the header and parameter section.
            let n = 1 + rng.below_by_remainder(4);
            let mut at = Vec::new();
            for _ in 0..n {
                let i = if rng.below_by_remainder(4) == 0 {
                    rng.below_by_remainder(len)
                } else {
                    rng.below_by_remainder(meta_end)
                };
                m[i] ^= 1 << rng.below_by_remainder(8);
                at.push(i);
            }
            desc = format!("bit flips at {at:?}");
        }
        3 => {
            // Header lies: counts, frame range, data start, analog per frame, rate.
            let word = [2usize, 4, 6, 8, 16, 18][rng.below_by_remainder(6)];
            let v = if rng.below_by_remainder(2) == 0 {
                LIES[rng.below_by_remainder(LIES.len())]
            } else {
                rng.next_u64() as u16
            };
            let b = if orig.get(pstart + 3) == Some(&86) {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            m[word..word + 2].copy_from_slice(&b);
            desc = format!("header word at byte {word} = {v}");
        }
        4 => {
            // Parameter-section preamble lies: block count, processor, pointer.
            match rng.below_by_remainder(3) {
                0 if pstart + 2 < len => {
                    let v = [0u8, 1, 255][rng.below_by_remainder(3)];
                    m[pstart + 2] = v;
                    desc = format!("parameter blocks = {v}");
                }
                1 if pstart + 3 < len => {
                    let v = [84u8, 85, 86, 0][rng.below_by_remainder(4)];
                    m[pstart + 3] = v;
                    desc = format!("processor = {v}");
                }
                _ => {
                    let v = rng.below_by_remainder(256) as u8;
                    m[0] = v;
                    desc = format!("parameter pointer = {v}");
                }
            }
        }
        _ => {
            // A lying 16-bit word inside the parameter section (dims, counts, offsets).
            if meta_end > pstart + 6 {
                let i = pstart + 4 + rng.below_by_remainder(meta_end - pstart - 6);
                let v = LIES[rng.below_by_remainder(LIES.len())];
                m[i..i + 2].copy_from_slice(&v.to_le_bytes());
                desc = format!("parameter word at {i} = {v}");
            } else {
                m.truncate(len / 2);
                desc = "halved".into();
            }
        }
    }
    (m, desc)
}

#[test]
fn mutations_never_panic_nor_overallocate() {
    let mut files = common::c3d_files(&common::committed_dir());
    match mocap_testkit::realdata::dir() {
        Some(d) => files.extend(common::c3d_files(&d)),
        None => println!("SKIP (corpus part): real-data folder not found; committed samples only"),
    }
    let inputs: Vec<(String, Vec<u8>)> = files
        .iter()
        .map(|p| (p.display().to_string(), std::fs::read(p).expect("readable")))
        .filter(|(_, b)| b.len() >= 512)
        .collect();
    assert!(!inputs.is_empty());
    // About 10,800 cases overall, shared evenly; files over 1 MiB get only 40 each
    // (their reads cost most, and their structure is that of the smaller ones).
    let big = inputs.iter().filter(|(_, b)| b.len() > 1 << 20).count();
    let small = inputs.len() - big;
    let per_small = ((10_800 - 40 * big.min(100)) / small.max(1)).max(40);
    std::panic::set_hook(Box::new(|_| {}));
    let t0 = std::time::Instant::now();
    let (mut cases, mut ok, mut worst) = (0usize, 0usize, 0.0f64);
    let mut failures = Vec::new();
    for (fi, (name, orig)) in inputs.iter().enumerate() {
        let n = if orig.len() > 1 << 20 { 40 } else { per_small };
        let mut rng = Rng::new(0x5eed ^ (fi as u64) << 20);
        for k in 0..n {
            let (m, desc) = mutate(orig, k, &mut rng);
            let base = CURRENT.load(Ordering::Relaxed);
            PEAK.store(base, Ordering::Relaxed);
            let res = std::panic::catch_unwind(|| {
                let r = c3d::read(&m);
                if let Ok(t) = &r {
                    // The writer must not panic on whatever the reader produced.
                    // ...and what it writes must read back.
                    if k % 16 == 0 {
                        if let Ok(w) = c3d::to_bytes(t, &c3d::WriteOptions::default()) {
                            if let Err(e) = c3d::read(&w) {
                                panic!("written file does not read back: {e}");
                            }
                        }
                    }
                }
                r.is_ok()
            });
            let peak = PEAK.load(Ordering::Relaxed).saturating_sub(base);
            cases += 1;
            match res {
                Err(e) => {
                    let msg = e
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    failures.push(format!("{name}: PANIC on {desc}: {msg}"))
                }
                Ok(r) => ok += r as usize,
            }
            let limit = budget(m.len()) + if k % 16 == 0 { 4 * budget(m.len()) } else { 0 };
            worst = worst.max(peak as f64 / m.len().max(1) as f64);
            if peak > limit {
                failures.push(format!(
                    "{name}: {desc}: peak {peak} bytes for a {} byte input",
                    m.len()
                ));
            }
        }
    }
    let _ = std::panic::take_hook();
    println!(
        "{cases} mutation cases over {} files in {:.1} s: {ok} read, {} failed cleanly; worst peak/input {:.2}",
        inputs.len(),
        t0.elapsed().as_secs_f64(),
        cases - ok - failures.iter().filter(|f| f.contains("PANIC")).count(),
        worst
    );
    assert!(cases >= 10_000, "only {cases} cases");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures[..failures.len().min(30)].join("\n")
    );
}
