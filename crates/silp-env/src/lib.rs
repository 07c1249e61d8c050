//! The SILP collision environment (Luo, Kasaei, Schomaker, ICRA 2021, Sec. III and V-A).
//!
//! A UR5e with the gripper held down reaches goals around a box obstacle on a table.
//! [`ReachEnv`] is one episode stream with the paper's reward and step semantics,
//! [`VecEnv`] steps many into caller-provided buffers, [`TaskSampler`] draws the paper's
//! three tasks with verified-reachable, collision-free starts and goals, and
//! [`ArmCollision`] checks configurations (fast path, parry reference, and the rapier
//! world in [`RapierScene`]). Beyond the paper: [`Scenario`] moves the obstacle and goal
//! during an episode, [`SafetyFilter`] (a clarabel QP) keeps the arm clear of them, and
//! [`NativePolicy`] runs a trained actor exported by the Python trainer.
//!
//! Cargo features (all on by default): `mcap` (the [`mcap_log`] writer), `policy`
//! ([`NativePolicy`], safetensors), `rapier` ([`RapierScene`]) and `safety-filter`
//! ([`SafetyFilter`]'s clarabel QP). The environment needs none of them; the planner crate
//! builds without them.
//!
//! ```
//! use silp_env::{EnvConfig, ReachEnv};
//! let mut env = ReachEnv::new(EnvConfig::default(), 7).unwrap();
//! env.reset(None).unwrap();
//! let info = env.step(&[0.1, -0.2, 0.3]).unwrap();
//! assert!(info.reward <= 1.0);
//! ```

mod collision;
mod collision_handling;
#[cfg(feature = "policy")]
mod dense;
mod env;
mod env_settings;
mod error;
#[cfg(feature = "mcap")]
pub mod mcap_log;
mod names;
#[cfg(feature = "policy")]
mod policy;
#[cfg(feature = "rapier")]
mod rapier_world;
mod reward;
mod safety_filter;
mod scenario;
mod task;
mod vec_env;
mod workspace;
mod workspace_exit;

pub use collision::{
    ArmCollision, Contact, PlacedShape, Proximity, MAX_FRAMES, TABLE_EXEMPT_LINKS,
};
pub use collision_handling::{CollisionHandling, COLLISION_HANDLING_NAMES};
pub use env::{
    ActionMode, EnvConfig, FilterStats, ReachEnv, StepInfo, ACTION_MODE_NAMES, MAX_EPISODE_STEPS,
    MAX_RECOVERY_TRIES,
};
pub use env_settings::EnvSettings;
pub use error::{EnvError, Result};
#[cfg(feature = "policy")]
pub use policy::NativePolicy;
#[cfg(feature = "rapier")]
pub use rapier_world::RapierScene;
pub use reward::{distance, RewardConfig, DEFAULT_SUCCESS_RADIUS};
pub use safety_filter::{
    ConstraintKind, FilterOutcome, Filtered, LinearConstraint, SafetyFilter, SafetyFilterConfig,
};
pub use scenario::{Scenario, ScenarioKind, Scene, SCENARIO_NAMES};
pub use task::{
    reachable, Episode, SamplerStats, TaskId, TaskSampler, OBSTACLE_SHAPES, OBSTACLE_XY,
    TASK1_GOAL, TASK1_OBSTACLE_XY, TASK1_START, TASK_NAMES,
};
pub use vec_env::{split_seed, StepBuffers, VecEnv, MAX_NUM_ENVS};
pub use workspace::{Aabb, WORKSPACE};
pub use workspace_exit::{WorkspaceExit, WORKSPACE_EXIT_NAMES};
