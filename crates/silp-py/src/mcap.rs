//! Recording a Python policy's rollouts to MCAP with the Rust writer (`silp_env::mcap_log`).

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use silp_env::mcap_log::McapRolloutWriter;
use silp_env::{split_seed, ReachEnv};

use crate::arrays::as_f64;
use crate::env_config::{self, PyEnvConfig};
use crate::errors::{env_err, silp_err};

/// Rolls out `policy` on `episodes` episodes and writes them to an MCAP file that
/// Foxglove opens (scene, arm, end-effector, joint states, per-step rewards).
///
/// Episode i is draw i of the seed, the one env i of `VecEnv(task, num_envs=episodes,
/// seed=seed)` gets after `reset(seed)`; with `draws` it is draw `draws[i]` instead (what
/// `Env.reset(split_seed(seed, draws[i]))` starts), so the recording can show the
/// trainer's evaluation set of reachable draws.
///
/// Args:
///     path: output file.
///     policy: callable mapping a (1, 15) float64 state array to a (1, 3) or (3,) action.
///     task, seed: as for `Env`.
///     episodes: episodes to record.
///     draws: the draw indices to record; `episodes` must equal their number.
///     config: an `EnvConfig`; or instead its keywords, as for `Env`.
///
/// Returns:
///     dict with episodes, steps, successes, collisions.
///
/// Raises:
///     OutputError: the file cannot be written. ShapeError/NonFiniteError: a bad action.
#[pyfunction]
#[pyo3(signature = (path, policy, task=None, episodes=10, seed=0, draws=None, *, config=None, **settings))]
#[allow(clippy::too_many_arguments)]
pub fn record_mcap<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    policy: &Bound<'py, PyAny>,
    task: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = crate::ints::episodes)] episodes: u64,
    #[pyo3(from_py_with = crate::ints::seed)] seed: u64,
    #[pyo3(from_py_with = crate::ints::opt_draws)] draws: Option<Vec<u64>>,
    config: Option<&Bound<'py, PyEnvConfig>>,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = env_config::resolve(py, task, config, settings)?;
    silp_env::mcap_log::check_rollout_episodes(episodes).map_err(env_err)?;
    let draws = match draws {
        Some(d) if d.len() as u64 != episodes => {
            return Err(silp_err(
                "InvalidInputError",
                format!("episodes is {episodes} but draws lists {} draws", d.len()),
            ))
        }
        Some(d) => d,
        None => (0..episodes).collect(),
    };
    if !policy.is_callable() {
        return Err(silp_err(
            "InvalidInputError",
            "policy must be callable: state (1, 15) -> action (1, 3)".into(),
        ));
    }
    let mut log = McapRolloutWriter::create(&path).map_err(env_err)?;
    let meta: std::collections::BTreeMap<String, String> = [
        ("task", cfg.task.to_string()),
        ("episodes", episodes.to_string()),
        ("seed", seed.to_string()),
        ("draws", format!("{draws:?}")),
        ("policy", "python callable".to_string()),
        ("max_steps", cfg.max_steps.to_string()),
        ("success_radius", cfg.reward.success_radius.to_string()),
        ("scenario", cfg.scenario.kind.name().to_string()),
        ("safety_filter", cfg.safety_filter.is_some().to_string()),
        ("workspace_exit", cfg.workspace_exit.name().to_string()),
        (
            "collision_handling",
            cfg.collision_handling.name().to_string(),
        ),
        ("silp_version", env!("CARGO_PKG_VERSION").to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    log.write_metadata("silp.rollout", &meta).map_err(env_err)?;
    for (i, &k) in draws.iter().enumerate() {
        let s = split_seed(seed, k);
        let mut env = ReachEnv::new(cfg.clone(), s).map_err(env_err)?;
        env.reset(Some(s)).map_err(env_err)?;
        log.begin_episode(&env).map_err(env_err)?;
        while !env.is_done() {
            let obs =
                PyArray1::from_slice(py, &env.observation()).reshape([1, silp_kin::STATE_DIM])?;
            let out = policy.call1((obs,))?;
            let a = as_f64(&out, "policy action")?;
            if a.len() != 3 {
                return Err(silp_err(
                    "ShapeError",
                    format!(
                        "policy returned an action of shape {:?}; expected (1, 3) or (3,)",
                        a.shape()
                    ),
                ));
            }
            let s = a
                .as_slice()
                .map_err(|e| silp_err("ShapeError", e.to_string()))?;
            let (act, clipped) = env.check_action(s, i).map_err(env_err)?;
            let info = env.step_checked(&act, clipped).map_err(env_err)?;
            log.log_step(&env, &info).map_err(env_err)?;
        }
    }
    let stats = log.finish().map_err(env_err)?;
    let d = PyDict::new(py);
    d.set_item("episodes", stats.episodes)?;
    d.set_item("steps", stats.steps)?;
    d.set_item("successes", stats.successes)?;
    d.set_item("collisions", stats.collisions)?;
    d.set_item("path", path)?;
    Ok(d)
}
