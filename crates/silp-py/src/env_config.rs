//! `silp.EnvConfig`: every environment setting, parsed and validated in one place.
//!
//! `Env`, `VecEnv` and `record_mcap` take either `config=EnvConfig(...)` or the same
//! keywords, which they hand to this constructor, so each keyword, its parsing and its
//! default (`silp_env::EnvConfig::default()`) exist once. The planners take `env=` to learn
//! the robot and the success radius of the env that produced their states.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use silp_env::{EnvConfig, EnvSettings};

use crate::env::parse_task;
use crate::errors::{env_err, silp_err};
use crate::kin::Robot;

/// The settings of a reaching environment (immutable; `replace` makes a changed copy).
#[pyclass(name = "EnvConfig", module = "silp._silp", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyEnvConfig {
    pub(crate) inner: EnvConfig,
}

#[pymethods]
impl PyEnvConfig {
    /// Checks and stores the settings; an omitted (or None) one takes its default.
    ///
    /// Args:
    ///     task: 1, 2, 3, "task1".."task3", or "task2-wide" / "task3-wide" (the obstacle
    ///         centre drawn over the whole workspace instead of the authors' region);
    ///         default 2.
    ///     max_steps: episode limit T (default 100).
    ///     success_radius: goal tolerance err in metres (default DEFAULT_SUCCESS_RADIUS).
    ///     action_mode: "clip" (clip finite out-of-range actions, the default) or "strict"
    ///         (raise).
    ///     tool_length: flange to TCP length in metres (default from the URDF, 0.235).
    ///     urdf: path of a URDF to use instead of the shipped UR5e.
    ///     recovery_tries: with collision_handling "in-step", random actions tried inside
    ///         the colliding step to continue (default 100).
    ///     scenario: "static" (the paper's, the default), "obstacle-jump", "goal-jump",
    ///         "jump", "obstacle-drift" or "goal-drift": how the obstacle/goal move.
    ///     safety_filter: pass every action through the QP safety filter (default off).
    ///     safety_margin: the filter's clearance to the obstacle and the table (m, default
    ///         0.02); only with safety_filter=True (an InvalidConfigError otherwise).
    ///     workspace_exit: what a motion that would take the TCP out of the workspace
    ///         (touching nothing) does: "collision" (-10, stepped back; the default) or
    ///         "stay" (refused: the arm stays, the usual -|ee - g|, not a collision).
    ///     collision_handling: what follows a colliding step (SILP+ §4.3): "store"
    ///         (type-2, the default: the next steps execute random actions until one is
    ///         collision-free, each a real step), "skip" (type-1: the same steps; a learner
    ///         does not store the collision rows), "terminate" (type-0: the episode ends),
    ///         or "in-step" (the random continuation is found inside the colliding step).
    ///
    /// Raises:
    ///     UnknownNameError, InvalidConfigError.
    #[new]
    #[pyo3(signature = (task=None, *, max_steps=None, success_radius=None, action_mode=None, tool_length=None, urdf=None, recovery_tries=None, scenario=None, safety_filter=false, safety_margin=None, workspace_exit=None, collision_handling=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        task: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::ints::opt_max_steps)] max_steps: Option<u32>,
        success_radius: Option<f64>,
        action_mode: Option<&str>,
        tool_length: Option<f64>,
        urdf: Option<std::path::PathBuf>,
        #[pyo3(from_py_with = crate::ints::opt_recovery_tries)] recovery_tries: Option<u32>,
        scenario: Option<&str>,
        safety_filter: bool,
        safety_margin: Option<f64>,
        workspace_exit: Option<&str>,
        collision_handling: Option<&str>,
    ) -> PyResult<Self> {
        let inner = EnvSettings {
            task: task.map(parse_task).transpose()?,
            max_steps,
            success_radius,
            action_mode: parse(action_mode)?,
            tool_length,
            urdf,
            recovery_tries,
            scenario: parse(scenario)?,
            safety_filter,
            safety_margin,
            workspace_exit: parse(workspace_exit)?,
            collision_handling: parse(collision_handling)?,
        }
        .build()
        .map_err(env_err)?;
        Ok(Self { inner })
    }

    /// The task's name: "task1".."task3", "task2-wide" or "task3-wide".
    #[getter]
    fn task(&self) -> String {
        self.inner.task.to_string()
    }

    /// Episode limit T.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.inner.max_steps
    }

    /// Goal tolerance err (m).
    #[getter]
    fn success_radius(&self) -> f64 {
        self.inner.reward.success_radius
    }

    /// "clip" or "strict".
    #[getter]
    fn action_mode(&self) -> &'static str {
        self.inner.action_mode.name()
    }

    /// Flange to TCP length (m), or None for the URDF's.
    #[getter]
    fn tool_length(&self) -> Option<f64> {
        self.inner.tool_length
    }

    /// The URDF in use instead of the shipped one, or None.
    #[getter]
    fn urdf(&self) -> Option<std::path::PathBuf> {
        self.inner.urdf.clone()
    }

    /// Random actions an in-step recovery tries.
    #[getter]
    fn recovery_tries(&self) -> u32 {
        self.inner.recovery_tries
    }

    /// The dynamic scenario's name ("static", ...).
    #[getter]
    fn scenario(&self) -> &'static str {
        self.inner.scenario.kind.name()
    }

    /// Whether every action passes through the QP safety filter.
    #[getter]
    fn safety_filter(&self) -> bool {
        self.inner.safety_filter.is_some()
    }

    /// The safety filter's clearance (m), or None with the filter off.
    #[getter]
    fn safety_margin(&self) -> Option<f64> {
        self.inner.safety_filter.map(|f| f.margin)
    }

    /// "collision" or "stay".
    #[getter]
    fn workspace_exit(&self) -> &'static str {
        self.inner.workspace_exit.name()
    }

    /// "store", "skip", "terminate" or "in-step".
    #[getter]
    fn collision_handling(&self) -> &'static str {
        self.inner.collision_handling.name()
    }

    /// The TCP's workspace box (xmin, xmax, ymin, ymax, zmin, zmax) in metres (fixed).
    #[getter]
    fn workspace(&self) -> [f64; 6] {
        self.inner.workspace.to_paper()
    }

    /// The reward of a colliding step (fixed; `silp.COLLISION_REWARD`).
    #[getter]
    fn collision_reward(&self) -> f64 {
        self.inner.reward.collision
    }

    /// The reward of a step that reaches the goal (fixed; `silp.SUCCESS_REWARD`).
    #[getter]
    fn success_reward(&self) -> f64 {
        self.inner.reward.success
    }

    /// The constructor keywords that rebuild this config: `EnvConfig(**c.to_dict()) == c`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("task", self.task())?;
        d.set_item("max_steps", self.max_steps())?;
        d.set_item("success_radius", self.success_radius())?;
        d.set_item("action_mode", self.action_mode())?;
        d.set_item("tool_length", self.tool_length())?;
        d.set_item(
            "urdf",
            self.inner.urdf.as_ref().map(|p| p.display().to_string()),
        )?;
        d.set_item("recovery_tries", self.recovery_tries())?;
        d.set_item("scenario", self.scenario())?;
        d.set_item("safety_filter", self.safety_filter())?;
        d.set_item("safety_margin", self.safety_margin())?;
        d.set_item("workspace_exit", self.workspace_exit())?;
        d.set_item("collision_handling", self.collision_handling())?;
        Ok(d)
    }

    /// A copy with the given settings changed (checked like the constructor's); turning
    /// the safety filter off drops its margin.
    #[pyo3(signature = (**changes))]
    fn replace(&self, py: Python<'_>, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let d = self.to_dict(py)?;
        if let Some(c) = changes {
            d.update(c.as_mapping())?;
            let margin_given = c.contains("safety_margin")?;
            if !d.as_any().get_item("safety_filter")?.is_truthy()? && !margin_given {
                d.set_item("safety_margin", py.None())?;
            }
        }
        construct(py, None, Some(&d))
    }

    /// The robot these settings load (`urdf`, `tool_length`).
    ///
    /// Raises:
    ///     UrdfError, UrdfNotFoundError.
    fn robot(&self) -> PyResult<Robot> {
        Ok(Robot {
            inner: self.inner.build_robot().map_err(env_err)?,
        })
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let d = self.to_dict(py)?;
        let parts: Vec<String> = d
            .iter()
            .filter(|(_, v)| !v.is_none())
            .map(|(k, v)| Ok(format!("{k}={}", v.repr()?)))
            .collect::<PyResult<_>>()?;
        Ok(format!("EnvConfig({})", parts.join(", ")))
    }

    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let rebuild = py.import("silp._silp")?.getattr("_env_config_from_dict")?;
        Ok((rebuild, (slf.get().to_dict(py)?,)))
    }
}

