//! Python view of `silp-env`: the single `Env` and the parsing of tasks and episodes.

use numpy::{PyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use silp_env::{Aabb, Episode, FilterStats, ReachEnv, TaskId};
use silp_kin::STATE_DIM;

use crate::arrays::{as_f64, check_finite, rows};
use crate::env_config::{self, PyEnvConfig};
use crate::errors::{env_err, shape_err, silp_err};
use crate::kin::Robot;

/// Parses a task given as 1/2/3 or "task1".."task3".
pub fn parse_task(task: &Bound<'_, PyAny>) -> PyResult<TaskId> {
    if let Ok(n) = task.extract::<i64>() {
        return TaskId::from_number(n).map_err(env_err);
    }
    if let Ok(s) = task.extract::<String>() {
        return s.parse().map_err(env_err);
    }
    Err(silp_err(
        "UnknownNameError",
        format!(
            "task must be 1, 2, 3 or one of {}, got {task}",
            silp_env::TASK_NAMES
        ),
    ))
}

/// Parses `(start_joints, obstacle, goal)` into an [`Episode`].
pub fn parse_episode(
    start_joints: &Bound<'_, PyAny>,
    obstacle: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
) -> PyResult<Episode> {
    let (j, o, g) = (
        as_f64(start_joints, "start_joints")?,
        as_f64(obstacle, "obstacle")?,
        as_f64(goal, "goal")?,
    );
    let (jn, jb, js) = rows(&j, "start_joints", 3)?;
    let (on, ob, os) = rows(&o, "obstacle", 6)?;
    let (gn, gb, gs) = rows(&g, "goal", 3)?;
    if jb || ob || gb || jn != 1 || on != 1 || gn != 1 {
        return Err(shape_err(
            "start_joints/obstacle/goal",
            "(3,), (6,), (3,)",
            &[jn, on, gn],
        ));
    }
    check_finite("start_joints", js, 3)?;
    check_finite("obstacle", os, 6)?;
    check_finite("goal", gs, 3)?;
    let obstacle = Aabb::from_paper(os);
    if (0..3).any(|k| obstacle.min[k] > obstacle.max[k]) {
        return Err(silp_err(
            "InvalidInputError",
            format!("obstacle {os:?} needs xmin<=xmax, ymin<=ymax, zmin<=zmax"),
        ));
    }
    Ok(Episode {
        start_joints: [js[0], js[1], js[2]],
        start_ee: [0.0; 3],
        obstacle,
        goal: [gs[0], gs[1], gs[2]],
    })
}

/// Safety filter counts as a dict.
pub fn filter_dict<'py>(py: Python<'py>, f: &FilterStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("steps", f.steps)?;
    d.set_item("projected", f.projected)?;
    d.set_item("relaxed", f.relaxed)?;
    d.set_item("backtracked", f.backtracked)?;
    Ok(d)
}

/// Episode as a dict of arrays.
pub fn episode_dict<'py>(py: Python<'py>, ep: &Episode) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("start_joints", PyArray1::from_slice(py, &ep.start_joints))?;
    d.set_item("start_ee", PyArray1::from_slice(py, &ep.start_ee))?;
    d.set_item(
        "obstacle",
        PyArray1::from_slice(py, &ep.obstacle.to_paper()),
    )?;
    d.set_item("goal", PyArray1::from_slice(py, &ep.goal))?;
    Ok(d)
}

/// One reaching environment (the paper's MDP). See `silp.SilpReachEnv` for the gymnasium API.
#[pyclass(module = "silp._silp")]
pub struct Env {
    inner: ReachEnv,
    last_action: Option<[f64; 3]>,
}

