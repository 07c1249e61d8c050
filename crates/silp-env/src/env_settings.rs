//! Env settings given by name, as the Python `silp.EnvConfig` and the `silp-env` CLI take
//! them: each unset one takes [`EnvConfig::default`]'s value.

use std::path::PathBuf;

use crate::collision_handling::CollisionHandling;
use crate::env::{ActionMode, EnvConfig};
use crate::error::{EnvError, Result};
use crate::reward::RewardConfig;
use crate::safety_filter::SafetyFilterConfig;
use crate::scenario::{Scenario, ScenarioKind};
use crate::task::TaskId;
use crate::workspace_exit::WorkspaceExit;

/// The settings a user names; [`EnvSettings::build`] turns them into a checked [`EnvConfig`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnvSettings {
    /// Task (default Task 2).
    pub task: Option<TaskId>,
    /// Episode limit `T`.
    pub max_steps: Option<u32>,
    /// Goal tolerance (m).
    pub success_radius: Option<f64>,
    /// Out-of-range action handling.
    pub action_mode: Option<ActionMode>,
    /// Flange→TCP length (m); unset keeps the URDF's.
    pub tool_length: Option<f64>,
    /// A URDF to load instead of the shipped one.
    pub urdf: Option<PathBuf>,
    /// Random actions an in-step recovery tries.
    pub recovery_tries: Option<u32>,
    /// How the obstacle and goal move.
    pub scenario: Option<ScenarioKind>,
    /// Pass every action through the QP safety filter.
    pub safety_filter: bool,
    /// The filter's clearance (m); only with `safety_filter`.
    pub safety_margin: Option<f64>,
    /// What a motion out of the workspace does.
    pub workspace_exit: Option<WorkspaceExit>,
    /// What follows a colliding step.
    pub collision_handling: Option<CollisionHandling>,
}

impl EnvSettings {
    /// The [`EnvConfig`] these settings ask for, validated. A `safety_margin` without
    /// `safety_filter` is an [`EnvError::InvalidConfig`], not ignored.
    pub fn build(self) -> Result<EnvConfig> {
        if let (Some(m), false) = (self.safety_margin, self.safety_filter) {
            return Err(EnvError::InvalidConfig {
                field: "safety_margin",
                value: m.to_string(),
                reason: "is the safety filter's clearance; pass safety_filter=True (--safety-filter) with it",
            });
        }
        let d = EnvConfig::default();
        let cfg = EnvConfig {
            task: self.task.unwrap_or(d.task),
            max_steps: self.max_steps.unwrap_or(d.max_steps),
            reward: RewardConfig {
                success_radius: self.success_radius.unwrap_or(d.reward.success_radius),
                ..d.reward
            },
            action_mode: self.action_mode.unwrap_or(d.action_mode),
            tool_length: self.tool_length,
            urdf: self.urdf,
            recovery_tries: self.recovery_tries.unwrap_or(d.recovery_tries),
            scenario: self.scenario.map_or(d.scenario, Scenario::of),
            safety_filter: self.safety_filter.then(|| SafetyFilterConfig {
                margin: self
                    .safety_margin
                    .unwrap_or(SafetyFilterConfig::default().margin),
                ..SafetyFilterConfig::default()
            }),
            workspace_exit: self.workspace_exit.unwrap_or(d.workspace_exit),
            collision_handling: self.collision_handling.unwrap_or(d.collision_handling),
            workspace: d.workspace,
        };
        cfg.validate()?;
        Ok(cfg)
    }
}
