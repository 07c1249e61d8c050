//! Python view of the native policy runtime (`silp_env::NativePolicy`).

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use silp_env::NativePolicy as Inner;

use crate::arrays::{as_f64, rows};
use crate::errors::env_err;

/// A trained actor (the `actor.safetensors` written by `silp-train`) run in Rust, without
/// torch. `act` gives the deterministic action `tanh(mu(s))`, computed in f32 like torch.
///
/// Raises:
///     PolicyNotFoundError (missing file), PolicyFormatError (wrong tensor names, shapes,
///     dtype or metadata; the message names the tensor and the shape expected).
#[pyclass(module = "silp._silp")]
pub struct NativePolicy {
    inner: Inner,
}

#[pymethods]
impl NativePolicy {
    #[new]
    fn new(path: std::path::PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Inner::load(&path).map_err(env_err)?,
        })
    }

    /// Hidden layer sizes.
    #[getter]
    fn hidden(&self) -> Vec<usize> {
        self.inner.hidden().to_vec()
    }

    /// Algorithm the actor was trained with ("sac" or "ddpg").
    #[getter]
    fn algo(&self) -> String {
        self.inner.algo().to_string()
    }

    /// Actions for a (15,) state or an (N, 15) batch: (3,) or (N, 3) float64.
    ///
    /// Raises:
    ///     ShapeError, InvalidInputError (non-finite entry).
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = as_f64(obs, "obs")?;
        let (n, batched, flat) = rows(&a, "obs", silp_kin::STATE_DIM)?;
        let mut out = vec![0.0; 3 * n];
        let inner = &mut self.inner;
        py.detach(|| inner.act_batch(flat, &mut out))
            .map_err(env_err)?;
        if batched {
            let arr = PyArray1::from_vec(py, out).reshape([n, 3])?;
            Ok(arr.into_any())
        } else {
            Ok(PyArray1::from_vec(py, out).into_any())
        }
    }
}
