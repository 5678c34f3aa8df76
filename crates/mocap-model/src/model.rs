//! [`Model`]: a trained network and its description, loaded from a folder, from bytes or
//! from the built-in registry.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};

use crate::candle_net::CandleNet;
use crate::error::{ModelError, Result};
use crate::fused::{FusedNet, Output};
use crate::meta::ModelMeta;
use crate::weights::{self, HostWeights};

/// Which implementation of the network to run (`fused` or `candle` in settings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// The fused CPU path ([`FusedNet`]); the default.
    #[default]
    Fused,
    /// candle-nn's stock layers ([`CandleNet`]); the reference. Its matrix products use
    /// candle's own thread count (`RAYON_NUM_THREADS`).
    Candle,
}

/// A trained model: `model.json` plus checked weights.
#[derive(Debug, Clone)]
pub struct Model {
    meta: ModelMeta,
    tensors: HashMap<String, Tensor>,
    fused: FusedNet,
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })
}

impl Model {
    /// Loads a model folder (or the `model.json` inside it): `model.json` plus
    /// `model.safetensors` (f32 or f16), or `model.pt` (a torch `state_dict`) when there is no
    /// safetensors file. Every tensor is checked against `architecture`.
    pub fn load(path: impl AsRef<Path>) -> Result<Model> {
        let path = path.as_ref();
        let dir: PathBuf = if path.is_dir() {
            path.to_path_buf()
        } else {
            path.parent().map(Path::to_path_buf).unwrap_or_default()
        };
        let json_path = if path.is_dir() {
            dir.join("model.json")
        } else {
            path.to_path_buf()
        };
        let json = String::from_utf8_lossy(&read(&json_path)?).into_owned();
        let meta = ModelMeta::from_json(&json)?;
        let st = dir.join("model.safetensors");
        let pt = dir.join("model.pt");
        let raw = if st.is_file() {
            weights::from_safetensors_bytes(&read(&st)?)?
        } else if pt.is_file() {
            weights::from_pth(&pt)?
        } else {
            return Err(ModelError::NoWeights(dir));
        };
        Model::from_tensors(meta, raw)
    }

    /// Loads `model.json` + `model.pt` explicitly (even when a safetensors file exists).
    pub fn load_pth(json_path: impl AsRef<Path>, pt_path: impl AsRef<Path>) -> Result<Model> {
        let json = String::from_utf8_lossy(&read(json_path.as_ref())?).into_owned();
        let meta = ModelMeta::from_json(&json)?;
        Model::from_tensors(meta, weights::from_pth(pt_path.as_ref())?)
    }

    /// A model from the text of `model.json` and the bytes of `model.safetensors`.
    pub fn from_bytes(json: &str, safetensors: &[u8]) -> Result<Model> {
        let meta = ModelMeta::from_json(json)?;
        Model::from_tensors(meta, weights::from_safetensors_bytes(safetensors)?)
    }

    /// A model from parsed metadata and raw tensors (checked and converted to f32 here).
    pub fn from_tensors(meta: ModelMeta, raw: HashMap<String, Tensor>) -> Result<Model> {
        meta.check()?;
        let tensors = weights::check_and_convert(raw, &meta.architecture)?;
        let host = HostWeights::new(&tensors, &meta.architecture)?;
        Ok(Model {
            meta,
            tensors,
            fused: FusedNet::new(host),
        })
    }

    /// The model's description.
    pub fn meta(&self) -> &ModelMeta {
        &self.meta
    }

    /// The checked f32 tensors by torch name.
    pub fn tensors(&self) -> &HashMap<String, Tensor> {
        &self.tensors
    }

    /// The fused CPU network.
    pub fn fused(&self) -> &FusedNet {
        &self.fused
    }

    /// Sets the fused network's block size (sequences per task).
    pub fn set_block(&mut self, block: usize) {
        self.fused = self.fused.clone().with_block(block);
    }

    /// Builds the stock candle network (the reference path).
    pub fn candle(&self) -> Result<CandleNet> {
        CandleNet::new(&self.tensors, &self.meta.architecture)
    }

    /// Runs `backend` on `x` (`[B, t, F]`, zero-padded) with true `lengths`, writing
    /// probabilities or logits `[B, C]` into `out`. The fused path runs on the current rayon
    /// pool (wrap the call in `pool.install` to set the threads).
    pub fn run(
        &self,
        backend: Backend,
        x: &[f32],
        lengths: &[usize],
        t: usize,
        out: &mut [f32],
        what: Output,
    ) -> Result<()> {
        match backend {
            Backend::Fused => self.fused.forward(x, lengths, t, out, what),
            Backend::Candle => {
                let a = &self.meta.architecture;
                let b = lengths.len();
                if x.len() != b * t * a.input_size || out.len() != b * a.classes {
                    return Err(ModelError::Input(format!(
                        "buffers of {} / {} values do not fit {b} sequences of {t} x {}",
                        x.len(),
                        out.len(),
                        a.input_size
                    )));
                }
                let xt = Tensor::from_slice(x, (b, t, a.input_size), &Device::Cpu)?;
                let net = self.candle()?;
                let y = match what {
                    Output::Logits => net.logits(&xt, lengths)?,
                    Output::Probs => net.probs(&xt, lengths)?,
                };
                let v = y.flatten_all()?.to_vec1::<f32>()?;
                out.copy_from_slice(&v);
                Ok(())
            }
        }
    }
}
