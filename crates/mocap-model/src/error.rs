//! Error type of the mocap-model crate.

use std::path::PathBuf;

/// Everything that can go wrong when loading a model, running it or labelling a trial.
///
/// The message ([`std::fmt::Display`]) is whole: it includes the message of the cause a
/// variant carries, so [`std::error::Error::source`] returns `None` and a reporter that
/// walks the cause chain prints each cause once. The typed cause stays in the variant.
#[derive(Debug)]
#[non_exhaustive]
pub enum ModelError {
    /// A file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// `model.json` is not valid JSON or lacks a field.
    Json(serde_json::Error),
    /// `model.json` declares another format than `mocap-label-model/1`.
    Format(String),
    /// `model.json` is self-contradictory (e.g. the class list and `architecture.classes` differ).
    Meta(String),
    /// The weights file lacks a tensor the architecture needs.
    MissingTensor(String),
    /// A tensor's shape does not match the architecture in `model.json`.
    Shape {
        /// Tensor name (torch state_dict key).
        key: String,
        /// Shape implied by `model.json`.
        expected: Vec<usize>,
        /// Shape in the weights file.
        found: Vec<usize>,
    },
    /// A weight is NaN or infinite.
    NonFinite(String),
    /// The model folder has neither `model.safetensors` nor `model.pt`.
    NoWeights(PathBuf),
    /// No built-in model has this name.
    UnknownBuiltin {
        /// The requested name.
        name: String,
        /// Names that exist.
        available: Vec<String>,
    },
    /// The weights file could not be decoded (candle error).
    Candle(candle_core::Error),
    /// An input buffer given to the network has the wrong size.
    Input(String),
    /// The thread pool could not be built.
    Threads(String),
    /// A setting is out of its documented range.
    Settings(crate::settings::SettingsError),
    /// The model's feature configuration or the trial's features could not be processed.
    Features(mocap_features::Error),
    /// A trial could not be read (the message names the file).
    Trial(mocap_io::Error),
    /// Labels asked for (`label --markers`) that the model does not have.
    UnknownLabels {
        /// The labels asked for that are not the model's.
        unknown: Vec<String>,
        /// The model's labels.
        available: Vec<String>,
    },
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelError::Io { path, source } => {
                write!(f, "cannot read {}: {source}", path.display())
            }
            ModelError::Json(e) => write!(f, "invalid model.json: {e}"),
            ModelError::Format(found) => write!(
                f,
                "unsupported model format {found:?} (expected \"mocap-label-model/1\")"
            ),
            ModelError::Meta(what) => write!(f, "inconsistent model.json: {what}"),
            ModelError::MissingTensor(key) => write!(f, "model weights lack tensor {key:?}"),
            ModelError::Shape {
                key,
                expected,
                found,
            } => write!(
                f,
                "tensor {key:?} has shape {found:?}, but model.json's architecture needs {expected:?}"
            ),
            ModelError::NonFinite(key) => {
                write!(f, "tensor {key:?} holds a NaN or infinite value")
            }
            ModelError::NoWeights(dir) => write!(
                f,
                "no model.safetensors or model.pt in {}",
                dir.display()
            ),
            ModelError::UnknownBuiltin { name, available } => write!(
                f,
                "no built-in model named {name:?} (built-in: {available:?})"
            ),
            ModelError::Candle(e) => write!(f, "cannot decode weights: {e}"),
            ModelError::Input(what) => write!(f, "network input: {what}"),
            ModelError::Threads(what) => write!(f, "cannot build a thread pool: {what}"),
            ModelError::Settings(e) => write!(f, "{e}"),
            ModelError::Features(e) => write!(f, "features: {e}"),
            ModelError::Trial(e) => write!(f, "{e}"),
            ModelError::UnknownLabels { unknown, available } => write!(
                f,
                "the model has no label {} (its labels: {})",
                unknown.join(", "),
                available.join(" ")
            ),
        }
    }
}

impl std::error::Error for ModelError {}

impl From<serde_json::Error> for ModelError {
    fn from(e: serde_json::Error) -> Self {
        ModelError::Json(e)
    }
}

impl From<candle_core::Error> for ModelError {
    fn from(e: candle_core::Error) -> Self {
        ModelError::Candle(e)
    }
}

impl From<mocap_features::Error> for ModelError {
    fn from(e: mocap_features::Error) -> Self {
        ModelError::Features(e)
    }
}

impl From<crate::settings::SettingsError> for ModelError {
    fn from(e: crate::settings::SettingsError) -> Self {
        ModelError::Settings(e)
    }
}

impl From<mocap_io::Error> for ModelError {
    fn from(e: mocap_io::Error) -> Self {
        ModelError::Trial(e)
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, ModelError>;
