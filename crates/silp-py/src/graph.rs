//! Python view of `silp-graph`: SILP demonstration planning in batches.

use std::sync::OnceLock;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use silp_env::ArmCollision;
use silp_graph::{
    prm_actions, DemoSource, FinishConfig, HindsightStrategy, PrmConfig, PrmOutcome, PrmPlanner,
    SilpPlanConfig, SilpPlanner,
};
use silp_kin::{RobotModel, STATE_DIM};

use crate::arrays::{as_f64, rows};
use crate::env_config::{self, PyEnvConfig};
use crate::errors::{graph_err, shape_err, silp_err};
use crate::signals::SignalCheck;

fn default_robot() -> &'static RobotModel {
    static ROBOT: OnceLock<RobotModel> = OnceLock::new();
    ROBOT.get_or_init(RobotModel::default)
}

/// The robot of `env` (its `urdf` / `tool_length`), or `None` when both are unset: the
/// shipped model, which the callers keep loaded once.
fn custom_robot(env: &silp_env::EnvConfig) -> PyResult<Option<RobotModel>> {
    if env.tool_length.is_none() && env.urdf.is_none() {
        return Ok(None);
    }
    env.build_robot().map(Some).map_err(crate::errors::env_err)
}

fn source_name(s: DemoSource) -> &'static str {
    match s {
        DemoSource::Planned => "planned",
        DemoSource::RawSegment => "raw_segment",
        DemoSource::Empty => "empty",
        #[allow(unreachable_patterns)]
        _ => "other",
    }
}

