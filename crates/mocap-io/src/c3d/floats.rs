//! Number encodings of the three C3D processor types.
//!
//! - Intel: little-endian integers, IEEE 754 single floats (little-endian).
//! - DEC: little-endian integers, VAX/DEC F-floats (two little-endian 16-bit words, the
//!   word holding sign, exponent and high fraction bits first; exponent bias 128 and a
//!   hidden bit worth 0.5, so the same bit pattern read as IEEE is 4 times the value).
//! - MIPS (SGI): big-endian integers and IEEE floats.
//!
//! Every reader here is bounds-checked: it returns `None` past the end of the slice.

use super::Processor;

/// Decodes a DEC F-float stored as the four bytes `b` (file order).
///
/// Exponent 0 (true zero, or the VAX "reserved operand" when the sign is set) gives 0.0;
/// values whose IEEE counterpart is subnormal lose their lowest fraction bits.
pub fn dec_to_f32(b: [u8; 4]) -> f32 {
    let hi = u16::from_le_bytes([b[0], b[1]]) as u32;
    let lo = u16::from_le_bytes([b[2], b[3]]) as u32;
    let bits = (hi << 16) | lo;
    let e = (bits >> 23) & 0xff;
    match e {
        0 => 0.0,
        // The IEEE reading of the same bits is 4x the value: lower the exponent by 2.
        3.. => f32::from_bits(bits - (2 << 23)),
        // Tiny values become IEEE subnormals.
        _ => f32::from_bits(bits) / 4.0,
    }
}

/// Encodes an IEEE float as a DEC F-float (file byte order).
///
/// NaN and values too small for the DEC range (below 2^-128) become 0; infinities and
/// values beyond the DEC range (about 1.7e38) become the largest DEC value of the same
/// sign. Every other float is encoded exactly.
pub fn f32_to_dec(v: f32) -> [u8; 4] {
    if v.is_nan() {
        return [0; 4];
    }
    let bits = v.to_bits();
    let e = (bits >> 23) & 0xff;
    let vax = match e {
        0 => {
            let x = (v * 4.0).to_bits();
            if (x >> 23) & 0xff == 0 {
                0
            } else {
                x
            }
        }
        1..=253 => bits + (2 << 23),
        _ => (bits & 0x8000_0000) | 0x7fff_ffff,
    };
    let hi = ((vax >> 16) as u16).to_le_bytes();
    let lo = (vax as u16).to_le_bytes();
    [hi[0], hi[1], lo[0], lo[1]]
}

/// Bounds-checked number decoding and encoding for one processor type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Codec {
    /// The processor type whose encodings are used.
    pub processor: Processor,
}

impl Codec {
    /// A codec for `processor`.
    pub fn new(processor: Processor) -> Codec {
        Codec { processor }
    }

    fn big(self) -> bool {
        self.processor == Processor::Mips
    }

    /// The 16-bit unsigned integer at byte `off`.
    pub fn u16_at(self, b: &[u8], off: usize) -> Option<u16> {
        let s = b.get(off..off.checked_add(2)?)?;
        Some(self.u16_from([s[0], s[1]]))
    }

    /// The 16-bit signed integer at byte `off`.
    pub fn i16_at(self, b: &[u8], off: usize) -> Option<i16> {
        self.u16_at(b, off).map(|v| v as i16)
    }

    /// The float at byte `off`.
    pub fn f32_at(self, b: &[u8], off: usize) -> Option<f32> {
        let s = b.get(off..off.checked_add(4)?)?;
        Some(self.f32_from([s[0], s[1], s[2], s[3]]))
    }

    /// Decodes two bytes as an unsigned 16-bit integer.
    #[inline]
    pub fn u16_from(self, b: [u8; 2]) -> u16 {
        if self.big() {
            u16::from_be_bytes(b)
        } else {
            u16::from_le_bytes(b)
        }
    }

    /// Decodes four bytes as a float.
    #[inline]
    pub fn f32_from(self, b: [u8; 4]) -> f32 {
        match self.processor {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Dec => dec_to_f32(b),
            Processor::Mips => f32::from_be_bytes(b),
        }
    }

    /// Encodes an unsigned 16-bit integer.
    #[inline]
    pub fn u16_bytes(self, v: u16) -> [u8; 2] {
        if self.big() {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    }

    /// Encodes a float.
    #[inline]
    pub fn f32_bytes(self, v: f32) -> [u8; 4] {
        match self.processor {
            Processor::Intel => v.to_le_bytes(),
            Processor::Dec => f32_to_dec(v),
            Processor::Mips => v.to_be_bytes(),
        }
    }

    /// Appends an unsigned 16-bit integer.
    pub fn put_u16(self, out: &mut Vec<u8>, v: u16) {
        out.extend_from_slice(&self.u16_bytes(v));
    }

    /// Appends a signed 16-bit integer.
    pub fn put_i16(self, out: &mut Vec<u8>, v: i16) {
        self.put_u16(out, v as u16);
    }

    /// Appends a float.
    pub fn put_f32(self, out: &mut Vec<u8>, v: f32) {
        out.extend_from_slice(&self.f32_bytes(v));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dec_known_values() {
        // 1.0 in VAX F: exponent 129, fraction 0 -> word 0x4080, then 0x0000.
        assert_eq!(f32_to_dec(1.0), [0x80, 0x40, 0x00, 0x00]);
        assert_eq!(dec_to_f32([0x80, 0x40, 0x00, 0x00]), 1.0);
        // -2.5: 0.625 * 2^2 -> exponent 130, fraction .25 -> 0xC120 0x0000.
        assert_eq!(f32_to_dec(-2.5), [0x20, 0xC1, 0x00, 0x00]);
        assert_eq!(dec_to_f32([0x20, 0xC1, 0x00, 0x00]), -2.5);
        assert_eq!(dec_to_f32([0, 0, 0, 0]), 0.0);
        // Reserved operand (sign set, exponent 0) reads as 0.
        assert_eq!(dec_to_f32([0x00, 0x80, 0x12, 0x34]), 0.0);
    }

    #[test]
    fn dec_roundtrip_many() {
        let mut x = 1.234e-30f32;
        while x < 1.6e38 {
            for v in [x, -x, x * 1.37] {
                assert_eq!(dec_to_f32(f32_to_dec(v)), v, "{v}");
            }
            x *= 1.7;
        }
        assert_eq!(dec_to_f32(f32_to_dec(f32::NAN)), 0.0);
        assert!(dec_to_f32(f32_to_dec(f32::INFINITY)) > 1.7e38);
        assert_eq!(dec_to_f32(f32_to_dec(3e-39)), 3e-39);
    }

    #[test]
    fn mips_is_big_endian() {
        let c = Codec::new(Processor::Mips);
        assert_eq!(c.u16_bytes(0x1234), [0x12, 0x34]);
        assert_eq!(c.f32_bytes(1.0), [0x3f, 0x80, 0, 0]);
        assert_eq!(c.f32_at(&[0x3f, 0x80, 0, 0], 0), Some(1.0));
        assert_eq!(c.i16_at(&[0xff], 0), None);
    }
}
