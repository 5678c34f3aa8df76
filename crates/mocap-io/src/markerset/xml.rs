//! Marker-set XML: a small element tree over quick-xml, the project's schema and OpenSim's.

use quick_xml::events::Event;
use quick_xml::Reader;

use super::{MarkerDef, MarkerSet, Substitute};
use crate::{Error, Result};

/// Deepest element nesting accepted.
const MAX_DEPTH: usize = 256;

/// An XML element with its attributes, children, text and the comment that follows its
/// start tag on the same line (OpenSim files describe markers so).
#[derive(Debug, Default)]
pub(super) struct Elem {
    pub(super) name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Elem>,
    text: String,
    lead_comment: Option<String>,
    /// Whether nothing but blanks without a line break followed the start tag so far.
    fresh: bool,
}

impl Elem {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
    fn child(&self, n: &str) -> Option<&Elem> {
        self.children.iter().find(|c| c.name == n)
    }
    fn children<'a>(&'a self, n: &'a str) -> impl Iterator<Item = &'a Elem> + 'a {
        self.children.iter().filter(move |c| c.name == n)
    }
}

fn xml_err(pos: u64, e: impl std::fmt::Display) -> Error {
    Error::invalid("XML", format!("at byte {pos}: {e}"))
}

fn start_elem(e: &quick_xml::events::BytesStart<'_>, reader: &Reader<&[u8]>) -> Result<Elem> {
    let pos = reader.buffer_position();
    let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    let mut attrs = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| xml_err(pos, err))?;
        let v = a
            .decode_and_unescape_value(reader.decoder())
            .map_err(|err| xml_err(pos, err))?;
        attrs.push((
            String::from_utf8_lossy(a.key.as_ref()).into_owned(),
            v.into_owned(),
        ));
    }
    Ok(Elem {
        name,
        attrs,
        fresh: true,
        ..Elem::default()
    })
}

