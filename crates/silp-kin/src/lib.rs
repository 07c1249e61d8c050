//! UR5e kinematics for SILP (Luo, Kasaei, Schomaker, ICRA 2021).
//!
//! The robot comes from a URDF ([`RobotModel`], the project ships [`UR5E_URDF`]); the
//! gripper is held pointing down, so three active joints (shoulder pan, shoulder lift,
//! elbow) determine all six ([`full_joints`]). The crate offers forward kinematics of every
//! link frame, a closed-form DH cross-check ([`dh_flange_pose`]), analytic IK for a TCP
//! position with all branches ([`RobotModel::ik_gripper_down`]), the TCP Jacobian, and
//! the paper's transition `f_s` and action model [`f_a`].
//!
//! ```
//! use silp_kin::RobotModel;
//! let robot = RobotModel::default();
//! let p = robot.tcp_position(&[0.3, -1.2, 1.5]);
//! let sols = robot.ik_gripper_down(&p).unwrap();
//! assert!(sols.iter().any(|s| (s.joints[2] - 1.5).abs() < 1e-9));
//! ```

mod dh;
mod display_urdf;
mod error;
mod gripper_down;
mod ik;
mod jacobian;
mod model;
mod transition;

pub use dh::{dh_flange_pose, dh_transform, UR5E_A, UR5E_ALPHA, UR5E_D};
pub use display_urdf::DISPLAY_RGBA;
pub use error::{check_finite, KinError, Result};
pub use gripper_down::{full_joints, WRIST2_DOWN, WRIST3_FIXED};
pub use ik::{wrap_angle, IkSolution};
pub use model::{ArmGeometry, Collider, JointLimit, LinkShape, RobotModel, UR5E_URDF};
pub use transition::{f_a, ACTION_DIM, ACTION_SCALE, EE, GOAL, JOINTS, OBSTACLE, STATE_DIM};
