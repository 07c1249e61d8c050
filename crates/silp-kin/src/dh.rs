//! Closed-form forward kinematics from UR's standard DH table, kept as a cross-check of
//! the URDF chain.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// UR5e standard DH `d` (m). Source: Universal Robots, "DH Parameters for calculations of
/// kinematics and dynamics" (UR5e row); identical to `default_kinematics.yaml` of
/// Universal_Robots_ROS2_Description 2.4.5.
pub const UR5E_D: [f64; 6] = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996];
/// UR5e standard DH `a` (m), same source.
pub const UR5E_A: [f64; 6] = [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0];
/// UR5e standard DH `alpha` (rad), same source.
pub const UR5E_ALPHA: [f64; 6] = [
    std::f64::consts::FRAC_PI_2,
    0.0,
    0.0,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    0.0,
];

/// One standard DH transform `Rz(theta) Tz(d) Tx(a) Rx(alpha)`.
pub fn dh_transform(theta: f64, d: f64, a: f64, alpha: f64) -> Isometry3<f64> {
    let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta);
    let rx = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha);
    Isometry3::from_parts(Translation3::identity(), rz)
        * Isometry3::from_parts(Translation3::new(a, 0.0, d), rx)
}

/// The flange pose (`tool0`) in the DH base frame for six joint angles, by the DH table.
///
/// At `q = 0` the flange is at (−0.8172, −0.2329, 0.0628) m.
pub fn dh_flange_pose(q: &[f64; 6]) -> Isometry3<f64> {
    (0..6).fold(Isometry3::identity(), |acc, i| {
        acc * dh_transform(q[i], UR5E_D[i], UR5E_A[i], UR5E_ALPHA[i])
    })
}
