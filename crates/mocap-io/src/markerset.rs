//! Marker sets: which markers a trial should have, in which order, and where they sit.
//!
//! (XML reading is being implemented: see issue 2.)

use crate::trial::bare_label;
use crate::{Error, Result};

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
}

/// An ordered marker set. Position `i` in `markers` is class `i` of a model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MarkerSet {
    /// Set name, e.g. "plug-in-gait".
    pub name: String,
    /// Markers in class order.
    pub markers: Vec<MarkerDef>,
}

/// Names of the built-in marker sets.
pub const BUILTIN_SETS: &[&str] = &["ior-full", "ior-lower", "plug-in-gait"];

impl MarkerSet {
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
    /// `Subject:` prefix, surrounding blanks and case.
    pub fn index_of(&self, label: &str) -> Option<usize> {
        let l = bare_label(label);
        if l.is_empty() {
            return None;
        }
        self.markers.iter().position(|m| {
            m.label.eq_ignore_ascii_case(l) || m.aliases.iter().any(|a| a.eq_ignore_ascii_case(l))
        })
    }

    /// A built-in set by name (`ior-full`, `ior-lower`, `plug-in-gait`).
    pub fn builtin(name: &str) -> Result<MarkerSet> {
        let n = name.to_ascii_lowercase();
        let defs: &[(&str, &str)] = match n.as_str() {
            "ior-full" => IOR_FULL,
            "ior-lower" => &IOR_FULL[..26],
            "plug-in-gait" | "pig" => PLUG_IN_GAIT,
            _ => {
                return Err(Error::MarkerSet(format!(
                    "unknown built-in marker set {name:?} (built-in: {})",
                    BUILTIN_SETS.join(", ")
                )))
            }
        };
        let canonical = match n.as_str() {
            "pig" => "plug-in-gait",
            other => other,
        };
        Ok(MarkerSet {
            name: canonical.to_string(),
            markers: defs.iter().map(|(l, d)| MarkerDef::new(l, d)).collect(),
        })
    }
}

/// The thesis's IOR marker set (30 markers); the first 26 are the lower-body set.
const IOR_FULL: &[(&str, &str)] = &[
    ("LCA", "left calcaneus (heel)"),
    ("RCA", "right calcaneus (heel)"),
    ("LIMH", "left first metatarsal head"),
    ("RIMH", "right first metatarsal head"),
    ("LIIT", "left second toe / hallux tip"),
    ("RIIT", "right second toe / hallux tip"),
    ("LVMH", "left fifth metatarsal head"),
    ("RVMH", "right fifth metatarsal head"),
    ("LMM", "left medial malleolus"),
    ("RMM", "right medial malleolus"),
    ("LLM", "left lateral malleolus"),
    ("RLM", "right lateral malleolus"),
    ("LTT", "left tibial tuberosity"),
    ("RTT", "right tibial tuberosity"),
    ("LHF", "left head of fibula"),
    ("RHF", "right head of fibula"),
    ("LME", "left medial femoral epicondyle"),
    ("RME", "right medial femoral epicondyle"),
    ("LLE", "left lateral femoral epicondyle"),
    ("RLE", "right lateral femoral epicondyle"),
    ("LGT", "left greater trochanter"),
    ("RGT", "right greater trochanter"),
    ("LASIS", "left anterior superior iliac spine"),
    ("RASIS", "right anterior superior iliac spine"),
    ("LPSIS", "left posterior superior iliac spine"),
    ("RPSIS", "right posterior superior iliac spine"),
    ("L5", "fifth lumbar vertebra spinous process"),
    ("LA", "left acromion"),
    ("RA", "right acromion"),
    ("C7", "seventh cervical vertebra spinous process"),
];

/// Vicon Plug-in Gait full body (39 markers).
const PLUG_IN_GAIT: &[(&str, &str)] = &[
    ("LFHD", "left front head"),
    ("RFHD", "right front head"),
    ("LBHD", "left back head"),
    ("RBHD", "right back head"),
    ("C7", "seventh cervical vertebra"),
    ("T10", "tenth thoracic vertebra"),
    ("CLAV", "clavicle (jugular notch)"),
    ("STRN", "sternum (xiphoid process)"),
    ("RBAK", "right back (scapula, asymmetry marker)"),
    ("LSHO", "left shoulder (acromio-clavicular joint)"),
    ("LUPA", "left upper arm"),
    ("LELB", "left elbow (lateral epicondyle)"),
    ("LFRM", "left forearm"),
    ("LWRA", "left wrist, radial side"),
    ("LWRB", "left wrist, ulnar side"),
    ("LFIN", "left finger (second metacarpal head)"),
    ("RSHO", "right shoulder (acromio-clavicular joint)"),
    ("RUPA", "right upper arm"),
    ("RELB", "right elbow (lateral epicondyle)"),
    ("RFRM", "right forearm"),
    ("RWRA", "right wrist, radial side"),
    ("RWRB", "right wrist, ulnar side"),
    ("RFIN", "right finger (second metacarpal head)"),
    ("LASI", "left anterior superior iliac spine"),
    ("RASI", "right anterior superior iliac spine"),
    ("LPSI", "left posterior superior iliac spine"),
    ("RPSI", "right posterior superior iliac spine"),
    ("LTHI", "left thigh (lateral, lower third)"),
    ("LKNE", "left knee (lateral epicondyle)"),
    ("LTIB", "left tibia (lateral, lower third)"),
    ("LANK", "left ankle (lateral malleolus)"),
    ("LHEE", "left heel (calcaneus)"),
    ("LTOE", "left toe (second metatarsal head)"),
    ("RTHI", "right thigh (lateral, lower third)"),
    ("RKNE", "right knee (lateral epicondyle)"),
    ("RTIB", "right tibia (lateral, lower third)"),
    ("RANK", "right ankle (lateral malleolus)"),
    ("RHEE", "right heel (calcaneus)"),
    ("RTOE", "right toe (second metatarsal head)"),
];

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
    }
}
