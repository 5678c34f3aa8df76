//! Error type of the mocap-model crate.

use std::path::PathBuf;

/// Everything that can go wrong when loading a model, running it or labelling a trial.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// `model.json` is not valid JSON or lacks a field.
    #[error("invalid model.json: {0}")]
    Json(#[from] serde_json::Error),
    /// `model.json` declares another format than `mocap-label-model/1`.
    #[error("unsupported model format {0:?} (expected \"mocap-label-model/1\")")]
    Format(String),
    /// `model.json` is self-contradictory (e.g. the class list and `architecture.classes` differ).
    #[error("inconsistent model.json: {0}")]
    Meta(String),
    /// The weights file lacks a tensor the architecture needs.
    #[error("model weights lack tensor {0:?}")]
    MissingTensor(String),
    /// A tensor's shape does not match the architecture in `model.json`.
    #[error(
        "tensor {key:?} has shape {found:?}, but model.json's architecture needs {expected:?}"
    )]
    Shape {
        /// Tensor name (torch state_dict key).
        key: String,
        /// Shape implied by `model.json`.
        expected: Vec<usize>,
        /// Shape in the weights file.
        found: Vec<usize>,
    },
    /// A weight is NaN or infinite.
    #[error("tensor {0:?} holds a NaN or infinite value")]
    NonFinite(String),
    /// The model folder has neither `model.safetensors` nor `model.pt`.
    #[error("no model.safetensors or model.pt in {0}")]
    NoWeights(PathBuf),
    /// No built-in model has this name.
    #[error("no built-in model named {name:?} (built-in: {available:?})")]
    UnknownBuiltin {
        /// The requested name.
        name: String,
        /// Names that exist.
        available: Vec<String>,
    },
    /// The weights file could not be decoded (candle error).
    #[error("cannot decode weights: {0}")]
    Candle(#[from] candle_core::Error),
    /// An input buffer given to the network has the wrong size.
    #[error("network input: {0}")]
    Input(String),
    /// The thread pool could not be built.
    #[error("cannot build a thread pool: {0}")]
    Threads(String),
    /// A setting is out of its documented range.
    #[error(transparent)]
    Settings(#[from] crate::settings::SettingsError),
    /// The model's feature configuration or the trial could not be processed.
    #[error("features: {0}")]
    Features(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, ModelError>;
