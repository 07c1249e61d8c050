//! SILP's online demonstration generation for whole episodes (paper Sec. IV-B, Alg. 1):
//! validate the visited states, pick the goal (hindsight), plan on the roadmap with A*,
//! relabel the path into transitions.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silp_env::{distance, split_seed, Aabb, ArmCollision, RewardConfig, WORKSPACE};
use silp_kin::{RobotModel, EE, GOAL, OBSTACLE, STATE_DIM};

use crate::demo::DemoBatch;
use crate::error::{GraphError, Result};
use crate::finish::{finish_demos, FinishConfig};
use crate::hindsight::{choose_goal, GoalChoice, HindsightStrategy};
use crate::motion_check::{MotionChecker, DEFAULT_RESOLUTION};
use crate::relabel::relabel_path;
use crate::roadmap::{check_distance, Roadmap, DEFAULT_D};

/// Largest distance (m) allowed between a state's stored end effector and forward
/// kinematics of its joints: loose enough for states kept in `float32`, tight enough to
/// catch a wrong robot model or tool length.
pub const EE_TOLERANCE: f64 = 1e-4;

/// Settings of SILP's demonstration planner.
#[derive(Clone, Debug, PartialEq)]
pub struct SilpPlanConfig {
    /// Roadmap connection distance `d` (m) between end effectors; default 0.15 (SILP+).
    pub d: f64,
    /// Goal choice when the real goal was not reached; default `final`.
    pub strategy: HindsightStrategy,
    /// Collision-check proximity edges (SILP+) before a demo may use them; default off
    /// (the paper assumes edges shorter than `d` are safe). Checked lazily along the path
    /// A* proposes, with [`MotionChecker`] on the joint-space segment the demo follows.
    pub check_edges: bool,
    /// Joint-space interpolation resolution for `check_edges` (rad); default 0.02.
    pub edge_resolution: f64,
    /// Reward and success radius of the relabelled transitions.
    pub reward: RewardConfig,
    /// Workspace the TCP must stay in for `check_edges` (the env's, by default).
    pub workspace: Aabb,
    /// Seed of the `random` strategy; episode `e` of a batch draws from
    /// `ChaCha8(split_seed(seed, e))`, so results do not depend on how episodes are batched.
    pub seed: u64,
    /// Goal-completion segments after each episode's demo ([`crate::finish_demos`]; ours,
    /// not the paper's); default off.
    pub finish: Option<FinishConfig>,
}

impl Default for SilpPlanConfig {
    fn default() -> Self {
        Self {
            d: DEFAULT_D,
            strategy: HindsightStrategy::Final,
            check_edges: false,
            edge_resolution: DEFAULT_RESOLUTION,
            reward: RewardConfig::default(),
            workspace: WORKSPACE,
            seed: 0,
            finish: None,
        }
    }
}

impl SilpPlanConfig {
    /// Checks every value; errors name the setting.
    pub fn validate(&self) -> Result<()> {
        check_distance(self.d)?;
        let bad = |field, value: String, reason| {
            Err(GraphError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        if !(self.edge_resolution.is_finite() && self.edge_resolution > 0.0) {
            return bad(
                "edge_resolution",
                self.edge_resolution.to_string(),
                "must be positive and finite (rad)",
            );
        }
        self.reward.validate()?;
        self.workspace.validate_workspace()?;
        if let Some(f) = &self.finish {
            f.validate()?;
        }
        Ok(())
    }
}

/// Where an episode's demonstration came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DemoSource {
    /// The A* path on the roadmap.
    Planned,
    /// The raw trajectory from the start to the goal node: the planned demo would have had
    /// more transitions, or a longer end-effector path, than what the agent did.
    RawSegment,
    /// Nothing: the goal node is the start.
    Empty,
}

/// What planning one episode did.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodePlan {
    /// Episode index in the batch.
    pub episode: usize,
    /// States in the episode.
    pub states: usize,
    /// Goal node (row within the episode).
    pub goal_index: usize,
    /// Goal written into the demo's states.
    pub goal: [f64; 3],
    /// `true` for a hindsight (virtual) goal, `false` when the real goal was reached.
    pub relabelled: bool,
    /// A* node path from the start (row 0) to the goal node; empty for [`DemoSource::Empty`].
    pub path: Vec<usize>,
    /// End-effector length of `path` (m).
    pub path_cost: f64,
    /// End-effector length of the raw trajectory from the start to the goal node (m).
    pub raw_cost: f64,
    /// Which demo was emitted.
    pub source: DemoSource,
    /// Transitions emitted.
    pub transitions: usize,
    /// Nodes A* expanded (over all its searches).
    pub expanded: usize,
    /// Proximity edges collision-checked (`check_edges`).
    pub edges_checked: usize,
    /// Proximity edges rejected by the check.
    pub edges_rejected: usize,
    /// Goal-completion transitions emitted after the demo (`finish`; 0 when off).
    pub finish_transitions: usize,
}

