//! `--settings FILE` and `--set KEY=VALUE`: a command's tuning settings given as data.
//!
//! A command's settings are one serde struct (for `label`, `batch` and `eval` the
//! [`mocap_model::LabelSettings`] tree). [`SettingsArgs::apply`] starts from the command's
//! defaults, merges the JSON file of `--settings` over them (a partial tree: the keys it
//! gives), then each `--set` in order. A key is a dotted path into the tree
//! (`rigid.spread_mm`, `sides.enabled`); a value is JSON (`12`, `false`, `"merge"`) or, for
//! a text setting, the bare text (`--set assign.ghost_policy=merge`). An unknown key is an
//! error that lists the keys there are, so a typo never passes silently.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;

/// The two options, for `#[command(flatten)]`.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SettingsArgs {
    /// Tuning settings from a JSON file: a partial settings tree whose keys replace the
    /// defaults (docs/ALGORITHM.md lists every key, its unit and default).
    #[arg(long, value_name = "FILE")]
    pub settings: Option<PathBuf>,
    /// One setting, `KEY=VALUE` with KEY a dotted path (e.g. `--set rigid.enabled=false`,
    /// `--set links.max_gap_s=0.3`); repeatable, applied after `--settings` in order.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Why settings given as data were refused.
#[derive(Debug)]
pub enum SettingsError {
    /// The settings file could not be read.
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The settings file is not JSON.
    Json {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: serde_json::Error,
    },
    /// A `--set` without `=`.
    Syntax(String),
    /// A key that is not in the settings tree.
    UnknownKey {
        /// The key as given (dotted).
        key: String,
        /// Where it came from (`--set` or the file).
        origin: String,
        /// The keys at that level of the tree.
        known: Vec<String>,
    },
    /// The tree with the new values does not fit the settings' types.
    Type {
        /// Where the values came from.
        origin: String,
        /// The cause (serde names the key and the expected type).
        source: serde_json::Error,
    },
}

impl std::fmt::Display for SettingsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SettingsError::Read { path, source } => {
                write!(f, "{}: cannot read settings: {source}", path.display())
            }
            SettingsError::Json { path, source } => {
                write!(f, "{}: not a JSON settings file: {source}", path.display())
            }
            SettingsError::Syntax(s) => write!(f, "--set {s:?}: expected KEY=VALUE"),
            SettingsError::UnknownKey { key, origin, known } => write!(
                f,
                "{origin}: unknown setting {key:?} (known here: {})",
                known.join(", ")
            ),
            SettingsError::Type { origin, source } => write!(f, "{origin}: {source}"),
        }
    }
}

/// The message holds the cause's text, so there is no separate source.
impl std::error::Error for SettingsError {}

impl SettingsArgs {
    /// `base` with the settings file and then each `--set` applied; `base` itself when
    /// neither is given.
    pub fn apply<T: Serialize + DeserializeOwned>(&self, base: T) -> Result<T, SettingsError> {
        if self.settings.is_none() && self.set.is_empty() {
            return Ok(base);
        }
        let mut tree = serde_json::to_value(&base).map_err(|source| SettingsError::Type {
            origin: "defaults".into(),
            source,
        })?;
        if let Some(path) = &self.settings {
            let file = read_file(path)?;
            let origin = path.display().to_string();
            merge(&mut tree, &file, "", &origin)?;
            tree = check_types::<T>(tree, &origin)?;
        }
        for s in &self.set {
            let (key, value) = s
                .split_once('=')
                .ok_or_else(|| SettingsError::Syntax(s.clone()))?;
            let origin = format!("--set {key}");
            set_key(&mut tree, key.trim(), value.trim(), &origin)?;
            tree = check_types::<T>(tree, &origin)?;
        }
        serde_json::from_value(tree).map_err(|source| SettingsError::Type {
            origin: "settings".into(),
            source,
        })
    }
}

fn read_file(path: &Path) -> Result<Value, SettingsError> {
    let text = std::fs::read_to_string(path).map_err(|source| SettingsError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| SettingsError::Json {
        path: path.to_path_buf(),
        source,
    })
}

/// Round-trips `tree` through `T`, so the error names the first value of the wrong type.
fn check_types<T: Serialize + DeserializeOwned>(
    tree: Value,
    origin: &str,
) -> Result<Value, SettingsError> {
    let typed: T = serde_json::from_value(tree).map_err(|source| SettingsError::Type {
        origin: origin.to_string(),
        source,
    })?;
    serde_json::to_value(&typed).map_err(|source| SettingsError::Type {
        origin: origin.to_string(),
        source,
    })
}

fn known_keys(tree: &serde_json::Map<String, Value>) -> Vec<String> {
    tree.keys().cloned().collect()
}

