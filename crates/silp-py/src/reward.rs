//! The paper's reward and success test over batches, for relabelling in Python (HER, the
//! gymnasium `compute_reward`, stay rows): one implementation, `silp_env::RewardConfig`.

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::arrays::{as_f64, check_finite, rows};
use crate::errors::{env_err, silp_err};

fn config(success_radius: Option<f64>) -> PyResult<silp_env::RewardConfig> {
    let cfg = silp_env::RewardConfig {
        success_radius: success_radius.unwrap_or(silp_env::DEFAULT_SUCCESS_RADIUS),
        ..Default::default()
    };
    cfg.validate().map_err(env_err)?;
    Ok(cfg)
}

/// `achieved` and `desired` read as finite (N, 3) (or (3,)) point arrays of the same length.
struct Points<'py> {
    achieved: PyReadonlyArrayDyn<'py, f64>,
    desired: PyReadonlyArrayDyn<'py, f64>,
}

impl<'py> Points<'py> {
    fn read(achieved: &Bound<'py, PyAny>, desired: &Bound<'py, PyAny>) -> PyResult<Self> {
        let p = Self {
            achieved: as_f64(achieved, "achieved")?,
            desired: as_f64(desired, "desired")?,
        };
        let (na, _, sa) = rows(&p.achieved, "achieved", 3)?;
        let (nd, _, sd) = rows(&p.desired, "desired", 3)?;
        check_finite("achieved", sa, 3)?;
        check_finite("desired", sd, 3)?;
        if na != nd {
            return Err(silp_err(
                "ShapeError",
                format!("achieved has {na} points but desired has {nd}"),
            ));
        }
        Ok(p)
    }

    /// (N, achieved, desired), flat (shapes checked by [`Self::read`]).
    fn slices(&self) -> PyResult<(usize, &[f64], &[f64])> {
        let (n, _, a) = rows(&self.achieved, "achieved", 3)?;
        let (_, _, d) = rows(&self.desired, "desired", 3)?;
        Ok((n, a, d))
    }
}

/// `r(s, a, s')` of the paper (Sec. III-B) for N transitions, as `Env.step` computes it:
/// −10 where `collided`, +1 where `|achieved − desired| < success_radius`, else the negative
/// distance. A distance beyond f64's range raises `NonFiniteError`.
///
/// Args:
///     achieved: (N, 3) TCP positions after the steps.
///     desired: (N, 3) goals.
///     collided: (N,) bool, or None for no collisions.
///     success_radius: goal tolerance (m; default DEFAULT_SUCCESS_RADIUS).
///
/// Returns: (N,) float64 rewards.
#[pyfunction]
#[pyo3(signature = (achieved, desired, collided=None, success_radius=None))]
pub fn reward_batch<'py>(
    py: Python<'py>,
    achieved: &Bound<'py, PyAny>,
    desired: &Bound<'py, PyAny>,
    collided: Option<PyReadonlyArray1<'py, bool>>,
    success_radius: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let cfg = config(success_radius)?;
    let points = Points::read(achieved, desired)?;
    let (n, a, d) = points.slices()?;
    let hit: Option<&[bool]> = match &collided {
        None => None,
        Some(c) => {
            if c.len() != n {
                return Err(silp_err(
                    "ShapeError",
                    format!("collided must have shape ({n},), got {:?}", c.shape()),
                ));
            }
            Some(
                c.as_slice()
                    .map_err(|e| silp_err("ShapeError", format!("collided: {e}")))?,
            )
        }
    };
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let c = hit.is_some_and(|h| h[i]);
        let r = cfg.reward(&a[3 * i..3 * i + 3], &d[3 * i..3 * i + 3], c);
        if !r.is_finite() {
            return Err(silp_err(
                "NonFiniteError",
                format!("the distance from achieved[{i}] to desired[{i}] overflows"),
            ));
        }
        out.push(r);
    }
    Ok(PyArray1::from_vec(py, out))
}

/// Whether each achieved point is within `success_radius` of its goal (the env's success
/// test, `RewardConfig::is_success`).
///
/// Args:
///     achieved: (N, 3) TCP positions.
///     desired: (N, 3) goals.
///     success_radius: goal tolerance (m; default DEFAULT_SUCCESS_RADIUS).
///
/// Returns: (N,) bool.
#[pyfunction]
#[pyo3(signature = (achieved, desired, success_radius=None))]
pub fn success_batch<'py>(
    py: Python<'py>,
    achieved: &Bound<'py, PyAny>,
    desired: &Bound<'py, PyAny>,
    success_radius: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    let cfg = config(success_radius)?;
    let points = Points::read(achieved, desired)?;
    let (n, a, d) = points.slices()?;
    let out: Vec<bool> = (0..n)
        .map(|i| cfg.is_success(&a[3 * i..3 * i + 3], &d[3 * i..3 * i + 3]))
        .collect();
    Ok(PyArray1::from_vec(py, out))
}
