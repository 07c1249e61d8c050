use silp_kin::RobotModel;

#[test]
fn jacobian_matches_central_differences() {
    let robot = RobotModel::default();
    let mut rng = crate::rng(5);
    let h = 1e-6;
    for _ in 0..1000 {
        let j = crate::random_active(&mut rng, &robot);
        let jac = robot.tcp_jacobian(&j);
        for k in 0..3 {
            let mut jp = j;
            let mut jm = j;
            jp[k] += h;
            jm[k] -= h;
            let (pp, pm) = (robot.tcp_position_chain(&jp), robot.tcp_position_chain(&jm));
            for i in 0..3 {
                let fd = (pp[i] - pm[i]) / (2.0 * h);
                assert!(
                    (fd - jac[i][k]).abs() < 1e-7,
                    "J[{i}][{k}] {} vs fd {fd}",
                    jac[i][k]
                );
            }
        }
    }
}
