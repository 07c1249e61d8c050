//! A probabilistic roadmap (Kavraki et al., IEEE T-RA 1996) in the arm's three-joint
//! configuration space: the classical planner SILP's roadmap on visited states is compared
//! with, and a scripted expert ([`prm_actions`]).
//!
//! Note on Task 2: with the shoulder pan limited to [−π, π] and the TCP kept inside the
//! workspace (x ≥ 0), the configurations that reach back over the base with pan below
//! about −π/2 form a region cut off from the rest: the pan cannot cross ±π, and a roadmap of
//! 4000 samples never joins the two. In 26 of 50 sampled Task 2 episodes every valid IK
//! branch of the goal lies on the other side of that seam from the start, so no
//! limit-respecting motion reaches it and the PRM answers [`PrmOutcome::NoPath`] there
//! however many samples it draws (`examples/prm_table.rs`).

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::{Aabb, ArmCollision, WORKSPACE};
use silp_kin::ACTION_SCALE;

use crate::adjacency::{Adjacency, Graph};
use crate::astar::astar;
use crate::error::{GraphError, Result};
use crate::motion_check::{action_steps, MotionChecker, DEFAULT_RESOLUTION};

/// PRM settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PrmConfig {
    /// Configurations drawn uniformly within the active joint limits (default 500); only
    /// the valid ones become nodes.
    pub samples: usize,
    /// Each node is joined to its `k` nearest nodes in joint space (default 10; the
    /// k-nearest PRM of Karaman & Frazzoli, IJRR 2011); an edge is kept when its joint-space
    /// segment is valid. The query's start and goal configurations connect the same way.
    pub k: usize,
    /// Interpolation resolution of the edge check (rad), default 0.02; see
    /// [`MotionChecker`].
    pub resolution: f64,
    /// TCP workspace (the env's by default).
    pub workspace: Aabb,
    /// Seed of the sample stream.
    pub seed: u64,
}

impl Default for PrmConfig {
    fn default() -> Self {
        Self {
            samples: 500,
            k: 10,
            resolution: DEFAULT_RESOLUTION,
            workspace: WORKSPACE,
            seed: 0,
        }
    }
}

/// The most configurations one roadmap draws.
pub const MAX_PRM_SAMPLES: usize = 1_000_000;
/// The most neighbours a node is joined to.
pub const MAX_PRM_K: usize = 1_000;
/// The most candidate edges `samples × k` a roadmap may hold (20 M, ~320 MB of pairs).
pub const MAX_PRM_EDGES: usize = 20_000_000;
/// The finest edge-check resolution (rad): a full-range edge is then ~10^5 checks.
pub const MIN_PRM_RESOLUTION: f64 = 1e-4;

impl PrmConfig {
    /// Checks every value against its documented bounds; errors name the setting, so no
    /// argument can make a build allocate without limit or run without end.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, value: String, reason| {
            Err(GraphError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        if self.k == 0 || self.k > MAX_PRM_K {
            return bad(
                "k",
                self.k.to_string(),
                "must be between 1 and MAX_PRM_K (1000)",
            );
        }
        if self.samples > MAX_PRM_SAMPLES {
            return bad(
                "samples",
                self.samples.to_string(),
                "must be at most MAX_PRM_SAMPLES (1 000 000)",
            );
        }
        if self.samples.saturating_mul(self.k) > MAX_PRM_EDGES {
            return bad(
                "k",
                format!("{} with {} samples", self.k, self.samples),
                "samples × k must be at most MAX_PRM_EDGES (20 000 000)",
            );
        }
        if !(self.resolution.is_finite() && self.resolution >= MIN_PRM_RESOLUTION) {
            return bad(
                "resolution",
                self.resolution.to_string(),
                "must be finite and at least MIN_PRM_RESOLUTION (1e-4 rad)",
            );
        }
        self.workspace.validate_workspace()?;
        Ok(())
    }
}

/// Samples drawn between two interrupt checks of [`PrmPlanner::build_interruptible`].
pub const INTERRUPT_EVERY: usize = 4096;

