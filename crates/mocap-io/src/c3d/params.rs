//! Parsing and serialising the C3D parameter section into [`crate::params::Parameters`].

use super::floats::Codec;
use crate::params::{latin1_decode, latin1_encode, Group, ParamValue, Parameter, Parameters};
use crate::{Error, Result};

/// Parses the parameter records that start at byte `start` of `bytes` (just after the
/// section's four-byte preamble).
///
/// The walk is bounded by the end of `bytes`, not by the section's claimed block count.
/// It stops cleanly (returning what it has, with a warning where the stop was not a
/// proper terminator) at a zero name length or group id, a zero "next" offset, an offset
/// pointing backwards, an unknown type code, or a record that runs past the end of the
/// bytes. Groups and parameters keep their file order; a parameter is attached to the
/// latest group of its id seen before it, or else to the first group of its id seen after
/// it; parameters of a group that never appears go into a group named `UNNAMED<id>`.
pub fn parse(bytes: &[u8], start: usize, codec: Codec) -> (Parameters, Vec<String>) {
    let mut warnings = Vec::new();
    let mut groups: Vec<Group> = Vec::new();
    let mut latest: [Option<usize>; 129] = [None; 129];
    // Parameters met before any group of their id.
    let mut pending: Vec<(u8, Parameter)> = Vec::new();
    let mut pos = start;
    loop {
        let (Some(&nl), Some(&gid)) = (bytes.get(pos), bytes.get(pos + 1)) else {
            warnings.push("parameter section ends without a terminator".into());
            break;
        };
        let (nl, gid) = (nl as i8, gid as i8);
        if nl == 0 || gid == 0 {
            break;
        }
        let rec = match parse_record(bytes, pos, nl, gid, codec) {
            Ok(r) => r,
            Err(why) => {
                warnings.push(format!("parameter section: stopped at byte {pos}: {why}"));
                break;
            }
        };
        match rec.item {
            Item::Group(g) => {
                latest[g.id as usize] = Some(groups.len());
                groups.push(g);
            }
            Item::Param(id, p) => match latest[id as usize] {
                Some(gi) => groups[gi].params.push(p),
                None => pending.push((id, p)),
            },
        }
        match rec.next {
            Some(next) => pos = next,
            None => {
                if rec.backwards {
                    warnings.push(format!(
                        "parameter section: record at byte {pos} points backwards; stopped there"
                    ));
                }
                break;
            }
        }
    }
    // Attach parameters that came before their group, keeping their order in front.
    let mut front: Vec<Vec<Parameter>> = vec![Vec::new(); groups.len()];
    for (id, p) in pending {
        match groups.iter().position(|g| g.id == id) {
            Some(gi) => front[gi].push(p),
            None => {
                let name = format!("UNNAMED{id}");
                let gi = match groups.iter().position(|g| g.name == name) {
                    Some(gi) => gi,
                    None => {
                        warnings.push(format!(
                            "parameters of group id {id}, which is never defined, kept in group {name}"
                        ));
                        groups.push(Group {
                            id,
                            name,
                            description: String::new(),
                            locked: false,
                            params: Vec::new(),
                        });
                        front.push(Vec::new());
                        groups.len() - 1
                    }
                };
                groups[gi].params.push(p);
            }
        }
    }
    for (g, mut f) in groups.iter_mut().zip(front) {
        if !f.is_empty() {
            f.append(&mut g.params);
            g.params = f;
        }
    }
    (Parameters { groups }, warnings)
}

enum Item {
    Group(Group),
    Param(u8, Parameter),
}

struct Record {
    item: Item,
    /// Byte position of the next record, or `None` when this is the last.
    next: Option<usize>,
    /// Whether the record ended the walk by pointing backwards.
    backwards: bool,
}

fn slice(bytes: &[u8], at: usize, len: usize) -> std::result::Result<&[u8], String> {
    at.checked_add(len)
        .and_then(|end| bytes.get(at..end))
        .ok_or_else(|| format!("record needs bytes {at}..{} past the end", at + len))
}