/// Plans SILP demonstrations (paper Alg. 1) for a batch of episodes in one call.
///
/// Args:
///     states: (R, 15) float64 visited states of every episode back to back.
///     offsets: (E + 1,) int64; episode e is rows offsets[e]:offsets[e+1].
///     reached: optional (E,) bool, whether episode e reached its real goal; None tests
///         the last state against env's success radius.
///     d: roadmap edge threshold on end-effector distance (m).
///     strategy: hindsight goal when the real goal was missed: "final", "closest", "random".
///     check_edges: collision-check proximity edges along joint-space segments (SILP+).
///     edge_resolution: joint-space resolution of that check (rad).
///     seed: seed of the "random" strategy.
///     finish_radius: goal-completion segments (ours, not the paper's): from every visited
///         state within this distance (m) of the real goal, the collision-checked straight
///         joint-space move into it, appended after the episode's demo; 0 turns them off.
///     finish_max_actions: longest goal-completion segment, in actions.
///     env: the `EnvConfig` of the env that made `states` (default `EnvConfig()`): its
///         robot (urdf, tool_length) and its success radius, which the relabelled rewards use.
///
/// Returns:
///     dict of arrays: obs (N, 15), act (N, 3), rew (N,), next_obs (N, 15), done (N,),
///     episode (N,) uint32; and per episode: goal_index (E,), relabelled (E,), source (list
///     of "planned" / "raw_segment" / "empty"), path_len (E,), finish_transitions (E,).
///
/// Raises:
///     ShapeError, NonFiniteError, UnknownNameError, InvalidConfigError, InvalidInputError.
#[pyfunction]
#[pyo3(signature = (states, offsets, reached=None, d=0.15, strategy="final", check_edges=false, edge_resolution=0.02, seed=0, finish_radius=0.0, finish_max_actions=4, env=None))]
#[allow(clippy::too_many_arguments)]
pub fn plan_demos_batch<'py>(
    py: Python<'py>,
    states: &Bound<'py, PyAny>,
    offsets: PyReadonlyArray1<'py, i64>,
    reached: Option<PyReadonlyArray1<'py, bool>>,
    d: f64,
    strategy: &str,
    check_edges: bool,
    edge_resolution: f64,
    #[pyo3(from_py_with = crate::ints::seed)] seed: u64,
    finish_radius: f64,
    #[pyo3(from_py_with = crate::ints::finish_max_actions)] finish_max_actions: usize,
    env: Option<&Bound<'py, PyEnvConfig>>,
) -> PyResult<Bound<'py, PyDict>> {
    let env = env_config::or_default(env);
    let strategy: HindsightStrategy = strategy.parse().map_err(graph_err)?;
    let s = as_f64(states, "states")?;
    let (_, batched, flat) = rows(&s, "states", STATE_DIM)?;
    if !batched {
        return Err(shape_err("states", "(R, 15)", s.shape()));
    }
    let off: Vec<usize> = offsets
        .as_slice()
        .map_err(|e| silp_err("ShapeError", format!("offsets: {e}")))?
        .iter()
        .map(|&o| {
            usize::try_from(o)
                .map_err(|_| silp_err("ShapeError", format!("offsets must be >= 0, got {o}")))
        })
        .collect::<PyResult<_>>()?;
    let reached_v: Option<Vec<bool>> = match &reached {
        Some(r) => Some(
            r.as_slice()
                .map_err(|e| silp_err("ShapeError", format!("reached: {e}")))?
                .to_vec(),
        ),
        None => None,
    };
    let cfg = SilpPlanConfig {
        d,
        strategy,
        check_edges,
        edge_resolution,
        reward: env.reward,
        seed,
        finish: (finish_radius != 0.0).then_some(FinishConfig {
            radius: finish_radius,
            max_actions: finish_max_actions,
        }),
        ..SilpPlanConfig::default()
    };
    let robot = custom_robot(&env)?;
    let planner =
        SilpPlanner::new(robot.as_ref().unwrap_or(default_robot()), cfg).map_err(graph_err)?;
    let mut signals = SignalCheck::new();
    let (batch, plans) = py
        .detach(|| {
            planner.plan_batch_interruptible(flat, &off, reached_v.as_deref(), &mut || {
                signals.interrupted()
            })
        })
        .map_err(|e| signals.error(e))?;
    let n = batch.len();
    let out = PyDict::new(py);
    out.set_item(
        "obs",
        PyArray1::from_vec(py, batch.obs).reshape([n, STATE_DIM])?,
    )?;
    out.set_item(
        "act",
        PyArray1::from_vec(py, batch.actions).reshape([n, 3])?,
    )?;
    out.set_item("rew", PyArray1::from_vec(py, batch.rewards))?;
    out.set_item(
        "next_obs",
        PyArray1::from_vec(py, batch.next_obs).reshape([n, STATE_DIM])?,
    )?;
    out.set_item("done", PyArray1::from_vec(py, batch.dones))?;
    out.set_item("episode", PyArray1::from_vec(py, batch.episode))?;
    out.set_item(
        "goal_index",
        PyArray1::from_vec(py, plans.iter().map(|p| p.goal_index as i64).collect()),
    )?;
    out.set_item(
        "relabelled",
        PyArray1::from_vec(py, plans.iter().map(|p| p.relabelled).collect()),
    )?;
    out.set_item(
        "path_len",
        PyArray1::from_vec(py, plans.iter().map(|p| p.path.len() as i64).collect()),
    )?;
    out.set_item(
        "finish_transitions",
        PyArray1::from_vec(
            py,
            plans.iter().map(|p| p.finish_transitions as i64).collect(),
        ),
    )?;
    out.set_item(
        "source",
        plans
            .iter()
            .map(|p| source_name(p.source))
            .collect::<Vec<_>>(),
    )?;
    Ok(out)
}

fn default_arm() -> PyResult<&'static ArmCollision> {
    static ARM: OnceLock<ArmCollision> = OnceLock::new();
    if let Some(a) = ARM.get() {
        return Ok(a);
    }
    let arm = ArmCollision::new(default_robot()).map_err(crate::errors::env_err)?;
    Ok(ARM.get_or_init(|| arm))
}

