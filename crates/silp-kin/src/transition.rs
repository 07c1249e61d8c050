//! The paper's transition function `f_s` and action model `f_a` (Sec. III-B), on the
//! 15-d state `(j1..j3, ee xyz, obstacle box, goal xyz)`.

use crate::model::RobotModel;

/// Joint change per unit action (rad): `Δj = 0.125·a` (paper, Sec. III-B "Actions").
pub const ACTION_SCALE: f64 = 0.125;
/// Length of the state vector.
pub const STATE_DIM: usize = 15;
/// Length of the action vector.
pub const ACTION_DIM: usize = 3;
/// State slice of the active joints.
pub const JOINTS: std::ops::Range<usize> = 0..3;
/// State slice of the end-effector (TCP) position.
pub const EE: std::ops::Range<usize> = 3..6;
/// State slice of the obstacle box `(xmin, xmax, ymin, ymax, zmin, zmax)`.
pub const OBSTACLE: std::ops::Range<usize> = 6..12;
/// State slice of the goal position.
pub const GOAL: std::ops::Range<usize> = 12..15;

impl RobotModel {
    /// Next active joints under the position controller: `j + 0.125·a`, saturated at the
    /// joint limits (the controller cannot command past them).
    #[inline]
    pub fn step_joints(&self, j: &[f64; 3], a: &[f64; 3]) -> [f64; 3] {
        let lim = self.active_limits();
        std::array::from_fn(|k| (j[k] + ACTION_SCALE * a[k]).clamp(lim[k].lower, lim[k].upper))
    }

    /// `f_s(s, a)`: the next state; joints by [`Self::step_joints`], the end-effector by
    /// forward kinematics, obstacle and goal unchanged.
    pub fn f_s(&self, s: &[f64; STATE_DIM], a: &[f64; 3]) -> [f64; STATE_DIM] {
        let j = [s[0], s[1], s[2]];
        let jn = self.step_joints(&j, a);
        let ee = self.tcp_position(&jn);
        let mut out = *s;
        out[JOINTS].copy_from_slice(&jn);
        out[EE].copy_from_slice(&ee);
        out
    }
}

/// `f_a(s, s')`: the action that moves the joints of `s` to those of `s'`,
/// `(j' − j) / 0.125`. It may lie outside `[−1, 1]^3`; SILP's InsertNodes splits it.
#[inline]
pub fn f_a(s: &[f64], s_next: &[f64]) -> [f64; 3] {
    std::array::from_fn(|k| (s_next[k] - s[k]) / ACTION_SCALE)
}
