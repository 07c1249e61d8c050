//! One reaching environment: the paper's MDP (Sec. III-B) on the UR5e.
//!
//! Step semantics: the action (in `[−1, 1]^3`) moves the active joints by `0.125·a` rad,
//! saturating at the joint limits. If the new configuration collides with the table or
//! the obstacle, or the TCP leaves the workspace, the step is a collision: reward −10 and
//! the arm is put back where it was (the paper: "we reset the agent and the environment
//! one step back and randomly select a valid action"). What follows is the
//! [`CollisionHandling`]: by default (SILP+'s type-2) the next steps execute random actions
//! until one is collision-free, each a real step of the episode. With
//! [`WorkspaceExit::Stay`] a motion that only leaves the workspace is refused instead: the
//! arm stays, the reward is the usual one.
//! Reaching within `err` of the goal gives +1 and ends the episode; otherwise the reward
//! is `−|ee − g|`. After `max_steps` steps the episode is truncated.
//!
//! Two settings go beyond the paper and are off by default: a dynamic [`Scenario`] moves
//! the obstacle or the goal after a step (the observation shows the current ones), and
//! the QP [`SafetyFilter`] replaces the action by the closest safe one before it runs.

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_kin::{RobotModel, STATE_DIM};

use crate::collision::ArmCollision;
use crate::collision_handling::CollisionHandling;
use crate::error::{EnvError, Result};
use crate::names::parse_name;
use crate::reward::RewardConfig;
use crate::safety_filter::{FilterOutcome, Filtered, SafetyFilter, SafetyFilterConfig};
use crate::scenario::{Scenario, Scene};
use crate::task::{Episode, SamplerStats, TaskId, TaskSampler};
use crate::workspace::{Aabb, WORKSPACE};
use crate::workspace_exit::WorkspaceExit;

/// What a commanded motion does (see [`ReachEnv::classify`]).
enum Motion {
    Free([f64; 3]),
    Blocked,
    Collision,
}

/// What to do with finite actions outside `[−1, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ActionMode {
    /// Clip each entry to `[−1, 1]` (what gymnasium's `ClipAction` and SB3 do); the step
    /// reports `clipped = true`.
    #[default]
    Clip,
    /// Reject the action with [`EnvError::ActionOutOfBounds`].
    Strict,
}

/// The valid action-mode names, for error messages.
pub const ACTION_MODE_NAMES: &str = "clip, strict";

impl ActionMode {
    /// Every variant.
    pub const ALL: [Self; 2] = [Self::Clip, Self::Strict];

    /// The name used in Python and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Clip => "clip",
            Self::Strict => "strict",
        }
    }
}

impl std::str::FromStr for ActionMode {
    type Err = EnvError;
    fn from_str(s: &str) -> Result<Self> {
        parse_name(
            s,
            &Self::ALL,
            |k, key| k.name() == key,
            "action_mode",
            ACTION_MODE_NAMES,
        )
    }
}

/// Environment settings. The defaults are the decisions documented in `docs/DESIGN.md`.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvConfig {
    /// Which task to sample episodes from.
    pub task: TaskId,
    /// Episode limit `T` (default 100, Luo et al. IJCNN 2020).
    pub max_steps: u32,
    /// Reward values and success radius.
    pub reward: RewardConfig,
    /// End-effector workspace; what leaving it does is `workspace_exit`.
    pub workspace: Aabb,
    /// A motion that would leave the workspace: a collision (default) or refused.
    pub workspace_exit: WorkspaceExit,
    /// Out-of-range action handling.
    pub action_mode: ActionMode,
    /// What follows a colliding step (default SILP+'s type-2, [`CollisionHandling::Store`]).
    pub collision_handling: CollisionHandling,
    /// With [`CollisionHandling::InStep`]: random actions tried inside the colliding step
    /// to find a collision-free continuation.
    pub recovery_tries: u32,
    /// Flange→TCP length (m); `None` keeps the URDF's 0.235.
    pub tool_length: Option<f64>,
    /// A URDF to load instead of the shipped one.
    pub urdf: Option<std::path::PathBuf>,
    /// Pass every action through the QP safety filter first (`None`: off, the paper's env).
    pub safety_filter: Option<SafetyFilterConfig>,
    /// How the obstacle and goal move during an episode (default static, the paper's).
    pub scenario: Scenario,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            task: TaskId::Task2,
            max_steps: 100,
            reward: RewardConfig::default(),
            workspace: WORKSPACE,
            workspace_exit: WorkspaceExit::default(),
            action_mode: ActionMode::Clip,
            collision_handling: CollisionHandling::default(),
            recovery_tries: 100,
            tool_length: None,
            urdf: None,
            safety_filter: None,
            scenario: Scenario::default(),
        }
    }
}

