//! Marker sets: which markers a trial should have, in which order, and where they sit.
//!
//! A [`MarkerSet`] is an ordered list of [`MarkerDef`]s: position `i` is class `i` of a
//! labelling model. Sets come from
//! - the built-ins ([`MarkerSet::builtin`]: `ior-full`, `ior-lower`, `plug-in-gait`),
//! - the project's own XML schema ([`MarkerSet::from_xml`], [`MarkerSet::to_xml`]),
//! - OpenSim marker-set XML and `.osim` models ([`MarkerSet::from_opensim`]),
//! - JSON (the serde form of [`MarkerSet`], as embedded in model and windows manifests),
//!
//! and [`MarkerSet::load`] picks the right one from a name or a path.
//!
//! # The mocap-label marker-set XML schema
//! ```xml
//! <?xml version="1.0" encoding="UTF-8"?>
//! <MarkerSet name="plug-in-gait">
//!   <Marker label="LASI" description="left anterior superior iliac spine"
//!           segment="pelvis" offset="0.0128 0.0 -0.1284">
//!     <Alias>L.ASIS</Alias>
//!     <Alias>LASIS</Alias>
//!   </Marker>
//!   <Marker label="LPSI"/>
//!   <Marker label="RPSI"/>
//!   <Substitute label="SACR">
//!     <For>LPSI</For>
//!     <For>RPSI</For>
//!   </Substitute>
//! </MarkerSet>
//! ```
//! - `MarkerSet@name` (required): the set's name.
//! - `Marker` (any number, in class order): `label` (required, unique ignoring case),
//!   `description` (optional), `segment` (optional: the body segment, e.g. an OpenSim body
//!   name), `offset` (optional: three numbers, the position in the segment's frame in
//!   **metres**). `Alias` children give other labels accepted for the marker.
//! - `Substitute` (any number): a trial label (`label`) accepted in place of the set
//!   markers named by its `For` children (or a whitespace-separated `for` attribute);
//!   see [`Substitute`].
//!
//! Unknown elements and attributes are ignored, so files may carry more information.
//!
//! # Label matching
//! [`MarkerSet::index_of`] matches a trial label against each marker's label and aliases
//! ignoring a `Subject:` prefix, surrounding blanks and case.
//! [`MarkerSet::match_labels`] scores a whole trial's labels against the set
//! ([`SetMatch`]: matched, substituted, missing, extra, duplicate, generic labels).
//!
//! # Substitutes (SACR for LPSI/RPSI in Plug-in Gait)
//! Plug-in Gait allows one sacral marker, SACR, instead of the two posterior superior
//! iliac spine markers. The built-in `plug-in-gait` set therefore carries the rule
//! `SACR -> {LPSI, RPSI}`. Its effect:
//! - *set matching* ([`MarkerSet::match_labels`]): a trial with SACR covers those of
//!   LPSI/RPSI it lacks, so a SACR trial matches Plug-in Gait completely
//!   (`substituted` counts them; SACR is then not an extra label);
//! - *class mapping*: SACR is **not** a class: [`MarkerSet::index_of`] returns `None` for
//!   it, so SACR's trajectory counts as extraneous in training windows and is never
//!   predicted. Its position (midway between the PSIS markers) belongs to neither class,
//!   and teaching it as LPSI or RPSI would blur those classes.
//!   [`MarkerSet::substitute_of`] lets callers find the rule when they need it.

mod builtin;
mod matching;
mod xml;

use std::path::Path;

use crate::trial::bare_label;
use crate::{Error, Result};

pub use matching::SetMatch;

/// One marker of a set.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MarkerDef {
    /// Label, e.g. "LASI".
    pub label: String,
    /// Anatomical landmark or free description (may be empty).
    #[serde(default)]
    pub description: String,
    /// Body segment the marker sits on (OpenSim body name, e.g. "pelvis"), if known.
    #[serde(default)]
    pub segment: Option<String>,
    /// Offset in the segment's frame, in metres, if known.
    #[serde(default)]
    pub offset: Option<[f64; 3]>,
    /// Other labels accepted for this marker (matched like `label`).
    #[serde(default)]
    pub aliases: Vec<String>,
}

