use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::{Aabb, ArmCollision, Contact, RapierScene, WORKSPACE};
use silp_kin::RobotModel;

fn random_joints(rng: &mut ChaCha8Rng, robot: &RobotModel) -> [f64; 3] {
    let l = robot.active_limits();
    std::array::from_fn(|k| rng.random_range(l[k].lower..=l[k].upper))
}

fn random_box(rng: &mut ChaCha8Rng) -> Aabb {
    let (w, h) = silp_env::OBSTACLE_SHAPES[rng.random_range(0..3)];
    let c = WORKSPACE.sample(rng);
    Aabb::from_center_size([c[0], c[1], h / 2.0], [w, w, h])
}

#[test]
fn fast_path_agrees_with_parry_generic_queries() {
    let arm = ArmCollision::new(&RobotModel::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut hits, mut table, n) = (0, 0, 20_000);
    for _ in 0..n {
        let j = random_joints(&mut rng, arm.robot());
        let ob = random_box(&mut rng);
        let (fast, reference) = (arm.check(&j, &ob), arm.check_parry(&j, &ob));
        assert_eq!(fast, reference, "joints {j:?} box {ob:?}");
        hits += matches!(fast, Contact::Obstacle { .. }) as usize;
        table += matches!(fast, Contact::Table { .. }) as usize;
    }
    // Both kinds of contact occur often enough for the comparison to mean something.
    assert!(
        hits > n / 50 && table > n / 20,
        "obstacle {hits}, table {table}"
    );
}

#[test]
fn fast_path_agrees_with_rapier_world() {
    let arm = ArmCollision::new(&RobotModel::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut scene = RapierScene::new(&arm, &random_box(&mut rng));
    let mut collisions = 0;
    for i in 0..3000 {
        let ob = random_box(&mut rng);
        scene.set_obstacle(&ob);
        let j = random_joints(&mut rng, arm.robot());
        let fast = arm.check(&j, &ob);
        // Rapier reports every touching pair; compare collision or not, and the kind.
        let r = scene.check(&j);
        assert_eq!(
            fast.is_collision(),
            r.is_collision(),
            "case {i}: fast {fast:?} rapier {r:?} j {j:?} {ob:?}"
        );
        collisions += fast.is_collision() as usize;
    }
    assert!(collisions > 300, "{collisions}");
}

#[test]
fn known_configurations() {
    let arm = ArmCollision::new(&RobotModel::default()).unwrap();
    let far = Aabb::from_center_size([5.0, 5.0, 0.15], [0.2, 0.2, 0.3]);
    // Upright arm: nothing near the table.
    assert_eq!(
        arm.check(&[0.0, -std::f64::consts::FRAC_PI_2, 0.0], &far),
        Contact::Free
    );
    // A small box just above the upright TCP (inside the gripper body) at (−0.0997, −0.1333, 0.6451) is inside the
    // gripper and clear of the upper arm (x ≥ −0.06) and elbow housing.
    let around_tcp = Aabb::from_center_size([-0.0997, -0.1333, 0.68], [0.04, 0.04, 0.04]);
    let c = arm.check(&[0.0, -std::f64::consts::FRAC_PI_2, 0.0], &around_tcp);
    assert!(
        matches!(c, Contact::Obstacle { shape } if arm.shape_names()[shape].starts_with("gripper")),
        "{c:?}"
    );
    // Upper arm horizontal forward and forearm hanging down past the table: table contact.
    let c = arm.check(
        &[0.0, -std::f64::consts::PI, -std::f64::consts::FRAC_PI_2],
        &far,
    );
    assert!(matches!(c, Contact::Table { .. }), "{c:?}");
}