/// The longest episode an env runs (10⁷ × the paper's T = 100; the step benchmarks walk
/// millions of steps in one episode).
pub const MAX_EPISODE_STEPS: u32 = 1_000_000_000;
/// The most random actions one in-step collision recovery tries.
pub const MAX_RECOVERY_TRIES: u32 = 10_000;

impl EnvConfig {
    /// Checks every value; errors name the setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, value: String, reason| {
            Err(EnvError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        if self.max_steps == 0 || self.max_steps > MAX_EPISODE_STEPS {
            return bad(
                "max_steps",
                self.max_steps.to_string(),
                "must be between 1 and MAX_EPISODE_STEPS (10^9)",
            );
        }
        if self.recovery_tries > MAX_RECOVERY_TRIES {
            return bad(
                "recovery_tries",
                self.recovery_tries.to_string(),
                "must be at most MAX_RECOVERY_TRIES (10 000)",
            );
        }
        self.reward.validate()?;
        self.workspace.validate_workspace()?;
        if let Some(t) = self.tool_length {
            if !(t.is_finite() && t > 0.0) {
                return bad("tool_length", t.to_string(), "must be positive and finite");
            }
        }
        if let Some(f) = &self.safety_filter {
            f.validate()?;
        }
        self.scenario.validate()?;
        Ok(())
    }

    /// Loads the robot this config asks for: `urdf` (default: the shipped UR5e) with its
    /// tool made `tool_length` long where set.
    pub fn build_robot(&self) -> Result<RobotModel> {
        self.validate()?;
        let mut robot = match &self.urdf {
            Some(p) => RobotModel::from_urdf_file(p)?,
            None => RobotModel::default(),
        };
        if let Some(t) = self.tool_length {
            robot = robot.with_tool_length(t)?;
        }
        Ok(robot)
    }

    /// Loads the robot and prepares the collision shapes this config asks for.
    pub fn build_arm(&self) -> Result<ArmCollision> {
        ArmCollision::new(&self.build_robot()?)
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// Reward of the transition.
    pub reward: f64,
    /// The goal was reached (episode over).
    pub terminated: bool,
    /// The step limit was hit without success.
    pub truncated: bool,
    /// The commanded motion collided (or left the workspace) and was stepped back.
    pub collided: bool,
    /// With [`WorkspaceExit::Stay`]: the commanded motion would have left the workspace
    /// (touching nothing), so the arm did not move.
    pub blocked: bool,
    /// The TCP is within the success radius of the goal after the step.
    pub success: bool,
    /// The action was clipped to `[−1, 1]`.
    pub clipped: bool,
    /// The action the step executed: the commanded one (clipped), a random recovery
    /// action (see `recovery`), or what the safety filter made of either.
    pub action: [f64; 3],
    /// The step followed a collision and executed a random action instead of the commanded
    /// one ([`CollisionHandling::Store`] and [`CollisionHandling::Skip`]).
    pub recovery: bool,
    /// With [`CollisionHandling::InStep`], after a collision: the random action executed
    /// inside the step to continue, if one was found.
    pub recovery_action: Option<[f64; 3]>,
    /// With the safety filter on: what it did (its `action` is the one executed).
    pub filter: Option<Filtered>,
    /// The scenario moved the obstacle or the goal after this step.
    pub scene_moved: bool,
}

/// What the safety filter did over an env's life (see [`ReachEnv::filter_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FilterStats {
    /// Steps filtered.
    pub steps: u64,
    /// Actions the QP changed.
    pub projected: u64,
    /// Steps where the QP was infeasible and the relaxed fallback was used.
    pub relaxed: u64,
    /// Steps where the exact check scaled the QP's action back.
    pub backtracked: u64,
}

