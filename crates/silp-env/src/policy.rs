//! The native policy runtime: runs the actor that `silp-train` exports
//! (`actor.safetensors`) in Rust, with no Python or torch.
//!
//! The file holds the torch `state_dict` of `trainer.networks.Actor` in f32:
//! `body.{0,2,4,..}.{weight,bias}` (Linear layers with ReLU after each) and
//! `mu.{weight,bias}`; SAC actors also carry `log_std.*`, which the deterministic action
//! does not use. The metadata (JSON values) must hold `hidden` (the hidden sizes) and
//! `algo`; `obs_dim`/`act_dim` default to 15/3. The action is `tanh(mu(body(s)))`, the
//! deterministic action the trainer evaluates and exports, computed in f32 like torch.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safetensors::{Dtype, SafeTensors};

use crate::dense::{padded, Dense};
use crate::error::{EnvError, Result};

/// A loaded actor.
#[derive(Clone, Debug)]
pub struct NativePolicy {
    layers: Vec<Dense>,
    hidden: Vec<usize>,
    algo: String,
    obs_dim: usize,
    act_dim: usize,
    origin: String,
    buf: [Vec<f32>; 2],
}

fn format_err(path: &str, tensor: Option<&str>, reason: String) -> EnvError {
    EnvError::PolicyFormat {
        path: path.to_string(),
        tensor: tensor.map(str::to_string),
        reason,
    }
}

fn meta_usize_list(path: &str, meta: &HashMap<String, String>, key: &str) -> Result<Vec<usize>> {
    let raw = meta.get(key).ok_or_else(|| {
        format_err(
            path,
            None,
            format!("metadata has no '{key}' (not written by silp-train?)"),
        )
    })?;
    serde_json::from_str::<Vec<usize>>(raw).map_err(|e| {
        format_err(
            path,
            None,
            format!("metadata '{key}' = {raw:?} is not a list of sizes: {e}"),
        )
    })
}

fn meta_usize(
    path: &str,
    meta: &HashMap<String, String>,
    key: &str,
    default: usize,
) -> Result<usize> {
    match meta.get(key) {
        None => Ok(default),
        Some(raw) => serde_json::from_str::<usize>(raw).map_err(|e| {
            format_err(
                path,
                None,
                format!("metadata '{key}' = {raw:?} is not a size: {e}"),
            )
        }),
    }
}