#[pymethods]
impl Env {
    /// Creates the environment; call `reset` before `step`.
    ///
    /// Args:
    ///     task: as for `EnvConfig` (default 2).
    ///     seed: seed of the env's random stream (episodes and recovery actions).
    ///     config: an `EnvConfig`; or instead the same keywords (max_steps, success_radius,
    ///         action_mode, tool_length, urdf, recovery_tries, scenario, safety_filter,
    ///         safety_margin, workspace_exit, collision_handling), as for `EnvConfig`.
    ///
    /// Raises:
    ///     UnknownNameError, InvalidConfigError, UrdfError, UrdfNotFoundError; TypeError
    ///     for an unknown keyword.
    #[new]
    #[pyo3(signature = (task=None, seed=0, *, config=None, **settings))]
    fn new(
        py: Python<'_>,
        task: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::ints::seed)] seed: u64,
        config: Option<&Bound<'_, PyEnvConfig>>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let cfg = env_config::resolve(py, task, config, settings)?;
        Ok(Self {
            inner: ReachEnv::new(cfg, seed).map_err(env_err)?,
            last_action: None,
        })
    }

    /// The env's settings.
    #[getter]
    fn config(&self) -> PyEnvConfig {
        PyEnvConfig {
            inner: self.inner.config().clone(),
        }
    }

    /// Starts a new episode; returns the (15,) state. `seed` reseeds the stream first.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::ints::opt_seed)] seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.inner.reset(seed).map_err(env_err)?;
        Ok(PyArray1::from_slice(py, &self.inner.observation()))
    }

    /// Starts the given episode (start joints (3,), obstacle (6,) as (xmin,xmax,ymin,ymax,zmin,zmax), goal (3,)).
    ///
    /// Raises:
    ///     JointLimitError, InvalidInputError (colliding start, start outside the workspace).
    fn reset_to<'py>(
        &mut self,
        py: Python<'py>,
        start_joints: &Bound<'py, PyAny>,
        obstacle: &Bound<'py, PyAny>,
        goal: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let ep = parse_episode(start_joints, obstacle, goal)?;
        self.inner.reset_to(ep).map_err(env_err)?;
        Ok(PyArray1::from_slice(py, &self.inner.observation()))
    }

    /// Takes one step.
    ///
    /// Returns:
    ///     (state (15,), reward, terminated, truncated, collided, success, clipped).
    ///
    /// Raises:
    ///     NonFiniteError, ShapeError, EpisodeOverError.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool, bool, bool, bool, bool)> {
        let a = as_f64(action, "action")?;
        let s = a
            .as_slice()
            .map_err(|e| silp_err("ShapeError", format!("action: {e}")))?;
        if a.ndim() != 1 {
            return Err(shape_err("action", "(3,)", a.shape()));
        }
        let info = self.inner.step(s).map_err(env_err)?;
        self.last_action = Some(info.action);
        let mut o = [0.0; STATE_DIM];
        self.inner.observe(&mut o);
        Ok((
            PyArray1::from_slice(py, &o),
            info.reward,
            info.terminated,
            info.truncated,
            info.collided,
            info.success,
            info.clipped,
        ))
    }

    /// The (3,) action the last step executed: the commanded one (clipped), or the random
    /// one of a recovery step after a collision; None before the first step.
    #[getter]
    fn last_action<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.last_action.map(|a| PyArray1::from_slice(py, &a))
    }

    /// Whether the next step executes a random recovery action instead of the commanded
    /// one (the last step collided, collision_handling "store" or "skip").
    #[getter]
    fn recovering(&self) -> bool {
        self.inner.is_recovering()
    }

    /// The collision handling's name ("store", "skip", "terminate" or "in-step").
    #[getter]
    fn collision_handling(&self) -> &'static str {
        self.inner.config().collision_handling.name()
    }

    /// The current (15,) state.
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.observation())
    }

    /// Whether active joints `joints` collide with the table or the current obstacle
    /// (or put the TCP outside the workspace).
    fn collides(&self, joints: &Bound<'_, PyAny>) -> PyResult<bool> {
        let a = as_f64(joints, "joints")?;
        let (n, b, s) = rows(&a, "joints", 3)?;
        if n != 1 || b {
            return Err(shape_err("joints", "(3,)", &[n, 3]));
        }
        check_finite("joints", s, 3)?;
        let sc = self
            .inner
            .scene()
            .ok_or_else(|| env_err(silp_env::EnvError::NeedsReset))?;
        let j = [s[0], s[1], s[2]];
        let ee = self.inner.robot().tcp_position(&j);
        Ok(!self.inner.config().workspace.contains(&ee)
            || self.inner.arm().check(&j, &sc.obstacle).is_collision())
    }

    /// Safety filter counts since construction: dict(steps, projected, relaxed, backtracked).
    fn filter_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        filter_dict(py, &self.inner.filter_stats())
    }

    /// The current episode as a dict (start_joints, start_ee, obstacle, goal), or None.
    #[getter]
    fn episode<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.inner
            .episode()
            .map(|e| episode_dict(py, e))
            .transpose()
    }

    /// Steps taken in the current episode.
    #[getter]
    fn elapsed(&self) -> u32 {
        self.inner.elapsed()
    }

    /// Episode limit T.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.inner.config().max_steps
    }

    /// Goal tolerance err (m).
    #[getter]
    fn success_radius(&self) -> f64 {
        self.inner.config().reward.success_radius
    }

    /// Task number (1, 2 or 3).
    #[getter]
    fn task(&self) -> u8 {
        self.inner.config().task.number()
    }

    /// The robot model.
    #[getter]
    fn robot(&self) -> Robot {
        Robot {
            inner: self.inner.robot().clone(),
        }
    }

    /// Sampler counts: draws, accepted and each rejection reason.
    fn sampler_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        stats_dict(py, &self.inner.sampler_stats())
    }
}

/// Sampler counts as a dict.
pub fn stats_dict<'py>(
    py: Python<'py>,
    s: &silp_env::SamplerStats,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in [
        ("draws", s.draws),
        ("accepted", s.accepted),
        ("order_rejected", s.order_rejected),
        ("start_unreachable", s.start_unreachable),
        ("start_colliding", s.start_colliding),
        ("goal_unreachable", s.goal_unreachable),
        ("goal_colliding", s.goal_colliding),
        ("start_at_goal", s.start_at_goal),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}