/// SILP's demonstration planner: a robot model, settings, and (with `check_edges` or
/// `finish`) the collision shapes, built once and used for every episode.
#[derive(Clone, Debug)]
pub struct SilpPlanner {
    robot: RobotModel,
    cfg: SilpPlanConfig,
    checker: Option<MotionChecker>,
}

impl SilpPlanner {
    /// A planner for `robot` with `cfg` (validated).
    pub fn new(robot: &RobotModel, cfg: SilpPlanConfig) -> Result<Self> {
        cfg.validate()?;
        let checker = if cfg.check_edges || cfg.finish.is_some() {
            Some(MotionChecker::new(
                ArmCollision::new(robot)?,
                cfg.workspace,
                cfg.edge_resolution,
            )?)
        } else {
            None
        };
        Ok(Self {
            robot: robot.clone(),
            cfg,
            checker,
        })
    }

    /// The settings.
    pub fn config(&self) -> &SilpPlanConfig {
        &self.cfg
    }

    /// The robot model.
    pub fn robot(&self) -> &RobotModel {
        &self.robot
    }

    /// Checks the rows `rows` of `states` (one episode) and returns their end-effector
    /// positions by forward kinematics.
    fn validate_rows(
        &self,
        states: &[f64],
        rows: std::ops::Range<usize>,
        episode: usize,
    ) -> Result<Vec<[f64; 3]>> {
        if rows.is_empty() {
            return Err(GraphError::EmptyEpisode { episode });
        }
        let limits = self.robot.active_limits();
        let first = &states[rows.start * STATE_DIM..(rows.start + 1) * STATE_DIM];
        let mut ee = Vec::with_capacity(rows.len());
        for row in rows.clone() {
            let s = &states[row * STATE_DIM..(row + 1) * STATE_DIM];
            if let Some(col) = s.iter().position(|v| !v.is_finite()) {
                return Err(GraphError::NonFiniteState {
                    row,
                    col,
                    value: s[col],
                });
            }
            for (joint, lim) in limits.iter().enumerate() {
                let value = s[joint];
                if value < lim.lower || value > lim.upper {
                    return Err(GraphError::JointOutOfLimits {
                        row,
                        joint,
                        value,
                        lower: lim.lower,
                        upper: lim.upper,
                    });
                }
            }
            for col in OBSTACLE.start..GOAL.end {
                if s[col] != first[col] {
                    return Err(GraphError::EpisodeMismatch {
                        row,
                        col,
                        value: s[col],
                        first: first[col],
                    });
                }
            }
            let p = self.robot.tcp_position(&[s[0], s[1], s[2]]);
            let error = distance(&p, &s[EE]);
            if error > EE_TOLERANCE {
                return Err(GraphError::InconsistentEe {
                    row,
                    error,
                    tolerance: EE_TOLERANCE,
                });
            }
            ee.push(p);
        }
        Ok(ee)
    }