/// A single reaching environment with its own seeded random stream.
#[derive(Clone, Debug)]
pub struct ReachEnv {
    cfg: EnvConfig,
    arm: Arc<ArmCollision>,
    sampler: TaskSampler,
    rng: ChaCha8Rng,
    joints: [f64; 3],
    ee: [f64; 3],
    episode: Option<Episode>,
    scene: Option<Scene>,
    t: u32,
    done: bool,
    /// The last step collided: the next one executes a random action (type-1/2).
    recovering: bool,
    filter_stats: FilterStats,
}

impl ReachEnv {
    /// A new env; call [`Self::reset`] before stepping.
    pub fn new(cfg: EnvConfig, seed: u64) -> Result<Self> {
        let arm = Arc::new(cfg.build_arm()?);
        Ok(Self::with_arm(cfg, arm, seed))
    }

    /// A new env sharing already-built collision shapes (used by [`crate::VecEnv`]).
    pub fn with_arm(cfg: EnvConfig, arm: Arc<ArmCollision>, seed: u64) -> Self {
        let sampler = TaskSampler::new(cfg.task, cfg.reward.success_radius);
        Self {
            cfg,
            arm,
            sampler,
            rng: ChaCha8Rng::seed_from_u64(seed),
            joints: [0.0; 3],
            ee: [0.0; 3],
            episode: None,
            scene: None,
            t: 0,
            done: true,
            recovering: false,
            filter_stats: FilterStats::default(),
        }
    }

    /// The settings.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }
    /// The robot model.
    pub fn robot(&self) -> &RobotModel {
        self.arm.robot()
    }
    /// The collision shapes.
    pub fn arm(&self) -> &ArmCollision {
        &self.arm
    }
    /// The current episode as it started, if one was started.
    pub fn episode(&self) -> Option<&Episode> {
        self.episode.as_ref()
    }
    /// The obstacle and goal now (they move under a dynamic [`Scenario`]).
    pub fn scene(&self) -> Option<&Scene> {
        self.scene.as_ref()
    }
    /// Current active joints.
    pub fn joints(&self) -> [f64; 3] {
        self.joints
    }
    /// Current TCP position.
    pub fn ee(&self) -> [f64; 3] {
        self.ee
    }
    /// Steps taken in this episode.
    pub fn elapsed(&self) -> u32 {
        self.t
    }
    /// Whether the episode has ended.
    pub fn is_done(&self) -> bool {
        self.done
    }
    /// Whether the next step will execute a random recovery action (the last one collided
    /// under [`CollisionHandling::Store`] or [`CollisionHandling::Skip`]).
    pub fn is_recovering(&self) -> bool {
        self.recovering
    }
    /// Safety filter counts since construction (all zero when the filter is off).
    pub fn filter_stats(&self) -> FilterStats {
        self.filter_stats
    }
    /// Sampler counts since construction.
    pub fn sampler_stats(&self) -> SamplerStats {
        self.sampler.stats
    }