/// Counts and timing of a roadmap build.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrmStats {
    /// Configurations drawn.
    pub samples: usize,
    /// Valid configurations kept as nodes.
    pub nodes: usize,
    /// Candidate edges (distinct k-nearest pairs) checked.
    pub candidate_edges: usize,
    /// Edges kept.
    pub edges: usize,
    /// Configurations collision-checked in edge checks.
    pub edge_checks: usize,
    /// Wall time of the build.
    pub build_time: Duration,
}

/// A joint-space path found by a query.
#[derive(Clone, Debug, PartialEq)]
pub struct PrmPath {
    /// Configurations from the start to a goal configuration, both included.
    pub waypoints: Vec<[f64; 3]>,
    /// Joint-space length (rad).
    pub cost: f64,
}

/// Result of a PRM query. Only [`PrmOutcome::Found`] holds a path.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum PrmOutcome {
    /// A path was found.
    Found(PrmPath),
    /// The start configuration collides or its TCP is outside the workspace.
    StartInvalid,
    /// The goal position has no gripper-down IK branch within the joint limits.
    GoalUnreachable,
    /// Every IK branch of the goal collides or leaves the workspace.
    GoalInvalid,
    /// Start and goal configurations are valid but not connected through the roadmap.
    NoPath,
}

/// A PRM query's outcome and time.
#[derive(Clone, Debug, PartialEq)]
pub struct PrmQuery {
    /// What the query found.
    pub outcome: PrmOutcome,
    /// Valid goal configurations (IK branches) tried.
    pub goal_configs: usize,
    /// Wall time of the query (connection and search).
    pub time: Duration,
}

impl PrmQuery {
    /// The path, if one was found.
    pub fn path(&self) -> Option<&PrmPath> {
        match &self.outcome {
            PrmOutcome::Found(p) => Some(p),
            _ => None,
        }
    }
}

/// A roadmap over one scene (one obstacle): build it once per episode, query it for any
/// number of start/goal pairs.
#[derive(Clone, Debug)]
pub struct PrmPlanner {
    checker: MotionChecker,
    obstacle: Aabb,
    k: usize,
    nodes: Vec<[f64; 3]>,
    adj: Adjacency,
    stats: PrmStats,
}

#[inline]
fn joint_distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Indices of the `k` points of `pts` nearest to `q` (excluding index `skip`), by brute
/// force, nearest first.
fn k_nearest(
    pts: &[[f64; 3]],
    q: &[f64; 3],
    k: usize,
    skip: Option<usize>,
    scratch: &mut Vec<(f64, usize)>,
) {
    scratch.clear();
    scratch.extend(
        pts.iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != skip)
            .map(|(i, p)| (joint_distance(p, q), i)),
    );
    if scratch.len() > k {
        scratch.select_nth_unstable_by(k, |a, b| a.0.total_cmp(&b.0));
        scratch.truncate(k);
    }
    scratch.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
}

impl PrmPlanner {
    /// Builds the roadmap for `obstacle`: draws `cfg.samples` configurations uniformly
    /// within the active joint limits from `ChaCha8(cfg.seed)`, keeps the valid ones, and
    /// joins each to its `cfg.k` nearest (joint-space Euclidean) by checked straight
    /// segments. `O(nodes²)` neighbour search (brute force; fine to a few thousand nodes).
    pub fn build(arm: &ArmCollision, obstacle: Aabb, cfg: &PrmConfig) -> Result<Self> {
        Self::build_interruptible(arm, obstacle, cfg, &mut || false)
    }

