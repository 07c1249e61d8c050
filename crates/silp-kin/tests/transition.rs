use rand::Rng;
use silp_kin::{f_a, RobotModel, ACTION_SCALE, STATE_DIM};

#[test]
fn f_a_inverts_f_s_away_from_limits() {
    let robot = RobotModel::default();
    let mut rng = crate::rng(6);
    for _ in 0..1000 {
        let mut s = [0.0; STATE_DIM];
        // Joints at least one full action (0.125 rad) inside the limits, so nothing saturates.
        let lim = robot.active_limits();
        let j: [f64; 3] =
            std::array::from_fn(|k| rng.random_range(lim[k].lower + 0.13..lim[k].upper - 0.13));
        s[..3].copy_from_slice(&j);
        for v in s[6..].iter_mut() {
            *v = rng.random_range(-1.0..1.0);
        }
        let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
        let s2 = robot.f_s(&s, &a);
        let back = f_a(&s, &s2);
        for k in 0..3 {
            assert!((back[k] - a[k]).abs() < 1e-9);
            assert!((s2[k] - s[k] - ACTION_SCALE * a[k]).abs() < 1e-12);
        }
        assert_eq!(s2[6..], s[6..], "obstacle and goal are carried over");
        let ee = robot.tcp_position(&[s2[0], s2[1], s2[2]]);
        assert_eq!(&s2[3..6], &ee);
    }
}

#[test]
fn f_s_saturates_at_joint_limits() {
    let robot = RobotModel::default();
    let lim = robot.active_limits();
    let mut s = [0.0; STATE_DIM];
    s[1] = lim[1].upper - 0.01;
    let s2 = robot.f_s(&s, &[0.0, 1.0, 0.0]);
    assert_eq!(s2[1], lim[1].upper);
}
