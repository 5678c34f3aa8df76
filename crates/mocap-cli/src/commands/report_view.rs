//! The data of the report page's 3D view: point positions (base64 of little-endian
//! `f32`), the pieces and their confidences, the sticks drawn between markers that keep
//! their distance, and the labels a correction may choose from. The page's script
//! (`report_view.js`) reads it from a `<script type="application/json">` element.

use mocap_io::Trial;
use serde_json::{json, Value};

use mocap_model::sidecar::PointRecord;

/// Most samples (frames x points) the page embeds; longer trials are embedded every
/// `stride` frames (about 30 MB of page at most).
const MAX_EMBEDDED_SAMPLES: usize = 2_500_000;
/// Sticks join markers whose median distance is at most this far apart (mm) ...
const STICK_MAX_MM: f32 = 350.0;
/// ... and whose distance varies by at most this (median absolute deviation, mm) plus
/// 3 % of the distance: markers of one segment.
const STICK_SPREAD_MM: f32 = 8.0;
/// Sticks kept per marker (its nearest rigid partners).
const STICKS_PER_MARKER: usize = 3;
/// Frames sampled to measure the distances.
const STICK_FRAMES: usize = 200;

/// Millimetres per unit of the trial.
fn mm_per_unit(units: &str) -> f32 {
    match units.trim().to_ascii_lowercase().as_str() {
        "m" => 1000.0,
        "cm" => 10.0,
        _ => 1.0,
    }
}