/// Parses an XML document into its root element.
pub(super) fn parse(text: &str) -> Result<Elem> {
    let mut reader = Reader::from_str(text);
    let mut stack: Vec<Elem> = Vec::new();
    let mut root: Option<Elem> = None;
    loop {
        let pos = reader.buffer_position();
        let ev = reader.read_event().map_err(|e| xml_err(pos, e))?;
        match ev {
            Event::Start(e) => {
                if stack.len() >= MAX_DEPTH {
                    return Err(xml_err(pos, "elements nested too deeply"));
                }
                if root.is_some() {
                    return Err(xml_err(pos, "content after the root element"));
                }
                let el = start_elem(&e, &reader)?;
                if let Some(top) = stack.last_mut() {
                    top.fresh = false;
                }
                stack.push(el);
            }
            Event::Empty(e) => {
                let el = start_elem(&e, &reader)?;
                match stack.last_mut() {
                    Some(top) => {
                        top.fresh = false;
                        top.children.push(el);
                    }
                    None if root.is_none() => root = Some(el),
                    None => return Err(xml_err(pos, "content after the root element")),
                }
            }
            Event::End(_) => {
                let el = stack
                    .pop()
                    .ok_or_else(|| xml_err(pos, "end tag without start tag"))?;
                match stack.last_mut() {
                    Some(top) => top.children.push(el),
                    None => root = Some(el),
                }
            }
            Event::Text(t) => {
                let s = t.decode().map_err(|e| xml_err(pos, e))?;
                if let Some(top) = stack.last_mut() {
                    if s.contains('\n') || !s.trim().is_empty() {
                        top.fresh = false;
                    }
                    top.text.push_str(&s);
                }
            }
            Event::CData(t) => {
                if let Some(top) = stack.last_mut() {
                    top.fresh = false;
                    top.text.push_str(&String::from_utf8_lossy(&t));
                }
            }
            Event::GeneralRef(r) => {
                let name = r.decode().map_err(|e| xml_err(pos, e))?;
                let resolved = match r.resolve_char_ref().map_err(|e| xml_err(pos, e))? {
                    Some(c) => c.to_string(),
                    None => quick_xml::escape::resolve_predefined_entity(&name)
                        .ok_or_else(|| xml_err(pos, format!("unknown entity &{name};")))?
                        .to_string(),
                };
                if let Some(top) = stack.last_mut() {
                    top.fresh = false;
                    top.text.push_str(&resolved);
                }
            }
            Event::Comment(c) => {
                if let Some(top) = stack.last_mut() {
                    if top.fresh && top.lead_comment.is_none() {
                        let s = String::from_utf8_lossy(&c).trim().to_string();
                        top.lead_comment = Some(s);
                    }
                    top.fresh = false;
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !stack.is_empty() {
        return Err(Error::invalid(
            "XML",
            format!("element <{}> is not closed", stack[stack.len() - 1].name),
        ));
    }
    root.ok_or_else(|| Error::invalid("XML", "no root element"))
}

fn parse_xyz(s: &str, what: &str) -> Result<[f64; 3]> {
    let v: Vec<f64> = s
        .split_whitespace()
        .map(|x| x.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::MarkerSet(format!("{what}: {s:?} is not three numbers")))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        _ => Err(Error::MarkerSet(format!(
            "{what}: {s:?} is not three finite numbers"
        ))),
    }
}

/// Reads the project's schema from its root element.
pub(super) fn read_own(root: &Elem) -> Result<MarkerSet> {
    if root.name != "MarkerSet" {
        return Err(Error::MarkerSet(format!(
            "root element is <{}>, expected <MarkerSet>",
            root.name
        )));
    }
    let name = root
        .attr("name")
        .ok_or_else(|| Error::MarkerSet("<MarkerSet> has no name attribute".into()))?;
    let mut set = MarkerSet::new(name, Vec::new());
    for m in root.children("Marker") {
        let label = m
            .attr("label")
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .ok_or_else(|| {
                Error::MarkerSet(format!(
                    "marker {} of set {name:?} has no label",
                    set.markers.len() + 1
                ))
            })?;
        let offset = match m.attr("offset") {
            Some(o) => Some(parse_xyz(o, &format!("offset of marker {label}"))?),
            None => None,
        };
        set.markers.push(MarkerDef {
            label: label.to_string(),
            description: m.attr("description").unwrap_or("").trim().to_string(),
            segment: m
                .attr("segment")
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty()),
            offset,
            aliases: m
                .children("Alias")
                .map(|a| a.text.trim().to_string())
                .filter(|a| !a.is_empty())
                .collect(),
        });
    }
    for s in root.children("Substitute") {
        let label = s.attr("label").unwrap_or("").trim().to_string();
        let mut replaces: Vec<String> = s
            .children("For")
            .map(|f| f.text.trim().to_string())
            .filter(|f| !f.is_empty())
            .collect();
        if let Some(f) = s.attr("for") {
            replaces.extend(f.split_whitespace().map(str::to_string));
        }
        set.substitutes.push(Substitute { label, replaces });
    }
    set.validate()?;
    Ok(set)
}

fn esc(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// Writes the project's schema.
pub(super) fn write_own(set: &MarkerSet) -> String {
    use std::fmt::Write;
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(s, "<MarkerSet name=\"{}\">", esc(&set.name));
    for m in &set.markers {
        let _ = write!(s, "  <Marker label=\"{}\"", esc(&m.label));
        if !m.description.is_empty() {
            let _ = write!(s, " description=\"{}\"", esc(&m.description));
        }
        if let Some(seg) = &m.segment {
            let _ = write!(s, " segment=\"{}\"", esc(seg));
        }
        if let Some([x, y, z]) = m.offset {
            let _ = write!(s, " offset=\"{x} {y} {z}\"");
        }
        if m.aliases.is_empty() {
            s.push_str("/>\n");
        } else {
            s.push_str(">\n");
            for a in &m.aliases {
                let _ = writeln!(s, "    <Alias>{}</Alias>", esc(a));
            }
            s.push_str("  </Marker>\n");
        }
    }
    for sub in &set.substitutes {
        let _ = writeln!(s, "  <Substitute label=\"{}\">", esc(&sub.label));
        for r in &sub.replaces {
            let _ = writeln!(s, "    <For>{}</For>", esc(r));
        }
        s.push_str("  </Substitute>\n");
    }
    s.push_str("</MarkerSet>\n");
    s
}

/// Writes an OpenSim MarkerSet document (OpenSim 4: `socket_parent_frame`, `location`) of
/// the markers that have a segment and an offset; descriptions, aliases and substitutes,
/// which OpenSim has no place for, are left out.
pub(super) fn write_opensim(set: &MarkerSet) -> String {
    use std::fmt::Write;
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n");
    s.push_str("<OpenSimDocument Version=\"40000\">\n");
    let _ = writeln!(s, "  <MarkerSet name=\"{}\">", esc(&set.name));
    s.push_str("    <objects>\n");
    for m in &set.markers {
        let (Some(seg), Some([x, y, z])) = (&m.segment, m.offset) else {
            continue;
        };
        let _ = writeln!(s, "      <Marker name=\"{}\">", esc(&m.label));
        let _ = writeln!(
            s,
            "        <socket_parent_frame>/bodyset/{}</socket_parent_frame>",
            esc(seg.trim_start_matches("/bodyset/"))
        );
        let _ = writeln!(s, "        <location>{x} {y} {z}</location>");
        s.push_str("        <fixed>false</fixed>\n");
        s.push_str("      </Marker>\n");
    }
    s.push_str("    </objects>\n    <groups />\n  </MarkerSet>\n</OpenSimDocument>\n");
    s
}

/// Reads an OpenSim MarkerSet document or model from its root element.
pub(super) fn read_opensim(root: &Elem) -> Result<MarkerSet> {
    let ms = if root.name == "MarkerSet" {
        Some(root)
    } else {
        root.child("MarkerSet")
            .or_else(|| root.child("Model").and_then(|m| m.child("MarkerSet")))
    };
    let ms = match (root.name.as_str(), ms) {
        ("OpenSimDocument" | "MarkerSet", Some(ms)) => ms,
        ("OpenSimDocument", None) => {
            return Err(Error::MarkerSet(
                "OpenSim document has no MarkerSet (neither OpenSimDocument/MarkerSet nor OpenSimDocument/Model/MarkerSet)".into(),
            ))
        }
        (other, _) => {
            return Err(Error::MarkerSet(format!(
                "root element is <{other}>, expected <OpenSimDocument>"
            )))
        }
    };
    let mut set = MarkerSet::new(ms.attr("name").unwrap_or("").trim(), Vec::new());
    let Some(objects) = ms.child("objects") else {
        return Ok(set);
    };
    for m in objects.children("Marker") {
        let label = m
            .attr("name")
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .ok_or_else(|| {
                Error::MarkerSet(format!(
                    "OpenSim marker {} has no name",
                    set.markers.len() + 1
                ))
            })?;
        let segment = m
            .child("socket_parent_frame")
            .map(|f| {
                let p = f.text.trim().trim_end_matches('/');
                p.rsplit('/').next().unwrap_or(p).to_string()
            })
            .or_else(|| m.child("body").map(|b| b.text.trim().to_string()))
            .filter(|s| !s.is_empty());
        let offset = match m.child("location") {
            Some(l) => Some(parse_xyz(&l.text, &format!("location of marker {label}"))?),
            None => None,
        };
        set.markers.push(MarkerDef {
            label: label.to_string(),
            description: m.lead_comment.clone().unwrap_or_default(),
            segment,
            offset,
            aliases: Vec::new(),
        });
    }
    set.validate()?;
    Ok(set)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn own_schema_round_trip() {
        let mut set = MarkerSet::builtin("plug-in-gait").unwrap();
        set.markers[23].segment = Some("pelvis".into());
        set.markers[23].offset = Some([0.0128, -1e-3, 0.1]);
        set.markers[23].aliases = vec!["L.ASIS".into(), "a<&>\"b".into()];
        set.markers[0].description = "tab\tand \"quotes\" & <angle>".into();
        let xml = set.to_xml();
        let back = MarkerSet::from_xml(&xml).unwrap();
        assert_eq!(back, set);
        assert_eq!(back.index_of("l.asis"), Some(23));
    }

    #[test]
    fn documented_example_parses() {
        let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<MarkerSet name="plug-in-gait">
  <Marker label="LASI" description="left anterior superior iliac spine"
          segment="pelvis" offset="0.0128 0.0 -0.1284">
    <Alias>L.ASIS</Alias>
    <Alias>LASIS</Alias>
  </Marker>
  <Marker label="LPSI"/>
  <Marker label="RPSI"/>
  <Substitute label="SACR">
    <For>LPSI</For>
    <For>RPSI</For>
  </Substitute>
</MarkerSet>"#;
        let s = MarkerSet::from_xml(xml).unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s.markers[0].offset, Some([0.0128, 0.0, -0.1284]));
        assert_eq!(s.markers[0].aliases, ["L.ASIS", "LASIS"]);
        assert_eq!(s.substitutes[0].replaces, ["LPSI", "RPSI"]);
        let short = r#"<MarkerSet name="x"><Marker label="A"/><Marker label="B"/><Substitute label="S" for="A B"/></MarkerSet>"#;
        assert_eq!(
            MarkerSet::from_xml(short).unwrap().substitutes[0].replaces,
            ["A", "B"]
        );
    }

    #[test]
    fn bad_xml_is_an_error() {
        for bad in [
            "",
            "<MarkerSet name=\"x\">",
            "<MarkerSet><Marker label=\"A\"/></MarkerSet>",
            "<MarkerSet name=\"x\"><Marker/></MarkerSet>",
            "<MarkerSet name=\"x\"><Marker label=\"A\" offset=\"1 2\"/></MarkerSet>",
            "<MarkerSet name=\"x\"><Marker label=\"A\"/><Marker label=\"a\"/></MarkerSet>",
            "<MarkerSet name=\"x\"></Other>",
            "<Other/>",
        ] {
            assert!(MarkerSet::from_xml(bad).is_err(), "{bad:?} accepted");
        }
        let deep = "<a>".repeat(10_000);
        assert!(parse(&deep).is_err());
    }

    #[test]
    fn opensim_40_and_30_markers() {
        let v4 = r#"<OpenSimDocument Version="40000"><Model name="m"><MarkerSet name="markerset"><objects>
            <Marker name="LASI"> <!--Left ASIS -->
              <!--Path to a Component-->
              <socket_parent_frame>/bodyset/pelvis</socket_parent_frame>
              <location>0.01 0.02 0.13</location>
            </Marker>
            <Marker name="C7">
              <!--Body segment in the model on which the marker resides.-->
              <body> torso </body>
              <location>  -0.1 0.4 0 </location>
            </Marker>
        </objects><groups/></MarkerSet></Model></OpenSimDocument>"#;
        let s = MarkerSet::from_opensim(v4).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s.markers[0].segment.as_deref(), Some("pelvis"));
        assert_eq!(s.markers[0].offset, Some([0.01, 0.02, 0.13]));
        assert_eq!(s.markers[0].description, "Left ASIS");
        assert_eq!(s.markers[1].segment.as_deref(), Some("torso"));
        assert_eq!(s.markers[1].description, "");
        assert!(MarkerSet::from_opensim("<OpenSimDocument/>").is_err());
    }
}
