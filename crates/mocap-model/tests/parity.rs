//! Parity of both network paths with torch (fixture made by
//! `training/scripts/make_parity_fixture.py`), padding independence, f16/pt loading and
//! rejection of shape mismatches.

use std::collections::HashMap;
use std::path::PathBuf;

use candle_core::{DType, Device, Tensor};
use mocap_model::{Backend, Model, ModelError, Output};

fn fixture() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/parity"
    ))
}

struct Io {
    x: Vec<f32>,
    lengths: Vec<usize>,
    t: usize,
    logits: Vec<f32>,
    probs: Vec<f32>,
}

fn io() -> Io {
    let m = candle_core::safetensors::load(fixture().join("io.safetensors"), &Device::Cpu).unwrap();
    let x = &m["x"];
    let t = x.dims3().unwrap().1;
    let flat = |k: &str| {
        m[k].to_dtype(DType::F32)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()
    };
    let lengths = m["lengths"]
        .to_vec1::<i64>()
        .unwrap()
        .iter()
        .map(|&l| l as usize)
        .collect();
    Io {
        x: flat("x"),
        lengths,
        t,
        logits: flat("logits"),
        probs: flat("probs"),
    }
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

fn run(model: &Model, backend: Backend, io: &Io, x: &[f32], what: Output) -> Vec<f32> {
    let mut out = vec![0f32; io.lengths.len() * model.meta().architecture.classes];
    model
        .run(backend, x, &io.lengths, io.t, &mut out, what)
        .unwrap();
    out
}

#[test]
fn fused_and_candle_match_torch() {
    let io = io();
    assert!(
        io.lengths.iter().any(|&l| l < io.t),
        "fixture must have short sequences"
    );
    let model = Model::load(fixture()).unwrap();
    for backend in [Backend::Fused, Backend::Candle] {
        let p = run(&model, backend, &io, &io.x, Output::Probs);
        let l = run(&model, backend, &io, &io.x, Output::Logits);
        let (dp, dl) = (max_diff(&p, &io.probs), max_diff(&l, &io.logits));
        println!("{backend:?}: max |probs - torch| = {dp:e}, max |logits - torch| = {dl:e}");
        assert!(dp < 1e-5, "{backend:?} probs differ by {dp}");
        assert!(dl < 1e-4, "{backend:?} logits differ by {dl}");
    }
    // Block size must not change the result.
    let mut m2 = model.clone();
    for block in [1, 7, 1000] {
        m2.set_block(block);
        let p = run(&m2, Backend::Fused, &io, &io.x, Output::Probs);
        assert!(max_diff(&p, &io.probs) < 1e-5, "block {block}");
    }
}

#[test]
fn padding_does_not_leak() {
    let io = io();
    let model = Model::load(fixture()).unwrap();
    let f = model.meta().architecture.input_size;
    let mut x = io.x.clone();
    for (i, &len) in io.lengths.iter().enumerate() {
        for v in &mut x[(i * io.t + len) * f..(i + 1) * io.t * f] {
            *v = 37.5;
        }
    }
    for backend in [Backend::Fused, Backend::Candle] {
        let p = run(&model, backend, &io, &x, Output::Probs);
        assert!(
            max_diff(&p, &io.probs) < 1e-5,
            "{backend:?}: padding leaked"
        );
    }
}

#[test]
fn pth_and_f16_load() {
    let io = io();
    let dir = fixture();
    let m = Model::load_pth(dir.join("model.json"), dir.join("model.pt")).unwrap();
    let p = run(&m, Backend::Fused, &io, &io.x, Output::Probs);
    assert!(max_diff(&p, &io.probs) < 1e-5);

    // f16 copy of the weights: loads, and is close (f16 rounding only).
    let tmp = tempfile::tempdir().unwrap();
    std::fs::copy(dir.join("model.json"), tmp.path().join("model.json")).unwrap();
    let ts = candle_core::safetensors::load(dir.join("model.safetensors"), &Device::Cpu).unwrap();
    let half: HashMap<String, Tensor> = ts
        .into_iter()
        .map(|(k, v)| {
            let v = if v.dtype() == DType::F32 {
                v.to_dtype(DType::F16).unwrap()
            } else {
                v
            };
            (k, v)
        })
        .collect();
    candle_core::safetensors::save(&half, tmp.path().join("model.safetensors")).unwrap();
    let m16 = Model::load(tmp.path()).unwrap();
    let p16 = run(&m16, Backend::Fused, &io, &io.x, Output::Probs);
    let d = max_diff(&p16, &io.probs);
    assert!(d < 2e-2 && d > 0.0, "f16 diff {d}");
}

#[test]
fn shape_mismatch_is_rejected() {
    let dir = fixture();
    let json = std::fs::read_to_string(dir.join("model.json")).unwrap();
    let st = std::fs::read(dir.join("model.safetensors")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["architecture"]["fc"] = serde_json::json!(32);
    match Model::from_bytes(&v.to_string(), &st) {
        Err(ModelError::Shape {
            key,
            expected,
            found,
        }) => {
            assert_eq!(key, "fc1.weight");
            assert_eq!(expected[0], 32);
            assert_eq!(found[0], 64);
        }
        other => panic!("expected a shape error, got {other:?}"),
    }
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["architecture"]["layers"] = serde_json::json!(4);
    assert!(
        matches!(Model::from_bytes(&v.to_string(), &st), Err(ModelError::MissingTensor(k)) if k == "lstm.weight_ih_l3")
    );
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["architecture"]["classes"] = serde_json::json!(13);
    assert!(matches!(
        Model::from_bytes(&v.to_string(), &st),
        Err(ModelError::Meta(_))
    ));
    assert!(matches!(
        Model::from_bytes(&json, b"not a safetensors file"),
        Err(ModelError::Candle(_))
    ));
    // Bad input sizes are errors, not panics.
    let m = Model::from_bytes(&json, &st).unwrap();
    let a = m.meta().architecture;
    let mut out = vec![0f32; a.classes];
    assert!(m
        .run(
            Backend::Fused,
            &[0.0; 10],
            &[1],
            10,
            &mut out,
            Output::Probs
        )
        .is_err());
    let x = vec![0f32; 10 * a.input_size];
    assert!(m
        .run(Backend::Fused, &x, &[0], 10, &mut out, Output::Probs)
        .is_err());
    assert!(m
        .run(Backend::Fused, &x, &[11], 10, &mut out, Output::Probs)
        .is_err());
    assert!(m
        .run(Backend::Fused, &x, &[10], 10, &mut out, Output::Probs)
        .is_ok());
    assert!(Model::builtin("no-such-model").is_err());
}
