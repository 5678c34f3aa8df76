//! Reading and checking the weight tensors of a model (safetensors f32/f16, or a torch
//! `state_dict` `.pt`), against the architecture in `model.json`.

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor};

use crate::error::{ModelError, Result};
use crate::meta::Architecture;

/// The tensor names and shapes that `arch` requires (torch `state_dict` keys).
pub fn expected_shapes(arch: &Architecture) -> Vec<(String, Vec<usize>)> {
    let (f, h, fc, c) = (arch.input_size, arch.hidden, arch.fc, arch.classes);
    let mut v = Vec::new();
    for k in 0..arch.layers {
        let inp = if k == 0 { f } else { h };
        v.push((format!("lstm.weight_ih_l{k}"), vec![4 * h, inp]));
        v.push((format!("lstm.weight_hh_l{k}"), vec![4 * h, h]));
        v.push((format!("lstm.bias_ih_l{k}"), vec![4 * h]));
        v.push((format!("lstm.bias_hh_l{k}"), vec![4 * h]));
    }
    v.push(("fc1.weight".into(), vec![fc, h]));
    v.push(("fc1.bias".into(), vec![fc]));
    for n in ["weight", "bias", "running_mean", "running_var"] {
        v.push((format!("bn.{n}"), vec![fc]));
    }
    v.push(("fc2.weight".into(), vec![c, fc]));
    v.push(("fc2.bias".into(), vec![c]));
    v
}

/// Checks that every tensor `arch` needs is present with the right shape, converts them to
/// f32 and drops the others (e.g. `bn.num_batches_tracked`). Rejects NaN/inf weights.
pub fn check_and_convert(
    raw: HashMap<String, Tensor>,
    arch: &Architecture,
) -> Result<HashMap<String, Tensor>> {
    let mut out = HashMap::new();
    let mut raw = raw;
    for (key, shape) in expected_shapes(arch) {
        let t = raw
            .remove(&key)
            .ok_or_else(|| ModelError::MissingTensor(key.clone()))?;
        if t.dims() != shape.as_slice() {
            return Err(ModelError::Shape {
                key,
                expected: shape,
                found: t.dims().to_vec(),
            });
        }
        let t = t.to_dtype(DType::F32)?;
        let vals = t.flatten_all()?.to_vec1::<f32>()?;
        if vals.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::NonFinite(key));
        }
        out.insert(key, t);
    }
    Ok(out)
}

/// Decodes a safetensors buffer (f32 or f16 tensors).
pub fn from_safetensors_bytes(bytes: &[u8]) -> Result<HashMap<String, Tensor>> {
    Ok(candle_core::safetensors::load_buffer(bytes, &Device::Cpu)?)
}

/// Reads a torch `state_dict` saved with `torch.save` (zip format).
pub fn from_pth(path: &std::path::Path) -> Result<HashMap<String, Tensor>> {
    Ok(candle_core::pickle::read_all(path)?.into_iter().collect())
}

/// Host copies of the weights arranged for the fused CPU network.
///
/// Matrices are stored transposed (input dimension first, row-major) so that they serve
/// directly as the right-hand side of `x @ W^T`; the two LSTM biases are summed and the
/// eval-mode BatchNorm is folded into `fc1`.
#[derive(Debug, Clone)]
pub struct HostWeights {
    /// Network sizes.
    pub arch: Architecture,
    /// Per layer: `W_ih^T`, in x 4H.
    pub w_ih_t: Vec<Vec<f32>>,
    /// Per layer: `W_hh^T`, H x 4H.
    pub w_hh_t: Vec<Vec<f32>>,
    /// Per layer: `b_ih + b_hh`, 4H.
    pub bias: Vec<Vec<f32>>,
    /// `fc1` with BatchNorm folded in, transposed: H x FC.
    pub fc1_t: Vec<f32>,
    /// Folded `fc1` bias, FC.
    pub fc1_b: Vec<f32>,
    /// `fc2^T`: FC x C.
    pub fc2_t: Vec<f32>,
    /// `fc2` bias, C.
    pub fc2_b: Vec<f32>,
}

/// BatchNorm1d epsilon (torch default).
pub const BN_EPS: f64 = 1e-5;

fn vec1(ts: &HashMap<String, Tensor>, key: &str) -> Result<Vec<f32>> {
    let t = ts
        .get(key)
        .ok_or_else(|| ModelError::MissingTensor(key.to_string()))?;
    Ok(t.flatten_all()?.to_vec1::<f32>()?)
}

fn transposed(ts: &HashMap<String, Tensor>, key: &str) -> Result<Vec<f32>> {
    let t = ts
        .get(key)
        .ok_or_else(|| ModelError::MissingTensor(key.to_string()))?;
    Ok(t.t()?.contiguous()?.flatten_all()?.to_vec1::<f32>()?)
}

impl HostWeights {
    /// Builds the host layout from checked f32 tensors (see [`check_and_convert`]).
    pub fn new(ts: &HashMap<String, Tensor>, arch: &Architecture) -> Result<HostWeights> {
        let mut w_ih_t = Vec::new();
        let mut w_hh_t = Vec::new();
        let mut bias = Vec::new();
        for k in 0..arch.layers {
            w_ih_t.push(transposed(ts, &format!("lstm.weight_ih_l{k}"))?);
            w_hh_t.push(transposed(ts, &format!("lstm.weight_hh_l{k}"))?);
            let bi = vec1(ts, &format!("lstm.bias_ih_l{k}"))?;
            let bh = vec1(ts, &format!("lstm.bias_hh_l{k}"))?;
            bias.push(bi.iter().zip(&bh).map(|(a, b)| a + b).collect());
        }
        let (h, fc) = (arch.hidden, arch.fc);
        let w1 = vec1(ts, "fc1.weight")?; // fc x h
        let b1 = vec1(ts, "fc1.bias")?;
        let gamma = vec1(ts, "bn.weight")?;
        let beta = vec1(ts, "bn.bias")?;
        let mean = vec1(ts, "bn.running_mean")?;
        let var = vec1(ts, "bn.running_var")?;
        let mut fc1_t = vec![0f32; h * fc];
        let mut fc1_b = vec![0f32; fc];
        for j in 0..fc {
            let s = gamma[j] as f64 / (var[j] as f64 + BN_EPS).sqrt();
            for i in 0..h {
                fc1_t[i * fc + j] = (w1[j * h + i] as f64 * s) as f32;
            }
            fc1_b[j] = ((b1[j] as f64 - mean[j] as f64) * s + beta[j] as f64) as f32;
        }
        Ok(HostWeights {
            arch: *arch,
            w_ih_t,
            w_hh_t,
            bias,
            fc1_t,
            fc1_b,
            fc2_t: transposed(ts, "fc2.weight")?,
            fc2_b: vec1(ts, "fc2.bias")?,
        })
    }
}
