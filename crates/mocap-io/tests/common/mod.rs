//! Helpers shared by the mocap-io integration tests (the real-data folder is
//! `mocap_testkit::realdata`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use mocap_io::params::{Group, Parameters};
use mocap_io::Trial;

/// The committed small files.
pub fn committed_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"))
}

/// The bytes of a committed file of `tests/data`.
///
/// # Panics
/// Panics when the file is missing (it is part of the repository).
pub fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(committed_dir().join(name)).expect("committed fixture")
}

/// Every `.c3d` file under `dir` (any case), sorted.
pub fn c3d_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p
                .extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| x.eq_ignore_ascii_case("c3d"))
            {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Parameters the writer updates on purpose (NAME* = NAME, NAME2, ...).
const UPDATED: &[(&str, &str)] = &[
    ("POINT", "USED"),
    ("POINT", "SCALE"),
    ("POINT", "RATE"),
    ("POINT", "FRAMES"),
    ("POINT", "UNITS"),
    ("POINT", "DATA_START"),
    ("POINT", "LABELS*"),
    ("POINT", "DESCRIPTIONS*"),
    ("ANALOG", "USED"),
    ("ANALOG", "LABELS*"),
    ("ANALOG", "DESCRIPTIONS*"),
    ("ANALOG", "UNITS*"),
    ("ANALOG", "SCALE*"),
    ("ANALOG", "OFFSET*"),
    ("ANALOG", "GEN_SCALE"),
    ("ANALOG", "RATE"),
    ("ANALOG", "FORMAT"),
    ("TRIAL", "ACTUAL_START_FIELD"),
    ("TRIAL", "ACTUAL_END_FIELD"),
];

/// Whether the writer updates `group:name` on purpose.
pub fn is_updated(group: &str, name: &str) -> bool {
    UPDATED.iter().any(|(g, n)| {
        g.eq_ignore_ascii_case(group)
            && match n.strip_suffix('*') {
                Some(stem) => {
                    name.len() >= stem.len()
                        && name[..stem.len()].eq_ignore_ascii_case(stem)
                        && name[stem.len()..].chars().all(|c| c.is_ascii_digit())
                }
                None => n.eq_ignore_ascii_case(name),
            }
    })
}

fn kept(g: &Group) -> Group {
    Group {
        params: g
            .params
            .iter()
            .filter(|p| !is_updated(&g.name, &p.name))
            .cloned()
            .collect(),
        ..g.clone()
    }
}

/// Differences between two parameter sections, ignoring the deliberately updated
/// parameters and groups that exist only in `b` holding only such parameters.
pub fn param_diffs(a: &Parameters, b: &Parameters) -> Vec<String> {
    let ka: Vec<Group> = a.groups.iter().map(kept).collect();
    let kb: Vec<Group> = b
        .groups
        .iter()
        .map(kept)
        .filter(|g| {
            !g.params.is_empty() || a.groups.iter().any(|x| x.name == g.name && x.id == g.id)
        })
        .collect();
    let mut d = Vec::new();
    if ka.len() != kb.len() {
        d.push(format!("{} groups vs {}", ka.len(), kb.len()));
        return d;
    }
    for (x, y) in ka.iter().zip(&kb) {
        if x != y {
            d.push(format!("group {} differs", x.name));
        }
    }
    d
}

fn same_f32(a: f32, b: f32) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

/// Differences between two trials' data (points, residuals, masks, labels, rates,
/// analog, events) and parameters (see [`param_diffs`]).
pub fn trial_diffs(a: &Trial, b: &Trial) -> Vec<String> {
    let mut d = Vec::new();
    if a.points.shape() != b.points.shape() {
        d.push(format!(
            "points shape {:?} vs {:?}",
            a.points.shape(),
            b.points.shape()
        ));
        return d;
    }
    let bad = a
        .points
        .iter()
        .zip(b.points.iter())
        .filter(|(x, y)| !same_f32(**x, **y))
        .count();
    if bad > 0 {
        d.push(format!("{bad} coordinates differ"));
    }
    if a.residuals != b.residuals {
        d.push("residuals differ".into());
    }
    if a.camera_masks != b.camera_masks {
        d.push("camera masks differ".into());
    }
    for (what, x, y) in [
        ("labels", &a.labels, &b.labels),
        ("descriptions", &a.descriptions, &b.descriptions),
        ("analog labels", &a.analog.labels, &b.analog.labels),
        ("analog units", &a.analog.units, &b.analog.units),
        (
            "analog descriptions",
            &a.analog.descriptions,
            &b.analog.descriptions,
        ),
    ] {
        if x != y {
            d.push(format!("{what} differ"));
        }
    }
    if a.units != b.units {
        d.push(format!("units {:?} vs {:?}", a.units, b.units));
    }
    if a.rate != b.rate {
        d.push(format!("rate {} vs {}", a.rate, b.rate));
    }
    if a.first_frame != b.first_frame {
        d.push(format!(
            "first frame {} vs {}",
            a.first_frame, b.first_frame
        ));
    }
    if a.analog.rate != b.analog.rate {
        d.push(format!(
            "analog rate {} vs {}",
            a.analog.rate, b.analog.rate
        ));
    }
    if a.analog.data.shape() != b.analog.data.shape() {
        d.push(format!(
            "analog shape {:?} vs {:?}",
            a.analog.data.shape(),
            b.analog.data.shape()
        ));
    } else {
        let bad = a
            .analog
            .data
            .iter()
            .zip(b.analog.data.iter())
            .filter(|(x, y)| !same_f32(**x, **y))
            .count();
        if bad > 0 {
            d.push(format!("{bad} analog samples differ"));
        }
    }
    if a.events != b.events {
        d.push(format!("events differ: {:?} vs {:?}", a.events, b.events));
    }
    d.extend(param_diffs(&a.parameters, &b.parameters));
    d
}
