//! The paper's three tasks (Sec. V-A) and their episode samplers.
//!
//! Every start and goal is verified, never assumed: the start is an end-effector point
//! with a gripper-down IK branch within the joint limits whose configuration is
//! collision-free; the goal must have such a branch too. Points that fail are redrawn, and
//! the counts of each rejection are kept in [`SamplerStats`].

use rand::Rng;
use silp_kin::{IkSolution, RobotModel};

use crate::collision::ArmCollision;
use crate::error::{EnvError, Result};
use crate::reward::distance;
use crate::workspace::{Aabb, WORKSPACE};

/// One of the paper's tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TaskId {
    /// Start right of the obstacle, goal left of it: one mode of behaviour.
    Task1,
    /// Start and goal anywhere in the workspace, the obstacle centre in the authors' region
    /// [`OBSTACLE_XY`], with `d2 > d1 > d3` (SILP+ §4.1).
    Task2,
    /// Task 2 with one of three box shapes drawn per episode.
    Task3,
    /// Task 2 with the obstacle centre drawn over the whole workspace: our first reading,
    /// kept so that results made with it stay reproducible (docs/DESIGN.md "Tasks").
    Task2Wide,
    /// Task 3 with the obstacle centre drawn over the whole workspace (see [`Self::Task2Wide`]).
    Task3Wide,
}

/// Valid task names, for error messages.
pub const TASK_NAMES: &str = "1, 2, 3 (or task1, task2, task3), task2-wide, task3-wide";

impl std::str::FromStr for TaskId {
    type Err = EnvError;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "1" | "task1" => Ok(Self::Task1),
            "2" | "task2" => Ok(Self::Task2),
            "3" | "task3" => Ok(Self::Task3),
            "2-wide" | "task2-wide" => Ok(Self::Task2Wide),
            "3-wide" | "task3-wide" => Ok(Self::Task3Wide),
            _ => Err(EnvError::UnknownTask {
                given: s.to_string(),
                valid: TASK_NAMES,
            }),
        }
    }
}

impl std::fmt::Display for TaskId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let wide = if self.is_wide() { "-wide" } else { "" };
        write!(f, "task{}{wide}", self.number())
    }
}

impl TaskId {
    /// Every task and variant.
    pub const ALL: [Self; 5] = [
        Self::Task1,
        Self::Task2,
        Self::Task3,
        Self::Task2Wide,
        Self::Task3Wide,
    ];

    /// The paper's task number, 1, 2 or 3 (a wide variant gives its task's).
    pub fn number(&self) -> u8 {
        match self {
            Self::Task1 => 1,
            Self::Task2 | Self::Task2Wide => 2,
            Self::Task3 | Self::Task3Wide => 3,
        }
    }
    /// Whether the obstacle centre is drawn over the whole workspace (our first reading).
    pub fn is_wide(&self) -> bool {
        matches!(self, Self::Task2Wide | Self::Task3Wide)
    }
    /// From 1, 2 or 3.
    pub fn from_number(n: i64) -> Result<Self> {
        n.to_string().parse()
    }
}

/// Obstacle footprint and height (m): "width, height" in the paper; the footprint is
/// square. Task 1 and 2 use the first; Task 3 draws one of the three per episode.
pub const OBSTACLE_SHAPES: [(f64, f64); 3] = [(0.2, 0.3), (0.3, 0.3), (0.3, 0.4)];
/// Task 1 start region of the end effector.
pub const TASK1_START: Aabb = Aabb {
    min: [0.1, -0.3, 0.0],
    max: [0.8, 0.3, 0.2],
};
/// Obstacle-centre region of Tasks 1–3 (z is half the obstacle height: it stands on the
/// table). SILP+ §4.1 on Task 2: "The obstacle's position (the center of the mass) is
/// limited to x ∈ [0.3, 0.7] m, y ∈ [0.1, 0.4] m, z = 0.15 m".
pub const OBSTACLE_XY: Aabb = Aabb {
    min: [0.3, 0.1, 0.0],
    max: [0.7, 0.4, 0.0],
};
/// Task 1's obstacle-centre region: [`OBSTACLE_XY`].
pub const TASK1_OBSTACLE_XY: Aabb = OBSTACLE_XY;
/// Task 1 goal region.
pub const TASK1_GOAL: Aabb = Aabb {
    min: [0.0, 0.5, 0.0],
    max: [0.4, 0.8, 0.4],
};

/// A sampled episode: start configuration, obstacle box, goal point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode {
    /// Start active joints.
    pub start_joints: [f64; 3],
    /// Start TCP position (FK of the start joints).
    pub start_ee: [f64; 3],
    /// Obstacle box.
    pub obstacle: Aabb,
    /// Goal TCP position.
    pub goal: [f64; 3],
}

/// Counts of what the sampler drew and why it rejected draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SamplerStats {
    /// Complete draws (start, goal, obstacle).
    pub draws: u64,
    /// Accepted episodes.
    pub accepted: u64,
    /// Rejected: Task 2/3 distance ordering `d2 > d1 > d3` failed.
    pub order_rejected: u64,
    /// Rejected: no IK branch within limits for the start point.
    pub start_unreachable: u64,
    /// Rejected: every reachable start configuration collides.
    pub start_colliding: u64,
    /// Rejected: no IK branch within limits for the goal point.
    pub goal_unreachable: u64,
    /// Rejected: every reachable goal configuration collides.
    pub goal_colliding: u64,
    /// Rejected: the start already satisfies the goal.
    pub start_at_goal: u64,
}

