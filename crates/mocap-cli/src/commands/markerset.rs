//! `mocap-label markerset STATIC -o SET.xml`: a marker set fitted to a labelled static trial.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use mocap_io::markerset::MarkerSet;
use mocap_io::read_trial;

use super::CmdResult;

/// Fit a marker set to a labelled static trial: each marker's body segment and offset,
/// for `train --markerset` and `synth --markerset`.
#[derive(clap::Args)]
#[command(
    after_help = "The subject must stand straight, the arms alongside the body or held out to a \
T-pose (each arm's pose is fitted), and the labels must name markers on both sides (L.../R..., Left.../Right...). The output is an \
OpenSim MarkerSet (.xml) or the project's JSON (.json), by extension.\n\nExamples:\n  \
mocap-label markerset static.c3d -o my-set.xml\n  \
mocap-label markerset static.c3d --like walk01.c3d -o my-dynamic-set.xml\n  \
mocap-label train --markerset my-set.xml --out models/my-lab --trials my-lab/"
)]
pub struct Args {
    /// The labelled static trial (.c3d, .tdf, .trc).
    pub input: PathBuf,
    /// The marker set to write (.xml: OpenSim MarkerSet; .json).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The set's name [default: the trial's file stem].
    #[arg(long)]
    pub name: Option<String>,
    /// Keep only the markers that these trials wear (e.g. a walking trial of a protocol
    /// whose anatomical markers come off after the static): the set the model learns is
    /// then that of the trials it will label. Repeatable.
    #[arg(long, value_name = "TRIAL")]
    pub like: Vec<PathBuf>,
    /// Keep only these markers (comma-separated labels).
    #[arg(long, value_delimiter = ',')]
    pub markers: Vec<String>,
    /// Print what the fit found as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Fits the set of the static trial `input`, named `name` (else the file stem), with all
/// its labelled markers (not the model outputs it stores as points); then keeps only the markers labelled `keep` (all when empty).
/// Fails when `keep` names none of the set's markers.
pub fn fit(
    input: &Path,
    name: Option<&str>,
    keep: &[String],
) -> Result<mocap_synth::FittedSet, String> {
    let trial = read_trial(input).map_err(|e| e.to_string())?;
    // Model outputs stored as points (angles, joint centres, segment axes) are not markers.
    let (trial, _) =
        mocap_features::without_points(&trial, &mocap_features::model_output_points(&trial));
    let stem = input
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("static");
    let mut fitted = mocap_synth::fit_static(&trial, name.unwrap_or(stem))
        .map_err(|e| format!("{}: {e}", input.display()))?;
    if !keep.is_empty() {
        let wanted = |m: &mocap_io::markerset::MarkerDef| keep.iter().any(|k| m.matches(k));
        let distances = std::mem::take(&mut fitted.distances_m);
        let (markers, distances): (Vec<_>, Vec<_>) = fitted
            .set
            .markers
            .drain(..)
            .zip(distances)
            .filter(|(m, _)| wanted(m))
            .unzip();
        if markers.is_empty() {
            return Err(format!(
                "{}: none of its markers is among those to keep ({})",
                input.display(),
                keep.join(", ")
            ));
        }
        fitted.rms_m =
            (distances.iter().map(|d| d * d).sum::<f64>() / distances.len() as f64).sqrt();
        fitted.set.markers = markers;
        fitted.distances_m = distances;
    }
    Ok(fitted)
}

/// The labels (not generic ones) the trials `paths` wear, in order of first appearance.
pub fn labels_worn(paths: &[PathBuf]) -> Result<Vec<String>, String> {
    let mut out: Vec<String> = Vec::new();
    for p in paths {
        let t = read_trial(p).map_err(|e| e.to_string())?;
        for l in &t.labels {
            let bare = mocap_io::bare_label(l);
            if !mocap_io::is_generic_label(bare) && !out.iter().any(|o| o == bare) {
                out.push(bare.to_string());
            }
        }
    }
    Ok(out)
}

/// Writes `set` to `path`: OpenSim XML for `.xml`, JSON for `.json`.
pub fn write(set: &MarkerSet, path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let text = match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
    {
        Some(e) if e == "json" => serde_json::to_string_pretty(set)?,
        Some(e) if e == "xml" => set.to_opensim_xml(),
        _ => {
            return Err(format!(
                "{}: give a .xml (OpenSim MarkerSet) or .json output",
                path.display()
            )
            .into())
        }
    };
    mocap_io::atomic_write(path, text.as_bytes()).map_err(|e| e.in_file(path))?;
    Ok(())
}

/// Runs `markerset`.
pub fn run(args: Args) -> CmdResult {
    if mocap_io::same_file(&args.input, &args.output) {
        return Err(format!(
            "refusing to overwrite the input file {}",
            args.output.display()
        )
        .into());
    }
    let mut keep = args.markers.clone();
    keep.extend(labels_worn(&args.like)?);
    let fitted = fit(&args.input, args.name.as_deref(), &keep)?;
    write(&fitted.set, &args.output)?;
    if args.json {
        let markers: Vec<serde_json::Value> = fitted
            .set
            .markers
            .iter()
            .zip(&fitted.distances_m)
            .map(|(m, d)| {
                serde_json::json!({
                    "label": m.label, "segment": m.segment, "offset": m.offset,
                    "surface_distance_m": d,
                })
            })
            .collect();
        outln!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "output": args.output.display().to_string(),
                "name": fitted.set.name,
                "scale": fitted.scale,
                "rms_m": fitted.rms_m,
                "markers": markers,
            }))?
        );
    } else {
        outln!(
            "{} -> {}: {} markers, subject {:.2} m tall (scale {:.3}), markers {:.1} mm from the body surface (rms)",
            args.input.display(),
            args.output.display(),
            fitted.set.len(),
            fitted.scale * 1.70,
            fitted.scale,
            fitted.rms_m * 1e3
        );
        for (m, d) in fitted.set.markers.iter().zip(&fitted.distances_m) {
            outln!(
                "  {:<12} {:<10} {:+.3} {:+.3} {:+.3}  ({:+.0} mm)",
                m.label,
                m.segment.as_deref().unwrap_or("?"),
                m.offset.map_or(0.0, |o| o[0]),
                m.offset.map_or(0.0, |o| o[1]),
                m.offset.map_or(0.0, |o| o[2]),
                d * 1e3
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
