//! Analytic inverse kinematics for a TCP position with the gripper pointing down.
//!
//! With `j4 = −(j2 + j3) − π/2` and `j5 = −π/2` (see [`crate::gripper_down`]), the TCP is
//! `p_xy = x·(c1, s1) + d4·(s1, −c1)` and `p_z = d1 + a2 s2 + a3 s23 − d6 − tool` with
//! `x = a2 c2 + a3 c23 − d5`. The pan angle solves the first equation (two roots, the
//! arm in front of or behind the base), and `j2, j3` the planar two-link problem
//! (elbow up or down): up to four branches.

use crate::error::{check_finite, Result};
use crate::model::RobotModel;

/// One IK solution and which branch it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// Active joints `(j1, j2, j3)` in rad, each taken in the representation (angle plus a
    /// multiple of 2π) that lies within the joint's limits.
    pub joints: [f64; 3],
    /// `true` when the arm reaches forward (positive planar reach), `false` when it
    /// reaches back over the base.
    pub front: bool,
    /// `true` for the elbow-up branch (elbow above the shoulder–wrist line).
    pub elbow_up: bool,
}

/// Wraps an angle into (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a.rem_euclid(two_pi);
    if w > std::f64::consts::PI {
        w -= two_pi;
    }
    w
}

/// Rounding tolerated in the elbow's cosine at the edge of the reach (a straight arm's FK
/// round trip lands ~1e-16 past ±1).
const C3_ROUNDING: f64 = 1e-12;

/// Shifts each angle by a multiple of 2π into its limits; `None` if one cannot be.
fn within_limits(q: [f64; 3], limits: &[crate::model::JointLimit; 3]) -> Option<[f64; 3]> {
    let mut out = q;
    for (v, l) in out.iter_mut().zip(limits.iter()) {
        let shifted = [*v, *v + std::f64::consts::TAU, *v - std::f64::consts::TAU];
        *v = shifted
            .into_iter()
            .find(|x| *x >= l.lower && *x <= l.upper)?;
    }
    Some(out)
}

impl RobotModel {
    /// Every gripper-down IK branch reaching TCP position `p` whose active joints lie
    /// within the model's limits, ordered front before back, elbow up before down.
    /// Empty when `p` is out of reach. Errors only on non-finite input.
    pub fn ik_gripper_down(&self, p: &[f64; 3]) -> Result<Vec<IkSolution>> {
        check_finite("position", p)?;
        let g = self.geometry();
        let r2 = p[0] * p[0] + p[1] * p[1];
        let mut out = Vec::with_capacity(4);
        if r2 < g.d4 * g.d4 {
            return Ok(out);
        }
        let reach = (r2 - g.d4 * g.d4).sqrt();
        let v = p[2] - g.d1 + g.d6 + g.tool;
        let limits = self.active_limits();
        for front in [true, false] {
            let x = if front { reach } else { -reach };
            // (p_x, p_y) = R(j1) (x, −d4)
            let j1 = wrap_angle(p[1].atan2(p[0]) - (-g.d4).atan2(x));
            let u = x + g.d5;
            let c3 = (u * u + v * v - g.a2 * g.a2 - g.a3 * g.a3) / (2.0 * g.a2 * g.a3);
            // A straight (or fully folded) elbow gives |c3| = 1 up to rounding: accept that
            // rounding, and nothing beyond it, as the boundary of the reach.
            if !(-1.0 - C3_ROUNDING..=1.0 + C3_ROUNDING).contains(&c3) {
                continue;
            }
            let c3 = c3.clamp(-1.0, 1.0);
            for elbow_sign in [1.0, -1.0] {
                let j3 = elbow_sign * c3.acos();
                let (s3, c3v) = j3.sin_cos();
                let j2 = wrap_angle(v.atan2(u) - (g.a3 * s3).atan2(g.a2 + g.a3 * c3v));
                let j3 = wrap_angle(j3);
                let Some(joints) = within_limits([j1, j2, j3], &limits) else {
                    continue;
                };
                // Elbow height relative to the shoulder–wrist chord (in the arm plane).
                let (s2, c2) = j2.sin_cos();
                let elbow = (g.a2 * c2, g.a2 * s2);
                let cross = u * elbow.1 - v * elbow.0;
                let elbow_up = if x >= 0.0 { cross > 0.0 } else { cross < 0.0 };
                out.push(IkSolution {
                    joints,
                    front,
                    elbow_up,
                });
            }
        }
        out.sort_by_key(|s| (!s.front, !s.elbow_up));
        Ok(out)
    }
}