impl MarkerDef {
    /// A marker with only a label and a description.
    pub fn new(label: &str, description: &str) -> MarkerDef {
        MarkerDef {
            label: label.to_string(),
            description: description.to_string(),
            segment: None,
            offset: None,
            aliases: Vec::new(),
        }
    }

    /// Whether a trial label names this marker (label or alias; `Subject:` prefix,
    /// blanks and case ignored).
    pub fn matches(&self, label: &str) -> bool {
        let l = bare_label(label);
        !l.is_empty()
            && (self.label.eq_ignore_ascii_case(l)
                || self.aliases.iter().any(|a| a.eq_ignore_ascii_case(l)))
    }
}

/// A trial label accepted in place of one or more markers of a set (e.g. SACR for LPSI
/// and RPSI in Plug-in Gait). See the [module documentation](self) for its effect.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Substitute {
    /// The substitute's label (matched like marker labels).
    pub label: String,
    /// Labels of the set markers it stands for.
    pub replaces: Vec<String>,
}

/// An ordered marker set. Position `i` in `markers` is class `i` of a model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MarkerSet {
    /// Set name, e.g. "plug-in-gait".
    pub name: String,
    /// Markers in class order.
    pub markers: Vec<MarkerDef>,
    /// Labels accepted in place of set markers for set matching (not classes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub substitutes: Vec<Substitute>,
}

/// Names of the built-in marker sets.
pub const BUILTIN_SETS: &[&str] = &["ior-full", "ior-lower", "plug-in-gait", "cmu-41"];

impl MarkerSet {
    /// A set of the given markers, without substitutes.
    pub fn new(name: impl Into<String>, markers: Vec<MarkerDef>) -> MarkerSet {
        MarkerSet {
            name: name.into(),
            markers,
            substitutes: Vec::new(),
        }
    }

    /// Number of markers.
    pub fn len(&self) -> usize {
        self.markers.len()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.markers.is_empty()
    }

    /// Labels in class order.
    pub fn labels(&self) -> Vec<&str> {
        self.markers.iter().map(|m| m.label.as_str()).collect()
    }

    /// The class index of a trial label: matches the label or an alias, ignoring a
    /// `Subject:` prefix, surrounding blanks and case. Substitutes are not classes.
    pub fn index_of(&self, label: &str) -> Option<usize> {
        self.markers.iter().position(|m| m.matches(label))
    }

    /// The substitute rule a trial label names (when it names no marker of the set).
    pub fn substitute_of(&self, label: &str) -> Option<&Substitute> {
        let l = bare_label(label);
        if l.is_empty() || self.index_of(l).is_some() {
            return None;
        }
        self.substitutes
            .iter()
            .find(|s| s.label.eq_ignore_ascii_case(l))
    }

    /// Checks that labels are non-empty and unique (ignoring case, across labels and
    /// aliases) and that substitutes name markers of the set.
    pub fn validate(&self) -> Result<()> {
        let mut seen: Vec<String> = Vec::new();
        for m in &self.markers {
            for l in std::iter::once(&m.label).chain(&m.aliases) {
                let k = l.trim().to_ascii_lowercase();
                if k.is_empty() {
                    return Err(Error::MarkerSet(format!(
                        "set {:?} has a marker with an empty label or alias",
                        self.name
                    )));
                }
                if seen.contains(&k) {
                    return Err(Error::MarkerSet(format!(
                        "set {:?}: label {l:?} is used twice",
                        self.name
                    )));
                }
                seen.push(k);
            }
        }
        for s in &self.substitutes {
            if s.label.trim().is_empty() {
                return Err(Error::MarkerSet(format!(
                    "set {:?} has a substitute without a label",
                    self.name
                )));
            }
            for r in &s.replaces {
                if self.index_of(r).is_none() {
                    return Err(Error::MarkerSet(format!(
                        "set {:?}: substitute {:?} replaces {r:?}, which is not in the set",
                        self.name, s.label
                    )));
                }
            }
        }
        Ok(())
    }