    /// Picks the goal of the episode in rows `rows` of `states` and plans to it.
    fn plan_rows(
        &self,
        states: &[f64],
        rows: std::ops::Range<usize>,
        episode: usize,
        reached: Option<bool>,
        out: &mut DemoBatch,
    ) -> Result<EpisodePlan> {
        let ee = self.validate_rows(states, rows.clone(), episode)?;
        let n = ee.len();
        let g0 = rows.start * STATE_DIM + GOAL.start;
        let real_goal = [states[g0], states[g0 + 1], states[g0 + 2]];
        let reached = reached.unwrap_or_else(|| self.cfg.reward.is_success(&ee[n - 1], &real_goal));
        let mut rng = ChaCha8Rng::seed_from_u64(split_seed(self.cfg.seed, episode as u64));
        let choice = choose_goal(self.cfg.strategy, &ee, &real_goal, reached, &mut rng);
        let mut plan = self.plan_validated(states, rows.clone(), &ee, episode, choice, out)?;
        if let (Some(f), Some(c)) = (&self.cfg.finish, &self.checker) {
            let tag = u32::try_from(episode).unwrap_or(u32::MAX);
            let span = &states[rows.start * STATE_DIM..rows.end * STATE_DIM];
            let st = finish_demos(&self.robot, c, span, &ee, f, &self.cfg.reward, tag, out)?;
            plan.finish_transitions = st.transitions;
        }
        Ok(plan)
    }

    /// Plans from the start of an already validated episode (rows `rows`, end effectors
    /// `ee`) to `choice`, appending the transitions to `out`.
    fn plan_validated(
        &self,
        states: &[f64],
        rows: std::ops::Range<usize>,
        ee: &[[f64; 3]],
        episode: usize,
        choice: GoalChoice,
        out: &mut DemoBatch,
    ) -> Result<EpisodePlan> {
        let n = ee.len();
        let row = |i: usize| -> [f64; STATE_DIM] {
            let r = rows.start + i;
            std::array::from_fn(|k| states[r * STATE_DIM + k])
        };
        let start = row(0);
        let obstacle = Aabb::from_paper(&start[OBSTACLE]);
        let g = choice.index;
        if g >= n {
            return Err(GraphError::GoalIndexOutOfRange { index: g, len: n });
        }
        let raw_cost: f64 = (1..=g).map(|t| distance(&ee[t - 1], &ee[t])).sum();
        let mut plan = EpisodePlan {
            episode,
            states: n,
            goal_index: g,
            goal: choice.goal,
            relabelled: choice.relabelled,
            path: Vec::new(),
            path_cost: 0.0,
            raw_cost,
            source: DemoSource::Empty,
            transitions: 0,
            expanded: 0,
            edges_checked: 0,
            edges_rejected: 0,
            finish_transitions: 0,
        };
        if g == 0 {
            return Ok(plan);
        }
        let roadmap = Roadmap::build(ee, self.cfg.d)?;
        let edge_checker = self.checker.as_ref().filter(|_| self.cfg.check_edges);
        let path = match edge_checker {
            None => roadmap.shortest_path(0, g),
            Some(c) => {
                let (p, st) = roadmap.shortest_path_checked(0, g, |i, j| {
                    let (a, b) = (row(i), row(j));
                    c.segment_free(&[a[0], a[1], a[2]], &[b[0], b[1], b[2]], &obstacle)
                });
                plan.edges_checked = st.checked;
                plan.edges_rejected = st.rejected;
                plan.expanded = st.expanded;
                p
            }
        };
        // The trajectory edges connect every pair of nodes, so A* always finds a path; the
        // raw segment stands in should it not.
        let nodes: Vec<usize> = path
            .as_ref()
            .map_or_else(|| (0..=g).collect(), |p| p.nodes.clone());
        plan.path_cost = path.as_ref().map_or(raw_cost, |p| p.cost);
        if edge_checker.is_none() {
            plan.expanded = path.as_ref().map_or(0, |p| p.expanded);
        }
        let joints = |i: usize| {
            let s = row(i);
            [s[0], s[1], s[2]]
        };
        let tag = u32::try_from(episode).unwrap_or(u32::MAX);
        let mark = out.len();
        let planned = relabel_path(
            &self.robot,
            &start,
            nodes[1..].iter().map(|&i| joints(i)),
            &choice.goal,
            &self.cfg.reward,
            tag,
            out,
        )?;
        plan.source = DemoSource::Planned;
        plan.transitions = planned.transitions;
        let is_raw = nodes.len() == g + 1 && nodes.iter().enumerate().all(|(k, &i)| k == i);
        if is_raw {
            plan.path = nodes;
            return Ok(plan);
        }
        let mut raw_demo = DemoBatch::new();
        let raw = relabel_path(
            &self.robot,
            &start,
            (1..=g).map(joints),
            &choice.goal,
            &self.cfg.reward,
            tag,
            &mut raw_demo,
        )?;
        // A demo is never longer than what the agent did, in steps or in end-effector path.
        if planned.transitions > raw.transitions || planned.ee_length > raw.ee_length {
            out.truncate(mark);
            out.append(&mut raw_demo);
            plan.source = DemoSource::RawSegment;
            plan.transitions = raw.transitions;
        }
        plan.path = nodes;
        Ok(plan)
    }

