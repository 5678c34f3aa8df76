//! The parameter section of a C3D file, kept whole for lossless round trips.
//!
//! Groups and parameters are stored in file order with their names, descriptions, lock
//! flags, dimensions and decoded values. Names are kept byte for byte (decoded as
//! Latin-1, so any byte sequence survives a round trip); lookups by name are
//! case-insensitive, as in C3D.

/// The decoded value array of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// Type -1: characters (bytes), column-major with the first dimension the string length.
    Char(Vec<u8>),
    /// Type 1: signed bytes (many writers mean unsigned; see [`Parameter::as_f64s`]).
    Byte(Vec<i8>),
    /// Type 2: 16-bit integers.
    Int(Vec<i16>),
    /// Type 4: 32-bit floats.
    Float(Vec<f32>),
}

impl ParamValue {
    /// The C3D type code: -1, 1, 2 or 4.
    pub fn type_code(&self) -> i8 {
        match self {
            ParamValue::Char(_) => -1,
            ParamValue::Byte(_) => 1,
            ParamValue::Int(_) => 2,
            ParamValue::Float(_) => 4,
        }
    }
    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            ParamValue::Char(v) => v.len(),
            ParamValue::Byte(v) => v.len(),
            ParamValue::Int(v) => v.len(),
            ParamValue::Float(v) => v.len(),
        }
    }
    /// Whether there are no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One parameter of a group.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name as stored (Latin-1 decoded).
    pub name: String,
    /// Description as stored.
    pub description: String,
    /// Locked flag (a negative name length in C3D).
    pub locked: bool,
    /// Dimensions (empty for a scalar).
    pub dims: Vec<usize>,
    /// Values.
    pub value: ParamValue,
}

impl Parameter {
    /// A parameter from a list of strings (padded to the longest, 2-D char array).
    pub fn strings(name: &str, values: &[String]) -> Parameter {
        let width = values
            .iter()
            .map(|s| latin1_encode(s).len())
            .max()
            .unwrap_or(0);
        let mut bytes = Vec::with_capacity(width * values.len());
        for s in values {
            let mut b = latin1_encode(s);
            b.resize(width, b' ');
            bytes.extend_from_slice(&b);
        }
        Parameter {
            name: name.to_string(),
            description: String::new(),
            locked: false,
            dims: vec![width, values.len()],
            value: ParamValue::Char(bytes),
        }
    }

    /// A scalar or 1-D integer parameter.
    pub fn ints(name: &str, values: &[i16], scalar: bool) -> Parameter {
        Parameter {
            name: name.to_string(),
            description: String::new(),
            locked: false,
            dims: if scalar { vec![] } else { vec![values.len()] },
            value: ParamValue::Int(values.to_vec()),
        }
    }

    /// A scalar or 1-D float parameter.
    pub fn floats(name: &str, values: &[f32], scalar: bool) -> Parameter {
        Parameter {
            name: name.to_string(),
            description: String::new(),
            locked: false,
            dims: if scalar { vec![] } else { vec![values.len()] },
            value: ParamValue::Float(values.to_vec()),
        }
    }

    /// Numeric values as f64 (bytes are read as unsigned, as most writers mean them;
    /// characters give `None`).
    pub fn as_f64s(&self) -> Option<Vec<f64>> {
        match &self.value {
            ParamValue::Char(_) => None,
            ParamValue::Byte(v) => Some(v.iter().map(|b| *b as u8 as f64).collect()),
            ParamValue::Int(v) => Some(v.iter().map(|x| *x as f64).collect()),
            ParamValue::Float(v) => Some(v.iter().map(|x| *x as f64).collect()),
        }
    }

    /// The first numeric value as f64.
    pub fn as_f64(&self) -> Option<f64> {
        self.as_f64s().and_then(|v| v.first().copied())
    }

    /// A count parameter (a whole, non-negative number of any numeric type; 16-bit
    /// integers are read as unsigned, as C3D writers with more than 32,767 items mean).
    pub fn as_count(&self) -> Option<usize> {
        let v = match &self.value {
            ParamValue::Int(v) => *v.first()? as u16 as f64,
            _ => self.as_f64()?,
        };
        (v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 1e12).then_some(v as usize)
    }

    /// Character data as a list of trimmed strings (first dimension = string length).
    pub fn as_strings(&self) -> Option<Vec<String>> {
        let ParamValue::Char(bytes) = &self.value else {
            return None;
        };
        let (width, count) = match self.dims.len() {
            0 => (bytes.len(), 1),
            1 => (self.dims[0], 1),
            _ => (
                self.dims[0],
                self.dims[1..]
                    .iter()
                    .fold(1usize, |a, d| a.saturating_mul(*d)),
            ),
        };
        if width == 0 {
            // No bytes back these strings: cap the count so that a lying dimension cannot
            // make us allocate.
            return Some(vec![String::new(); count.min(MAX_EMPTY_STRINGS)]);
        }
        Some(
            bytes
                .chunks(width)
                .take(count)
                .map(|c| {
                    latin1_decode(c)
                        .trim_end_matches([' ', '\0'])
                        .trim()
                        .to_string()
                })
                .collect(),
        )
    }
}

/// Most empty strings [`Parameter::as_strings`] returns for a zero-width character array.
pub const MAX_EMPTY_STRINGS: usize = 1024;

