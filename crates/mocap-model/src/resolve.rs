//! Which model labels a trial: a model named by the user (a built-in name, a model folder
//! or a `model.json` path) or, without one, the built-in model that fits the trial best
//! ([`crate::select::choose_builtin`]).

use std::path::Path;

use mocap_io::Trial;

use crate::error::Result;
use crate::model::Model;
use crate::select;

impl Model {
    /// The model `spec` names: an existing path (a model folder or its `model.json`) is
    /// loaded from disk, anything else is a built-in model's name.
    pub fn resolve(spec: &str) -> Result<Model> {
        let path = Path::new(spec);
        if path.exists() {
            Model::load(path)
        } else {
            Model::builtin(spec)
        }
    }
}

/// The model chosen for one trial, before it is loaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelChoice {
    /// What names the model: the spec given, or the chosen built-in's name. Two trials
    /// with the same key are labelled by the same model (a key for a cache of labellers).
    pub key: String,
    /// Why this model: `given`, or the automatic choice's reason.
    pub reason: String,
    /// Whether the user named the model (else it is the chosen built-in).
    pub given: bool,
}

impl ModelChoice {
    /// The model for `trial`: `given` (a spec for [`Model::resolve`]) when there is one,
    /// else the built-in model that fits the trial best, among those of `markerset` when
    /// that is given.
    pub fn for_trial(
        given: Option<&str>,
        markerset: Option<&str>,
        trial: &Trial,
    ) -> Result<ModelChoice> {
        Ok(match given {
            Some(spec) => ModelChoice {
                key: spec.to_string(),
                reason: "given".to_string(),
                given: true,
            },
            None => {
                let choice = select::choose_builtin(trial, markerset)?;
                ModelChoice {
                    key: choice.name,
                    reason: choice.reason,
                    given: false,
                }
            }
        })
    }

    /// Loads the chosen model.
    pub fn load(&self) -> Result<Model> {
        if self.given {
            Model::resolve(&self.key)
        } else {
            Model::builtin(&self.key)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ModelError;

    #[test]
    fn a_spec_is_a_path_when_one_exists_else_a_built_in_name() {
        let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/plug-in-gait");
        let from_disk = Model::resolve(folder.to_str().unwrap()).unwrap();
        let built_in = Model::resolve("plug-in-gait").unwrap();
        assert_eq!(from_disk.meta(), built_in.meta());
        assert!(matches!(
            Model::resolve("no-such-model"),
            Err(ModelError::UnknownBuiltin { .. })
        ));
    }

    #[test]
    fn a_given_model_is_not_chosen_and_loads_by_its_spec() {
        let trial = mocap_io::Trial::new(100, 8, 100.0);
        let c = ModelChoice::for_trial(Some("ior-lower"), None, &trial).unwrap();
        assert_eq!(
            c,
            ModelChoice {
                key: "ior-lower".into(),
                reason: "given".into(),
                given: true,
            }
        );
        assert_eq!(
            c.load().unwrap().meta().name,
            Model::builtin("ior-lower").unwrap().meta().name
        );
    }
}
