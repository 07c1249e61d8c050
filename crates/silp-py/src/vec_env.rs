//! Python view of `silp_env::VecEnv`: batched stepping into numpy buffers, GIL released.

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadwriteArray1, PyReadwriteArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyList;
use silp_env::StepBuffers;
use silp_kin::STATE_DIM;

use crate::arrays::{as_f64, rows};
use crate::env::{episode_dict, filter_dict, parse_episode, stats_dict};
use crate::env_config::PyEnvConfig;
use crate::errors::{env_err, shape_err, silp_err};

/// N environments stepped in one call with same-step auto-reset.
///
/// `step` writes into buffers owned by this object and returns them: they are
/// overwritten by the next `step`/`reset`, so copy what you keep. `step_into` writes into
/// buffers you own instead.
#[pyclass(module = "silp._silp")]
pub struct VecEnv {
    inner: silp_env::VecEnv,
    obs: Py<PyArray2<f64>>,
    reward: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    collided: Py<PyArray1<bool>>,
    final_obs: Py<PyArray2<f64>>,
}

fn rw_2<'a, 'py>(
    a: &'a mut PyReadwriteArray2<'py, f64>,
    what: &str,
    n: usize,
) -> PyResult<&'a mut [f64]> {
    if a.shape() != [n, STATE_DIM] {
        return Err(shape_err(what, &format!("({n}, {STATE_DIM})"), a.shape()));
    }
    a.as_slice_mut()
        .map_err(|e| silp_err("ShapeError", format!("{what}: {e}")))
}

fn rw_1<'a, 'py, T: numpy::Element>(
    a: &'a mut PyReadwriteArray1<'py, T>,
    what: &str,
    n: usize,
) -> PyResult<&'a mut [T]> {
    if a.shape() != [n] {
        return Err(shape_err(what, &format!("({n},)"), a.shape()));
    }
    a.as_slice_mut()
        .map_err(|e| silp_err("ShapeError", format!("{what}: {e}")))
}

impl VecEnv {
    #[allow(clippy::too_many_arguments)]
    fn step_buffers(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        obs: &Bound<'_, PyArray2<f64>>,
        reward: &Bound<'_, PyArray1<f64>>,
        terminated: &Bound<'_, PyArray1<bool>>,
        truncated: &Bound<'_, PyArray1<bool>>,
        collided: &Bound<'_, PyArray1<bool>>,
        final_obs: &Bound<'_, PyArray2<f64>>,
    ) -> PyResult<()> {
        let n = self.inner.len();
        let a = as_f64(actions, "actions")?;
        let (m, batched, acts) = rows(&a, "actions", 3)?;
        if m != n || !batched {
            return Err(shape_err("actions", &format!("({n}, 3)"), a.shape()));
        }
        let (mut o, mut r) = (obs.try_readwrite()?, reward.try_readwrite()?);
        let (mut te, mut tr, mut co) = (
            terminated.try_readwrite()?,
            truncated.try_readwrite()?,
            collided.try_readwrite()?,
        );
        let mut fo = final_obs.try_readwrite()?;
        let buffers = StepBuffers {
            obs: rw_2(&mut o, "obs", n)?,
            reward: rw_1(&mut r, "reward", n)?,
            terminated: rw_1(&mut te, "terminated", n)?,
            truncated: rw_1(&mut tr, "truncated", n)?,
            collided: rw_1(&mut co, "collided", n)?,
            final_obs: rw_2(&mut fo, "final_obs", n)?,
        };
        let inner = &mut self.inner;
        py.detach(|| inner.step_into(acts, buffers))
            .map_err(env_err)
    }
}

