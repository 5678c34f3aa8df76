//! `model.json`: the description that accompanies the weights of a trained model
//! (format `mocap-label-model/1`, described in docs/FORMATS.md).

use mocap_features::FeatureConfig;
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};

/// The format tag every `model.json` carries.
pub const MODEL_FORMAT: &str = "mocap-label-model/1";

/// Network sizes (`architecture` in `model.json`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Architecture {
    /// Features per frame (F).
    pub input_size: usize,
    /// LSTM units per layer (H).
    pub hidden: usize,
    /// Number of stacked LSTM layers (L).
    pub layers: usize,
    /// Width of the fully connected layer (FC).
    pub fc: usize,
    /// Number of output classes (C).
    pub classes: usize,
    /// Dropout used in training (ignored at inference).
    #[serde(default)]
    pub dropout: f64,
}

/// Parsed `model.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    /// Must be [`MODEL_FORMAT`].
    pub format: String,
    /// Model name.
    pub name: String,
    /// Network sizes.
    pub architecture: Architecture,
    /// Class labels in output order; the last one is "unlabelled" when `unlabelled_class`.
    pub classes: Vec<String>,
    /// Whether the last class means "not a marker of the set".
    #[serde(default)]
    pub unlabelled_class: bool,
    /// The marker set the classes come from.
    pub markerset: mocap_io::markerset::MarkerSet,
    /// The feature configuration used to make the training windows (the export's
    /// `config`; files that give none read as the defaults, and files written before the
    /// variant was one enum still read, see [`FeatureConfig`]).
    #[serde(default)]
    pub features: FeatureConfig,
    /// Training summary (free form).
    #[serde(default)]
    pub training: serde_json::Value,
    /// The label settings this model is meant to be run with, as a partial
    /// [`crate::LabelSettings`] tree (missing keys take the defaults; absent in older
    /// files and in the built-in models, which use the defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<crate::LabelSettings>,
    /// The calibration of its piece confidences ([`crate::calibration`]; absent in older
    /// files, whose confidences are vote shares).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<crate::calibration::Calibration>,
}

impl ModelMeta {
    /// Parses and checks a `model.json` text: format tag, non-zero sizes, class list length.
    pub fn from_json(text: &str) -> Result<ModelMeta> {
        let meta: ModelMeta = serde_json::from_str(text)?;
        meta.check()?;
        Ok(meta)
    }

    /// Checks internal consistency.
    pub fn check(&self) -> Result<()> {
        if self.format != MODEL_FORMAT {
            return Err(ModelError::Format(self.format.clone()));
        }
        let a = &self.architecture;
        if a.input_size == 0 || a.hidden == 0 || a.layers == 0 || a.fc == 0 || a.classes == 0 {
            return Err(ModelError::Meta(format!(
                "architecture has a zero size: {a:?}"
            )));
        }
        // Bound sizes so that a lying header cannot make us allocate absurd buffers.
        let limit = 1 << 16;
        if a.input_size > limit
            || a.hidden > limit
            || a.fc > limit
            || a.classes > limit
            || a.layers > 64
        {
            return Err(ModelError::Meta(format!(
                "architecture sizes out of range: {a:?}"
            )));
        }
        if self.classes.len() != a.classes {
            return Err(ModelError::Meta(format!(
                "{} class labels but architecture.classes = {}",
                self.classes.len(),
                a.classes
            )));
        }
        let markers = self.n_markers();
        if markers == 0 {
            return Err(ModelError::Meta("no marker classes".into()));
        }
        if let Some(s) = &self.settings {
            s.check()?;
        }
        if let Some(c) = &self.calibration {
            c.check().map_err(|e| ModelError::Meta(e.to_string()))?;
        }
        Ok(())
    }

    /// The label settings to start from for this model: [`ModelMeta::settings`], or the
    /// defaults.
    pub fn label_settings(&self) -> crate::LabelSettings {
        self.settings.unwrap_or_default()
    }

    /// Number of marker classes (classes without the "unlabelled" class).
    pub fn n_markers(&self) -> usize {
        if self.unlabelled_class {
            self.classes.len().saturating_sub(1)
        } else {
            self.classes.len()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mocap_features::Variant;

    /// The committed model.json files outside the built-in ones, from this crate's folder.
    const FIXTURES: [&str; 2] = [
        "../../benches/fixtures/pig-62/model.json",
        "tests/fixtures/parity/model.json",
    ];

    /// The `features` of a model.json rewritten in today's form: `"variant": "local"` or
    /// `"upright"` instead of `"body"` with `local_heading` or a 1e9 m/s heading speed.
    fn in_todays_form(mut features: serde_json::Value) -> serde_json::Value {
        let f = features.as_object_mut().expect("features is an object");
        let local = f.remove("local_heading") == Some(serde_json::Value::Bool(true));
        let upright = f["heading_min_speed"].as_f64().unwrap_or(0.0) >= 1e9;
        if local || upright {
            f.insert(
                "variant".into(),
                if local { "local" } else { "upright" }.into(),
            );
            f.insert("heading_min_speed".into(), 0.2.into());
        }
        features
    }

    #[test]
    fn every_committed_model_json_loads_its_typed_features() {
        let mut texts: Vec<(String, String)> = crate::builtin::names()
            .iter()
            .map(|n| {
                let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
                let text = std::fs::read_to_string(dir.join(n).join("model.json")).unwrap();
                (n.to_string(), text)
            })
            .collect();
        assert!(!texts.is_empty());
        for f in FIXTURES {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(f);
            texts.push((f.to_string(), std::fs::read_to_string(path).unwrap()));
        }
        for (name, text) in &texts {
            let meta = ModelMeta::from_json(text).unwrap();
            let raw: serde_json::Value = serde_json::from_str(text).unwrap();
            let today: FeatureConfig =
                serde_json::from_value(in_todays_form(raw["features"].clone())).unwrap();
            assert_eq!(meta.features, today, "{name}");
            assert_eq!(
                meta.features.n_features(),
                meta.architecture.input_size,
                "{name}"
            );
            meta.features.validate().unwrap();
            // The old form says "body" plus `local_heading`, today's "local".
            let expected = if raw["features"]["local_heading"] == true
                || raw["features"]["variant"] == "local"
            {
                Variant::Local
            } else {
                Variant::Relative
            };
            assert_eq!(meta.features.variant, expected, "{name}");
            // Written again, the features read back the same.
            let again: ModelMeta =
                serde_json::from_str(&serde_json::to_string(&meta).unwrap()).unwrap();
            assert_eq!(again, meta, "{name}");
        }
    }
}
