use nalgebra::Vector3;
use rand::Rng;
use silp_kin::{dh_flange_pose, full_joints, RobotModel};

fn flange(robot: &RobotModel, q: &[f64; 6]) -> nalgebra::Isometry3<f64> {
    let i = robot
        .link_names()
        .iter()
        .position(|n| n == "flange")
        .unwrap();
    robot.fk_frames(q)[i]
}

#[test]
fn urdf_chain_matches_dh_table_on_random_configurations() {
    let robot = RobotModel::default();
    let mut rng = crate::rng(1);
    for _ in 0..2000 {
        let q: [f64; 6] = std::array::from_fn(|_| {
            rng.random_range(-std::f64::consts::TAU..std::f64::consts::TAU)
        });
        let a = flange(&robot, &q);
        let b = dh_flange_pose(&q);
        assert!(
            (a.translation.vector - b.translation.vector).norm() < 1e-9,
            "q={q:?}"
        );
        assert!(a.rotation.angle_to(&b.rotation) < 1e-9, "q={q:?}");
    }
}

#[test]
fn zero_pose_matches_published_flange_position() {
    // UR5e at q = 0: flange at (a2 + a3, −(d4 + d6), d1 − d5) = (−0.8172, −0.2329, 0.0628).
    let p = dh_flange_pose(&[0.0; 6]).translation.vector;
    assert!(
        (p - Vector3::new(-0.8172, -0.2329, 0.0628)).norm() < 1e-12,
        "{p}"
    );
    let p = flange(&RobotModel::default(), &[0.0; 6]).translation.vector;
    assert!(
        (p - Vector3::new(-0.8172, -0.2329, 0.0628)).norm() < 1e-12,
        "{p}"
    );
}

#[test]
fn upright_pose_matches_hand_computation() {
    // j = (0, −π/2, 0): upper arm and forearm straight up, wrist 1 at height
    // d1 + 0.425 + 0.3922 = 0.9797; d4 = 0.1333 sideways along −y, d5 = 0.0997 along −x,
    // then d6 = 0.0996 and the 0.235 m tool straight down: TCP (−0.0997, −0.1333, 0.6451).
    let robot = RobotModel::default();
    let active = [0.0, -std::f64::consts::FRAC_PI_2, 0.0];
    let want = [-0.0997, -0.1333, 0.6451];
    for p in [
        robot.tcp_position(&active),
        robot.tcp_position_chain(&active),
    ] {
        for k in 0..3 {
            assert!((p[k] - want[k]).abs() < 1e-12, "{p:?}");
        }
    }
}

#[test]
fn gripper_down_constraint_keeps_tool_axis_vertical() {
    let robot = RobotModel::default();
    let mut rng = crate::rng(2);
    for _ in 0..2000 {
        let active = crate::random_active(&mut rng, &robot);
        let frames = robot.fk_frames(&full_joints(&active));
        let z = frames[robot.tcp_index()].rotation * Vector3::z();
        assert!((z - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12, "{z}");
    }
}

#[test]
fn closed_form_tcp_matches_chain() {
    let robot = RobotModel::default();
    let mut rng = crate::rng(3);
    for _ in 0..2000 {
        let active = crate::random_active(&mut rng, &robot);
        let a = robot.tcp_position(&active);
        let b = robot.tcp_position_chain(&active);
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-9);
        }
    }
}
