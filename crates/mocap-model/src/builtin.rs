//! Built-in models embedded in the library.
//!
//! Each entry is `(name, model.json text, model.safetensors bytes)` taken with
//! `include_str!`/`include_bytes!` from `crates/mocap-model/models/<name>/`. Adding a trained
//! model is one line in [`REGISTRY`] (plus its two files in that folder). [`Model::builtin`]
//! is defined here, so the model type does not depend on the registry.

use crate::error::{ModelError, Result};
use crate::model::Model;

/// One embedded model: name, `model.json`, `model.safetensors`.
pub type Entry = (&'static str, &'static str, &'static [u8]);

/// The embedded models. Add one with
/// `("name", include_str!("../models/name/model.json"), include_bytes!("../models/name/model.safetensors")),`.
pub const REGISTRY: &[Entry] = &[
    (
        "plug-in-gait",
        include_str!("../models/plug-in-gait/model.json"),
        include_bytes!("../models/plug-in-gait/model.safetensors"),
    ),
    (
        "ior-full",
        include_str!("../models/ior-full/model.json"),
        include_bytes!("../models/ior-full/model.safetensors"),
    ),
    (
        "ior-lower",
        include_str!("../models/ior-lower/model.json"),
        include_bytes!("../models/ior-lower/model.safetensors"),
    ),
    (
        "cmu-41",
        include_str!("../models/cmu-41/model.json"),
        include_bytes!("../models/cmu-41/model.safetensors"),
    ),
];

/// Names of the built-in models.
pub fn names() -> Vec<&'static str> {
    REGISTRY.iter().map(|e| e.0).collect()
}

/// The description (`model.json`) of a built-in model, without decoding its weights.
///
/// # Errors
/// [`ModelError::UnknownBuiltin`] for an unknown name; a metadata error if its
/// `model.json` does not parse.
pub fn meta(name: &str) -> Result<crate::meta::ModelMeta> {
    crate::meta::ModelMeta::from_json(entry(name)?.1)
}

fn entry(name: &str) -> Result<&'static Entry> {
    REGISTRY
        .iter()
        .find(|e| e.0 == name)
        .ok_or_else(|| ModelError::UnknownBuiltin {
            name: name.to_string(),
            available: names().into_iter().map(String::from).collect(),
        })
}

/// Loads a built-in model by name.
///
/// # Errors
/// [`ModelError::UnknownBuiltin`] (listing the available names) for an unknown name.
pub fn load(name: &str) -> Result<Model> {
    let (_, json, st) = entry(name)?;
    Model::from_bytes(json, st)
}

impl Model {
    /// A built-in model by name (see [`names`]); the same as [`load`].
    ///
    /// # Errors
    /// [`ModelError::UnknownBuiltin`] (listing the available names) for an unknown name.
    pub fn builtin(name: &str) -> Result<Model> {
        load(name)
    }
}