/// A parameter group.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Group id (positive, 1..=127).
    pub id: u8,
    /// Name as stored.
    pub name: String,
    /// Description.
    pub description: String,
    /// Locked flag.
    pub locked: bool,
    /// Parameters in file order.
    pub params: Vec<Parameter>,
}

/// The whole parameter section: groups in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Parameters {
    /// Groups in file order.
    pub groups: Vec<Group>,
}

impl Parameters {
    /// Names the subjects of a capture in the `SUBJECTS` group as Vicon Nexus writes it:
    /// `USED` (their number), `NAMES`, `LABEL_PREFIXES` (`Name:`) and `USES_PREFIXES` (1).
    pub fn set_subjects(&mut self, names: &[String]) {
        let prefixes: Vec<String> = names.iter().map(|n| format!("{n}:")).collect();
        let used = i16::try_from(names.len()).unwrap_or(i16::MAX);
        self.set("SUBJECTS", Parameter::ints("USED", &[used], true));
        self.set("SUBJECTS", Parameter::strings("NAMES", names));
        self.set("SUBJECTS", Parameter::strings("LABEL_PREFIXES", &prefixes));
        self.set("SUBJECTS", Parameter::ints("USES_PREFIXES", &[1], true));
    }

    /// The group named `name` (case-insensitive).
    pub fn group(&self, name: &str) -> Option<&Group> {
        self.groups
            .iter()
            .find(|g| g.name.eq_ignore_ascii_case(name))
    }

    /// The group named `name`, created (with the next free id) when absent.
    pub fn group_mut_or_insert(&mut self, name: &str) -> &mut Group {
        if let Some(i) = self
            .groups
            .iter()
            .position(|g| g.name.eq_ignore_ascii_case(name))
        {
            return &mut self.groups[i];
        }
        let id = (1..=127u8)
            .find(|id| self.groups.iter().all(|g| g.id != *id))
            .unwrap_or(127);
        self.groups.push(Group {
            id,
            name: name.to_string(),
            description: String::new(),
            locked: false,
            params: Vec::new(),
        });
        self.groups.last_mut().expect("just pushed")
    }

    /// The parameter `group:name` (case-insensitive; the first when repeated).
    pub fn get(&self, group: &str, name: &str) -> Option<&Parameter> {
        self.group(group)?
            .params
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name))
    }

    /// Sets `group:name`, replacing the first parameter of that name (keeping its
    /// description and lock flag) or appending it.
    pub fn set(&mut self, group: &str, param: Parameter) {
        let g = self.group_mut_or_insert(group);
        if let Some(old) = g
            .params
            .iter_mut()
            .find(|p| p.name.eq_ignore_ascii_case(&param.name))
        {
            let description = std::mem::take(&mut old.description);
            let locked = old.locked;
            *old = Parameter {
                description: if param.description.is_empty() {
                    description
                } else {
                    param.description
                },
                locked,
                ..param
            };
        } else {
            g.params.push(param);
        }
    }

    /// Removes `group:name` (every copy), returning whether one was present.
    pub fn remove(&mut self, group: &str, name: &str) -> bool {
        let Some(g) = self
            .groups
            .iter_mut()
            .find(|g| g.name.eq_ignore_ascii_case(group))
        else {
            return false;
        };
        let before = g.params.len();
        g.params.retain(|p| !p.name.eq_ignore_ascii_case(name));
        g.params.len() != before
    }

    /// Strings of `group:name`, or empty when absent or not characters.
    pub fn strings(&self, group: &str, name: &str) -> Vec<String> {
        self.get(group, name)
            .and_then(|p| p.as_strings())
            .unwrap_or_default()
    }
}

/// Decodes bytes as Latin-1 (lossless: every byte maps to one char).
pub fn latin1_decode(bytes: &[u8]) -> String {
    bytes.iter().map(|b| *b as char).collect()
}

/// Encodes a string as Latin-1; characters above U+00FF become `?`.
pub fn latin1_encode(s: &str) -> Vec<u8> {
    s.chars()
        .map(|c| {
            if (c as u32) < 256 {
                c as u32 as u8
            } else {
                b'?'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_roundtrip() {
        let p = Parameter::strings("LABELS", &["LASI".into(), "RASI".into(), "C7".into()]);
        assert_eq!(p.dims, vec![4, 3]);
        assert_eq!(p.as_strings().unwrap(), vec!["LASI", "RASI", "C7"]);
        let mut ps = Parameters::default();
        ps.set("POINT", p);
        ps.set("POINT", Parameter::ints("USED", &[3], true));
        assert_eq!(ps.get("point", "used").unwrap().as_count(), Some(3));
        assert_eq!(ps.strings("POINT", "LABELS").len(), 3);
        assert!(ps.remove("POINT", "USED"));
    }

    #[test]
    fn counts() {
        assert_eq!(Parameter::floats("F", &[12.0], true).as_count(), Some(12));
        assert_eq!(Parameter::floats("F", &[12.5], true).as_count(), None);
        assert_eq!(Parameter::floats("F", &[-1.0], true).as_count(), None);
        assert_eq!(Parameter::ints("F", &[-1], true).as_count(), Some(65535));
    }
}
