//! The 512-byte C3D header block.

use super::floats::Codec;
use super::HeaderEvent;

/// Byte offset of the header's events key word (word 150).
const EVENTS_KEY: usize = 298;
/// Byte offset of the event count (word 151).
const EVENT_COUNT: usize = 300;
/// Byte offset of the 18 event times (words 153-188).
const EVENT_TIMES: usize = 304;
/// Byte offset of the 18 display flags (words 189-197).
const EVENT_FLAGS: usize = 376;
/// Byte offset of the 18 four-character labels (words 199-234).
const EVENT_LABELS: usize = 396;
/// Most events the header holds.
pub const MAX_HEADER_EVENTS: usize = 18;
/// The key marking four-character event labels.
const EVENTS_KEY_VALUE: u16 = 12345;

/// The decoded header.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Header {
    /// Block number (1-based) of the parameter section.
    pub param_block: u8,
    /// Word 2: points per frame.
    pub points: u16,
    /// Word 3: analog values per frame (channels x samples per frame).
    pub analog_per_frame: u16,
    /// Word 4: first frame.
    pub first_frame: u16,
    /// Word 5: last frame.
    pub last_frame: u16,
    /// Word 6: maximum interpolation gap.
    pub max_gap: u16,
    /// Words 7-8: scale factor (negative = float storage).
    pub scale: f32,
    /// Word 9: first block of the data section.
    pub data_start: u16,
    /// Word 10: analog samples per frame (per channel).
    pub analog_spf: u16,
    /// Words 11-12: point frame rate.
    pub rate: f32,
    /// Header events.
    pub events: Vec<HeaderEvent>,
}

impl Header {
    /// Decodes the header from the first 512 bytes (`block.len() >= 512`), using `codec`.
    pub fn parse(block: &[u8], codec: Codec) -> Option<Header> {
        let w = |off: usize| codec.u16_at(block, off);
        let mut events = Vec::new();
        let count = (w(EVENT_COUNT)? as usize).min(MAX_HEADER_EVENTS);
        for i in 0..count {
            let time = codec.f32_at(block, EVENT_TIMES + 4 * i)?;
            let display = *block.get(EVENT_FLAGS + i)? != 0;
            let raw = block.get(EVENT_LABELS + 4 * i..EVENT_LABELS + 4 * i + 4)?;
            let label = crate::params::latin1_decode(raw)
                .trim_end_matches([' ', '\0'])
                .trim()
                .to_string();
            events.push(HeaderEvent {
                time,
                display,
                label,
            });
        }
        Some(Header {
            param_block: *block.first()?,
            points: w(2)?,
            analog_per_frame: w(4)?,
            first_frame: w(6)?,
            last_frame: w(8)?,
            max_gap: w(10)?,
            scale: codec.f32_at(block, 12)?,
            data_start: w(16)?,
            analog_spf: w(18)?,
            rate: codec.f32_at(block, 20)?,
            events,
        })
    }

    /// Encodes the header as one 512-byte block (key byte 0x50).
    pub fn to_bytes(&self, codec: Codec) -> Vec<u8> {
        let mut b = vec![0u8; 512];
        let put16 = |b: &mut Vec<u8>, off: usize, v: u16| {
            b[off..off + 2].copy_from_slice(&codec.u16_bytes(v));
        };
        let put32 = |b: &mut Vec<u8>, off: usize, v: f32| {
            b[off..off + 4].copy_from_slice(&codec.f32_bytes(v));
        };
        b[0] = self.param_block;
        b[1] = 0x50;
        put16(&mut b, 2, self.points);
        put16(&mut b, 4, self.analog_per_frame);
        put16(&mut b, 6, self.first_frame);
        put16(&mut b, 8, self.last_frame);
        put16(&mut b, 10, self.max_gap);
        put32(&mut b, 12, self.scale);
        put16(&mut b, 16, self.data_start);
        put16(&mut b, 18, self.analog_spf);
        put32(&mut b, 20, self.rate);
        let n = self.events.len().min(MAX_HEADER_EVENTS);
        put16(&mut b, EVENTS_KEY, EVENTS_KEY_VALUE);
        put16(&mut b, EVENT_COUNT, n as u16);
        for (i, e) in self.events.iter().take(n).enumerate() {
            put32(&mut b, EVENT_TIMES + 4 * i, e.time);
            b[EVENT_FLAGS + i] = e.display as u8;
            let mut label = crate::params::latin1_encode(&e.label);
            label.resize(4, b' ');
            b[EVENT_LABELS + 4 * i..EVENT_LABELS + 4 * i + 4].copy_from_slice(&label[..4]);
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::c3d::Processor;

    #[test]
    fn header_roundtrip_all_processors() {
        let h = Header {
            param_block: 2,
            points: 300,
            analog_per_frame: 64,
            first_frame: 7,
            last_frame: 65535,
            max_gap: 10,
            scale: -0.1,
            data_start: 11,
            analog_spf: 4,
            rate: 120.0,
            events: vec![HeaderEvent {
                time: 1.25,
                display: true,
                label: "RHS".into(),
            }],
        };
        for p in [Processor::Intel, Processor::Dec, Processor::Mips] {
            let c = Codec::new(p);
            let b = h.to_bytes(c);
            assert_eq!(b.len(), 512);
            assert_eq!(Header::parse(&b, c).unwrap(), h, "{p:?}");
        }
    }
}
