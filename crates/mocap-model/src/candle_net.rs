//! The stock candle network (candle-nn `LSTM`, `Linear`, `BatchNorm`): the reference path
//! that the fused network is tested against.

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor, D};
use candle_nn::{
    BatchNorm, BatchNormConfig, LSTMConfig, Linear, Module, ModuleT, VarBuilder, LSTM, RNN,
};

use crate::error::{ModelError, Result};
use crate::meta::Architecture;

/// The network built from candle-nn layers.
#[derive(Debug, Clone)]
pub struct CandleNet {
    arch: Architecture,
    lstms: Vec<LSTM>,
    fc1: Linear,
    bn: BatchNorm,
    fc2: Linear,
}

impl CandleNet {
    /// Builds the layers from checked f32 tensors.
    pub fn new(tensors: &HashMap<String, Tensor>, arch: &Architecture) -> Result<CandleNet> {
        let vb = VarBuilder::from_tensors(tensors.clone(), DType::F32, &Device::Cpu);
        let vl = vb.pp("lstm");
        let mut lstms = Vec::with_capacity(arch.layers);
        for l in 0..arch.layers {
            let cfg = LSTMConfig {
                layer_idx: l,
                ..Default::default()
            };
            let inp = if l == 0 { arch.input_size } else { arch.hidden };
            lstms.push(candle_nn::lstm(inp, arch.hidden, cfg, vl.clone())?);
        }
        let fc1 = candle_nn::linear(arch.hidden, arch.fc, vb.pp("fc1"))?;
        let bn = candle_nn::batch_norm(arch.fc, BatchNormConfig::default(), vb.pp("bn"))?;
        let fc2 = candle_nn::linear(arch.fc, arch.classes, vb.pp("fc2"))?;
        Ok(CandleNet {
            arch: *arch,
            lstms,
            fc1,
            bn,
            fc2,
        })
    }

    /// Logits `[B, C]` for `x` `[B, T, F]` taken at each sequence's last true frame
    /// (`lengths[i]` in `1..=T`).
    pub fn logits(&self, x: &Tensor, lengths: &[usize]) -> Result<Tensor> {
        let (b, t, f) = x.dims3()?;
        if f != self.arch.input_size || b != lengths.len() {
            return Err(ModelError::Input(format!(
                "x is {b}x{t}x{f}, expected {}x{t}x{}",
                lengths.len(),
                self.arch.input_size
            )));
        }
        if let Some(bad) = lengths.iter().find(|&&l| l == 0 || l > t) {
            return Err(ModelError::Input(format!(
                "sequence length {bad} not in 1..={t}"
            )));
        }
        let mut h = x.clone();
        for lstm in &self.lstms {
            let states = lstm.seq(&h)?;
            h = lstm.states_to_tensor(&states)?; // [B, T, H]
        }
        let hd = self.arch.hidden;
        let flat = h.reshape((b * t, hd))?;
        let idx: Vec<u32> = lengths
            .iter()
            .enumerate()
            .map(|(i, &l)| (i * t + l - 1) as u32)
            .collect();
        let idx = Tensor::from_vec(idx, b, &Device::Cpu)?;
        let last = flat.index_select(&idx, 0)?;
        let y = self
            .bn
            .forward_t(&self.fc1.forward(&last)?, false)?
            .relu()?;
        Ok(self.fc2.forward(&y)?)
    }

    /// Softmax probabilities `[B, C]`.
    pub fn probs(&self, x: &Tensor, lengths: &[usize]) -> Result<Tensor> {
        Ok(candle_nn::ops::softmax(
            &self.logits(x, lengths)?,
            D::Minus1,
        )?)
    }
}
