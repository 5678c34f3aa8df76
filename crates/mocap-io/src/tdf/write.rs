//! Serialising a trial as TDF: Data3D write-back into the source file, or a minimal file.

use super::read::{block_slice, find_data3d, first_frame_of, parse_data3d, parse_table, Data3d};
use super::{
    Link, TdfInfo, DATA3D, DATA3D_HEADER_SIZE, ENTRY_SIZE, HEADER_SIZE, LABEL_SIZE, SIGNATURE,
};
use crate::{Error, FormatExtra, Result, Trial};

/// Serialises a trial as TDF.
///
/// A trial read from a TDF ([`FormatExtra::Tdf`]) is written back into its source file:
/// only the Data3D block changes (see the [module documentation](super)); an unchanged
/// trial gives the identical file. Any other trial gives a minimal TDF with one Data3D
/// block (format 1). Points are converted from the trial's units to metres.
///
/// Fails when the units are not `m`, `cm` or `mm`, when the rate is not a whole number
/// of Hz, when a label is longer than 255 bytes, or when the source file's blocks overlap
/// its Data3D block.
pub fn to_bytes(trial: &Trial) -> Result<Vec<u8>> {
    trial.validate()?;
    let scale = metres_per_unit(&trial.units)?;
    match &trial.extra {
        FormatExtra::Tdf(info) if !info.source.is_empty() => write_back(trial, info, scale),
        _ => minimal(trial, scale),
    }
}

/// Metres per unit of a length unit name.
fn metres_per_unit(units: &str) -> Result<f64> {
    match units.trim().to_ascii_lowercase().as_str() {
        "m" | "" => Ok(1.0),
        "cm" => Ok(0.01),
        "mm" => Ok(0.001),
        u => Err(Error::Unsupported {
            format: "TDF",
            reason: format!("point units {u:?} (expected m, cm or mm)"),
        }),
    }
}

fn whole_rate(rate: f64) -> Result<i32> {
    let r = rate.round();
    if rate.is_finite() && (rate - r).abs() < 1e-6 && (0.0..=i32::MAX as f64).contains(&r) {
        Ok(r as i32)
    } else {
        Err(Error::Unsupported {
            format: "TDF",
            reason: format!("point rate {rate} Hz (TDF stores a whole number of Hz)"),
        })
    }
}

fn count_i32(n: usize, what: &str) -> Result<i32> {
    i32::try_from(n).map_err(|_| Error::Unsupported {
        format: "TDF",
        reason: format!("{n} {what} (at most {})", i32::MAX),
    })
}

/// Everything needed to encode a Data3D block besides the trial.
struct Data3dLayout<'a> {
    format: u32,
    /// The 80-byte header to start from (fields 0..16 are overwritten).
    header: [u8; DATA3D_HEADER_SIZE],
    start_time: f32,
    links: &'a [Link],
    link_pad: [u8; 4],
}