/// Outcome of checking one end-effector point.
enum PointCheck {
    /// The collision-free gripper-down IK branches, in IK order (front before back,
    /// elbow up before down); never empty.
    Free(Vec<IkSolution>),
    Unreachable,
    Colliding,
}

fn check_point(arm: &ArmCollision, p: &[f64; 3], obstacle: &Aabb) -> Result<PointCheck> {
    let sols = arm.robot().ik_gripper_down(p)?;
    if sols.is_empty() {
        return Ok(PointCheck::Unreachable);
    }
    let free: Vec<IkSolution> = sols
        .into_iter()
        .filter(|s| !arm.check(&s.joints, obstacle).is_collision())
        .collect();
    Ok(if free.is_empty() {
        PointCheck::Colliding
    } else {
        PointCheck::Free(free)
    })
}

/// Whether `goal` is reachable with the gripper down by a configuration that does not
/// touch `obstacle` (the sampler's goal test, reused by moving scenes).
/// Stops at the first free branch: moving scenes call it on every move.
pub(crate) fn goal_is_valid(arm: &ArmCollision, goal: &[f64; 3], obstacle: &Aabb) -> Result<bool> {
    Ok(arm
        .robot()
        .ik_gripper_down(goal)?
        .iter()
        .any(|s| !arm.check(&s.joints, obstacle).is_collision()))
}

/// The start configuration: the first start branch whose family (front/back, elbow
/// up/down) some free goal branch shares, else the first start branch. Moving between
/// families passes the stretched-arm singularity or the far side of the pan window, which
/// is not what the paper's tasks are about (docs/DESIGN.md, "Tasks").
fn start_branch(start: &[IkSolution], goal: &[IkSolution]) -> [f64; 3] {
    start
        .iter()
        .find(|s| {
            goal.iter()
                .any(|g| g.front == s.front && g.elbow_up == s.elbow_up)
        })
        .unwrap_or(&start[0])
        .joints
}

/// Draws episodes of a task.
#[derive(Clone, Debug)]
pub struct TaskSampler {
    /// The task.
    pub task: TaskId,
    /// Success radius; a start within it of the goal is redrawn.
    pub success_radius: f64,
    /// Most draws per episode before [`EnvError::SamplerExhausted`].
    pub max_tries: u32,
    /// Running counts.
    pub stats: SamplerStats,
}

impl TaskSampler {
    /// A sampler for `task` (10 000 tries per episode).
    pub fn new(task: TaskId, success_radius: f64) -> Self {
        Self {
            task,
            success_radius,
            max_tries: 10_000,
            stats: SamplerStats::default(),
        }
    }

    /// Draws one valid episode.
    pub fn sample(&mut self, rng: &mut impl Rng, arm: &ArmCollision) -> Result<Episode> {
        for _ in 0..self.max_tries {
            if let Some(ep) = self.draw(rng, arm)? {
                self.stats.accepted += 1;
                return Ok(ep);
            }
        }
        Err(EnvError::SamplerExhausted {
            task: self.task.to_string(),
            tries: self.max_tries,
        })
    }

    fn draw(&mut self, rng: &mut impl Rng, arm: &ArmCollision) -> Result<Option<Episode>> {
        self.stats.draws += 1;
        let (w, h) = match self.task {
            TaskId::Task3 | TaskId::Task3Wide => {
                OBSTACLE_SHAPES[rng.random_range(0..OBSTACLE_SHAPES.len())]
            }
            _ => OBSTACLE_SHAPES[0],
        };
        let (start, obstacle_c, goal) = match self.task {
            TaskId::Task1 => {
                let s = TASK1_START.sample(rng);
                let o = TASK1_OBSTACLE_XY.sample(rng);
                let g = TASK1_GOAL.sample(rng);
                (s, [o[0], o[1], h / 2.0], g)
            }
            task => {
                let s = WORKSPACE.sample(rng);
                let o = if task.is_wide() {
                    WORKSPACE.sample(rng)
                } else {
                    OBSTACLE_XY.sample(rng)
                };
                let g = WORKSPACE.sample(rng);
                let o = [o[0], o[1], h / 2.0];
                let (d1, d2, d3) = (distance(&s, &o), distance(&s, &g), distance(&o, &g));
                if !(d2 > d1 && d1 > d3) {
                    self.stats.order_rejected += 1;
                    return Ok(None);
                }
                (s, o, g)
            }
        };
        if distance(&start, &goal) < self.success_radius {
            self.stats.start_at_goal += 1;
            return Ok(None);
        }
        let obstacle = Aabb::from_center_size(obstacle_c, [w, w, h]);
        let start_free = match check_point(arm, &start, &obstacle)? {
            PointCheck::Free(free) => free,
            PointCheck::Unreachable => {
                self.stats.start_unreachable += 1;
                return Ok(None);
            }
            PointCheck::Colliding => {
                self.stats.start_colliding += 1;
                return Ok(None);
            }
        };
        let goal_free = match check_point(arm, &goal, &obstacle)? {
            PointCheck::Free(free) => free,
            PointCheck::Unreachable => {
                self.stats.goal_unreachable += 1;
                return Ok(None);
            }
            PointCheck::Colliding => {
                self.stats.goal_colliding += 1;
                return Ok(None);
            }
        };
        let start_joints = start_branch(&start_free, &goal_free);
        let start_ee = arm.robot().tcp_position(&start_joints);
        Ok(Some(Episode {
            start_joints,
            start_ee,
            obstacle,
            goal,
        }))
    }
}

/// Whether a TCP point is reachable with the gripper down within `robot`'s limits.
pub fn reachable(robot: &RobotModel, p: &[f64; 3]) -> Result<bool> {
    Ok(!robot.ik_gripper_down(p)?.is_empty())
}