/// Copies the keys of `over` into `tree`, recursing into objects; every key must exist.
fn merge(tree: &mut Value, over: &Value, prefix: &str, origin: &str) -> Result<(), SettingsError> {
    let (Value::Object(t), Value::Object(o)) = (&mut *tree, over) else {
        *tree = over.clone();
        return Ok(());
    };
    for (k, v) in o {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        let known = known_keys(t);
        let Some(slot) = t.get_mut(k) else {
            return Err(SettingsError::UnknownKey {
                key,
                origin: origin.to_string(),
                known,
            });
        };
        if slot.is_object() && v.is_object() {
            merge(slot, v, &key, origin)?;
        } else {
            *slot = v.clone();
        }
    }
    Ok(())
}

/// Sets the dotted `key` of `tree` to `value` (JSON, or bare text for a text setting).
fn set_key(tree: &mut Value, key: &str, value: &str, origin: &str) -> Result<(), SettingsError> {
    let mut node = tree;
    let mut path = String::new();
    for part in key.split('.') {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(part);
        let Value::Object(map) = node else {
            return Err(SettingsError::UnknownKey {
                key: path,
                origin: origin.to_string(),
                known: Vec::new(),
            });
        };
        let known = known_keys(map);
        node = match map.get_mut(part) {
            Some(n) => n,
            None => {
                return Err(SettingsError::UnknownKey {
                    key: path,
                    origin: origin.to_string(),
                    known,
                })
            }
        };
    }
    if node.is_object() {
        let known = node
            .as_object()
            .map(known_keys)
            .unwrap_or_default()
            .into_iter()
            .map(|k| format!("{key}.{k}"))
            .collect();
        return Err(SettingsError::UnknownKey {
            key: format!("{key} (a group: give one of its keys)"),
            origin: origin.to_string(),
            known,
        });
    }
    *node = match serde_json::from_str::<Value>(value) {
        Ok(v) => v,
        Err(_) => Value::String(value.to_string()),
    };
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Inner {
        spread_mm: f64,
        enabled: bool,
        policy: String,
    }
    impl Default for Inner {
        fn default() -> Self {
            Inner {
                spread_mm: 12.0,
                enabled: true,
                policy: "keep_both".into(),
            }
        }
    }
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Outer {
        threads: usize,
        rigid: Inner,
    }

    fn args(file: Option<PathBuf>, set: &[&str]) -> SettingsArgs {
        SettingsArgs {
            settings: file,
            set: set.iter().map(|s| s.to_string()).collect(),
        }
    }

    #[test]
    fn set_replaces_the_dotted_keys_in_order() {
        let out = args(
            None,
            &[
                "rigid.spread_mm=10",
                "rigid.enabled=false",
                "rigid.policy=merge",
                "threads=2",
            ],
        )
        .apply(Outer::default())
        .unwrap();
        assert_eq!(out.threads, 2);
        assert_eq!(
            out.rigid,
            Inner {
                spread_mm: 10.0,
                enabled: false,
                policy: "merge".into()
            }
        );
        let later = args(None, &["threads=2", "threads=3"])
            .apply(Outer::default())
            .unwrap();
        assert_eq!(later.threads, 3);
    }

    #[test]
    fn a_file_gives_a_partial_tree_and_set_comes_after_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.json");
        std::fs::write(&path, r#"{"rigid": {"spread_mm": 8}, "threads": 4}"#).unwrap();
        let out = args(Some(path.clone()), &["threads=1"])
            .apply(Outer::default())
            .unwrap();
        assert_eq!(out.rigid.spread_mm, 8.0);
        assert!(out.rigid.enabled);
        assert_eq!(out.threads, 1);
    }

    #[test]
    fn unknown_keys_wrong_types_and_bad_files_are_named() {
        let e = args(None, &["rigid.sprad_mm=10"])
            .apply(Outer::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rigid.sprad_mm") && e.contains("spread_mm"),
            "{e}"
        );
        let e = args(None, &["rigid=1"])
            .apply(Outer::default())
            .unwrap_err();
        assert!(e.to_string().contains("rigid.enabled"), "{e}");
        let e = args(None, &["threads=fast"])
            .apply(Outer::default())
            .unwrap_err();
        assert!(matches!(e, SettingsError::Type { .. }), "{e}");
        let e = args(None, &["threads"])
            .apply(Outer::default())
            .unwrap_err();
        assert!(matches!(e, SettingsError::Syntax(_)), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.json");
        std::fs::write(&path, r#"{"rigid": {"nope": 1}}"#).unwrap();
        let e = args(Some(path.clone()), &[])
            .apply(Outer::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("rigid.nope") && e.contains("bad.json"), "{e}");
        let missing = dir.path().join("missing.json");
        let e = args(Some(missing), &[])
            .apply(Outer::default())
            .unwrap_err();
        assert!(e.to_string().contains("missing.json"), "{e}");
    }
}