    /// A built-in set by name (`ior-full`, `ior-lower`, `plug-in-gait`, `cmu-41`; `pig`
    /// is accepted for `plug-in-gait`, `cmu` for `cmu-41`), case-insensitive.
    pub fn builtin(name: &str) -> Result<MarkerSet> {
        let n = name.trim().to_ascii_lowercase();
        let defs: &[(&str, &str)] = match n.as_str() {
            "ior-full" => builtin::IOR_FULL,
            "ior-lower" => &builtin::IOR_FULL[..26],
            "plug-in-gait" | "pig" => builtin::PLUG_IN_GAIT,
            "cmu-41" | "cmu" => builtin::CMU_41,
            _ => {
                return Err(Error::MarkerSet(format!(
                    "unknown built-in marker set {name:?} (built-in: {})",
                    BUILTIN_SETS.join(", ")
                )))
            }
        };
        let canonical = match n.as_str() {
            "pig" => "plug-in-gait",
            "cmu" => "cmu-41",
            other => other,
        };
        let mut set = MarkerSet::new(
            canonical,
            defs.iter().map(|(l, d)| MarkerDef::new(l, d)).collect(),
        );
        // Spellings seen in real exports for the same landmark.
        for (label, alias) in builtin::ALIASES {
            if let Some(m) = set.markers.iter_mut().find(|m| m.label == *label) {
                m.aliases.push((*alias).to_string());
            }
        }
        if canonical == "plug-in-gait" {
            set.substitutes.push(Substitute {
                label: "SACR".into(),
                replaces: vec!["LPSI".into(), "RPSI".into()],
            });
        }
        Ok(set)
    }

    /// Reads a set in the project's XML schema (see the [module documentation](self)).
    pub fn from_xml(text: &str) -> Result<MarkerSet> {
        xml::read_own(&xml::parse(text)?)
    }

    /// The set as an OpenSim MarkerSet document (`<OpenSimDocument><MarkerSet>`): the
    /// markers with a segment and an offset, each as a `Marker` with `socket_parent_frame`
    /// `/bodyset/<segment>` and `location` in metres. [`MarkerSet::load`] reads it back
    /// (without descriptions, aliases and substitutes, which OpenSim does not hold).
    pub fn to_opensim_xml(&self) -> String {
        xml::write_opensim(self)
    }

    /// Writes the set in the project's XML schema; [`MarkerSet::from_xml`] reads it back
    /// identical.
    pub fn to_xml(&self) -> String {
        xml::write_own(self)
    }

    /// Reads the marker set of an OpenSim document: a MarkerSet file
    /// (`OpenSimDocument/MarkerSet/objects/Marker`) or a model (`.osim`:
    /// `OpenSimDocument/Model/MarkerSet/objects/Marker`). Each marker's `name` becomes its
    /// label, its parent frame (`socket_parent_frame`, e.g. `/bodyset/pelvis`, or the
    /// older `<body>`) its segment, its `location` (metres) its offset, and a comment
    /// right after the `<Marker>` tag on the same line its description.
    pub fn from_opensim(text: &str) -> Result<MarkerSet> {
        xml::read_opensim(&xml::parse(text)?)
    }

    /// Reads a set from XML of either kind, told apart by the root element
    /// (`MarkerSet`: the project's schema; `OpenSimDocument`: OpenSim).
    pub fn from_any_xml(text: &str) -> Result<MarkerSet> {
        let root = xml::parse(text)?;
        match root.name.as_str() {
            "MarkerSet" => xml::read_own(&root),
            "OpenSimDocument" => xml::read_opensim(&root),
            other => Err(Error::MarkerSet(format!(
                "XML root element <{other}> is neither <MarkerSet> nor <OpenSimDocument>"
            ))),
        }
    }