impl NativePolicy {
    /// Loads `actor.safetensors`. Errors: [`EnvError::PolicyNotFound`] if the file cannot
    /// be read, [`EnvError::PolicyFormat`] naming the tensor and the shape expected when
    /// the contents do not match the actor the metadata declares.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| EnvError::PolicyNotFound {
            path: PathBuf::from(path),
            message: e.to_string(),
        })?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// Parses an actor from the bytes of a safetensors file; `origin` names it in errors.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self> {
        let (_, header) = SafeTensors::read_metadata(bytes)
            .map_err(|e| format_err(origin, None, format!("not a safetensors file: {e}")))?;
        let st = SafeTensors::deserialize(bytes)
            .map_err(|e| format_err(origin, None, format!("not a safetensors file: {e}")))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let hidden = meta_usize_list(origin, &meta, "hidden")?;
        if hidden.is_empty() || hidden.contains(&0) {
            return Err(format_err(
                origin,
                None,
                format!("metadata 'hidden' = {hidden:?} must be non-empty sizes >= 1"),
            ));
        }
        let algo = match meta.get("algo") {
            Some(raw) => serde_json::from_str::<String>(raw)
                .map_err(|e| format_err(origin, None, format!("metadata 'algo' = {raw:?}: {e}")))?,
            None => {
                return Err(format_err(
                    origin,
                    None,
                    "metadata has no 'algo' (not written by silp-train?)".into(),
                ))
            }
        };
        let obs_dim = meta_usize(origin, &meta, "obs_dim", 15)?;
        let act_dim = meta_usize(origin, &meta, "act_dim", 3)?;
        if obs_dim != silp_kin::STATE_DIM || act_dim != 3 {
            return Err(format_err(
                origin,
                None,
                format!("obs_dim {obs_dim} / act_dim {act_dim}; this env needs 15 / 3"),
            ));
        }
        let mut names: Vec<(String, usize, usize)> = Vec::new();
        let mut prev = obs_dim;
        for (i, &h) in hidden.iter().enumerate() {
            names.push((format!("body.{}", 2 * i), h, prev));
            prev = h;
        }
        names.push(("mu".into(), act_dim, prev));
        let mut expected: Vec<String> = Vec::new();
        let mut layers = Vec::new();
        for (name, out, inp) in &names {
            let w = read_f32(&st, origin, &format!("{name}.weight"), &[*out, *inp])?;
            let b = read_f32(&st, origin, &format!("{name}.bias"), &[*out])?;
            layers.push(Dense::new(*inp, *out, &w, &b));
            expected.push(format!("{name}.weight"));
            expected.push(format!("{name}.bias"));
        }
        if algo == "sac" {
            for (suffix, shape) in [("weight", vec![act_dim, prev]), ("bias", vec![act_dim])] {
                let name = format!("log_std.{suffix}");
                read_f32(&st, origin, &name, &shape)?;
                expected.push(name);
            }
        }
        let mut extra: Vec<&str> = st
            .names()
            .into_iter()
            .filter(|n| !expected.iter().any(|e| e == n))
            .collect();
        if !extra.is_empty() {
            extra.sort();
            return Err(format_err(origin, Some(extra[0]), format!(
                "unexpected tensors {extra:?} for a {algo} actor with hidden {hidden:?} (expected exactly {expected:?})"
            )));
        }
        let width = padded(*hidden.iter().chain([&obs_dim]).max().unwrap_or(&obs_dim));
        Ok(Self {
            layers,
            hidden,
            algo,
            obs_dim,
            act_dim,
            origin: origin.to_string(),
            buf: [vec![0.0; width], vec![0.0; width]],
        })
    }

    /// Hidden layer sizes.
    pub fn hidden(&self) -> &[usize] {
        &self.hidden
    }
    /// The algorithm the actor was trained with (`sac` or `ddpg`).
    pub fn algo(&self) -> &str {
        &self.algo
    }
    /// The file or label it was loaded from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The deterministic action for one 15-d state. Errors on a wrong length or a
    /// non-finite entry.
    pub fn act(&mut self, obs: &[f64]) -> Result<[f64; 3]> {
        if obs.len() != self.obs_dim {
            return Err(EnvError::WrongLength {
                what: "policy observation",
                expected: self.obs_dim,
                got: obs.len(),
            });
        }
        if let Some(i) = obs.iter().position(|v| !v.is_finite()) {
            return Err(EnvError::InvalidState {
                reason: format!("policy observation has non-finite entry [{i}] = {}", obs[i]),
            });
        }
        Ok(self.act_unchecked(obs))
    }

    /// [`Self::act`] without the input checks (the caller guarantees 15 finite values).
    pub fn act_unchecked(&mut self, obs: &[f64]) -> [f64; 3] {
        let [a, b] = &mut self.buf;
        let n_in = padded(self.obs_dim);
        for (dst, src) in a[..n_in]
            .iter_mut()
            .zip(obs.iter().map(|&v| v as f32).chain(std::iter::repeat(0.0)))
        {
            *dst = src;
        }
        let last = self.layers.len() - 1;
        let (mut x, mut y) = (a, b);
        for (i, layer) in self.layers.iter().enumerate() {
            layer.forward(x, y, i < last);
            let end = padded(layer.outputs).min(y.len());
            y[layer.outputs..end].fill(0.0);
            std::mem::swap(&mut x, &mut y);
        }
        debug_assert_eq!(self.act_dim, 3);
        [
            f64::from(x[0].tanh()),
            f64::from(x[1].tanh()),
            f64::from(x[2].tanh()),
        ]
    }

    /// Actions for `n` states in a row-major `(n, 15)` slice, into `out` `(n, 3)`.
    pub fn act_batch(&mut self, obs: &[f64], out: &mut [f64]) -> Result<()> {
        if obs.len() % self.obs_dim != 0 || out.len() != obs.len() / self.obs_dim * 3 {
            return Err(EnvError::WrongLength {
                what: "policy batch output",
                expected: obs.len() / self.obs_dim * 3,
                got: out.len(),
            });
        }
        for (o, a) in obs.chunks_exact(self.obs_dim).zip(out.chunks_exact_mut(3)) {
            a.copy_from_slice(&self.act(o)?);
        }
        Ok(())
    }
}

/// Reads tensor `name`, checking dtype F32 and `shape`.
fn read_f32(st: &SafeTensors<'_>, origin: &str, name: &str, shape: &[usize]) -> Result<Vec<f32>> {
    let t = st.tensor(name).map_err(|_| {
        format_err(
            origin,
            Some(name),
            format!("missing tensor '{name}' (expected shape {shape:?}, f32)"),
        )
    })?;
    if t.dtype() != Dtype::F32 {
        return Err(format_err(
            origin,
            Some(name),
            format!("tensor '{name}' has dtype {:?}, expected F32", t.dtype()),
        ));
    }
    if t.shape() != shape {
        return Err(format_err(
            origin,
            Some(name),
            format!(
                "tensor '{name}' has shape {:?}, expected {shape:?}",
                t.shape()
            ),
        ));
    }
    let v: Vec<f32> = t
        .data()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(format_err(
            origin,
            Some(name),
            format!("tensor '{name}' has a non-finite entry at flat index {i}"),
        ));
    }
    Ok(v)
}
