//! Unit tests on hand-built files: every processor and storage, lies, gaps, analog formats.

use ndarray::Array2;

use super::floats::Codec;
use super::header::Header;
use super::*;
use crate::params::{ParamValue, Parameter, Parameters};
use crate::{Event, Trial};

/// A deterministic trial: `np` points x `nf` frames (every 7th sample missing), residuals
/// on the 0.1 grid, camera masks, `nc` analog channels at 4 samples per frame, 2 events.
fn synthetic(np: usize, nf: usize, nc: usize) -> Trial {
    let mut t = Trial::new(nf, np, 100.0);
    for f in 0..nf {
        for p in 0..np {
            if (f * 31 + p * 17) % 7 == 0 {
                continue;
            }
            let v = [
                (p as f32 * 10.5) + f as f32 * 0.25,
                -(p as f32) * 3.0 + (f % 13) as f32,
                1000.0 + (f as f32 * 0.01).sin() * 100.0,
            ];
            t.set_point(f, p, Some(v));
            t.residuals[[f, p]] = ((f + p) % 200) as f32 * 0.1f32;
            t.camera_masks[[f, p]] = ((f * 3 + p) % 128) as u8;
        }
    }
    t.labels = (0..np).map(|i| format!("M{i:03}")).collect();
    t.descriptions = (0..np).map(|i| format!("marker {i}")).collect();
    t.analog.labels = (0..nc).map(|i| format!("EMG{i}")).collect();
    t.analog.descriptions = vec!["emg".into(); nc];
    t.analog.units = vec!["V".into(); nc];
    t.analog.rate = 400.0;
    t.analog.data = Array2::from_shape_fn((nf * 4, nc), |(s, c)| {
        ((s as f32) * 0.37 + c as f32).sin() * 2.5
    });
    t.events = vec![
        Event {
            label: "Foot Strike".into(),
            context: "Left".into(),
            time: 0.5,
            description: "heel".into(),
        },
        Event {
            label: "Foot Off".into(),
            context: "Right".into(),
            time: 0.75,
            description: String::new(),
        },
    ];
    t.parameters
        .set("SUBJECTS", Parameter::ints("USED", &[1], true));
    t
}

fn info(t: &Trial) -> &C3dInfo {
    match &t.extra {
        crate::FormatExtra::C3d(i) => i,
        _ => panic!("not from C3D"),
    }
}