    /// Starts a new episode drawn from the task; `Some(seed)` first reseeds the stream.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        let ep = self.sampler.sample(&mut self.rng, &self.arm)?;
        self.start(ep);
        Ok(())
    }

    /// Starts the given episode. Errors if its start is outside the limits, collides or
    /// leaves the workspace, if the goal is outside the workspace or inside the obstacle,
    /// if the obstacle box is empty or reaches under the table, or if any number is
    /// non-finite.
    pub fn reset_to(&mut self, ep: Episode) -> Result<()> {
        self.robot().check_active(&ep.start_joints)?;
        let finite = ep
            .goal
            .iter()
            .chain(ep.obstacle.min.iter())
            .chain(ep.obstacle.max.iter())
            .all(|v| v.is_finite());
        if !finite {
            return Err(EnvError::InvalidState {
                reason: format!("non-finite goal or obstacle in {ep:?}"),
            });
        }
        let o = &ep.obstacle;
        if (0..3).any(|k| o.min[k] >= o.max[k]) || o.min[2] < 0.0 {
            return Err(EnvError::InvalidState {
                reason: format!(
                    "obstacle {o:?} needs min < max on every axis and must not reach under the table (zmin >= 0)"
                ),
            });
        }
        let ee = self.robot().tcp_position(&ep.start_joints);
        if !self.cfg.workspace.contains(&ee) {
            return Err(EnvError::InvalidState {
                reason: format!("start TCP {ee:?} is outside the workspace"),
            });
        }
        let c = self.arm.check(&ep.start_joints, &ep.obstacle);
        if c.is_collision() {
            return Err(EnvError::InvalidState {
                reason: format!("start configuration collides: {c:?}"),
            });
        }
        let ws = &self.cfg.workspace;
        if !ws.contains(&ep.goal) {
            return Err(EnvError::InvalidState {
                reason: format!("goal {:?} is outside the workspace {ws:?}", ep.goal),
            });
        }
        if ep.obstacle.contains(&ep.goal) {
            return Err(EnvError::InvalidState {
                reason: format!(
                    "goal {:?} is inside the obstacle {:?}",
                    ep.goal, ep.obstacle
                ),
            });
        }
        self.start(Episode { start_ee: ee, ..ep });
        Ok(())
    }

    fn start(&mut self, ep: Episode) {
        self.scene = Some(Scene::start(
            &self.cfg.scenario,
            ep.obstacle,
            ep.goal,
            &mut self.rng,
        ));
        self.joints = ep.start_joints;
        self.ee = ep.start_ee;
        self.episode = Some(ep);
        self.t = 0;
        self.done = false;
        self.recovering = false;
    }

    /// Writes the 15-d state `(j1..j3, ee, obstacle box, goal)` into `out[..15]`.
    pub fn observe(&self, out: &mut [f64]) {
        out[0..3].copy_from_slice(&self.joints);
        out[3..6].copy_from_slice(&self.ee);
        if let Some(sc) = &self.scene {
            out[6..12].copy_from_slice(&sc.obstacle.to_paper());
            out[12..15].copy_from_slice(&sc.goal);
        }
    }

    /// The 15-d state as an array.
    pub fn observation(&self) -> [f64; STATE_DIM] {
        let mut o = [0.0; STATE_DIM];
        self.observe(&mut o);
        o
    }

    /// Checks an action and returns it clipped per the action mode.
    pub fn check_action(&self, a: &[f64], env: usize) -> Result<([f64; 3], bool)> {
        if a.len() != 3 {
            return Err(EnvError::WrongLength {
                what: "action",
                expected: 3,
                got: a.len(),
            });
        }
        if let Some(index) = a.iter().position(|v| !v.is_finite()) {
            return Err(EnvError::NonFiniteAction {
                env,
                index,
                value: a[index],
            });
        }
        if let Some(index) = a.iter().position(|v| v.abs() > 1.0) {
            if self.cfg.action_mode == ActionMode::Strict {
                return Err(EnvError::ActionOutOfBounds {
                    env,
                    index,
                    value: a[index],
                });
            }
            return Ok((std::array::from_fn(|k| a[k].clamp(-1.0, 1.0)), true));
        }
        Ok(([a[0], a[1], a[2]], false))
    }

    /// Whether moving to `joints` is valid: TCP inside the workspace, no contact.
    #[inline]
    fn valid(&self, joints: &[f64; 3], obstacle: &Aabb) -> Option<[f64; 3]> {
        let ee = self.robot().tcp_position(joints);
        if !self.cfg.workspace.contains(&ee) || self.arm.check(joints, obstacle).is_collision() {
            return None;
        }
        Some(ee)
    }

    /// What moving to `joints` does: free, refused at the workspace boundary
    /// ([`WorkspaceExit::Stay`], touching nothing), or a collision. One contact check at
    /// most; none for an exit that is a collision anyway.
    #[inline]
    fn classify(&self, joints: &[f64; 3], obstacle: &Aabb) -> Motion {
        let ee = self.robot().tcp_position(joints);
        let inside = self.cfg.workspace.contains(&ee);
        if !inside && self.cfg.workspace_exit == WorkspaceExit::Collision
            || self.arm.check(joints, obstacle).is_collision()
        {
            return Motion::Collision;
        }
        if inside {
            Motion::Free(ee)
        } else {
            Motion::Blocked
        }
    }

    /// Whether `action` (checked like [`Self::step`]'s) would move the arm without a
    /// collision from where it is now: the "valid action" of the paper's random exploration
    /// (Sec. V-B). Changes nothing; the safety filter and a pending recovery are not
    /// applied. A motion refused at the workspace boundary ([`WorkspaceExit::Stay`]) is
    /// valid. Errors on a bad action or when no episode is running.
    pub fn motion_is_valid(&self, action: &[f64]) -> Result<bool> {
        let (a, _) = self.check_action(action, 0)?;
        let Some(scene) = self.scene.filter(|_| !self.done) else {
            return Err(EnvError::NeedsReset);
        };
        let next = self.robot().step_joints(&self.joints, &a);
        Ok(!matches!(
            self.classify(&next, &scene.obstacle),
            Motion::Collision
        ))
    }

    /// Takes one step. Errors (and changes nothing) on a bad action or a finished episode.
    pub fn step(&mut self, action: &[f64]) -> Result<StepInfo> {
        let (a, clipped) = self.check_action(action, 0)?;
        self.step_checked(&a, clipped)
    }

    /// [`Self::step`] for an action already checked by [`Self::check_action`].
    pub fn step_checked(&mut self, a: &[f64; 3], clipped: bool) -> Result<StepInfo> {
        let Some(mut scene) = self.scene.filter(|_| !self.done) else {
            return Err(EnvError::NeedsReset);
        };
        let mut info = StepInfo {
            clipped,
            ..StepInfo::default()
        };
        let mut a = *a;
        if self.recovering {
            a = std::array::from_fn(|_| self.rng.random_range(-1.0..=1.0));
            info.recovery = true;
        }
        if let Some(cfg) = self.cfg.safety_filter {
            let f = SafetyFilter { cfg }.filter(
                &self.arm,
                &self.joints,
                &a,
                &scene.obstacle,
                &self.cfg.workspace,
            )?;
            a = f.action;
            info.filter = Some(f);
            self.filter_stats.steps += 1;
            match f.outcome {
                FilterOutcome::Projected => self.filter_stats.projected += 1,
                FilterOutcome::Relaxed { .. } => self.filter_stats.relaxed += 1,
                FilterOutcome::Backtracked { .. } => self.filter_stats.backtracked += 1,
                FilterOutcome::Unchanged => {}
            }
        }
        info.action = a;
        let next = self.robot().step_joints(&self.joints, &a);
        self.t += 1;
        let handling = self.cfg.collision_handling;
        self.recovering = false;
        match self.classify(&next, &scene.obstacle) {
            Motion::Free(ee) => {
                self.joints = next;
                self.ee = ee;
                info.reward = self.cfg.reward.reward(&ee, &scene.goal, false);
            }
            Motion::Blocked => {
                info.blocked = true;
                info.reward = self.cfg.reward.reward(&self.ee, &scene.goal, false);
            }
            Motion::Collision => {
                info.collided = true;
                info.reward = self.cfg.reward.collision;
                self.recovering = handling.recovers_by_steps();
                let tries = if handling == CollisionHandling::InStep {
                    self.cfg.recovery_tries
                } else {
                    0
                };
                for _ in 0..tries {
                    let ar: [f64; 3] = std::array::from_fn(|_| self.rng.random_range(-1.0..=1.0));
                    let jr = self.robot().step_joints(&self.joints, &ar);
                    if let Some(ee) = self.valid(&jr, &scene.obstacle) {
                        self.joints = jr;
                        self.ee = ee;
                        info.recovery_action = Some(ar);
                        break;
                    }
                }
            }
        }
        info.success = self.cfg.reward.is_success(&self.ee, &scene.goal);
        info.terminated = info.success || info.collided && handling == CollisionHandling::Terminate;
        info.truncated = !info.terminated && self.t >= self.cfg.max_steps;
        self.done = info.terminated || info.truncated;
        if !self.done {
            let r = self.cfg.reward.success_radius;
            let sc = self.cfg.scenario;
            info.scene_moved = scene.advance(
                &sc,
                self.t,
                &self.arm,
                &self.joints,
                &self.ee,
                &self.cfg.workspace,
                r,
                &mut self.rng,
            )?;
            self.scene = Some(scene);
        }
        Ok(info)
    }
}
