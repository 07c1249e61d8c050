use proptest::prelude::*;
use silp_kin::{KinError, RobotModel};

#[test]
fn every_branch_round_trips_and_contains_the_original() {
    let robot = RobotModel::default();
    let mut rng = crate::rng(4);
    let mut branches = 0usize;
    for _ in 0..3000 {
        let active = crate::random_active(&mut rng, &robot);
        let p = robot.tcp_position(&active);
        let sols = robot.ik_gripper_down(&p).unwrap();
        assert!(!sols.is_empty());
        branches += sols.len();
        for s in &sols {
            let q = robot.tcp_position_chain(&s.joints);
            for k in 0..3 {
                assert!(
                    (q[k] - p[k]).abs() < 1e-9,
                    "branch {s:?} misses {p:?}: {q:?}"
                );
            }
            robot.check_active(&s.joints).unwrap();
        }
        let found = sols.iter().any(|s| {
            s.joints
                .iter()
                .zip(active.iter())
                .all(|(a, b)| silp_kin::wrap_angle(a - b).abs() < 1e-7)
        });
        assert!(found, "original {active:?} not among {sols:?}");
    }
    // More than one branch on average: the IK really enumerates them.
    assert!(branches as f64 / 3000.0 > 1.5, "{branches}");
}

#[test]
fn the_straight_arm_round_trips() {
    // Elbow straight (j3 = 0): the TCP lies exactly on the edge of the reach.
    let robot = RobotModel::default();
    for (j1, j2) in [(0.0, 0.0), (0.7, -0.4), (-1.1, -1.2), (3.3, -2.6)] {
        let active = [j1, j2, 0.0];
        let p = robot.tcp_position(&active);
        let sols = robot.ik_gripper_down(&p).unwrap();
        let found = sols.iter().find(|s| {
            s.joints
                .iter()
                .zip(active.iter())
                .all(|(a, b)| silp_kin::wrap_angle(a - b).abs() < 1e-6)
        });
        let s = found.unwrap_or_else(|| panic!("{active:?} not among {sols:?}"));
        let q = robot.tcp_position(&s.joints);
        assert!((0..3).all(|k| (q[k] - p[k]).abs() < 1e-9), "{q:?} vs {p:?}");
    }
    // A millimetre beyond the straight arm is out of reach.
    let p = robot.tcp_position(&[0.0, 0.0, 0.0]);
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let beyond = [p[0] * (r + 1e-3) / r, p[1] * (r + 1e-3) / r, p[2]];
    assert!(robot.ik_gripper_down(&beyond).unwrap().is_empty());
}

#[test]
fn unreachable_points_have_no_solution() {
    let robot = RobotModel::default();
    assert!(robot.ik_gripper_down(&[2.0, 0.0, 0.3]).unwrap().is_empty());
    assert!(robot.ik_gripper_down(&[0.0, 0.0, 1.9]).unwrap().is_empty());
    // Inside the wrist offset cylinder around the base axis.
    assert!(robot.ik_gripper_down(&[0.05, 0.0, 0.3]).unwrap().is_empty());
}

#[test]
fn non_finite_positions_are_errors() {
    let robot = RobotModel::default();
    let e = robot.ik_gripper_down(&[0.1, f64::NAN, 0.2]).unwrap_err();
    assert!(matches!(e, KinError::NonFinite { index: 1, .. }), "{e}");
}

proptest! {
    #[test]
    fn ik_never_panics_and_solutions_are_exact(x in -3.0..3.0f64, y in -3.0..3.0f64, z in -3.0..3.0f64) {
        let robot = RobotModel::default();
        for s in robot.ik_gripper_down(&[x, y, z]).unwrap() {
            let q = robot.tcp_position(&s.joints);
            prop_assert!((q[0] - x).abs() < 1e-8 && (q[1] - y).abs() < 1e-8 && (q[2] - z).abs() < 1e-8);
        }
    }
}
