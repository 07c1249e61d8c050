//! Dynamic scenarios: the obstacle and/or the goal move while an episode runs, as in the
//! paper's real-robot test (Sec. V-D, Fig. 6–7), along scripted, seeded paths.
//!
//! - `obstacle-jump`, `goal-jump`, `jump` (both): after step `jump_step` the object is
//!   displaced by `jump_distance` in a horizontal direction drawn from the env's stream;
//!   up to `tries` directions are drawn until the new scene is valid, otherwise it stays.
//! - `obstacle-drift`, `goal-drift`: from the first step the object moves `drift_speed`
//!   metres per step in a horizontal direction drawn at reset; a step of motion that
//!   would make the scene invalid is skipped (the object waits).
//!
//! A scene is valid when the obstacle's centre stays inside the workspace's x/y range
//! (where the samplers draw it), the box
//! does not touch the arm where it stands (the moving obstacle never pushes into the arm:
//! collisions stay the arm's doing, with the paper's −10 and step back), and the goal is
//! inside the workspace, reachable with the gripper down by a configuration that does
//! not touch the obstacle, and not already within the success radius of the TCP.
//! Everything is drawn from the env's seeded stream, so a scenario is deterministic per
//! seed; `static` draws nothing and leaves the paper's environment bit for bit as it was.

use std::fmt;
use std::str::FromStr;

use rand::Rng;

use crate::collision::ArmCollision;
use crate::error::{EnvError, Result};
use crate::names::parse_name;
use crate::reward::distance;
use crate::task::goal_is_valid;
use crate::workspace::Aabb;

/// The scenario names, for messages.
pub const SCENARIO_NAMES: &str =
    "static, obstacle-jump, goal-jump, jump, obstacle-drift, goal-drift";

/// What moves, and how.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum ScenarioKind {
    /// Nothing moves (the paper's training and evaluation setting).
    #[default]
    Static,
    /// The obstacle jumps once.
    ObstacleJump,
    /// The goal jumps once.
    GoalJump,
    /// Both jump at the same step.
    Jump,
    /// The obstacle drifts at constant velocity.
    ObstacleDrift,
    /// The goal drifts at constant velocity.
    GoalDrift,
}

impl ScenarioKind {
    /// Every kind, in [`SCENARIO_NAMES`] order.
    pub const ALL: [ScenarioKind; 6] = [
        ScenarioKind::Static,
        ScenarioKind::ObstacleJump,
        ScenarioKind::GoalJump,
        ScenarioKind::Jump,
        ScenarioKind::ObstacleDrift,
        ScenarioKind::GoalDrift,
    ];

    /// The name used by the CLI and Python.
    pub fn name(&self) -> &'static str {
        match self {
            ScenarioKind::Static => "static",
            ScenarioKind::ObstacleJump => "obstacle-jump",
            ScenarioKind::GoalJump => "goal-jump",
            ScenarioKind::Jump => "jump",
            ScenarioKind::ObstacleDrift => "obstacle-drift",
            ScenarioKind::GoalDrift => "goal-drift",
        }
    }

    fn moves_obstacle(&self) -> bool {
        matches!(
            self,
            ScenarioKind::ObstacleJump | ScenarioKind::Jump | ScenarioKind::ObstacleDrift
        )
    }

    fn moves_goal(&self) -> bool {
        matches!(
            self,
            ScenarioKind::GoalJump | ScenarioKind::Jump | ScenarioKind::GoalDrift
        )
    }

    fn drifts(&self) -> bool {
        matches!(self, ScenarioKind::ObstacleDrift | ScenarioKind::GoalDrift)
    }
}

impl fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ScenarioKind {
    type Err = EnvError;
    fn from_str(s: &str) -> Result<Self> {
        parse_name(
            s,
            &Self::ALL,
            |k, key| k.name() == key,
            "scenario",
            SCENARIO_NAMES,
        )
    }
}

/// A scenario and its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scenario {
    /// What moves.
    pub kind: ScenarioKind,
    /// Jumps happen after this many steps (default 30).
    pub jump_step: u32,
    /// Jump length (m, default 0.15).
    pub jump_distance: f64,
    /// Drift speed (m per step, default 0.003: 0.3 m over a 100-step episode).
    pub drift_speed: f64,
    /// Directions drawn per jump before giving up (default 50).
    pub tries: u32,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            kind: ScenarioKind::Static,
            jump_step: 30,
            jump_distance: 0.15,
            drift_speed: 0.003,
            tries: 50,
        }
    }
}

impl Scenario {
    /// The default parameters for `kind`.
    pub fn of(kind: ScenarioKind) -> Self {
        Self {
            kind,
            ..Self::default()
        }
    }