    /// [`PrmPlanner::build`] that calls `interrupted` between units of work (every
    /// [`INTERRUPT_EVERY`] samples, every node's neighbour search, every edge check) and
    /// returns [`GraphError::Interrupted`] as soon as it answers `true`. A bounded build can
    /// still take hours (10⁶ samples, 1e-4 rad edges); this is how a caller stops one.
    pub fn build_interruptible(
        arm: &ArmCollision,
        obstacle: Aabb,
        cfg: &PrmConfig,
        interrupted: &mut dyn FnMut() -> bool,
    ) -> Result<Self> {
        let t0 = Instant::now();
        cfg.validate()?;
        let checker = MotionChecker::new(arm.clone(), cfg.workspace, cfg.resolution)?;
        let lim = arm.robot().active_limits();
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let mut nodes = Vec::new();
        for i in 0..cfg.samples {
            if i % INTERRUPT_EVERY == 0 && interrupted() {
                return Err(GraphError::Interrupted);
            }
            let q: [f64; 3] =
                std::array::from_fn(|j| rng.random_range(lim[j].lower..=lim[j].upper));
            if checker.config_free(&q, &obstacle) {
                nodes.push(q);
            }
        }
        let mut pairs: Vec<(usize, usize)> = Vec::with_capacity(nodes.len() * cfg.k);
        let mut scratch = Vec::new();
        for (i, q) in nodes.iter().enumerate() {
            if interrupted() {
                return Err(GraphError::Interrupted);
            }
            k_nearest(&nodes, q, cfg.k, Some(i), &mut scratch);
            pairs.extend(scratch.iter().map(|&(_, j)| (i.min(j), i.max(j))));
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut stats = PrmStats {
            samples: cfg.samples,
            nodes: nodes.len(),
            candidate_edges: pairs.len(),
            ..PrmStats::default()
        };
        let mut edges = Vec::with_capacity(pairs.len());
        for &(i, j) in &pairs {
            if interrupted() {
                return Err(GraphError::Interrupted);
            }
            if checker.segment_free_counted(&nodes[i], &nodes[j], &obstacle, &mut stats.edge_checks)
            {
                edges.push((i, j, joint_distance(&nodes[i], &nodes[j])));
            }
        }
        stats.edges = edges.len();
        let adj = Adjacency::from_edges(nodes.len(), &edges);
        stats.build_time = t0.elapsed();
        log::debug!("PRM built: {stats:?}");
        Ok(Self {
            checker,
            obstacle,
            k: cfg.k,
            nodes,
            adj,
            stats,
        })
    }

    /// The roadmap's nodes (valid configurations).
    pub fn nodes(&self) -> &[[f64; 3]] {
        &self.nodes
    }
    /// The roadmap graph (edge cost = joint-space distance).
    pub fn adjacency(&self) -> &Adjacency {
        &self.adj
    }
    /// Counts and build time.
    pub fn stats(&self) -> &PrmStats {
        &self.stats
    }
    /// The obstacle the roadmap was built for.
    pub fn obstacle(&self) -> &Aabb {
        &self.obstacle
    }
    /// The motion checker (resolution, workspace, shapes).
    pub fn checker(&self) -> &MotionChecker {
        &self.checker
    }

    /// Plans from the start configuration `start` to the TCP position `goal`.
    ///
    /// The start and every valid gripper-down IK branch of `goal` join the roadmap: the start
    /// connects to its `k` nearest among the roadmap nodes and the goal configurations, each
    /// goal configuration to its `k` nearest roadmap nodes, by checked segments. A* then runs
    /// in joint space (cost = joint-space Euclidean length, heuristic = joint distance to the
    /// nearest goal configuration: admissible and consistent). Errors only on a non-finite or
    /// out-of-limit `start` or a non-finite `goal`.
    pub fn query(&self, start: &[f64; 3], goal: &[f64; 3]) -> Result<PrmQuery> {
        let t0 = Instant::now();
        let robot = self.checker.arm().robot();
        robot.check_active(start)?;
        let done = |outcome, goal_configs| {
            Ok(PrmQuery {
                outcome,
                goal_configs,
                time: t0.elapsed(),
            })
        };
        if !self.checker.config_free(start, &self.obstacle) {
            return done(PrmOutcome::StartInvalid, 0);
        }
        let branches = robot.ik_gripper_down(goal)?;
        if branches.is_empty() {
            return done(PrmOutcome::GoalUnreachable, 0);
        }
        let goals: Vec<[f64; 3]> = branches
            .iter()
            .map(|b| b.joints)
            .filter(|q| self.checker.config_free(q, &self.obstacle))
            .collect();
        if goals.is_empty() {
            return done(PrmOutcome::GoalInvalid, 0);
        }
        // Query nodes: start = n, goals = n + 1 ..
        let n = self.nodes.len();
        let s_id = n;
        let mut extra: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n + 1 + goals.len()];
        let connect = |extra: &mut Vec<Vec<(usize, f64)>>,
                       a: usize,
                       qa: &[f64; 3],
                       b: usize,
                       qb: &[f64; 3]| {
            if self.checker.segment_free(qa, qb, &self.obstacle) {
                let c = joint_distance(qa, qb);
                extra[a].push((b, c));
                extra[b].push((a, c));
            }
        };
        // Start: k nearest among roadmap nodes and goal configurations together.
        let mut cands: Vec<(f64, usize)> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, p)| (joint_distance(p, start), i))
            .collect();
        cands.extend(
            goals
                .iter()
                .enumerate()
                .map(|(g, q)| (joint_distance(q, start), n + 1 + g)),
        );
        cands.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, j) in cands.iter().take(self.k) {
            let qj = if j < n {
                self.nodes[j]
            } else {
                goals[j - n - 1]
            };
            connect(&mut extra, s_id, start, j, &qj);
        }
        let mut scratch = Vec::new();
        for (g, q) in goals.iter().enumerate() {
            k_nearest(&self.nodes, q, self.k, None, &mut scratch);
            for &(_, j) in &scratch {
                connect(&mut extra, n + 1 + g, q, j, &self.nodes[j]);
            }
        }
        let graph = QueryGraph {
            base: &self.adj,
            extra: &extra,
        };
        let pos = |i: usize| {
            if i < n {
                self.nodes[i]
            } else if i == s_id {
                *start
            } else {
                goals[i - n - 1]
            }
        };
        let h = |i: usize| {
            goals
                .iter()
                .map(|g| joint_distance(&pos(i), g))
                .fold(f64::INFINITY, f64::min)
        };
        let outcome = match astar(&graph, s_id, |i| i > s_id, h) {
            Some(p) => PrmOutcome::Found(PrmPath {
                waypoints: p.nodes.iter().map(|&i| pos(i)).collect(),
                cost: p.cost,
            }),
            None => PrmOutcome::NoPath,
        };
        done(outcome, goals.len())
    }
}

