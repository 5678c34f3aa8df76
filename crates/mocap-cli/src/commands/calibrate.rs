//! `mocap-label calibrate PIECES.jsonl... -o calibration.json`: fit the calibration of a
//! model's confidences on pieces `eval --pieces` scored.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

use mocap_io::atomic_write;
use mocap_model::calibration::{Calibration, Evidence, Sample};
use mocap_model::ModelMeta;
use serde::{Deserialize, Serialize};

use super::CmdResult;

/// Fit the calibration of a model's confidences (the probability that a label is right)
/// on pieces whose truth is known, as `eval --pieces` writes them.
#[derive(clap::Args)]
#[command(
    after_help = "Each input line is a scored piece of `mocap-label eval --pieces FILE` (file, \
first, last, label, truth, correct, confidence, evidence). Labelled pieces are fitted, weighted by \
their frames; the fit is a logistic regression on the evidence (docs/ALGORITHM.md, \"Calibrated \
confidence\"). Fit on trials that did not train the model and are not the trials you will judge \
it on.\n\n\
--into DIR writes the calibration into DIR/model.json (a trained model's folder); `label` and \
`eval` then report calibrated confidences, and `--min-confidence` is a probability.\n\n\
JSON keys: calibration, per_file (pieces, marker_frames, accuracy, ece_before, ece_after).\n\n\
Examples:\n  mocap-label eval --truth heldout/ --model models/mine --occlude 5 --ghosts 3 --pieces p.jsonl\n  \
mocap-label calibrate p.jsonl --into models/mine\n  \
mocap-label calibrate a.jsonl b.jsonl -o calibration.json --json"
)]
pub struct Args {
    /// Scored pieces (JSON lines from `eval --pieces`).
    #[arg(required = true, num_args = 1..)]
    pieces: Vec<PathBuf>,
    /// Write the calibration (JSON) here.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Write the calibration into this model folder's model.json.
    #[arg(long, value_name = "DIR")]
    into: Option<PathBuf>,
    /// Ridge penalty on the weights (per piece).
    #[arg(long, default_value_t = 1e-3)]
    ridge: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// One line of `eval --pieces` (the keys `calibrate` reads).
#[derive(Deserialize)]
struct Line {
    file: String,
    first: usize,
    last: usize,
    label: Option<String>,
    correct: bool,
    confidence: f32,
    evidence: Evidence,
}

/// One input file's figures before and after (`per_file` in the JSON).
#[derive(Serialize)]
struct FileFit {
    pieces: usize,
    marker_frames: f64,
    accuracy: f64,
    ece_before: f64,
    ece_after: f64,
}

/// The frame-weighted expected calibration error (10 equal bins) of (confidence, right,
/// frames) triples, as `eval` computes it.
fn ece(rows: impl Iterator<Item = (f32, bool, f64)>) -> f64 {
    let mut bins = [(0f64, 0f64, 0f64); 10];
    for (c, right, w) in rows {
        let c = c.clamp(0.0, 1.0) as f64;
        let b = ((c * 10.0) as usize).min(9);
        bins[b].0 += c * w;
        bins[b].1 += if right { w } else { 0.0 };
        bins[b].2 += w;
    }
    let total: f64 = bins.iter().map(|b| b.2).sum();
    if total <= 0.0 {
        return 0.0;
    }
    bins.iter()
        .filter(|b| b.2 > 0.0)
        .map(|b| (b.1 / b.2 - b.0 / b.2).abs() * b.2 / total)
        .sum()
}

/// `model_json` with `cal` as its `calibration` (replacing one there). The text is kept
/// as it was but for that key, written last, so that a model's file changes by that key
/// alone; when the file is not laid out so that this is possible (its calibration is not its
/// last key), the whole object is written again.
fn with_calibration(model_json: &str, cal: &Calibration) -> Result<String, String> {
    let mut value: serde_json::Value =
        serde_json::from_str(model_json).map_err(|e| e.to_string())?;
    let Some(obj) = value.as_object_mut() else {
        return Err("not a JSON object".into());
    };
    let had = obj.remove("calibration").is_some();
    let kept = value.clone();
    // The file's own indentation (that of its first key), for the block too.
    let indent: String = model_json
        .lines()
        .nth(1)
        .map(|l| l.chars().take_while(|c| *c == ' ').collect())
        .filter(|i: &String| !i.is_empty())
        .unwrap_or_else(|| "  ".into());
    let mut buf = Vec::new();
    let fmt = serde_json::ser::PrettyFormatter::with_indent(indent.as_bytes());
    serde::Serialize::serialize(
        cal,
        &mut serde_json::Serializer::with_formatter(&mut buf, fmt),
    )
    .map_err(|e| e.to_string())?;
    let block = String::from_utf8(buf)
        .map_err(|e| e.to_string())?
        .replace('\n', &format!("\n{indent}"));
    // The text before the calibration (or before the closing brace), without the comma.
    let head = match model_json.rfind("\"calibration\"") {
        Some(i) if had => &model_json[..i],
        _ => &model_json[..model_json.rfind('}').unwrap_or(0)],
    };
    let head = head.trim_end().trim_end_matches(',').trim_end();
    let text = format!("{head},\n{indent}\"calibration\": {block}\n}}\n");
    // Keep the text only when it says exactly that.
    if let Ok(serde_json::Value::Object(mut got)) = serde_json::from_str::<serde_json::Value>(&text)
    {
        // (The block is compared as parsed, as the calibration will be read.)
        let want: Option<serde_json::Value> = serde_json::from_str(&block).ok();
        let ok = want.is_some()
            && got.remove("calibration") == want
            && serde_json::Value::Object(got) == kept;
        if ok {
            return Ok(text);
        }
    }
    let mut value = kept;
    value["calibration"] = serde_json::to_value(cal).map_err(|e| e.to_string())?;
    Ok(serde_json::to_string_pretty(&value).map_err(|e| e.to_string())? + "\n")
}

/// Runs `calibrate`.
pub fn run(args: Args) -> CmdResult {
    if args.output.is_none() && args.into.is_none() && !args.json {
        return Err("nothing to write: give -o FILE, --into MODEL_DIR or --json".into());
    }
    let mut lines: Vec<(usize, Line)> = Vec::new();
    for (k, path) in args.pieces.iter().enumerate() {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        for (n, l) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let line: Line = serde_json::from_str(l)
                .map_err(|e| format!("{}: line {}: {e}", path.display(), n + 1))?;
            if line.label.is_some() && line.last >= line.first {
                lines.push((k, line));
            }
        }
    }
    let samples: Vec<Sample> = lines
        .iter()
        .map(|(_, l)| Sample {
            evidence: l.evidence,
            correct: l.correct,
            weight: (l.last + 1 - l.first) as f64,
        })
        .collect();
    let mut cal = Calibration::fit(&samples, args.ridge)?;
    cal.fitted_on["inputs"] = serde_json::json!(args
        .pieces
        .iter()
        .filter_map(|p| p.file_name().map(|f| f.to_string_lossy().into_owned()))
        .collect::<Vec<_>>());
    let mut per_file: BTreeMap<String, FileFit> = BTreeMap::new();
    let mut by_file: BTreeMap<(usize, &str), Vec<&Line>> = BTreeMap::new();
    for (k, l) in &lines {
        by_file.entry((*k, l.file.as_str())).or_default().push(l);
    }
    for ((k, file), ls) in by_file {
        let w = |l: &Line| (l.last + 1 - l.first) as f64;
        let frames: f64 = ls.iter().map(|l| w(l)).sum();
        let right: f64 = ls.iter().filter(|l| l.correct).map(|l| w(l)).sum();
        let key = format!("{} ({file})", args.pieces[k].display());
        per_file.insert(
            key,
            FileFit {
                pieces: ls.len(),
                marker_frames: frames,
                accuracy: right / frames.max(1.0),
                ece_before: ece(ls.iter().map(|l| (l.confidence, l.correct, w(l)))),
                ece_after: ece(ls
                    .iter()
                    .map(|l| (cal.probability(&l.evidence), l.correct, w(l)))),
            },
        );
    }
    if let Some(out) = &args.output {
        let text = serde_json::to_string_pretty(&cal)? + "\n";
        atomic_write(out, text.as_bytes()).map_err(|e| e.in_file(out))?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(dir) = &args.into {
        let path = dir.join("model.json");
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let text = with_calibration(&text, &cal).map_err(|e| format!("{}: {e}", path.display()))?;
        ModelMeta::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        atomic_write(&path, text.as_bytes()).map_err(|e| e.in_file(&path))?;
        eprintln!("wrote the calibration into {}", path.display());
    }
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "calibration": cal,
                "per_file": per_file,
            }))?
        );
    } else {
        outln!(
            "calibration: {} pieces, weights {:?}",
            samples.len(),
            cal.weights
        );
        for (f, r) in &per_file {
            outln!(
                "  {f}: {} pieces, accuracy {:.4}, ECE {:.3} -> {:.3}",
                r.pieces,
                r.accuracy,
                r.ece_before,
                r.ece_after
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cal(w: f64) -> Calibration {
        Calibration {
            method: "logistic".into(),
            features: mocap_model::calibration::FEATURE_NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            weights: vec![w; 7],
            fitted_on: serde_json::json!({"pieces": 3}),
        }
    }

    #[test]
    fn the_calibration_is_added_then_replaced_and_the_rest_kept_as_written() {
        let original = "{\n \"format\": \"x\",\n \"b\": [1,   2],\n \"a\": 0.1940099144152072\n}";
        let once = with_calibration(original, &cal(1.0)).unwrap();
        // The file's text up to its last key is kept verbatim, in its own indentation.
        assert!(once.starts_with("{\n \"format\": \"x\",\n \"b\": [1,   2],\n \"a\": 0.1940099144152072,\n \"calibration\": {\n  \"method\""), "{once}");
        let twice = with_calibration(&once, &cal(2.0)).unwrap();
        let v: serde_json::Value = serde_json::from_str(&twice).unwrap();
        assert_eq!(v["calibration"]["weights"][0], 2.0);
        assert_eq!(v["b"], serde_json::json!([1, 2]));
        assert_eq!(twice.matches("\"calibration\"").count(), 1);
        assert!(twice.starts_with("{\n \"format\": \"x\",\n \"b\": [1,   2],"));
        // Not an object: refused.
        assert!(with_calibration("[1]", &cal(1.0)).is_err());
    }
}
