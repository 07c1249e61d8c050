//! Turning a planned path into MDP transitions: the paper's Algorithm 1 ("Demonstrations
//! Generation in SILP") with its InsertNodes splitting of out-of-range actions.

use silp_env::{distance, RewardConfig};
use silp_kin::{f_a, RobotModel, EE, GOAL, JOINTS, STATE_DIM};

use crate::demo::DemoBatch;
use crate::error::{GraphError, Result};

/// Slack on the action box: an action whose entries are within `1 + ACTION_TOL` of the
/// origin counts as inside `[−1, 1]^3` and is clamped onto it. It keeps `f_a` of a
/// transition made with an action of exactly ±1 (which rounds to 1 + 2e-16) from being split
/// in two; the clamp moves the joints by at most 1.25e-10 rad, and the next step aims at the
/// waypoint again, so the error does not accumulate.
pub const ACTION_TOL: f64 = 1e-9;

/// What [`relabel_path`] emitted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Relabelled {
    /// Transitions pushed.
    pub transitions: usize,
    /// Sum of the end-effector distances between consecutive emitted states (m).
    pub ee_length: f64,
    /// Whether the last transition reached the goal (the demo stopped there).
    pub done: bool,
}

#[inline]
fn max_abs(a: &[f64; 3]) -> f64 {
    a.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Emits the transitions that drive the arm from `start` through the joint `waypoints`,
/// relabelled with `goal`, into `out` (tagged `episode`).
///
/// Per Algorithm 1: for each waypoint `s'`, `a = f_a(s, s')`; while `a ∉ [−1, 1]^3`,
/// InsertNodes halves it until it lies inside (`a' = a / 2^k`, smallest `k ≥ 1`), emits
/// `(s, a', r, s'' = f_s(s, a'))`, and continues from `s''` with `a = f_a(s'', s')`; the
/// in-range remainder is emitted last. Every emitted state is made by
/// [`RobotModel::f_s`] from the previous one (so replaying the actions reproduces them),
/// starting from `start` with its end effector recomputed by forward kinematics; every state
/// carries `goal` in its goal slice (12..15). Rewards are
/// `reward.reward(ee', goal, collided = false)`, `done = reward.is_success(ee', goal)`, and
/// the demo stops at the first `done`. A waypoint equal to the current joints (a repeated
/// state) emits nothing.
///
/// Errors when a waypoint is not finite or lies outside the joint limits (`row` = waypoint
/// index), since `f_s` saturates there and could not reach it.
pub fn relabel_path(
    robot: &RobotModel,
    start: &[f64; STATE_DIM],
    waypoints: impl IntoIterator<Item = [f64; 3]>,
    goal: &[f64; 3],
    reward: &RewardConfig,
    episode: u32,
    out: &mut DemoBatch,
) -> Result<Relabelled> {
    let limits = robot.active_limits();
    let mut s = *start;
    let j0 = [s[0], s[1], s[2]];
    s[EE].copy_from_slice(&robot.tcp_position(&j0));
    s[GOAL].copy_from_slice(goal);
    let mut stats = Relabelled::default();
    for (row, target) in waypoints.into_iter().enumerate() {
        for (joint, (&value, lim)) in target.iter().zip(limits.iter()).enumerate() {
            if !value.is_finite() {
                return Err(GraphError::NonFiniteState {
                    row,
                    col: joint,
                    value,
                });
            }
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
        // Each step outside the box shrinks max|a| by more than 1/2, so this many steps
        // always suffice; the cap only guards against rounding at the joint limits.
        let cap = 2 * (max_abs(&f_a(&s, &target)).ceil() as usize) + 4;
        for _ in 0..cap {
            let a = f_a(&s[JOINTS], &target);
            let m = max_abs(&a);
            if m == 0.0 {
                break;
            }
            let inside = m <= 1.0 + ACTION_TOL;
            let step: [f64; 3] = if inside {
                std::array::from_fn(|k| a[k].clamp(-1.0, 1.0))
            } else {
                // InsertNodes: halve until inside.
                let mut h = a;
                while max_abs(&h) > 1.0 + ACTION_TOL {
                    h = h.map(|v| v / 2.0);
                }
                h.map(|v| v.clamp(-1.0, 1.0))
            };
            let next = robot.f_s(&s, &step);
            let ee_next = &next[EE];
            let done = reward.is_success(ee_next, goal);
            out.push(
                &s,
                &step,
                reward.reward(ee_next, goal, false),
                &next,
                done,
                episode,
            );
            stats.transitions += 1;
            stats.ee_length += distance(&s[EE], ee_next);
            s = next;
            if done {
                stats.done = true;
                return Ok(stats);
            }
            if inside {
                break;
            }
        }
    }
    Ok(stats)
}
