//! Jacobian of the TCP position in the three active joints (gripper down).

use crate::model::RobotModel;

impl RobotModel {
    /// `J[i][k] = ∂p_i / ∂j_k` of the TCP position (m/rad), from differentiating the
    /// closed form in [`RobotModel::tcp_position`].
    pub fn tcp_jacobian(&self, active: &[f64; 3]) -> [[f64; 3]; 3] {
        let g = self.geometry();
        let (s1, c1) = active[0].sin_cos();
        let (s2, c2) = active[1].sin_cos();
        let (s23, c23) = (active[1] + active[2]).sin_cos();
        let x = g.a2 * c2 + g.a3 * c23 - g.d5;
        let x2 = -g.a2 * s2 - g.a3 * s23;
        let y2 = g.a2 * c2 + g.a3 * c23;
        let x3 = -g.a3 * s23;
        let y3 = g.a3 * c23;
        [
            [-s1 * x + c1 * g.d4, c1 * x2, c1 * x3],
            [c1 * x + s1 * g.d4, s1 * x2, s1 * x3],
            [0.0, y2, y3],
        ]
    }
}
