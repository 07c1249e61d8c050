//! The gripper-down constraint: three active joints determine all six.

/// Wrist-2 angle that, with `j4 = −(j2 + j3) − π/2`, keeps the tool z axis pointing
/// straight down (checked against the DH chain in the tests).
pub const WRIST2_DOWN: f64 = -std::f64::consts::FRAC_PI_2;
/// Wrist-3 angle, held constant.
pub const WRIST3_FIXED: f64 = 0.0;

/// Expands the active joints `(j1, j2, j3)` into six UR5e joint angles with the gripper
/// pointing down: `j4 = −(j2 + j3) − π/2`, `j5 = −π/2`, `j6 = 0`.
#[inline]
pub fn full_joints(active: &[f64; 3]) -> [f64; 6] {
    [
        active[0],
        active[1],
        active[2],
        -(active[1] + active[2]) - std::f64::consts::FRAC_PI_2,
        WRIST2_DOWN,
        WRIST3_FIXED,
    ]
}
