//! Python bindings of SILP, imported as `silp._silp` (use the `silp` package).
//!
//! Mirrors the core crates: `kin.rs` ↔ `silp-kin`, `env.rs`/`vec_env.rs` ↔ `silp-env`.
//! Every error becomes an exception of `silp.errors` (see `errors.rs`); nothing panics
//! across the boundary.

mod arrays;
mod env;
mod env_config;
mod errors;
mod graph;
mod ints;
mod kin;
mod mcap;
mod policy;
mod reward;
mod signals;
mod vec_env;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _silp(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let _ = env_logger::Builder::from_env(env_logger::Env::new().filter("SILP_LOG")).try_init();
    m.add_class::<kin::Robot>()?;
    m.add_class::<env_config::PyEnvConfig>()?;
    m.add_class::<env::Env>()?;
    m.add_class::<vec_env::VecEnv>()?;
    m.add_class::<policy::NativePolicy>()?;
    m.add("STATE_DIM", silp_kin::STATE_DIM)?;
    m.add("ACTION_SCALE", silp_kin::ACTION_SCALE)?;
    m.add("DEFAULT_SUCCESS_RADIUS", silp_env::DEFAULT_SUCCESS_RADIUS)?;
    let rewards = silp_env::RewardConfig::default();
    m.add("COLLISION_REWARD", rewards.collision)?;
    m.add("SUCCESS_REWARD", rewards.success)?;
    // Upper bounds of the size arguments (each documented where it is defined).
    m.add("MAX_NUM_ENVS", silp_env::MAX_NUM_ENVS)?;
    m.add("MAX_EPISODE_STEPS", silp_env::MAX_EPISODE_STEPS)?;
    m.add("MAX_RECOVERY_TRIES", silp_env::MAX_RECOVERY_TRIES)?;
    m.add(
        "MAX_ROLLOUT_EPISODES",
        silp_env::mcap_log::MAX_ROLLOUT_EPISODES,
    )?;
    m.add("MAX_PRM_SAMPLES", silp_graph::MAX_PRM_SAMPLES)?;
    m.add("MAX_PRM_K", silp_graph::MAX_PRM_K)?;
    m.add("MAX_PRM_EDGES", silp_graph::MAX_PRM_EDGES)?;
    m.add("MAX_PLAN_STATES", silp_graph::MAX_PLAN_STATES)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(split_seed, m)?)?;
    m.add_function(wrap_pyfunction!(env_config::_env_config_from_dict, m)?)?;
    m.add_function(wrap_pyfunction!(mcap::record_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(graph::plan_demos_batch, m)?)?;
    m.add_function(wrap_pyfunction!(graph::prm_plan, m)?)?;
    m.add_function(wrap_pyfunction!(reward::reward_batch, m)?)?;
    m.add_function(wrap_pyfunction!(reward::success_batch, m)?)?;
    Ok(())
}

/// Per-env seed derived from a base seed (SplitMix64), as `VecEnv` uses.
#[pyfunction]
fn split_seed(
    #[pyo3(from_py_with = crate::ints::seed)] seed: u64,
    #[pyo3(from_py_with = crate::ints::index)] index: u64,
) -> u64 {
    silp_env::split_seed(seed, index)
}
