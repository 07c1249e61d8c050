use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silp_env::{
    distance, ArmCollision, EnvConfig, TaskId, TaskSampler, OBSTACLE_XY, TASK1_GOAL,
    TASK1_OBSTACLE_XY, TASK1_START, WORKSPACE,
};

fn sampler_episodes(
    task: TaskId,
    n: usize,
) -> (Vec<silp_env::Episode>, ArmCollision, silp_env::SamplerStats) {
    let arm = EnvConfig::default().build_arm().unwrap();
    let mut s = TaskSampler::new(task, silp_env::DEFAULT_SUCCESS_RADIUS);
    let mut rng = ChaCha8Rng::seed_from_u64(task.number() as u64);
    let eps = (0..n).map(|_| s.sample(&mut rng, &arm).unwrap()).collect();
    (eps, arm, s.stats)
}

fn common_checks(ep: &silp_env::Episode, arm: &ArmCollision) {
    let robot = arm.robot();
    robot.check_active(&ep.start_joints).unwrap();
    let ee = robot.tcp_position(&ep.start_joints);
    assert!(distance(&ee, &ep.start_ee) < 1e-12);
    assert!(WORKSPACE.contains(&ep.start_ee) && WORKSPACE.contains(&ep.goal));
    assert!(!arm.check(&ep.start_joints, &ep.obstacle).is_collision());
    assert!(!arm
        .check_parry(&ep.start_joints, &ep.obstacle)
        .is_collision());
    // The goal has a collision-free gripper-down configuration within limits.
    let goal_ok = robot
        .ik_gripper_down(&ep.goal)
        .unwrap()
        .iter()
        .any(|s| !arm.check(&s.joints, &ep.obstacle).is_collision());
    assert!(goal_ok, "{ep:?}");
    // The obstacle stands on the table.
    assert_eq!(ep.obstacle.min[2], 0.0);
    assert!(distance(&ep.start_ee, &ep.goal) >= silp_env::DEFAULT_SUCCESS_RADIUS);
}

#[test]
fn task1_regions() {
    let (eps, arm, stats) = sampler_episodes(TaskId::Task1, 300);
    for ep in &eps {
        common_checks(ep, &arm);
        assert!(TASK1_START.contains(&ep.start_ee), "{ep:?}");
        assert!(TASK1_GOAL.contains(&ep.goal), "{ep:?}");
        let c = ep.obstacle.center();
        assert!(c[0] >= TASK1_OBSTACLE_XY.min[0] && c[0] <= TASK1_OBSTACLE_XY.max[0]);
        assert!(c[1] >= TASK1_OBSTACLE_XY.min[1] && c[1] <= TASK1_OBSTACLE_XY.max[1]);
        assert!(
            (c[2] - 0.15).abs() < 1e-12,
            "paper: obstacle centre z = 0.15"
        );
        let size: Vec<f64> = (0..3)
            .map(|k| ep.obstacle.max[k] - ep.obstacle.min[k])
            .collect();
        assert!(
            (size[0] - 0.2).abs() < 1e-12
                && (size[1] - 0.2).abs() < 1e-12
                && (size[2] - 0.3).abs() < 1e-12
        );
    }
    assert_eq!(stats.accepted, 300);
    assert!(
        stats.draws > stats.accepted,
        "some draws are rejected: {stats:?}"
    );
}

#[test]
fn task2_distance_ordering() {
    let (eps, arm, stats) = sampler_episodes(TaskId::Task2, 300);
    for ep in &eps {
        common_checks(ep, &arm);
        let o = ep.obstacle.center();
        let (d1, d2, d3) = (
            distance(&ep.start_ee, &o),
            distance(&ep.start_ee, &ep.goal),
            distance(&o, &ep.goal),
        );
        assert!(d2 > d1 && d1 > d3, "{d1} {d2} {d3}");
    }
    assert!(stats.order_rejected > 0);
}

#[test]
fn task3_draws_all_three_shapes() {
    let (eps, arm, _) = sampler_episodes(TaskId::Task3, 300);
    let mut seen = [0usize; 3];
    for ep in &eps {
        common_checks(ep, &arm);
        let w = ep.obstacle.max[0] - ep.obstacle.min[0];
        let h = ep.obstacle.max[2] - ep.obstacle.min[2];
        let k = silp_env::OBSTACLE_SHAPES
            .iter()
            .position(|(sw, sh)| (sw - w).abs() < 1e-12 && (sh - h).abs() < 1e-12)
            .unwrap();
        seen[k] += 1;
    }
    assert!(seen.iter().all(|&c| c > 30), "{seen:?}");
}