fn parse_record(
    bytes: &[u8],
    pos: usize,
    nl: i8,
    gid: i8,
    codec: Codec,
) -> std::result::Result<Record, String> {
    let locked = nl < 0;
    let name_len = nl.unsigned_abs() as usize;
    let name = latin1_decode(slice(bytes, pos + 2, name_len)?);
    let off_pos = pos + 2 + name_len;
    let offset = codec
        .u16_at(bytes, off_pos)
        .ok_or_else(|| "offset past the end".to_string())?;
    let mut p = off_pos + 2;
    let item = if gid < 0 {
        let dl = *slice(bytes, p, 1)?.first().unwrap_or(&0) as usize;
        let description = latin1_decode(slice(bytes, p + 1, dl)?);
        p += 1 + dl;
        Item::Group(Group {
            id: gid.unsigned_abs(),
            name,
            description,
            locked,
            params: Vec::new(),
        })
    } else {
        let head = slice(bytes, p, 2)?;
        let (ty, nd) = (head[0] as i8, head[1] as usize);
        let dims: Vec<usize> = slice(bytes, p + 2, nd)?
            .iter()
            .map(|d| *d as usize)
            .collect();
        p += 2 + nd;
        let count = dims
            .iter()
            .try_fold(1usize, |a, d| a.checked_mul(*d))
            .ok_or_else(|| "dimensions overflow".to_string())?;
        let size = match ty {
            -1 | 1 => 1,
            2 => 2,
            4 => 4,
            t => return Err(format!("parameter {name:?} has unknown type code {t}")),
        };
        let nbytes = count
            .checked_mul(size)
            .ok_or_else(|| "data size overflows".to_string())?;
        let data = slice(bytes, p, nbytes)?;
        let value = match ty {
            -1 => ParamValue::Char(data.to_vec()),
            1 => ParamValue::Byte(data.iter().map(|b| *b as i8).collect()),
            2 => ParamValue::Int(
                data.chunks_exact(2)
                    .map(|c| codec.u16_from([c[0], c[1]]) as i16)
                    .collect(),
            ),
            _ => ParamValue::Float(
                data.chunks_exact(4)
                    .map(|c| codec.f32_from([c[0], c[1], c[2], c[3]]))
                    .collect(),
            ),
        };
        p += nbytes;
        let dl = *slice(bytes, p, 1)?.first().unwrap_or(&0) as usize;
        let description = latin1_decode(slice(bytes, p + 1, dl)?);
        p += 1 + dl;
        Item::Param(
            gid as u8,
            Parameter {
                name,
                description,
                locked,
                dims,
                value,
            },
        )
    };
    // The offset counts from the offset field itself. It is stored as a signed word; a
    // negative one is taken as unsigned only when that agrees with the record's own size
    // and stays inside the section (records longer than 32 KiB); otherwise it points
    // backwards and ends the walk.
    let (next, backwards) = if offset == 0 {
        (None, false)
    } else if (offset as i16) > 0
        || (off_pos + offset as usize >= p && off_pos + offset as usize <= bytes.len())
    {
        (Some(off_pos + offset as usize), false)
    } else {
        (None, true)
    };
    Ok(Record {
        item,
        next,
        backwards,
    })
}

/// A string-list parameter whose strings are cut to 255 characters (C3D's dimension
/// limit), for the writer and the event encoder.
pub(crate) fn strings_param(name: &str, values: &[String]) -> Parameter {
    let cut: Vec<String> = values
        .iter()
        .map(|s| s.chars().take(255).collect())
        .collect();
    Parameter::strings(name, &cut)
}