/// The PRM baseline: builds a roadmap of `samples` configurations for `obstacle` and
/// queries a path from `start_joints` to a gripper-down configuration at `goal`.
///
/// Args:
///     start_joints: (3,) start configuration.
///     obstacle: (6,) box (xmin, xmax, ymin, ymax, zmin, zmax).
///     goal: (3,) TCP goal position.
///     samples: configurations sampled (the paper's comparison: 100).
///     k: neighbours per node.
///     resolution: joint-space collision-check resolution of edges (rad).
///     seed: sampling seed.
///     env: the `EnvConfig` whose robot (urdf, tool_length) plans (default `EnvConfig()`).
///
/// Returns:
///     dict: outcome ("found", "no_path", "start_invalid", "goal_unreachable",
///     "goal_invalid"), waypoints (K, 3), actions (M, 3) (the path split into valid
///     actions), cost, nodes, edges, build_s, query_s.
#[pyfunction]
#[pyo3(signature = (start_joints, obstacle, goal, samples=100, k=10, resolution=0.02, seed=0, env=None))]
#[allow(clippy::too_many_arguments)]
pub fn prm_plan<'py>(
    py: Python<'py>,
    start_joints: &Bound<'py, PyAny>,
    obstacle: &Bound<'py, PyAny>,
    goal: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::ints::samples)] samples: usize,
    #[pyo3(from_py_with = crate::ints::k)] k: usize,
    resolution: f64,
    #[pyo3(from_py_with = crate::ints::seed)] seed: u64,
    env: Option<&Bound<'py, PyEnvConfig>>,
) -> PyResult<Bound<'py, PyDict>> {
    let ep = crate::env::parse_episode(start_joints, obstacle, goal)?;
    let owned;
    let arm = match custom_robot(&env_config::or_default(env))? {
        None => default_arm()?,
        Some(robot) => {
            owned = ArmCollision::new(&robot).map_err(crate::errors::env_err)?;
            &owned
        }
    };
    let cfg = PrmConfig {
        samples,
        k,
        resolution,
        seed,
        ..PrmConfig::default()
    };
    let mut signals = SignalCheck::new();
    let (stats, q) = py
        .detach(|| -> silp_graph::Result<_> {
            let prm = PrmPlanner::build_interruptible(arm, ep.obstacle, &cfg, &mut || {
                signals.interrupted()
            })?;
            let q = prm.query(&ep.start_joints, &ep.goal)?;
            Ok((*prm.stats(), q))
        })
        .map_err(|e| signals.error(e))?;
    let d = PyDict::new(py);
    let (name, waypoints, cost) = match &q.outcome {
        PrmOutcome::Found(p) => ("found", p.waypoints.clone(), p.cost),
        PrmOutcome::NoPath => ("no_path", vec![], f64::INFINITY),
        PrmOutcome::StartInvalid => ("start_invalid", vec![], f64::INFINITY),
        PrmOutcome::GoalUnreachable => ("goal_unreachable", vec![], f64::INFINITY),
        PrmOutcome::GoalInvalid => ("goal_invalid", vec![], f64::INFINITY),
        #[allow(unreachable_patterns)]
        _ => ("other", vec![], f64::INFINITY),
    };
    let actions = prm_actions(&waypoints);
    d.set_item("outcome", name)?;
    let nw = waypoints.len();
    d.set_item(
        "waypoints",
        PyArray1::from_vec(py, waypoints.into_iter().flatten().collect()).reshape([nw, 3])?,
    )?;
    let na = actions.len();
    d.set_item(
        "actions",
        PyArray1::from_vec(py, actions.into_iter().flatten().collect()).reshape([na, 3])?,
    )?;
    d.set_item("cost", cost)?;
    d.set_item("nodes", stats.nodes)?;
    d.set_item("edges", stats.edges)?;
    d.set_item("build_s", stats.build_time.as_secs_f64())?;
    d.set_item("query_s", q.time.as_secs_f64())?;
    Ok(d)
}