fn same(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

const ALL: [Processor; 3] = [Processor::Intel, Processor::Dec, Processor::Mips];

#[test]
fn float_roundtrip_is_exact_on_every_processor() {
    let t = synthetic(12, 50, 3);
    for processor in ALL {
        let opts = WriteOptions {
            processor,
            storage: Storage::Float,
        };
        let b = to_bytes(&t, &opts).unwrap();
        assert_eq!(b.len() % 512, 0);
        assert_eq!(&b[512..514], &[0x01, 0x50]);
        assert_eq!(b[512 + 3], processor.code());
        let r = read(&b).unwrap();
        let i = info(&r);
        assert_eq!(i.processor, processor);
        assert_eq!(i.storage, Storage::Float);
        assert!(i.warnings.is_empty(), "{:?}", i.warnings);
        assert!(same(
            r.points.as_slice().unwrap(),
            t.points.as_slice().unwrap()
        ));
        // Residuals are quantised to the scale (max residual / 255 here).
        for (a, b) in r.residuals.iter().zip(t.residuals.iter()) {
            assert!((a - b).abs() <= i.point_scale * 0.5 + 1e-6, "{a} vs {b}");
        }
        assert_eq!(r.camera_masks, t.camera_masks);
        assert_eq!(r.labels, t.labels);
        assert_eq!(r.descriptions, t.descriptions);
        assert_eq!(r.analog.data, t.analog.data);
        assert_eq!(r.analog.labels, t.analog.labels);
        assert_eq!(r.analog.rate, 400.0);
        assert_eq!(r.rate, 100.0);
        assert_eq!(r.events, t.events);
        assert_eq!(
            r.parameters.get("SUBJECTS", "USED").unwrap().as_count(),
            Some(1)
        );
        // A second trip is byte-identical.
        assert_eq!(
            to_bytes(&r, &opts).unwrap(),
            to_bytes(&read(&to_bytes(&r, &opts).unwrap()).unwrap(), &opts).unwrap()
        );
    }
}

#[test]
fn integer_roundtrip_within_half_a_step() {
    let t = synthetic(5, 40, 2);
    for processor in ALL {
        let opts = WriteOptions {
            processor,
            storage: Storage::Integer,
        };
        let r = read(&to_bytes(&t, &opts).unwrap()).unwrap();
        let i = info(&r);
        assert_eq!(i.storage, Storage::Integer);
        let s = i.point_scale;
        assert!(s > 0.0 && s < 0.05, "{s}");
        for (a, b) in r.points.iter().zip(t.points.iter()) {
            assert_eq!(a.is_nan(), b.is_nan());
            if a.is_finite() {
                assert!((a - b).abs() <= s * 0.5 + 1e-3, "{a} vs {b}");
            }
        }
        for (a, b) in r.analog.data.iter().zip(t.analog.data.iter()) {
            assert!((a - b).abs() <= 2.5 / 32000.0 + 1e-6, "{a} vs {b}");
        }
        assert_eq!(r.camera_masks, t.camera_masks);
        // Integer -> integer keeps the values exactly.
        let again = read(&to_bytes(&r, &opts).unwrap()).unwrap();
        assert_eq!(again.points.as_slice().unwrap().len(), r.points.len());
        assert!(same(
            again.points.as_slice().unwrap(),
            r.points.as_slice().unwrap()
        ));
        assert_eq!(again.residuals, r.residuals);
    }
}

#[test]
fn more_than_255_points_use_labels2() {
    let t = synthetic(300, 3, 0);
    let b = to_bytes(&t, &WriteOptions::default()).unwrap();
    let r = read(&b).unwrap();
    assert_eq!(r.parameters.strings("POINT", "LABELS").len(), 255);
    assert_eq!(r.parameters.strings("POINT", "LABELS2").len(), 45);
    assert_eq!(r.parameters.strings("POINT", "DESCRIPTIONS2").len(), 45);
    assert_eq!(r.labels, t.labels);
    assert_eq!(r.descriptions[299], "marker 299");
    assert_eq!(r.n_points(), 300);
    // Fewer points again: the stale LABELS2 goes.
    let mut small = r.clone();
    small.points = small.points.slice(ndarray::s![.., ..10, ..]).to_owned();
    small.residuals = small.residuals.slice(ndarray::s![.., ..10]).to_owned();
    small.camera_masks = small.camera_masks.slice(ndarray::s![.., ..10]).to_owned();
    small.labels.truncate(10);
    small.descriptions.truncate(10);
    let r2 = read(&to_bytes(&small, &WriteOptions::default()).unwrap()).unwrap();
    assert!(r2.parameters.get("POINT", "LABELS2").is_none());
    assert_eq!(r2.labels, small.labels);
}

#[test]
fn more_than_65535_frames() {
    let mut t = Trial::new(70_000, 1, 100.0);
    for f in (0..70_000).step_by(3) {
        t.set_point(f, 0, Some([f as f32, 1.0, 2.0]));
    }
    t.first_frame = 5;
    let b = to_bytes(&t, &WriteOptions::default()).unwrap();
    let h = Header::parse(&b, Codec::new(Processor::Intel)).unwrap();
    assert_eq!(h.last_frame, 65535);
    let r = read(&b).unwrap();
    assert_eq!(r.frames(), 70_000);
    assert_eq!(r.first_frame, 5);
    let end = r.parameters.get("TRIAL", "ACTUAL_END_FIELD").unwrap();
    assert_eq!(
        end.value,
        ParamValue::Int(vec![(70_004u32 & 0xffff) as i16, 1])
    );
    assert_eq!(
        r.parameters.get("POINT", "FRAMES").unwrap().value,
        ParamValue::Int(vec![-1])
    );
    assert_eq!(r.point(69_999, 0), Some([69_999.0, 1.0, 2.0]));
    assert_eq!(r.point(69_998, 0), None);
}

/// Builds a file by hand: header, the given parameters, and raw data bytes.
fn assemble(proc: Processor, h: &Header, ps: &Parameters, data: &[u8]) -> Vec<u8> {
    let c = Codec::new(proc);
    let sec = params::serialise(ps, c).unwrap();
    let mut h = h.clone();
    h.param_block = 2;
    h.data_start = (2 + sec.len() / 512) as u16;
    let mut b = h.to_bytes(c);
    b.extend_from_slice(&sec);
    b.extend_from_slice(data);
    b
}

#[test]
fn missing_mandatory_parameters_are_derived() {
    // No POINT group at all, no ANALOG group: header says 2 points, 3 frames, float,
    // 2 analog values per frame with 1 sample per frame.
    let c = Codec::new(Processor::Intel);
    let h = Header {
        points: 2,
        analog_per_frame: 2,
        first_frame: 1,
        last_frame: 3,
        scale: -0.5,
        analog_spf: 1,
        rate: 60.0,
        ..Header::default()
    };
    let mut ps = Parameters::default();
    ps.set("MANUFACTURER", Parameter::strings("COMPANY", &["X".into()]));
    let mut data = Vec::new();
    for f in 0..3 {
        for p in 0..2 {
            for v in [f as f32, p as f32, 7.0, 2.0] {
                c.put_f32(&mut data, v);
            }
        }
        c.put_f32(&mut data, 10.0 + f as f32);
        c.put_f32(&mut data, -1.0);
    }
    let r = read(&assemble(Processor::Intel, &h, &ps, &data)).unwrap();
    assert_eq!((r.frames(), r.n_points()), (3, 2));
    assert_eq!(r.rate, 60.0);
    assert_eq!(r.units, "mm");
    assert_eq!(r.labels, vec![String::new(), String::new()]);
    assert_eq!(r.point(2, 1), Some([2.0, 1.0, 7.0]));
    assert_eq!(r.residuals[[0, 0]], 1.0); // word 2 x 0.5
    assert_eq!(r.analog.channels(), 2);
    assert_eq!(r.analog.data[[2, 0]], 12.0);
    assert_eq!(r.analog.rate, 60.0);
    let w = &info(&r).warnings;
    assert!(w.iter().any(|m| m.contains("POINT:RATE")), "{w:?}");
    // And it writes back with the mandatory parameters added.
    let r2 = read(&to_bytes(&r, &WriteOptions::default()).unwrap()).unwrap();
    assert!(r2.parameters.get("ANALOG", "GEN_SCALE").is_some());
    assert_eq!(r2.analog.data, r.analog.data);
}

#[test]
fn unsigned_analog_with_offsets_and_gen_scale() {
    for proc in ALL {
        let c = Codec::new(proc);
        let h = Header {
            points: 1,
            analog_per_frame: 4,
            first_frame: 1,
            last_frame: 2,
            scale: 0.1,
            analog_spf: 2,
            rate: 50.0,
            ..Header::default()
        };
        let mut ps = Parameters::default();
        ps.set("POINT", Parameter::ints("USED", &[1], true));
        ps.set("POINT", Parameter::floats("SCALE", &[0.1], true));
        ps.set("POINT", Parameter::floats("RATE", &[50.0], true));
        ps.set("ANALOG", Parameter::ints("USED", &[2], true));
        ps.set("ANALOG", Parameter::floats("RATE", &[100.0], true));
        ps.set("ANALOG", Parameter::strings("FORMAT", &["UNSIGNED".into()]));
        ps.set("ANALOG", Parameter::ints("OFFSET", &[2048, -32768], false));
        ps.set("ANALOG", Parameter::floats("SCALE", &[0.01, 1.0], false));
        ps.set("ANALOG", Parameter::floats("GEN_SCALE", &[2.0], true));
        let mut data = Vec::new();
        for f in 0..2u16 {
            for v in [100i16, 200, 300, (5 << 8) | 3] {
                c.put_i16(&mut data, v);
            }
            for s in 0..2u16 {
                c.put_u16(&mut data, 40_000 + f * 10 + s);
                c.put_u16(&mut data, 32_768 + s);
            }
        }
        let r = read(&assemble(proc, &h, &ps, &data)).unwrap();
        assert_eq!(info(&r).analog_format, AnalogFormat::Unsigned);
        assert_eq!(r.analog.samples(), 4);
        let want = ((40_000.0f64 + 11.0 - 2048.0) * 0.01 * 2.0) as f32;
        assert_eq!(r.analog.data[[3, 0]], want, "{proc:?}");
        assert_eq!(r.analog.data[[3, 1]], 2.0);
        assert_eq!(r.analog.data[[0, 1]], 0.0);
        let p = r.point(1, 0).unwrap();
        assert!((p[0] - 10.0).abs() < 1e-5 && (p[2] - 30.0).abs() < 1e-4);
        assert_eq!(r.camera_masks[[0, 0]], 5);
        assert!((r.residuals[[0, 0]] - 0.3).abs() < 1e-6);
        // Float write keeps the scaled values exactly.
        let r2 = read(&to_bytes(&r, &WriteOptions::default()).unwrap()).unwrap();
        assert_eq!(r2.analog.data, r.analog.data);
    }
}

#[test]
fn coded_gaps_are_kept_as_stored_and_negative_residuals_are_gaps() {
    let t = synthetic(3, 4, 0);
    let mut b = to_bytes(&t, &WriteOptions::default()).unwrap();
    let r = read(&b).unwrap();
    let ds = (info(&r).data_start - 1) * 512;
    // Frame 1, point 1 (valid in the synthetic trial) -> 0,0,0 with residual word 0.
    let (f, p) = (1usize, 1usize);
    assert!(t.is_visible(f, p));
    let at = ds + (f * 3 + p) * 16;
    b[at..at + 16].fill(0);
    // Frame 2, point 0: residual word -2, coordinates kept.
    let at2 = ds + (2 * 3) * 16 + 12;
    b[at2..at2 + 4].copy_from_slice(&(-2.0f32).to_le_bytes());
    // Frame 0, point 2: the word -1 stored unsigned (65535.0) at (0, 0, 0), as Vicon
    // exports do; frame 0, point 1: a valid word with the camera mask's top bit (32767).
    let at3 = ds + 2 * 16;
    b[at3..at3 + 12].fill(0);
    b[at3 + 12..at3 + 16].copy_from_slice(&65535.0f32.to_le_bytes());
    let at4 = ds + 16 + 12;
    b[at4..at4 + 4].copy_from_slice(&32767.0f32.to_le_bytes());
    // Frame 3, point 0: an integer word's bytes in the float slot (00 7F 00 7F, as some
    // writers leave them): visible, word 0x7F00.
    let at5 = ds + (3 * 3) * 16 + 12;
    b[at5..at5 + 4].copy_from_slice(&[0x00, 0x7f, 0x00, 0x7f]);
    let r = read(&b).unwrap();
    assert!(r.is_visible(3, 0));
    assert_eq!((r.camera_masks[[3, 0]], r.residuals[[3, 0]]), (127, 0.0));
    // A negative word is a gap, as for every peer.
    assert!(!r.is_visible(2, 0));
    assert_eq!(r.residuals[[2, 0]], -1.0);
    // Gaps coded by value are kept as the file stores them...
    assert_eq!(r.point(f, p), Some([0.0; 3]));
    assert_eq!(r.residuals[[f, p]], 0.0);
    assert_eq!(r.point(0, 2), Some([0.0; 3]));
    assert_eq!(r.camera_masks[[0, 2]], 255);
    assert!(r.is_coded_gap(f, p) && r.is_coded_gap(0, 2));
    assert!(r.is_visible(0, 1) && !r.is_coded_gap(0, 1));
    assert_eq!(r.camera_masks[[0, 1]], 127);
    assert_eq!(info(&r).coded_gaps, 2);
    assert_eq!(r.coded_gaps(), 2);
    // ... and written back word for word.
    let out = to_bytes(&r, &WriteOptions::default()).unwrap();
    let ods = (info(&read(&out).unwrap()).data_start - 1) * 512;
    assert_eq!(&out[ods + (f * 3 + p) * 16..][..16], &[0u8; 16]);
    assert_eq!(&out[ods + 2 * 16 + 12..][..4], &65535.0f32.to_le_bytes());
    assert_eq!(&out[ods + 16 + 12..][..4], &32767.0f32.to_le_bytes());
    let back = read(&out).unwrap();
    assert!(back.is_visible(3, 0));
    // Labelling's view: both are gaps.
    let mut hidden = r.clone();
    assert_eq!(hidden.hide_coded_gaps(), 2);
    assert!(!hidden.is_visible(f, p) && !hidden.is_visible(0, 2));
    assert_eq!(hidden.residuals[[f, p]], -1.0);
    assert!(hidden.is_visible(0, 1) && hidden.is_visible(3, 0));
}

#[test]
fn lying_counts_are_clipped_to_the_data() {
    let t = synthetic(4, 20, 2);
    let b = to_bytes(&t, &WriteOptions::default()).unwrap();
    let c = Codec::new(Processor::Intel);
    // Header claims 65535 frames.
    let mut lie = b.clone();
    lie[8..10].copy_from_slice(&c.u16_bytes(65535));
    let r = read(&lie).unwrap();
    // Clipped to the whole frames present (the zero padding of the last block counts).
    let fb = (4 * 4 + 2 * 4) * 4;
    let ds = (info(&r).data_start - 1) * 512;
    assert_eq!(r.frames(), (b.len() - ds) / fb);
    assert!(r.frames() >= 20 && r.frames() < 20 + 512 / fb + 1);
    assert_eq!(info(&r).frames_claimed, 65535);
    assert!(info(&r).warnings.iter().any(|w| w.contains("clipped")));
    // TRIAL:ACTUAL fields and a float POINT:FRAMES claiming a billion frames.
    let mut r0 = read(&b).unwrap();
    r0.parameters.set(
        "TRIAL",
        Parameter::ints("ACTUAL_START_FIELD", &[1, 0], false),
    );
    let mut big = to_bytes(&r0, &WriteOptions::default()).unwrap();
    let rr = read(&big).unwrap();
    assert_eq!(rr.frames(), 20);
    // Patch ACTUAL_END_FIELD's high word to 0x4000 (~1e9 frames).
    let key = b"ACTUAL_END_FIELD";
    let at = big.windows(key.len()).position(|w| w == key).unwrap() + key.len();
    // offset(2) type(1) ndims(1) dims(1) lo(2) hi(2)
    big[at + 7..at + 9].copy_from_slice(&c.u16_bytes(0x4000));
    let rr = read(&big).unwrap();
    let ds = (info(&rr).data_start - 1) * 512;
    assert_eq!(rr.frames(), (big.len() - ds) / fb);
    assert!(info(&rr).frames_claimed > 1_000_000_000);
    // Header claims 65535 points: no frame fits, so only the labelled points are kept.
    let mut lie = b.clone();
    lie[2..4].copy_from_slice(&c.u16_bytes(65535));
    let r = read(&lie).unwrap();
    assert_eq!(r.frames(), 0);
    assert_eq!(r.n_points(), 4);
}

#[test]
fn header_only_events_and_locked_duplicate_parameters_survive() {
    let mut t = synthetic(2, 5, 0);
    t.events.clear();
    let mut g = Parameter::floats("BODYMASS", &[70.0], true);
    g.locked = true;
    let grp = t.parameters.group_mut_or_insert("PROCESSING");
    grp.locked = true;
    grp.params.push(g.clone());
    grp.params.push(Parameter {
        value: ParamValue::Float(vec![71.0]),
        ..g
    });
    let b = to_bytes(&t, &WriteOptions::default()).unwrap();
    let c = Codec::new(Processor::Intel);
    // Put two header events in by hand.
    let mut h = Header::parse(&b, c).unwrap();
    h.events = vec![
        HeaderEvent {
            time: 0.02,
            display: true,
            label: "RHS".into(),
        },
        HeaderEvent {
            time: 0.04,
            display: false,
            label: "LTO".into(),
        },
    ];
    let mut b2 = h.to_bytes(c);
    b2.extend_from_slice(&b[512..]);
    let r = read(&b2).unwrap();
    assert_eq!(r.events.len(), 2);
    assert_eq!(r.events[1].label, "LTO");
    assert!((r.events[1].time - 0.04).abs() < 1e-7);
    let pg = r.parameters.group("PROCESSING").unwrap();
    assert!(pg.locked && pg.params.len() == 2 && pg.params[1].locked);
    // Round trip keeps the header events (no EVENT group is invented).
    let b3 = to_bytes(&r, &WriteOptions::default()).unwrap();
    let r3 = read(&b3).unwrap();
    assert_eq!(r3.events, r.events);
    assert_eq!(Header::parse(&b3, c).unwrap().events, h.events);
    assert!(r3.parameters.get("EVENT", "USED").is_none());
    // Changing events writes the EVENT group.
    let mut r4 = r3.clone();
    r4.events[0].time = 1.5;
    let r5 = read(&to_bytes(&r4, &WriteOptions::default()).unwrap()).unwrap();
    assert_eq!(r5.events, r4.events);
    assert_eq!(
        r5.parameters.get("EVENT", "USED").unwrap().as_count(),
        Some(2)
    );
}

#[test]
fn bad_files_fail_cleanly() {
    assert!(matches!(read(&[]), Err(crate::Error::Truncated(_))));
    let mut b = vec![0u8; 512];
    b[1] = 0x50;
    assert!(read(&b).is_err());
    b[0] = 2;
    assert!(matches!(read(&b), Err(crate::Error::Truncated(_))));
    b.resize(1024, 0);
    b[512 + 3] = 99;
    assert!(matches!(read(&b), Err(crate::Error::Unsupported { .. })));
    b[512 + 3] = 84;
    // No data start anywhere.
    assert!(matches!(read(&b), Err(crate::Error::Invalid { .. })));
    b[1] = 0x51;
    assert!(matches!(read(&b), Err(crate::Error::Invalid { .. })));
}

/// Header word 10 (analog samples per frame) and ANALOG:RATE / POINT:RATE agree in what
/// we write, as py-c3d demands: with no analog at all, with the older Vicon convention
/// (one sample per frame at the point rate), and at a point rate that is not a whole
/// number with three samples per frame (the rate moves by units in the last place so
/// that the quotient is exact, never below the sample count, which ezc3d truncates).
#[test]
fn analog_rate_agrees_with_header_word_10() {
    let word10 = |b: &[u8]| u16::from_le_bytes([b[18], b[19]]) as f64;
    let rates = |t: &Trial| {
        let b = to_bytes(t, &WriteOptions::default()).unwrap();
        let r = read(&b).unwrap();
        let point = r.parameters.get("POINT", "RATE").unwrap().as_f64().unwrap();
        let analog = r
            .parameters
            .get("ANALOG", "RATE")
            .unwrap()
            .as_f64()
            .unwrap();
        (word10(&b), point, analog, r)
    };
    let mut never = synthetic(3, 10, 0);
    never.analog.rate = 0.0;
    let (w, p, a, _) = rates(&never);
    assert_eq!((w, p, a), (0.0, 100.0, 0.0));
    let mut vicon = synthetic(3, 10, 0);
    vicon.analog.rate = vicon.rate;
    let (w, p, a, _) = rates(&vicon);
    assert_eq!((w, a / p), (1.0, 1.0));
    let mut odd = synthetic(3, 10, 2);
    odd.rate = 60.003_288;
    odd.analog.rate = odd.rate * 3.0;
    odd.analog.data = ndarray::Array2::zeros((30, 2));
    let (w, p, a, back) = rates(&odd);
    assert_eq!(w, 3.0);
    assert_eq!(a / p, 3.0, "ANALOG:RATE {a} / POINT:RATE {p}");
    assert!((p - 60.003_288).abs() < 1e-4, "{p}");
    assert_eq!(back.analog.samples(), 30);
    // A source whose ANALOG:RATE disagrees with its layout (evart.c3d: 1,000 Hz beside
    // 60 Hz x 17) is written with the layout's rate.
    let mut liar = synthetic(2, 10, 1);
    liar.rate = 60.0;
    liar.analog.rate = 1000.0;
    liar.analog.data = ndarray::Array2::zeros((170, 1));
    let (w, p, a, _) = rates(&liar);
    assert_eq!((w, p, a), (17.0, 60.0, 1020.0));
}

/// A trial seen only through [`crate::Frames`] (not as a [`Trial`]).
struct Streamed<'a>(&'a Trial);

