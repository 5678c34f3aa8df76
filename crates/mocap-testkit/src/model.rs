//! Random-weight models and random network input, for benches and examples that need a
//! model of a given shape but not a trained one.

use std::collections::HashMap;

use candle_core::{Device, Tensor};
use mocap_features::FeatureConfig;
use mocap_io::markerset::{MarkerDef, MarkerSet};
use mocap_model::meta::{Architecture, ModelMeta, MODEL_FORMAT};
use mocap_model::weights::expected_shapes;
use mocap_model::{Model, Result};

use crate::Rng;

/// A model with random weights (uniform in ±1/sqrt(H), like torch's init; BatchNorm with
/// non-trivial statistics), `n_markers` marker classes named `M0..` plus "unlabelled",
/// and the given feature configuration (JSON as in `model.json`; `null` gives the default
/// configuration). Deterministic for a seed.
///
/// # Errors
/// The model's own checks ([`Model::from_tensors`]) when `arch` is not a valid
/// architecture.
pub fn random_model(arch: Architecture, features: serde_json::Value, seed: u64) -> Result<Model> {
    let features = match features {
        serde_json::Value::Null => FeatureConfig::default(),
        v => serde_json::from_value(v)?,
    };
    let mut rng = Rng::new(seed);
    let n_markers = arch.classes.saturating_sub(1);
    let mut classes: Vec<String> = (0..n_markers).map(|i| format!("M{i}")).collect();
    classes.push("unlabelled".into());
    let markerset = MarkerSet::new(
        "generated",
        classes[..n_markers]
            .iter()
            .map(|l| MarkerDef::new(l, ""))
            .collect(),
    );
    let meta = ModelMeta {
        format: MODEL_FORMAT.into(),
        name: "random".into(),
        architecture: arch,
        classes,
        unlabelled_class: true,
        markerset,
        features,
        training: serde_json::Value::Null,
        settings: None,
        calibration: None,
    };
    let k = 1.0 / (arch.hidden as f64).sqrt();
    let mut ts = HashMap::new();
    for (key, shape) in expected_shapes(&arch) {
        let n: usize = shape.iter().product();
        let vals: Vec<f32> = (0..n)
            .map(|_| match key.as_str() {
                "bn.running_var" => rng.range(0.5, 2.0) as f32,
                "bn.weight" => rng.range(0.5, 1.5) as f32,
                _ => rng.range(-k, k) as f32,
            })
            .collect();
        ts.insert(key, Tensor::from_vec(vals, shape, &Device::Cpu)?);
    }
    Model::from_tensors(meta, ts)
}

/// A random-weight model ([`random_model`]) that reads `features`: its input size is the
/// configuration's feature count, `layers` LSTM layers and the fully connected layer have
/// `hidden` units, `classes` classes (the last "unlabelled"), no dropout.
///
/// # Errors
/// As [`random_model`].
pub fn random_model_for(
    features: &FeatureConfig,
    hidden: usize,
    layers: usize,
    classes: usize,
    seed: u64,
) -> Result<Model> {
    let arch = Architecture {
        input_size: features.n_features(),
        hidden,
        layers,
        fc: hidden,
        classes,
        dropout: 0.0,
    };
    random_model(arch, serde_json::to_value(features)?, seed)
}

/// Random network input: `n` sequences of `t` frames x `f` features (standard normal-ish),
/// with lengths `t` except every 10th sequence, which is shorter (zero-padded).
pub fn random_input(n: usize, t: usize, f: usize, seed: u64) -> (Vec<f32>, Vec<usize>) {
    let mut rng = Rng::new(seed);
    let mut x = vec![0f32; n * t * f];
    let mut lengths = vec![t; n];
    for (i, len) in lengths.iter_mut().enumerate() {
        if i % 10 == 9 {
            *len = 1 + rng.below(t);
        }
        for v in &mut x[i * t * f..(i * t + *len) * f] {
            *v = rng.range(-1.7, 1.7) as f32;
        }
    }
    (x, lengths)
}
