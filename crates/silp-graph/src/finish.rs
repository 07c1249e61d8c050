//! Goal-completion demonstrations (ours, beyond the paper): from the visited states of an
//! episode that lie near its real goal, the straight joint-space move into the goal,
//! planned and relabelled like a roadmap edge.
//!
//! Why: a policy trained with the paper's demos learns a goal-directed field whose fixed
//! point may sit just outside the 5 cm success ball, where the last, decisive step is never
//! taken (REPRODUCTION.md). The paper's demos end at the real goal only when the
//! agent reached it; these segments show, from exactly the states where the agent stopped
//! short, the step that finishes. They are plans by the same rules as SILP+'s checked
//! roadmap edges: the goal's gripper-down configuration joins the roadmap as a node,
//! connected to every visited state within `radius` whose joint-space segment to it is
//! collision-free and no longer than `max_actions` actions.

use silp_env::{distance, Aabb, RewardConfig};
use silp_kin::{RobotModel, ACTION_SCALE, GOAL, OBSTACLE, STATE_DIM};

use crate::demo::DemoBatch;
use crate::error::{GraphError, Result};
use crate::motion_check::MotionChecker;
use crate::relabel::relabel_path;

/// Joint-space distance (rad, max-norm) under which a visited state counts as a repeat of
/// the last one a segment was planned from: an arm standing still for 40 steps yields one
/// segment, not 40 copies.
pub const REPEAT_TOLERANCE: f64 = 0.01;

/// Settings of the goal-completion demos.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FinishConfig {
    /// Visited states whose TCP lies within this distance of the real goal (m) get a
    /// segment; default 0.15, the roadmap's edge threshold `d`.
    pub radius: f64,
    /// Longest segment, in actions of at most 0.125 rad per joint; default 4.
    pub max_actions: usize,
}

impl Default for FinishConfig {
    fn default() -> Self {
        Self {
            radius: crate::roadmap::DEFAULT_D,
            max_actions: 4,
        }
    }
}

impl FinishConfig {
    /// Errors name the setting: `radius` must be positive and finite, `max_actions` ≥ 1.
    pub fn validate(&self) -> Result<()> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(GraphError::InvalidConfig {
                field: "finish_radius",
                value: self.radius.to_string(),
                reason: "must be positive and finite (m)",
            });
        }
        if self.max_actions == 0 {
            return Err(GraphError::InvalidConfig {
                field: "finish_max_actions",
                value: "0".into(),
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// What [`finish_demos`] emitted for one episode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FinishStats {
    /// Visited states within `radius` of the goal (outside the success ball), repeats dropped.
    pub candidates: usize,
    /// Segments emitted.
    pub segments: usize,
    /// Transitions emitted.
    pub transitions: usize,
}

/// The goal's valid gripper-down configurations: every IK branch, in each representation
/// (plus or minus 2π per joint) inside the joint limits, that `checker` finds free.
fn goal_configurations(
    robot: &RobotModel,
    checker: &MotionChecker,
    goal: &[f64; 3],
    obstacle: &Aabb,
) -> Result<Vec<[f64; 3]>> {
    let limits = robot.active_limits();
    let tau = std::f64::consts::TAU;
    let mut out = Vec::new();
    for sol in robot.ik_gripper_down(goal)? {
        let options: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                [-tau, 0.0, tau]
                    .iter()
                    .map(|s| sol.joints[k] + s)
                    .filter(|v| *v >= limits[k].lower && *v <= limits[k].upper)
                    .collect()
            })
            .collect();
        for &a in &options[0] {
            for &b in &options[1] {
                for &c in &options[2] {
                    let q = [a, b, c];
                    if checker.config_free(&q, obstacle) {
                        out.push(q);
                    }
                }
            }
        }
    }
    Ok(out)
}

fn max_delta(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max)
}

/// Appends goal-completion segments for one episode (`states`: its rows of 15, `ee`: their
/// end effectors, already validated) to `out`, tagged `tag`.
///
/// For each visited state `s` with `|ee − g| < radius` that is not inside the success ball
/// and not a repeat ([`REPEAT_TOLERANCE`]) of the last state a segment came from: the goal
/// configuration nearest to `s` in max-norm; if that is at most `max_actions · 0.125` rad
/// away and the straight segment and `s` itself pass `checker`, [`relabel_path`] emits it
/// with the real goal `g` (InsertNodes splitting, f_s states, env rewards, ending `done` at
/// the first state in the ball). Every emitted state is checked again with `checker`; a
/// segment with one that fails is withdrawn.
#[allow(clippy::too_many_arguments)]
pub fn finish_demos(
    robot: &RobotModel,
    checker: &MotionChecker,
    states: &[f64],
    ee: &[[f64; 3]],
    cfg: &FinishConfig,
    reward: &RewardConfig,
    tag: u32,
    out: &mut DemoBatch,
) -> Result<FinishStats> {
    let mut stats = FinishStats::default();
    if ee.is_empty() {
        return Ok(stats);
    }
    let row = |i: usize| -> [f64; STATE_DIM] { std::array::from_fn(|k| states[i * STATE_DIM + k]) };
    let first = row(0);
    let goal: [f64; 3] = std::array::from_fn(|k| first[GOAL.start + k]);
    let obstacle = Aabb::from_paper(&first[OBSTACLE]);
    let near: Vec<usize> = (0..ee.len())
        .filter(|&i| distance(&ee[i], &goal) < cfg.radius && !reward.is_success(&ee[i], &goal))
        .collect();
    if near.is_empty() {
        return Ok(stats);
    }
    let targets = goal_configurations(robot, checker, &goal, &obstacle)?;
    let reach = cfg.max_actions as f64 * ACTION_SCALE + 1e-9;
    let mut last: Option<[f64; 3]> = None;
    for i in near {
        let s = row(i);
        let j = [s[0], s[1], s[2]];
        if last.is_some_and(|l| max_delta(&l, &j) < REPEAT_TOLERANCE) {
            continue;
        }
        last = Some(j);
        stats.candidates += 1;
        let Some(q) = targets
            .iter()
            .min_by(|a, b| max_delta(a, &j).total_cmp(&max_delta(b, &j)))
        else {
            continue;
        };
        if max_delta(q, &j) > reach
            || !checker.config_free(&j, &obstacle)
            || !checker.segment_free(&j, q, &obstacle)
        {
            continue;
        }
        let mark = out.len();
        let rel = relabel_path(robot, &s, [*q], &goal, reward, tag, out)?;
        let all_free = (mark..out.len()).all(|k| {
            let n = out.next_obs_row(k).unwrap_or(&[]);
            n.len() == STATE_DIM && checker.config_free(&[n[0], n[1], n[2]], &obstacle)
        });
        if !(rel.done && all_free) {
            out.truncate(mark);
            continue;
        }
        stats.segments += 1;
        stats.transitions += rel.transitions;
    }
    Ok(stats)
}