fn encode_data3d(trial: &Trial, scale: f64, lay: &Data3dLayout<'_>) -> Result<Vec<u8>> {
    let (nf, np) = (trial.frames(), trial.n_points());
    let frames = count_i32(nf, "frames")?;
    let tracks = count_i32(np, "tracks")?;
    let rate = whole_rate(trial.rate)?;
    let mut out = Vec::with_capacity(DATA3D_HEADER_SIZE + np * (LABEL_SIZE + 16) + nf * np * 12);
    let mut header = lay.header;
    header[0..4].copy_from_slice(&frames.to_le_bytes());
    header[4..8].copy_from_slice(&rate.to_le_bytes());
    header[8..12].copy_from_slice(&lay.start_time.to_le_bytes());
    header[12..16].copy_from_slice(&tracks.to_le_bytes());
    out.extend_from_slice(&header);
    if lay.format == 1 || lay.format == 3 {
        out.extend_from_slice(&count_i32(lay.links.len(), "links")?.to_le_bytes());
        out.extend_from_slice(&lay.link_pad);
        for l in lay.links {
            out.extend_from_slice(&l[0].to_le_bytes());
            out.extend_from_slice(&l[1].to_le_bytes());
        }
    }
    let label_field = |out: &mut Vec<u8>, label: &str| -> Result<()> {
        let b = crate::params::latin1_encode(label);
        if b.len() >= LABEL_SIZE {
            return Err(Error::invalid(
                "TDF",
                format!("label {label:?} is longer than {} bytes", LABEL_SIZE - 1),
            ));
        }
        out.extend_from_slice(&b);
        out.resize(out.len() + LABEL_SIZE - b.len(), 0);
        Ok(())
    };
    let value = |f: usize, p: usize, d: usize| -> f32 {
        let v = trial.points[[f, p, d]];
        if scale == 1.0 {
            v
        } else {
            (v as f64 * scale) as f32
        }
    };
    if lay.format <= 2 {
        for p in 0..np {
            label_field(&mut out, &trial.labels[p])?;
            let mut segs: Vec<(usize, usize)> = Vec::new();
            let mut f = 0;
            while f < nf {
                if trial.is_visible(f, p) {
                    let start = f;
                    while f < nf && trial.is_visible(f, p) {
                        f += 1;
                    }
                    segs.push((start, f - start));
                } else {
                    f += 1;
                }
            }
            out.extend_from_slice(&(segs.len() as i32).to_le_bytes());
            out.extend_from_slice(&[0; 4]);
            for (s, n) in &segs {
                out.extend_from_slice(&(*s as i32).to_le_bytes());
                out.extend_from_slice(&(*n as i32).to_le_bytes());
            }
            for (s, n) in segs {
                for f in s..s + n {
                    for d in 0..3 {
                        out.extend_from_slice(&value(f, p, d).to_le_bytes());
                    }
                }
            }
        }
    } else {
        for p in 0..np {
            label_field(&mut out, &trial.labels[p])?;
        }
        for f in 0..nf {
            for p in 0..np {
                let visible = trial.is_visible(f, p);
                for d in 0..3 {
                    let v = if visible { value(f, p, d) } else { 0.0 };
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
    Ok(out)
}

/// Whether the trial's Data3D content equals the decoded source block `d`.
fn unchanged(trial: &Trial, d: &Data3d, scale: f64) -> bool {
    if scale != 1.0 {
        return false;
    }
    d.labels == trial.labels
        && d.rate as f64 == trial.rate
        && first_frame_of(d.start_time, d.rate) == trial.first_frame
        && d.points.shape() == trial.points.shape()
        && d.points
            .iter()
            .zip(trial.points.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()))
}

/// Links of the source kept for the trial: verbatim when the tracks keep their labels
/// and order, else remapped by (unique, non-empty) label, dropping links to tracks that
/// are gone.
fn remap_links(info: &TdfInfo, labels: &[String]) -> Vec<Link> {
    if info.track_labels == labels {
        return info.links.clone();
    }
    let unique = |ls: &[String], i: usize| -> Option<usize> {
        let l = ls.get(i)?;
        if l.is_empty() || ls.iter().filter(|x| *x == l).count() != 1 {
            return None;
        }
        Some(i)
    };
    let new_index = |old: i32| -> Option<i32> {
        let i = unique(&info.track_labels, usize::try_from(old).ok()?)?;
        let l = &info.track_labels[i];
        let j = labels.iter().position(|x| x == l)?;
        unique(labels, j).map(|j| j as i32)
    };
    info.links
        .iter()
        .filter_map(|[a, b]| Some([new_index(*a)?, new_index(*b)?]))
        .collect()
}

fn write_back(trial: &Trial, info: &TdfInfo, scale: f64) -> Result<Vec<u8>> {
    let src = &info.source;
    let blocks = parse_table(src)?;
    let Some(i) = find_data3d(&blocks) else {
        return add_data3d(trial, src, &blocks, scale);
    };
    let b = blocks[i];
    let old = block_slice(src, &b, i)?;
    let d = parse_data3d(old, b.format)?;
    if unchanged(trial, &d, scale) {
        return Ok(src.clone());
    }
    let mut header = [0u8; DATA3D_HEADER_SIZE];
    header.copy_from_slice(&old[..DATA3D_HEADER_SIZE]);
    let keep_start = whole_rate(trial.rate).ok() == Some(d.rate)
        && first_frame_of(d.start_time, d.rate) == trial.first_frame;
    let start_time = if keep_start {
        d.start_time
    } else {
        start_time_of(trial)
    };
    let mut link_pad = [0u8; 4];
    if (b.format == 1 || b.format == 3) && old.len() >= DATA3D_HEADER_SIZE + 8 {
        link_pad.copy_from_slice(&old[DATA3D_HEADER_SIZE + 4..DATA3D_HEADER_SIZE + 8]);
    }
    let links = remap_links(info, &trial.labels);
    let new = encode_data3d(
        trial,
        scale,
        &Data3dLayout {
            format: b.format,
            header,
            start_time,
            links: &links,
            link_pad,
        },
    )?;
    splice(src, &blocks, i, &new)
}

fn start_time_of(trial: &Trial) -> f32 {
    if trial.rate > 0.0 {
        (trial.first_frame.saturating_sub(1) as f64 / trial.rate) as f32
    } else {
        0.0
    }
}

/// Replaces block `i` of `src` by `new`, shifting the offsets of the entries that follow.
fn splice(src: &[u8], blocks: &[super::TdfBlock], i: usize, new: &[u8]) -> Result<Vec<u8>> {
    let b = blocks[i];
    let (o, end) = (b.offset as usize, b.offset as usize + b.size as usize);
    for (j, e) in blocks.iter().enumerate() {
        let (eo, ee) = (e.offset as usize, e.offset as usize + e.size as usize);
        if j != i && e.is_used() && e.size > 0 && eo < end && ee > o {
            return Err(Error::Unsupported {
                format: "TDF",
                reason: format!(
                    "block {j} ({}) overlaps the Data3D block; cannot rewrite it",
                    e.kind_name()
                ),
            });
        }
    }
    let delta = new.len() as i64 - b.size as i64;
    let mut out = Vec::with_capacity(src.len() - b.size as usize + new.len());
    out.extend_from_slice(&src[..o]);
    out.extend_from_slice(new);
    out.extend_from_slice(&src[end..]);
    for (j, e) in blocks.iter().enumerate() {
        let at = HEADER_SIZE + j * ENTRY_SIZE;
        if j == i {
            let size = count_i32(new.len(), "bytes in the Data3D block")?;
            out[at + 12..at + 16].copy_from_slice(&size.to_le_bytes());
        } else if (e.offset as usize) >= end && delta != 0 {
            let off = e.offset as i64 + delta;
            let off = i32::try_from(off).map_err(|_| Error::Unsupported {
                format: "TDF",
                reason: "file larger than 2 GiB".into(),
            })?;
            out[at + 8..at + 12].copy_from_slice(&off.to_le_bytes());
        }
    }
    Ok(out)
}

fn fresh_layout() -> Data3dLayout<'static> {
    let mut header = [0u8; DATA3D_HEADER_SIZE];
    // Calibration rotation: identity (floats 3..12 of the 15 after the first 16 bytes).
    for k in [0usize, 4, 8] {
        let at = 16 + 12 + 4 * k;
        header[at..at + 4].copy_from_slice(&1.0f32.to_le_bytes());
    }
    Data3dLayout {
        format: 1,
        header,
        start_time: 0.0,
        links: &[],
        link_pad: [0; 4],
    }
}

/// A source TDF without Data3D: the new block goes to the end of the file, described by
/// the first unused entry of the table.
fn add_data3d(
    trial: &Trial,
    src: &[u8],
    blocks: &[super::TdfBlock],
    scale: f64,
) -> Result<Vec<u8>> {
    if trial.n_points() == 0 {
        return Ok(src.to_vec());
    }
    let Some(j) = blocks.iter().position(|b| !b.is_used()) else {
        return Err(Error::Unsupported {
            format: "TDF",
            reason: "the source file has no Data3D block and no free block entry for one".into(),
        });
    };
    let mut lay = fresh_layout();
    lay.start_time = start_time_of(trial);
    let new = encode_data3d(trial, scale, &lay)?;
    let mut out = src.to_vec();
    let off = count_i32(out.len(), "bytes before the Data3D block")?;
    let size = count_i32(new.len(), "bytes in the Data3D block")?;
    out.extend_from_slice(&new);
    let at = HEADER_SIZE + j * ENTRY_SIZE;
    out[at..at + 4].copy_from_slice(&DATA3D.to_le_bytes());
    out[at + 4..at + 8].copy_from_slice(&1u32.to_le_bytes());
    out[at + 8..at + 12].copy_from_slice(&off.to_le_bytes());
    out[at + 12..at + 16].copy_from_slice(&size.to_le_bytes());
    Ok(out)
}

/// A minimal TDF: header, one block entry, one Data3D block (format 1, no links).
fn minimal(trial: &Trial, scale: f64) -> Result<Vec<u8>> {
    let mut lay = fresh_layout();
    lay.start_time = start_time_of(trial);
    let block = encode_data3d(trial, scale, &lay)?;
    let offset = HEADER_SIZE + ENTRY_SIZE;
    let mut out = Vec::with_capacity(offset + block.len());
    for s in SIGNATURE {
        out.extend_from_slice(&s.to_le_bytes());
    }
    out.extend_from_slice(&1u32.to_le_bytes());
    out.extend_from_slice(&1i32.to_le_bytes());
    out.resize(HEADER_SIZE, 0);
    out.extend_from_slice(&DATA3D.to_le_bytes());
    out.extend_from_slice(&1u32.to_le_bytes());
    out.extend_from_slice(&count_i32(offset, "bytes")?.to_le_bytes());
    out.extend_from_slice(&count_i32(block.len(), "bytes in the Data3D block")?.to_le_bytes());
    out.resize(offset, 0);
    out.extend_from_slice(&block);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_trial() -> Trial {
        let mut t = Trial::new(6, 3, 100.0);
        t.units = "m".into();
        t.labels = vec!["a".into(), "b".into(), "".into()];
        for f in 0..6 {
            if f != 2 {
                t.set_point(f, 0, Some([f as f32, 1.0, -2.5]));
            }
            if f >= 3 {
                t.set_point(f, 2, Some([0.5, 0.25, f as f32]));
            }
        }
        t
    }

    #[test]
    fn all_four_layouts_round_trip() {
        let t = sample_trial();
        let links = [[0, 1], [1, 2]];
        for format in 1..=4 {
            let mut lay = fresh_layout();
            lay.format = format;
            lay.links = &links;
            let block = encode_data3d(&t, 1.0, &lay).unwrap();
            let d = parse_data3d(&block, format).unwrap();
            assert_eq!(d.labels, t.labels, "format {format}");
            assert_eq!(d.rate, 100);
            let expect_links: &[Link] = if format % 2 == 1 { &links } else { &[] };
            assert_eq!(d.links, expect_links, "format {format}");
            assert_eq!(d.points.shape(), t.points.shape());
            for (a, b) in d.points.iter().zip(t.points.iter()) {
                assert!(a == b || (a.is_nan() && b.is_nan()), "format {format}");
            }
        }
    }

    #[test]
    fn rates_units_and_labels_checked() {
        let mut t = sample_trial();
        t.rate = 59.94;
        assert!(to_bytes(&t).is_err());
        t.rate = 60.0;
        t.labels[0] = "x".repeat(300);
        assert!(to_bytes(&t).is_err());
        t.labels[0] = "a".into();
        t.units = "mm".into();
        let back = super::super::read(&to_bytes(&t).unwrap()).unwrap();
        assert_eq!(back.point(0, 0), Some([0.0, 0.001, -0.0025]));
    }

    #[test]
    fn links_remap_by_label() {
        let info = TdfInfo {
            links: vec![[0, 1], [1, 2], [0, 2]],
            track_labels: vec!["a".into(), "b".into(), "c".into()],
            ..TdfInfo::default()
        };
        // Same labels: verbatim. Reordered with "b" dropped: remapped, links to b gone.
        assert_eq!(remap_links(&info, &info.track_labels.clone()), info.links);
        let new = vec!["c".to_string(), "x".into(), "a".into()];
        assert_eq!(remap_links(&info, &new), vec![[2, 0]]);
    }
}