/// `s` parsed, or None when `s` is None.
fn parse<T: std::str::FromStr<Err = silp_env::EnvError>>(s: Option<&str>) -> PyResult<Option<T>> {
    s.map(|s| s.parse().map_err(env_err)).transpose()
}

/// `EnvConfig(task, **settings)` called as from Python, so that pyo3 checks the keywords
/// (an unknown one is a `TypeError` naming it).
fn construct(
    py: Python<'_>,
    task: Option<&Bound<'_, PyAny>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyEnvConfig> {
    let args = match task {
        Some(t) => PyTuple::new(py, [t.clone()])?,
        None => PyTuple::empty(py),
    };
    let c = py.get_type::<PyEnvConfig>().call(args, settings)?;
    Ok(c.cast::<PyEnvConfig>()?.get().clone())
}

/// Unpickles an `EnvConfig` from its `to_dict()`.
#[pyfunction]
pub fn _env_config_from_dict(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<PyEnvConfig> {
    construct(py, None, Some(d))
}

/// The settings an `Env`/`VecEnv`/`record_mcap` call asks for: `config`, or `task` and the
/// keyword `settings` read by the `EnvConfig` constructor; both at once is an
/// `InvalidConfigError`.
pub fn resolve(
    py: Python<'_>,
    task: Option<&Bound<'_, PyAny>>,
    config: Option<&Bound<'_, PyEnvConfig>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<EnvConfig> {
    let has_settings = settings.is_some_and(|s| !s.is_empty());
    match config {
        Some(_) if task.is_some() || has_settings => Err(silp_err(
            "InvalidConfigError",
            "pass either config=EnvConfig(...) or the env settings (task, max_steps, ...), not both"
                .into(),
        )),
        Some(c) => Ok(c.get().inner.clone()),
        None => Ok(construct(py, task, settings)?.inner),
    }
}

/// The env settings a planner is given (`env=`), or the defaults.
pub fn or_default(env: Option<&Bound<'_, PyEnvConfig>>) -> EnvConfig {
    env.map(|e| e.get().inner.clone()).unwrap_or_default()
}