/// Serialises `params` as a parameter section for `codec`'s processor: the preamble
/// (0x01 0x50, block count, processor code), then each group followed by its parameters,
/// the last record's "next" offset 0, padded with zeros to whole 512-byte blocks.
pub fn serialise(params: &Parameters, codec: Codec) -> Result<Vec<u8>> {
    let mut out = vec![0x01, 0x50, 0, codec.processor.code()];
    let mut last_offset: Option<usize> = None;
    for g in &params.groups {
        if g.id == 0 || g.id > 127 {
            return Err(Error::invalid(
                "C3D",
                format!("group {:?} has id {} outside 1..=127", g.name, g.id),
            ));
        }
        let off = put_name(&mut out, &g.name, g.locked, -(g.id as i8), codec)?;
        put_description(&mut out, &g.description);
        patch_offset(&mut out, off, codec)?;
        last_offset = Some(off);
        for p in &g.params {
            let off = put_name(&mut out, &p.name, p.locked, g.id as i8, codec)?;
            put_param_data(&mut out, p, codec, &g.name)?;
            put_description(&mut out, &p.description);
            patch_offset(&mut out, off, codec)?;
            last_offset = Some(off);
        }
    }
    if let Some(off) = last_offset {
        out[off..off + 2].copy_from_slice(&codec.u16_bytes(0));
    }
    let blocks = out.len().div_ceil(512).max(1);
    if blocks > 255 {
        return Err(Error::Unsupported {
            format: "C3D",
            reason: format!("parameter section of {blocks} blocks (at most 255)"),
        });
    }
    out.resize(blocks * 512, 0);
    out[2] = blocks as u8;
    Ok(out)
}

/// Writes name length, group id and name, and a placeholder offset; returns the offset's
/// position.
fn put_name(out: &mut Vec<u8>, name: &str, locked: bool, gid: i8, codec: Codec) -> Result<usize> {
    let mut n = latin1_encode(name);
    n.truncate(127);
    if n.is_empty() {
        return Err(Error::invalid(
            "C3D",
            "a group or parameter has an empty name",
        ));
    }
    let len = n.len() as i8;
    out.push(if locked { -len } else { len } as u8);
    out.push(gid as u8);
    out.extend_from_slice(&n);
    let at = out.len();
    codec.put_u16(out, 0);
    Ok(at)
}

fn put_description(out: &mut Vec<u8>, d: &str) {
    let mut b = latin1_encode(d);
    b.truncate(255);
    out.push(b.len() as u8);
    out.extend_from_slice(&b);
}

fn patch_offset(out: &mut [u8], at: usize, codec: Codec) -> Result<()> {
    let off = out.len() - at;
    let off = u16::try_from(off).map_err(|_| Error::Unsupported {
        format: "C3D",
        reason: format!("parameter record of {off} bytes"),
    })?;
    out[at..at + 2].copy_from_slice(&codec.u16_bytes(off));
    Ok(())
}