    /// Checks the parameters; errors name the setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, v: String, reason| {
            Err(EnvError::InvalidConfig {
                field,
                value: v,
                reason,
            })
        };
        if !(self.jump_distance.is_finite() && self.jump_distance > 0.0) {
            return bad(
                "scenario jump_distance",
                self.jump_distance.to_string(),
                "must be positive and finite",
            );
        }
        if !(self.drift_speed.is_finite() && self.drift_speed > 0.0) {
            return bad(
                "scenario drift_speed",
                self.drift_speed.to_string(),
                "must be positive and finite",
            );
        }
        if self.tries == 0 {
            return bad("scenario tries", "0".into(), "must be at least 1");
        }
        Ok(())
    }
}

/// The moving part of an episode: the current obstacle and goal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scene {
    /// Obstacle box now.
    pub obstacle: Aabb,
    /// Goal now.
    pub goal: [f64; 3],
    /// Drift direction (unit, horizontal) drawn at reset, for drift scenarios.
    pub(crate) direction: [f64; 2],
}

fn random_direction(rng: &mut impl Rng) -> [f64; 2] {
    let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    [a.cos(), a.sin()]
}

fn shifted_box(b: &Aabb, d: [f64; 2]) -> Aabb {
    Aabb {
        min: [b.min[0] + d[0], b.min[1] + d[1], b.min[2]],
        max: [b.max[0] + d[0], b.max[1] + d[1], b.max[2]],
    }
}

impl Scene {
    /// The scene at reset; draws the drift direction for drift scenarios only.
    pub(crate) fn start(
        scenario: &Scenario,
        obstacle: Aabb,
        goal: [f64; 3],
        rng: &mut impl Rng,
    ) -> Self {
        let direction = if scenario.kind.drifts() {
            random_direction(rng)
        } else {
            [0.0, 0.0]
        };
        Self {
            obstacle,
            goal,
            direction,
        }
    }

    fn obstacle_ok(
        &self,
        b: &Aabb,
        arm: &ArmCollision,
        joints: &[f64; 3],
        ws: &Aabb,
    ) -> Result<bool> {
        let c = b.center();
        let inside = (0..2).all(|k| c[k] >= ws.min[k] && c[k] <= ws.max[k]);
        Ok(inside && !arm.check(joints, b).is_collision() && goal_is_valid(arm, &self.goal, b)?)
    }

    fn goal_ok(
        &self,
        g: &[f64; 3],
        arm: &ArmCollision,
        ee: &[f64; 3],
        ws: &Aabb,
        radius: f64,
    ) -> Result<bool> {
        Ok(ws.contains(g) && distance(g, ee) >= radius && goal_is_valid(arm, g, &self.obstacle)?)
    }

    /// Moves the scene after step `t` (steps taken so far) with the arm at `joints`
    /// (TCP `ee`). Returns whether anything moved.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn advance(
        &mut self,
        scenario: &Scenario,
        t: u32,
        arm: &ArmCollision,
        joints: &[f64; 3],
        ee: &[f64; 3],
        ws: &Aabb,
        radius: f64,
        rng: &mut impl Rng,
    ) -> Result<bool> {
        let kind = scenario.kind;
        let mut moved = false;
        if kind.drifts() {
            let d = self.direction.map(|v| v * scenario.drift_speed);
            if kind.moves_obstacle() {
                let b = shifted_box(&self.obstacle, d);
                if self.obstacle_ok(&b, arm, joints, ws)? {
                    self.obstacle = b;
                    moved = true;
                }
            } else {
                let g = [self.goal[0] + d[0], self.goal[1] + d[1], self.goal[2]];
                if self.goal_ok(&g, arm, ee, ws, radius)? {
                    self.goal = g;
                    moved = true;
                }
            }
            return Ok(moved);
        }
        if kind == ScenarioKind::Static || t != scenario.jump_step {
            return Ok(false);
        }
        if kind.moves_obstacle() {
            for _ in 0..scenario.tries {
                let d = random_direction(rng).map(|v| v * scenario.jump_distance);
                let b = shifted_box(&self.obstacle, d);
                if self.obstacle_ok(&b, arm, joints, ws)? {
                    self.obstacle = b;
                    moved = true;
                    break;
                }
            }
        }
        if kind.moves_goal() {
            for _ in 0..scenario.tries {
                let d = random_direction(rng).map(|v| v * scenario.jump_distance);
                let g = [self.goal[0] + d[0], self.goal[1] + d[1], self.goal[2]];
                if self.goal_ok(&g, arm, ee, ws, radius)? {
                    self.goal = g;
                    moved = true;
                    break;
                }
            }
        }
        Ok(moved)
    }
}