impl crate::Frames for Streamed<'_> {
    fn info(&self) -> crate::TrialInfo<'_> {
        crate::TrialInfo::of(self.0)
    }
    fn frames(&self) -> usize {
        self.0.frames()
    }
    fn for_each_frame(
        &self,
        visit: &mut dyn FnMut(usize, crate::FrameSamples<'_>) -> crate::Result<()>,
    ) -> crate::Result<()> {
        self.0.for_each_frame(visit)
    }
}

/// Streaming a trial frame by frame writes the bytes of [`to_bytes`], in both storages
/// and on a trial of more than 65,535 frames (not padded); a frame of the wrong size
/// is an error.
#[test]
fn a_streamed_trial_writes_the_same_bytes() {
    for (t, storage) in [
        (synthetic(5, 300, 2), Storage::Float),
        (synthetic(5, 300, 2), Storage::Integer),
        (synthetic(2, 70_000, 0), Storage::Float),
    ] {
        let opts = WriteOptions {
            storage,
            ..WriteOptions::default()
        };
        let whole = to_bytes(&t, &opts).unwrap();
        let mut streamed = Vec::new();
        write(&Streamed(&t), &opts, &mut streamed).unwrap();
        assert!(whole == streamed, "{storage:?}, {} frames", t.frames());
    }
    struct Wrong(Trial);
    impl crate::Frames for Wrong {
        fn info(&self) -> crate::TrialInfo<'_> {
            crate::TrialInfo::of(&self.0)
        }
        fn frames(&self) -> usize {
            self.0.frames()
        }
        fn for_each_frame(
            &self,
            visit: &mut dyn FnMut(usize, crate::FrameSamples<'_>) -> crate::Result<()>,
        ) -> crate::Result<()> {
            visit(
                0,
                crate::FrameSamples {
                    points: &[0.0; 3],
                    residuals: &[0.0],
                    camera_masks: &[0],
                },
            )
        }
    }
    let mut sink = Vec::new();
    assert!(write(
        &Wrong(synthetic(3, 10, 0)),
        &WriteOptions::default(),
        &mut sink
    )
    .is_err());
}