fn put_param_data(out: &mut Vec<u8>, p: &Parameter, codec: Codec, group: &str) -> Result<()> {
    let bad = |why: String| Error::invalid("C3D", format!("parameter {group}:{}: {why}", p.name));
    if p.dims.len() > 255 || p.dims.iter().any(|d| *d > 255) {
        return Err(bad(format!("dimensions {:?} exceed 255", p.dims)));
    }
    let count: usize = p.dims.iter().product();
    if count != p.value.len() {
        return Err(bad(format!(
            "dimensions {:?} do not match {} values",
            p.dims,
            p.value.len()
        )));
    }
    out.push(p.value.type_code() as u8);
    out.push(p.dims.len() as u8);
    out.extend(p.dims.iter().map(|d| *d as u8));
    match &p.value {
        ParamValue::Char(v) => out.extend_from_slice(v),
        ParamValue::Byte(v) => out.extend(v.iter().map(|b| *b as u8)),
        ParamValue::Int(v) => v.iter().for_each(|x| codec.put_i16(out, *x)),
        ParamValue::Float(v) => v.iter().for_each(|x| codec.put_f32(out, *x)),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::c3d::Processor;

    fn sample() -> Parameters {
        let mut ps = Parameters::default();
        ps.set("POINT", Parameter::ints("USED", &[3], true));
        ps.set("POINT", Parameter::floats("SCALE", &[-0.5], true));
        ps.set(
            "POINT",
            Parameter::strings("LABELS", &["A".into(), "BB".into(), "C:D".into()]),
        );
        let g = ps.group_mut_or_insert("SUBJECT");
        g.locked = true;
        g.description = "who".into();
        let mut p = Parameter::floats("BODYMASS", &[70.5], true);
        p.locked = true;
        g.params.push(p.clone());
        g.params.push(Parameter {
            description: "again".into(),
            ..p
        });
        g.params.push(Parameter {
            name: "ODD name!é".into(),
            description: String::new(),
            locked: false,
            dims: vec![2],
            value: ParamValue::Byte(vec![-3, 100]),
        });
        ps
    }

    #[test]
    fn roundtrip_each_processor() {
        let ps = sample();
        for proc in [Processor::Intel, Processor::Dec, Processor::Mips] {
            let c = Codec::new(proc);
            let b = serialise(&ps, c).unwrap();
            assert_eq!(&b[..2], &[0x01, 0x50]);
            assert_eq!(b[3], proc.code());
            assert_eq!(b.len(), 512 * b[2] as usize);
            let (back, w) = parse(&b, 4, c);
            assert!(w.is_empty(), "{w:?}");
            assert_eq!(back, ps, "{proc:?}");
        }
    }

    #[test]
    fn params_before_group_and_orphans() {
        let c = Codec::new(Processor::Intel);
        // Parameter of group 5 before group 5, then group 5, then an orphan of group 9.
        let mut b = Vec::new();
        let rec = |b: &mut Vec<u8>, name: &[u8], gid: i8, body: &[u8]| {
            b.push(name.len() as u8);
            b.push(gid as u8);
            b.extend_from_slice(name);
            let off = (2 + body.len()) as u16;
            b.extend_from_slice(&off.to_le_bytes());
            b.extend_from_slice(body);
        };
        rec(&mut b, b"X", 5, &[2, 0, 7, 0, 0]);
        rec(&mut b, b"G", -5, &[0]);
        rec(&mut b, b"Y", 5, &[2, 0, 8, 0, 0]);
        rec(&mut b, b"Z", 9, &[1, 0, 1, 0]);
        b.extend_from_slice(&[0, 0]);
        let (ps, w) = parse(&b, 0, c);
        assert_eq!(ps.groups.len(), 2);
        let names: Vec<_> = ps.groups[0].params.iter().map(|p| p.name.clone()).collect();
        assert_eq!(names, ["X", "Y"]);
        assert_eq!(ps.groups[1].name, "UNNAMED9");
        assert_eq!(w.len(), 1);
    }

    #[test]
    fn zero_and_backward_offsets_stop() {
        let c = Codec::new(Processor::Intel);
        let ps = sample();
        let mut b = serialise(&ps, c).unwrap();
        // Make the first record's offset 0: only the first group survives.
        let nl = b[4] as usize;
        b[6 + nl] = 0;
        b[7 + nl] = 0;
        let (back, _) = parse(&b, 4, c);
        assert_eq!(back.groups.len(), 1);
        assert!(back.groups[0].params.is_empty());
        // Backwards.
        b[6 + nl..8 + nl].copy_from_slice(&(-6i16).to_le_bytes());
        let (back, w) = parse(&b, 4, c);
        assert_eq!(back.groups.len(), 1);
        assert!(w[0].contains("backwards"), "{w:?}");
    }

    #[test]
    fn truncated_and_lying_records_stop_cleanly() {
        let c = Codec::new(Processor::Intel);
        let b = serialise(&sample(), c).unwrap();
        for cut in 0..b.len().min(400) {
            let (_, _) = parse(&b[..cut], 4.min(cut), c);
        }
        let mut lie = b.clone();
        // A parameter claiming 255 x 255 floats.
        let pos = lie.iter().position(|x| *x == b'U').unwrap() - 2;
        let nl = lie[pos] as usize;
        let ty = pos + 4 + nl;
        lie[ty] = 4;
        lie[ty + 1] = 2;
        lie[ty + 2] = 255;
        lie[ty + 3] = 255;
        let (back, w) = parse(&lie, 4, c);
        assert!(back.get("POINT", "USED").is_none());
        assert!(!w.is_empty());
    }
}
