//! `mocap-label models`: the built-in models.

use std::process::ExitCode;

use mocap_model::{builtin, Model};
use serde::Serialize;

use super::CmdResult;

/// List the built-in models: marker set, network, feature configuration and the accuracy
/// measured when they were shipped.
#[derive(clap::Args)]
#[command(after_help = "Examples:\n  mocap-label models\n  mocap-label models --json")]
pub struct Args {
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Entry {
    name: String,
    markerset: String,
    markers: usize,
    labels: Vec<String>,
    layers: usize,
    hidden: usize,
    fc: usize,
    inputs: usize,
    classes: usize,
    unlabelled_class: bool,
    features: mocap_features::FeatureConfig,
    training: serde_json::Value,
    accuracy: serde_json::Value,
    /// The confidence calibration (null: the model reports vote shares).
    calibration: Option<mocap_model::calibration::Calibration>,
}

fn entry(name: &str, m: &Model) -> Entry {
    let meta = m.meta();
    let a = &meta.architecture;
    Entry {
        name: name.to_string(),
        markerset: meta.markerset.name.clone(),
        markers: meta.markerset.len(),
        labels: meta
            .markerset
            .labels()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        layers: a.layers,
        hidden: a.hidden,
        fc: a.fc,
        inputs: a.input_size,
        classes: a.classes,
        unlabelled_class: meta.unlabelled_class,
        features: meta.features.clone(),
        training: meta
            .training
            .get("summary")
            .cloned()
            .unwrap_or_else(|| meta.training.clone()),
        accuracy: meta
            .training
            .get("evaluation")
            .cloned()
            .unwrap_or(serde_json::Value::Null),
        calibration: meta.calibration.clone(),
    }
}

/// Runs `models`.
pub fn run(args: Args) -> CmdResult {
    let mut entries = Vec::new();
    for name in builtin::names() {
        let m = builtin::load(name)?;
        entries.push(entry(name, &m));
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&entries)?);
        return Ok(ExitCode::SUCCESS);
    }
    if entries.is_empty() {
        outln!("no built-in models in this build");
    }
    for e in &entries {
        let f = &e.features;
        outln!("{}", e.name);
        outln!(
            "  marker set  {} ({} markers{})",
            e.markerset,
            e.markers,
            if e.unlabelled_class {
                " + unlabelled class"
            } else {
                ""
            }
        );
        outln!(
            "  network     {} x {} LSTM, FC {}, {} inputs, {} classes",
            e.layers,
            e.hidden,
            e.fc,
            e.inputs,
            e.classes
        );
        outln!(
            "  features    {}, {} neighbours, window {} step {}, gaps <= {} filled, {} Hz low-pass",
            variant_label(f),
            f.neighbours,
            f.window,
            f.step,
            f.max_gap,
            f.filter.cutoff_hz,
        );
        match &e.calibration {
            Some(c) => outln!(
                "  confidence  calibrated (logistic, fitted on {} pieces)",
                c.fitted_on.get("pieces").cloned().unwrap_or_default()
            ),
            None => outln!("  confidence  vote shares (no calibration)"),
        }
        if let Some(obj) = e.accuracy.as_object() {
            for (k, v) in obj {
                outln!("  accuracy    {k}: {v}");
            }
        } else {
            outln!("  accuracy    (not measured)");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// "NAME variant", with " + own height" and " + facing" when the model has them.
fn variant_label(c: &mocap_features::FeatureConfig) -> String {
    format!(
        "{} variant{}{}",
        c.variant,
        if c.own_height { " + own height" } else { "" },
        if c.facing { " + facing" } else { "" }
    )
}