#[pymethods]
impl VecEnv {
    /// Creates `num_envs` environments; env i is seeded with split_seed(seed, i).
    ///
    /// Args: as `Env`, plus `num_envs` (>= 1).
    #[new]
    #[pyo3(signature = (task=None, num_envs=1, seed=0, *, config=None, **settings))]
    fn new(
        py: Python<'_>,
        task: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::ints::num_envs)] num_envs: usize,
        #[pyo3(from_py_with = crate::ints::seed)] seed: u64,
        config: Option<&Bound<'_, PyEnvConfig>>,
        settings: Option<&Bound<'_, pyo3::types::PyDict>>,
    ) -> PyResult<Self> {
        let cfg = crate::env_config::resolve(py, task, config, settings)?;
        let inner = silp_env::VecEnv::new(cfg, num_envs, seed).map_err(env_err)?;
        let n = num_envs;
        Ok(Self {
            inner,
            obs: PyArray2::zeros(py, [n, STATE_DIM], false).unbind(),
            reward: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; n]).unbind(),
            collided: PyArray1::from_vec(py, vec![false; n]).unbind(),
            final_obs: PyArray2::zeros(py, [n, STATE_DIM], false).unbind(),
        })
    }

    /// Safety filter counts summed over the envs: dict(steps, projected, relaxed, backtracked).
    fn filter_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let mut t = silp_env::FilterStats::default();
        for e in self.inner.envs() {
            let f = e.filter_stats();
            t.steps += f.steps;
            t.projected += f.projected;
            t.relaxed += f.relaxed;
            t.backtracked += f.backtracked;
        }
        filter_dict(py, &t)
    }

    /// Number of environments.
    /// The (num_envs, 3) actions the last step executed (a copy): the clipped commanded
    /// ones, or the random ones of recovery steps after a collision.
    fn executed_actions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.len();
        PyArray1::from_slice(py, self.inner.executed_actions()).reshape([n, 3])
    }

    /// The collision handling's name ("store", "skip", "terminate" or "in-step").
    #[getter]
    fn collision_handling(&self) -> &'static str {
        self.inner.envs()[0].config().collision_handling.name()
    }

    /// (num_envs,) bool: whether each env's row of `actions` (num_envs, 3) would move its
    /// arm without a collision from where it is now (the paper's "valid actions" of random
    /// exploration). Changes no env.
    ///
    /// Raises:
    ///     ShapeError, NonFiniteError, EpisodeOverError.
    fn valid_actions<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let n = self.inner.len();
        let a = as_f64(actions, "actions")?;
        let (m, batched, acts) = rows(&a, "actions", 3)?;
        if m != n || !batched {
            return Err(shape_err("actions", &format!("({n}, 3)"), a.shape()));
        }
        let mut valid = vec![false; n];
        let inner = &self.inner;
        py.detach(|| inner.valid_motions(acts, &mut valid))
            .map_err(env_err)?;
        Ok(PyArray1::from_vec(py, valid))
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// Episode limit T.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.inner.envs()[0].config().max_steps
    }

    /// Goal tolerance err (m).
    #[getter]
    fn success_radius(&self) -> f64 {
        self.inner.envs()[0].config().reward.success_radius
    }

    /// The settings every env of the batch shares.
    #[getter]
    fn config(&self) -> PyEnvConfig {
        PyEnvConfig {
            inner: self.inner.envs()[0].config().clone(),
        }
    }

    /// Resets every env; returns the (N, 15) observation buffer.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::ints::opt_seed)] seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let obs = self.obs.bind(py).clone();
        {
            let mut o = obs.try_readwrite()?;
            let n = self.inner.len();
            let s = rw_2(&mut o, "obs", n)?;
            let inner = &mut self.inner;
            py.detach(|| inner.reset(seed, s)).map_err(env_err)?;
        }
        Ok(obs)
    }

    /// Resets env i with `seeds[i]` itself (not split): env i then plays the episode, and
    /// the random stream, of `Env.reset(seeds[i])`. Returns the (N, 15) observation buffer.
    ///
    /// Raises:
    ///     ShapeError when `len(seeds) != num_envs`.
    fn reset_seeds<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::ints::seeds)] seeds: Vec<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.len();
        if seeds.len() != n {
            return Err(shape_err("seeds", &format!("({n},)"), &[seeds.len()]));
        }
        let obs = self.obs.bind(py).clone();
        {
            let mut o = obs.try_readwrite()?;
            let s = rw_2(&mut o, "obs", n)?;
            let inner = &mut self.inner;
            py.detach(|| inner.reset_seeds(&seeds, s))
                .map_err(env_err)?;
        }
        Ok(obs)
    }

    /// Starts env `index` at a given episode; returns its (15,) state.
    fn reset_to<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::ints::env_index)] index: usize,
        start_joints: &Bound<'py, PyAny>,
        obstacle: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.inner.len();
        if index >= n {
            return Err(silp_err(
                "InvalidInputError",
                format!("index {index} out of range for {n} envs"),
            ));
        }
        let ep = parse_episode(start_joints, obstacle, goal)?;
        let env = &mut self.inner.envs_mut()[index];
        env.reset_to(ep).map_err(env_err)?;
        let o = env.observation();
        let obs = self.obs.bind(py);
        obs.try_readwrite()?
            .as_slice_mut()
            .map_err(|e| silp_err("ShapeError", e.to_string()))?
            [index * STATE_DIM..(index + 1) * STATE_DIM]
            .copy_from_slice(&o);
        Ok(PyArray1::from_slice(py, &o))
    }

    /// Steps all envs with (N, 3) actions; returns the object's own buffers
    /// `(obs (N,15), reward (N,), terminated (N,), truncated (N,), collided (N,), final_obs (N,15))`.
    /// `final_obs` rows are valid where terminated or truncated.
    ///
    /// Raises:
    ///     ShapeError, NonFiniteError (naming the env), EpisodeOverError. No env moves on error.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let (o, r) = (self.obs.bind(py).clone(), self.reward.bind(py).clone());
        let (te, tr, co) = (
            self.terminated.bind(py).clone(),
            self.truncated.bind(py).clone(),
            self.collided.bind(py).clone(),
        );
        let fo = self.final_obs.bind(py).clone();
        self.step_buffers(py, actions, &o, &r, &te, &tr, &co, &fo)?;
        Ok((o, r, te, tr, co, fo))
    }

    /// Like `step`, but writes into caller-owned contiguous arrays of the same shapes
    /// (float64 obs/reward/final_obs, bool flags).
    #[allow(clippy::too_many_arguments)]
    fn step_into(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        obs: &Bound<'_, PyArray2<f64>>,
        reward: &Bound<'_, PyArray1<f64>>,
        terminated: &Bound<'_, PyArray1<bool>>,
        truncated: &Bound<'_, PyArray1<bool>>,
        collided: &Bound<'_, PyArray1<bool>>,
        final_obs: &Bound<'_, PyArray2<f64>>,
    ) -> PyResult<()> {
        self.step_buffers(
            py, actions, obs, reward, terminated, truncated, collided, final_obs,
        )
    }

    /// Current episode of every env, as a list of dicts.
    fn episodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items: PyResult<Vec<_>> = self
            .inner
            .envs()
            .iter()
            .map(|e| {
                e.episode()
                    .map(|ep| episode_dict(py, ep).map(|d| d.into_any()))
                    .transpose()
                    .map(|o| o.unwrap_or_else(|| py.None().into_bound(py)))
            })
            .collect();
        PyList::new(py, items?)
    }

    /// Steps taken in the current episode of every env, (N,) uint32.
    fn elapsed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_vec(py, self.inner.envs().iter().map(|e| e.elapsed()).collect())
    }

    /// Sampler counts summed over the envs.
    fn sampler_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let mut s = silp_env::SamplerStats::default();
        for e in self.inner.envs() {
            let t = e.sampler_stats();
            s.draws += t.draws;
            s.accepted += t.accepted;
            s.order_rejected += t.order_rejected;
            s.start_unreachable += t.start_unreachable;
            s.start_colliding += t.start_colliding;
            s.goal_unreachable += t.goal_unreachable;
            s.goal_colliding += t.goal_colliding;
            s.start_at_goal += t.start_at_goal;
        }
        stats_dict(py, &s)
    }
}