/// Standard base64 (RFC 4648, with padding).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        out.push(A[(n >> 18) as usize & 63] as char);
        out.push(A[(n >> 12) as usize & 63] as char);
        out.push(if c.len() > 1 {
            A[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        out.push(if c.len() > 2 {
            A[n as usize & 63] as char
        } else {
            '='
        });
    }
    out
}

/// The vertical axis: the one along which the markers of a frame spread most (a person
/// is taller than wide), measured robustly (the median absolute deviation about the
/// median, so far extraneous points do not decide) and taken as the median over sampled
/// frames.
fn up_axis(trial: &Trial) -> usize {
    let nf = trial.frames();
    let step = (nf / 100).max(1);
    let mut spreads: [Vec<f32>; 3] = Default::default();
    let mut coord: Vec<f32> = Vec::with_capacity(trial.n_points());
    let median = |v: &mut Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    for f in (0..nf).step_by(step) {
        for (c, spread) in spreads.iter_mut().enumerate() {
            coord.clear();
            coord.extend((0..trial.n_points()).filter_map(|p| trial.point(f, p).map(|v| v[c])));
            if coord.len() < 3 {
                continue;
            }
            let m = median(&mut coord);
            let mut dev: Vec<f32> = coord.iter().map(|x| (x - m).abs()).collect();
            spread.push(median(&mut dev));
        }
    }
    let m: Vec<f32> = spreads.iter_mut().map(median).collect();
    (0..3).max_by(|&a, &b| m[a].total_cmp(&m[b])).unwrap_or(2)
}

/// Pairs of labelled points that keep their distance (markers of one segment): each
/// point's [`STICKS_PER_MARKER`] nearest such partners.
fn sticks(trial: &Trial, recs: &[PointRecord]) -> Vec<[usize; 2]> {
    let labelled: Vec<usize> = recs
        .iter()
        .filter(|r| r.label.is_some() && r.index < trial.n_points())
        .map(|r| r.index)
        .collect();
    let nf = trial.frames();
    let frames: Vec<usize> = (0..STICK_FRAMES.min(nf))
        .map(|k| k * nf / STICK_FRAMES.min(nf).max(1))
        .collect();
    let scale = mm_per_unit(&trial.units);
    let mut rigid: Vec<(usize, usize, f32)> = Vec::new();
    let mut d = Vec::with_capacity(frames.len());
    for (i, &a) in labelled.iter().enumerate() {
        for &b in &labelled[i + 1..] {
            d.clear();
            for &f in &frames {
                if let (Some(p), Some(q)) = (trial.point(f, a), trial.point(f, b)) {
                    let dist =
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                            .sqrt();
                    d.push(dist * scale);
                }
            }
            if d.len() < 5 {
                continue;
            }
            d.sort_by(f32::total_cmp);
            let med = d[d.len() / 2];
            let mut dev: Vec<f32> = d.iter().map(|x| (x - med).abs()).collect();
            dev.sort_by(f32::total_cmp);
            let mad = dev[dev.len() / 2];
            if med <= STICK_MAX_MM && mad <= STICK_SPREAD_MM + 0.03 * med {
                rigid.push((a, b, med));
            }
        }
    }
    rigid.sort_by(|x, y| x.2.total_cmp(&y.2));
    let mut used = vec![0usize; trial.n_points()];
    let mut out = Vec::new();
    for (a, b, _) in rigid {
        if used[a] < STICKS_PER_MARKER || used[b] < STICKS_PER_MARKER {
            used[a] += 1;
            used[b] += 1;
            out.push([a, b]);
        }
    }
    out
}

/// The view's data (see the module docs). `choices` are the labels a correction may
/// pick; `fixes_name` the file name the page downloads corrections as.
pub fn data(
    trial: &Trial,
    recs: &[PointRecord],
    input: &str,
    choices: &[String],
    fixes_name: &str,
) -> Value {
    let (nf, np) = (trial.frames(), trial.n_points());
    let stride = (nf * np).div_ceil(MAX_EMBEDDED_SAMPLES).max(1);
    let mut bytes = Vec::with_capacity(nf.div_ceil(stride) * np * 12);
    for f in (0..nf).step_by(stride) {
        for p in 0..np {
            let v = trial.point(f, p).unwrap_or([f32::NAN; 3]);
            for c in v {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    let num = |c: f32| if c.is_finite() { json!(c) } else { Value::Null };
    let mut points: Vec<Value> = (0..np)
        .map(|p| {
            json!({"index": p, "name": trial.labels[p].trim(), "label": Value::Null,
                   "confidence": Value::Null, "pieces": []})
        })
        .collect();
    for r in recs.iter().filter(|r| r.index < np) {
        points[r.index] = json!({
            "index": r.index,
            "name": r.label.clone().unwrap_or_else(|| trial.labels[r.index].trim().to_string()),
            "label": r.label,
            "confidence": num(r.confidence),
            "pieces": r.pieces.iter().map(|q| json!([q.first, q.last, num(q.confidence), q.manual])).collect::<Vec<_>>(),
        });
    }
    json!({
        "trial": input,
        "frames": nf,
        "rate": trial.rate,
        "units": trial.units,
        "mm_per_unit": mm_per_unit(&trial.units),
        "up": up_axis(trial),
        "stride": stride,
        "points": points,
        "labels": choices,
        "sticks": sticks(trial, recs),
        "fixes_name": fixes_name,
        "positions": base64(&bytes),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mocap_model::sidecar::PieceRecord;

    #[test]
    fn base64_matches_rfc4648() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn sticks_join_markers_that_keep_their_distance() {
        // Two markers 100 mm apart moving together, a third swinging far.
        let mut t = Trial::new(50, 3, 100.0);
        for f in 0..50 {
            let x = f as f32 * 10.0;
            t.set_point(f, 0, Some([x, 0.0, 1000.0]));
            t.set_point(f, 1, Some([x, 100.0, 1000.0]));
            t.set_point(f, 2, Some([x + (f as f32 * 0.5).sin() * 300.0, 0.0, 500.0]));
        }
        let recs: Vec<PointRecord> = (0..3)
            .map(|i| PointRecord {
                index: i,
                label: Some(format!("M{i}")),
                confidence: 1.0,
                pieces: vec![PieceRecord {
                    first: 0,
                    last: 49,
                    confidence: 1.0,
                    manual: false,
                }],
            })
            .collect();
        assert_eq!(sticks(&t, &recs), vec![[0, 1]]);
        // A standing body (markers from the feet to the head) with one far extraneous
        // point: the vertical is the axis the body spreads along, not the outlier's.
        let mut body = Trial::new(20, 7, 100.0);
        for f in 0..20 {
            for p in 0..6 {
                let z = p as f32 * 330.0;
                body.set_point(
                    f,
                    p,
                    Some([f as f32 + (p % 2) as f32 * 150.0, (p % 3) as f32 * 90.0, z]),
                );
            }
            body.set_point(f, 6, Some([6000.0, 0.0, 100.0]));
        }
        assert_eq!(up_axis(&body), 2);
        let mut y_up = body.clone();
        for f in 0..20 {
            for p in 0..7 {
                let v = body.point(f, p).unwrap();
                y_up.set_point(f, p, Some([v[0], v[2], v[1]]));
            }
        }
        assert_eq!(up_axis(&y_up), 1);
        let v = data(&t, &recs, "t.c3d", &["M0".into()], "t.fixes.json");
        assert_eq!(v["stride"], 1);
        assert_eq!(v["positions"].as_str().unwrap().len(), 50 * 3 * 12 / 3 * 4);
    }
}