/// Whether the obstacle's centre lies in the authors' region (SILP+ §4.1), standing on
/// the table.
fn centre_in_authors_region(ep: &silp_env::Episode) -> bool {
    let c = ep.obstacle.center();
    let h = ep.obstacle.max[2] - ep.obstacle.min[2];
    (0..2).all(|k| c[k] >= OBSTACLE_XY.min[k] && c[k] <= OBSTACLE_XY.max[k])
        && (c[2] - h / 2.0).abs() < 1e-12
}

#[test]
fn tasks_2_and_3_draw_every_obstacle_centre_in_the_authors_region() {
    for task in [TaskId::Task2, TaskId::Task3] {
        let (eps, arm, _) = sampler_episodes(task, 300);
        for ep in &eps {
            common_checks(ep, &arm);
            assert!(centre_in_authors_region(ep), "{task}: {ep:?}");
        }
        // The region is covered, not one corner of it: each quarter holds draws.
        let mut quarters = [0usize; 4];
        for ep in &eps {
            let c = ep.obstacle.center();
            let q = usize::from(c[0] > 0.5) + 2 * usize::from(c[1] > 0.25);
            quarters[q] += 1;
        }
        assert!(quarters.iter().all(|&n| n >= 15), "{task}: {quarters:?}");
    }
    assert_eq!(TASK1_OBSTACLE_XY, OBSTACLE_XY);
}

#[test]
fn wide_variants_draw_the_obstacle_over_the_workspace() {
    for (task, paper) in [(TaskId::Task2Wide, 2), (TaskId::Task3Wide, 3)] {
        assert_eq!(task.number(), paper);
        assert!(task.is_wide());
        let (eps, arm, _) = sampler_episodes(task, 300);
        let outside = eps
            .iter()
            .filter(|ep| !centre_in_authors_region(ep))
            .count();
        for ep in &eps {
            common_checks(ep, &arm);
            let c = ep.obstacle.center();
            assert!((0..2).all(|k| c[k] >= WORKSPACE.min[k] && c[k] <= WORKSPACE.max[k]));
        }
        // Most of the workspace lies outside the authors' region.
        assert!(
            outside > 150,
            "{task}: {outside} of 300 outside the authors' region"
        );
    }
}

#[test]
fn task_names_parse_and_unknown_names_list_valid_ones() {
    assert_eq!("2".parse::<TaskId>().unwrap(), TaskId::Task2);
    assert_eq!("Task3".parse::<TaskId>().unwrap(), TaskId::Task3);
    for t in TaskId::ALL {
        assert_eq!(t.to_string().parse::<TaskId>().unwrap(), t);
    }
    assert_eq!("2-wide".parse::<TaskId>().unwrap(), TaskId::Task2Wide);
    assert_eq!(TaskId::Task3Wide.to_string(), "task3-wide");
    let e = "task9".parse::<TaskId>().unwrap_err().to_string();
    assert!(e.contains("task9") && e.contains("1, 2, 3"), "{e}");
}

/// The start configuration is in an IK family (front/back, elbow up/down) that a free goal
/// branch shares whenever such a start branch exists; otherwise it is the first free one.
#[test]
fn start_branch_shares_a_family_with_the_goal_when_it_can() {
    for task in [TaskId::Task1, TaskId::Task2, TaskId::Task3] {
        let (eps, arm, _) = sampler_episodes(task, 300);
        let (mut shared, mut moved) = (0, 0);
        for ep in &eps {
            let free = |p: &[f64; 3]| -> Vec<silp_kin::IkSolution> {
                arm.robot()
                    .ik_gripper_down(p)
                    .unwrap()
                    .into_iter()
                    .filter(|s| !arm.check(&s.joints, &ep.obstacle).is_collision())
                    .collect()
            };
            let (starts, goals) = (free(&ep.start_ee), free(&ep.goal));
            let chosen = starts
                .iter()
                .find(|s| distance(&s.joints, &ep.start_joints) < 1e-9)
                .expect("the start is one of its point's free IK branches");
            let fits = |s: &silp_kin::IkSolution| {
                goals
                    .iter()
                    .any(|g| g.front == s.front && g.elbow_up == s.elbow_up)
            };
            if starts.iter().any(fits) {
                assert!(fits(chosen), "{task:?} {ep:?}");
                shared += 1;
            } else {
                assert_eq!(chosen, &starts[0]);
            }
            moved += usize::from(chosen != &starts[0]);
        }
        // Most episodes have a shared family, and the rule changes the start in some.
        assert!(
            shared > 200 && moved > 10,
            "{task:?}: shared {shared}, moved {moved}"
        );
    }
}