    /// [`plan_demos`] with this planner's model and settings, appending to `out`.
    /// `reached` overrides the real-goal test (`None`: the last state within the success
    /// radius of the goal). The episode is tagged 0 and draws the `random` strategy from
    /// `split_seed(seed, 0)`.
    pub fn plan_episode(
        &self,
        states: &[f64],
        reached: Option<bool>,
        out: &mut DemoBatch,
    ) -> Result<EpisodePlan> {
        let rows = check_rows(states)?;
        self.plan_rows(states, 0..rows, 0, reached, out)
    }

    /// Plans one episode (rows of 15, as for [`plan_demos`]) to the goal node `goal_index`
    /// chosen by the caller, with `goal` written into the demo's states (`None`: the goal
    /// node's end effector, a hindsight goal). Tagged episode 0.
    pub fn plan_to(
        &self,
        states: &[f64],
        goal_index: usize,
        goal: Option<[f64; 3]>,
        out: &mut DemoBatch,
    ) -> Result<EpisodePlan> {
        let rows = check_rows(states)?;
        let ee = self.validate_rows(states, 0..rows, 0)?;
        if goal_index >= rows {
            return Err(GraphError::GoalIndexOutOfRange {
                index: goal_index,
                len: rows,
            });
        }
        if let Some(g) = goal {
            if let Some(k) = g.iter().position(|v| !v.is_finite()) {
                return Err(GraphError::NonFiniteState {
                    row: goal_index,
                    col: GOAL.start + k,
                    value: g[k],
                });
            }
        }
        let choice = GoalChoice {
            index: goal_index,
            goal: goal.unwrap_or(ee[goal_index]),
            relabelled: goal.is_none(),
        };
        self.plan_validated(states, 0..rows, &ee, 0, choice, out)
    }

    /// [`plan_demos_batch`] with this planner's model and settings.
    pub fn plan_batch(
        &self,
        states: &[f64],
        offsets: &[usize],
        reached: Option<&[bool]>,
    ) -> Result<(DemoBatch, Vec<EpisodePlan>)> {
        self.plan_batch_interruptible(states, offsets, reached, &mut || false)
    }

    /// [`SilpPlanner::plan_batch`] that calls `interrupted` before each episode and returns
    /// [`GraphError::Interrupted`] as soon as it answers `true`.
    pub fn plan_batch_interruptible(
        &self,
        states: &[f64],
        offsets: &[usize],
        reached: Option<&[bool]>,
        interrupted: &mut dyn FnMut() -> bool,
    ) -> Result<(DemoBatch, Vec<EpisodePlan>)> {
        let rows = check_rows(states)?;
        if offsets.len() < 2 {
            return Err(GraphError::WrongLength {
                what: "offsets (episodes + 1)",
                expected: 2,
                got: offsets.len(),
            });
        }
        let n_eps = offsets.len() - 1;
        for (index, &offset) in offsets.iter().enumerate() {
            let ok = match index {
                0 => offset == 0,
                _ => offset >= offsets[index - 1] && offset <= rows,
            } && (index < n_eps || offset == rows);
            if !ok {
                return Err(GraphError::InvalidOffsets {
                    index,
                    offset,
                    rows,
                });
            }
        }
        if let Some(r) = reached {
            if r.len() != n_eps {
                return Err(GraphError::WrongLength {
                    what: "reached",
                    expected: n_eps,
                    got: r.len(),
                });
            }
        }
        let mut out = DemoBatch::new();
        let mut plans = Vec::with_capacity(n_eps);
        for e in 0..n_eps {
            let len = offsets[e + 1] - offsets[e];
            if len > MAX_PLAN_STATES {
                return Err(GraphError::InvalidConfig {
                    field: "states",
                    value: format!("episode {e} with {len} rows"),
                    reason: "an episode may have at most MAX_PLAN_STATES (10 000) states",
                });
            }
        }
        for e in 0..n_eps {
            if interrupted() {
                return Err(GraphError::Interrupted);
            }
            let flag = reached.map(|r| r[e]);
            plans.push(self.plan_rows(states, offsets[e]..offsets[e + 1], e, flag, &mut out)?);
        }
        Ok((out, plans))
    }
}