/// The roadmap plus a query's start and goal nodes and their edges.
struct QueryGraph<'a> {
    base: &'a Adjacency,
    extra: &'a [Vec<(usize, f64)>],
}

impl Graph for QueryGraph<'_> {
    fn node_count(&self) -> usize {
        self.extra.len()
    }
    fn for_each_neighbor<F: FnMut(usize, f64, usize)>(&self, node: usize, mut f: F) {
        for (j, c, id) in self.base.neighbors(node) {
            f(j, c, id);
        }
        if let Some(row) = self.extra.get(node) {
            for &(j, c) in row {
                f(j, c, usize::MAX);
            }
        }
    }
}

/// Actions in `[−1, 1]^3` that drive the joints along `path` (a scripted expert): each
/// segment is split evenly into `ceil(max|Δj| / 0.125)` steps of `Δj / steps / 0.125`, so
/// stepping them through [`silp_kin::RobotModel::step_joints`] from `path[0]` visits every
/// waypoint (to rounding), and every configuration it stops at is one the PRM's edge check
/// tested (see [`MotionChecker`]). Repeated waypoints emit nothing.
pub fn prm_actions(path: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for w in path.windows(2) {
        let delta: [f64; 3] = std::array::from_fn(|k| w[1][k] - w[0][k]);
        let m = delta.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let steps = action_steps(m);
        if steps == 0 || !m.is_finite() {
            continue;
        }
        let a: [f64; 3] =
            std::array::from_fn(|k| (delta[k] / (steps as f64 * ACTION_SCALE)).clamp(-1.0, 1.0));
        out.extend(std::iter::repeat_n(a, steps));
    }
    out
}
