//! The environment's settings as command-line flags: one flag per field of
//! [`EnvConfig`], each default taken from `EnvConfig::default()`.

use std::path::PathBuf;

use silp_env::{
    ActionMode, CollisionHandling, EnvConfig, EnvError, EnvSettings, ScenarioKind, TaskId,
    WorkspaceExit,
};

fn parse<T: std::str::FromStr<Err = EnvError>>(s: &str) -> Result<T, EnvError> {
    s.parse()
}

/// Every setting of the rollout's environment.
#[derive(clap::Args, Debug)]
pub struct EnvArgs {
    /// Task: 1, 2 or 3 (or task1..task3, task2-wide, task3-wide).
    #[arg(long, value_parser = parse::<TaskId>)]
    pub task: TaskId,
    /// Episode step limit T [default: the env's, 100].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_steps: Option<u32>,
    /// Goal tolerance in metres [default: DEFAULT_SUCCESS_RADIUS, 0.05].
    #[arg(long)]
    pub success_radius: Option<f64>,
    /// Out-of-range actions: clip (the default) or strict (an error).
    #[arg(long, value_parser = parse::<ActionMode>, default_value = "clip")]
    pub action_mode: ActionMode,
    /// Flange to TCP length in metres [default: the URDF's, 0.235].
    #[arg(long)]
    pub tool_length: Option<f64>,
    /// A URDF to load instead of the shipped UR5e.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// With --collision-handling in-step: random actions tried inside the colliding step
    /// [default: 100].
    #[arg(long)]
    pub recovery_tries: Option<u32>,
    /// Dynamic scenario: static, obstacle-jump, goal-jump, jump, obstacle-drift, goal-drift.
    #[arg(long, value_parser = parse::<ScenarioKind>, default_value = "static")]
    pub scenario: ScenarioKind,
    /// Pass every action through the QP safety filter.
    #[arg(long)]
    pub safety_filter: bool,
    /// Safety filter clearance to the obstacle and table (m) [default: 0.02]; needs
    /// --safety-filter.
    #[arg(long, requires = "safety_filter")]
    pub safety_margin: Option<f64>,
    /// A motion out of the workspace: collision (-10, the default) or stay (refused).
    #[arg(long, value_parser = parse::<WorkspaceExit>, default_value = "collision")]
    pub workspace_exit: WorkspaceExit,
    /// After a collision: store (SILP+ type-2, the default: random actions as the next
    /// steps), skip (type-1), terminate (type-0) or in-step (random recovery inside the step).
    #[arg(long, value_parser = parse::<CollisionHandling>, default_value = "store")]
    pub collision_handling: CollisionHandling,
}

impl EnvArgs {
    /// The settings as a checked [`EnvConfig`].
    pub fn config(&self) -> silp_env::Result<EnvConfig> {
        EnvSettings {
            task: Some(self.task),
            max_steps: self.max_steps,
            success_radius: self.success_radius,
            action_mode: Some(self.action_mode),
            tool_length: self.tool_length,
            urdf: self.urdf.clone(),
            recovery_tries: self.recovery_tries,
            scenario: Some(self.scenario),
            safety_filter: self.safety_filter,
            safety_margin: self.safety_margin,
            workspace_exit: Some(self.workspace_exit),
            collision_handling: Some(self.collision_handling),
        }
        .build()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "tests fail loudly on errors")]
mod tests {
    use clap::Parser;
    use silp_env::{RewardConfig, SafetyFilterConfig};

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        env: EnvArgs,
    }

    fn config(args: &[&str]) -> EnvConfig {
        Cli::parse_from(std::iter::once("t").chain(args.iter().copied()))
            .env
            .config()
            .unwrap()
    }

    #[test]
    fn only_the_task_given_is_the_default_config() {
        let want = EnvConfig {
            task: TaskId::Task3,
            ..EnvConfig::default()
        };
        assert_eq!(config(&["--task", "3"]), want);
    }

    #[test]
    fn every_flag_reaches_its_field() {
        let c = config(&[
            "--task=task2-wide",
            "--max-steps=50",
            "--success-radius=0.03",
            "--action-mode=strict",
            "--tool-length=0.2",
            "--urdf=arm.urdf",
            "--recovery-tries=7",
            "--scenario=goal-drift",
            "--safety-filter",
            "--safety-margin=0.05",
            "--workspace-exit=stay",
            "--collision-handling=terminate",
        ]);
        assert_eq!(c.task, TaskId::Task2Wide);
        assert_eq!(c.max_steps, 50);
        assert_eq!(c.reward.success_radius, 0.03);
        assert_eq!(c.reward.collision, RewardConfig::default().collision);
        assert_eq!(c.action_mode, ActionMode::Strict);
        assert_eq!(c.tool_length, Some(0.2));
        assert_eq!(c.urdf, Some(PathBuf::from("arm.urdf")));
        assert_eq!(c.recovery_tries, 7);
        assert_eq!(c.scenario.kind, ScenarioKind::GoalDrift);
        assert_eq!(c.safety_filter.map(|f| f.margin), Some(0.05));
        assert_eq!(c.workspace_exit, WorkspaceExit::Stay);
        assert_eq!(c.collision_handling, CollisionHandling::Terminate);
    }

    #[test]
    fn a_margin_without_the_filter_is_refused() {
        let err = Cli::try_parse_from(["t", "--task", "2", "--safety-margin", "0.05"])
            .err()
            .map(|e| e.kind());
        assert_eq!(err, Some(clap::error::ErrorKind::MissingRequiredArgument));
        let on = config(&["--task", "2", "--safety-filter"]);
        assert_eq!(
            on.safety_filter.map(|f| f.margin),
            Some(SafetyFilterConfig::default().margin)
        );
    }
}