    /// Reads the JSON form of a set (as in model and windows manifests).
    pub fn from_json(text: &str) -> Result<MarkerSet> {
        serde_json::from_str(text)
            .map_err(|e| Error::MarkerSet(format!("bad marker-set JSON: {e}")))
    }

    /// Loads a set from a built-in name or a file.
    ///
    /// A bare name (no path separator) that names a built-in set gives the built-in (to
    /// load a file of that name, write `./name`). Otherwise the file is read and parsed by
    /// extension: `.osim` as an OpenSim model, `.json` as JSON, anything else (`.xml`) by
    /// its root element ([`MarkerSet::from_any_xml`]). A set whose name is empty or
    /// OpenSim's default `markerset` takes the file stem as its name. Errors name the file.
    pub fn load(name_or_path: impl AsRef<Path>) -> Result<MarkerSet> {
        let p = name_or_path.as_ref();
        if let Some(s) = p.to_str() {
            let bare = !s.contains('/') && !s.contains('\\');
            if bare && MarkerSet::builtin(s).is_ok() {
                return MarkerSet::builtin(s);
            }
        }
        let inner = || -> Result<MarkerSet> {
            let bytes = std::fs::read(p).map_err(|e| {
                if e.kind() == std::io::ErrorKind::NotFound {
                    Error::MarkerSet(format!(
                        "no built-in marker set or file named {:?} (built-in: {})",
                        p.display().to_string(),
                        BUILTIN_SETS.join(", ")
                    ))
                } else {
                    Error::Io(e)
                }
            })?;
            let text = String::from_utf8(bytes)
                .map_err(|_| Error::MarkerSet("marker-set file is not UTF-8 text".into()))?;
            let ext = p
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("")
                .to_ascii_lowercase();
            let mut set = match ext.as_str() {
                "osim" => MarkerSet::from_opensim(&text)?,
                "json" => MarkerSet::from_json(&text)?,
                _ => MarkerSet::from_any_xml(&text)?,
            };
            if set.name.trim().is_empty() || set.name.eq_ignore_ascii_case("markerset") {
                if let Some(stem) = p.file_stem().and_then(|s| s.to_str()) {
                    set.name = stem.to_string();
                }
            }
            Ok(set)
        };
        inner().map_err(|e| e.in_file(p))
    }

    /// Scores how well a trial's labels match the set (see [`SetMatch`]).
    pub fn match_labels<S: AsRef<str>>(&self, labels: &[S]) -> SetMatch {
        matching::match_labels(self, labels)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins() {
        assert_eq!(MarkerSet::builtin("ior-full").unwrap().len(), 30);
        assert_eq!(MarkerSet::builtin("ior-lower").unwrap().len(), 26);
        let pig = MarkerSet::builtin("plug-in-gait").unwrap();
        assert_eq!(pig.len(), 39);
        assert_eq!(pig.index_of("Derrick:lasi"), Some(23));
        assert!(MarkerSet::builtin("nope").is_err());
        for n in BUILTIN_SETS {
            MarkerSet::builtin(n).unwrap().validate().unwrap();
        }
    }

    #[test]
    fn sacr_is_a_substitute_not_a_class() {
        let pig = MarkerSet::builtin("pig").unwrap();
        assert_eq!(pig.index_of("SACR"), None);
        let s = pig.substitute_of("Subj:sacr").unwrap();
        assert_eq!(s.replaces, ["LPSI", "RPSI"]);
        assert!(pig.substitute_of("LPSI").is_none());
        assert!(MarkerSet::builtin("ior-full")
            .unwrap()
            .substitute_of("SACR")
            .is_none());
    }

    #[test]
    fn validate_catches_duplicates_and_bad_substitutes() {
        let mut s = MarkerSet::new("x", vec![MarkerDef::new("A", ""), MarkerDef::new("a", "")]);
        assert!(s.validate().is_err());
        s.markers[1].label = "B".into();
        s.validate().unwrap();
        s.substitutes.push(Substitute {
            label: "S".into(),
            replaces: vec!["C".into()],
        });
        assert!(s.validate().is_err());
    }
}