/// The longest episode a batch may hold: its roadmap is `O(rows²)` (100 × the paper's T).
pub const MAX_PLAN_STATES: usize = 10_000;

fn check_rows(states: &[f64]) -> Result<usize> {
    if states.len() % STATE_DIM != 0 {
        return Err(GraphError::WrongLength {
            what: "states (rows of 15)",
            expected: (states.len() / STATE_DIM + 1) * STATE_DIM,
            got: states.len(),
        });
    }
    Ok(states.len() / STATE_DIM)
}

/// Plans SILP demonstrations for one episode: `states` holds its visited states in order,
/// rows of 15 (`j1..j3, ee, obstacle box, goal`), the first being the start.
///
/// Steps: the goal node is chosen by [`choose_goal`] (the last state with the real goal when
/// it was reached, otherwise `cfg.strategy`'s virtual goal); A* finds the shortest
/// end-effector path on the [`Roadmap`] from the start to it (with `cfg.check_edges`,
/// proximity edges whose joint-space segment collides are dropped); [`relabel_path`]
/// turns the path into transitions. If that demo has more transitions, or a longer
/// end-effector path, than the raw trajectory from the start to the goal node relabelled the
/// same way, the raw segment is emitted instead ([`DemoSource::RawSegment`]), so a demo is
/// never longer than what the agent did.
///
/// End-effector positions are recomputed by forward kinematics and must agree with the
/// stored ones within [`EE_TOLERANCE`]. Errors: [`GraphError::WrongLength`] (not rows of 15),
/// [`GraphError::EmptyEpisode`], [`GraphError::NonFiniteState`],
/// [`GraphError::JointOutOfLimits`], [`GraphError::InconsistentEe`],
/// [`GraphError::EpisodeMismatch`] (obstacle or goal changes within the episode), and
/// invalid settings. An episode of one state gives an empty demo ([`DemoSource::Empty`]).
///
/// [`choose_goal`]: crate::choose_goal
pub fn plan_demos(
    states: &[f64],
    robot: &RobotModel,
    cfg: &SilpPlanConfig,
) -> Result<(DemoBatch, EpisodePlan)> {
    let planner = SilpPlanner::new(robot, cfg.clone())?;
    let mut out = DemoBatch::new();
    let plan = planner.plan_episode(states, None, &mut out)?;
    Ok((out, plan))
}

/// [`plan_demos`] for many episodes: `states` holds every episode's rows back to back and
/// episode `e` is rows `offsets[e]..offsets[e + 1]` (`offsets` rises from 0 to the number of
/// rows; `n_episodes + 1` entries). `reached[e]`, when given, says whether episode `e`
/// reached its real goal (e.g. the env's `terminated`); `None` tests the last state against
/// the success radius. Episodes are planned in order on one thread, deterministically;
/// transitions carry their episode index. The first invalid episode's error is returned.
pub fn plan_demos_batch(
    states: &[f64],
    offsets: &[usize],
    reached: Option<&[bool]>,
    robot: &RobotModel,
    cfg: &SilpPlanConfig,
) -> Result<(DemoBatch, Vec<EpisodePlan>)> {
    SilpPlanner::new(robot, cfg.clone())?.plan_batch(states, offsets, reached)
}
