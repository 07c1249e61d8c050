use silp_env::RewardConfig;
use silp_graph::{plan_demos, relabel_path, DemoBatch, DemoSource, GraphError, SilpPlanConfig};
use silp_kin::RobotModel;

use crate::support::{check_demo, state, states, FAR_BOX};

const J0: [f64; 3] = [0.0, -1.5, 1.5];

#[test]
fn insert_nodes_halves_exactly_as_algorithm_1() {
    // a = f_a(s, s') = (3, 0, 0): halve to 0.75, then the remainders 2.25 -> 0.5625,
    // 1.6875 -> 0.84375, and 0.84375 is inside.
    let robot = RobotModel::default();
    let s = state(&robot, J0, FAR_BOX, [9.0, 9.0, 9.0]);
    let target = [J0[0] + 0.375, J0[1], J0[2]];
    let mut out = DemoBatch::new();
    let goal = robot.tcp_position(&target);
    let st = relabel_path(
        &robot,
        &s,
        [target],
        &goal,
        &RewardConfig::default(),
        0,
        &mut out,
    )
    .unwrap();
    let a0: Vec<f64> = (0..out.len()).map(|t| out.actions[3 * t]).collect();
    let want = [0.75, 0.5625, 0.84375, 0.84375];
    assert_eq!(st.transitions, 4);
    for (a, w) in a0.iter().zip(want) {
        assert!((a - w).abs() < 1e-12, "{a0:?} vs {want:?}");
    }
    assert!(out.actions.chunks(3).all(|a| a[1] == 0.0 && a[2] == 0.0));
    let last = out.next_obs_row(3).unwrap();
    assert!((last[0] - target[0]).abs() < 1e-12);
    assert!(st.done && out.dones[3] && out.rewards[3] == 1.0);
    assert!(
        out.obs_row(0).unwrap()[12..15] == goal,
        "goal slice relabelled"
    );
}

#[test]
fn in_range_steps_are_not_split_and_repeats_emit_nothing() {
    let robot = RobotModel::default();
    let s = state(&robot, J0, FAR_BOX, [9.0, 9.0, 9.0]);
    // A full step (+1, −1, +1) made by the controller, then the same configuration again.
    let j1 = robot.step_joints(&J0, &[1.0, -1.0, 1.0]);
    let j2 = robot.step_joints(&j1, &[-0.3, 0.2, 1.0]);
    let mut out = DemoBatch::new();
    let goal = robot.tcp_position(&j2);
    let st = relabel_path(
        &robot,
        &s,
        [j1, j1, j2],
        &goal,
        &RewardConfig::default(),
        7,
        &mut out,
    )
    .unwrap();
    assert_eq!(st.transitions, 2);
    assert_eq!(&out.actions[..3], &[1.0, -1.0, 1.0]);
    assert!(out.episode.iter().all(|&e| e == 7));
}

#[test]
fn waypoints_outside_the_limits_are_rejected() {
    let robot = RobotModel::default();
    let s = state(&robot, J0, FAR_BOX, [9.0; 3]);
    let mut out = DemoBatch::new();
    let e = relabel_path(
        &robot,
        &s,
        [J0, [0.0, 0.5, 0.0]],
        &[0.0; 3],
        &RewardConfig::default(),
        0,
        &mut out,
    );
    assert!(
        matches!(
            e,
            Err(GraphError::JointOutOfLimits {
                row: 1,
                joint: 1,
                ..
            })
        ),
        "{e:?}"
    );
    let e = relabel_path(
        &robot,
        &s,
        [[f64::NAN, 0.0, 0.0]],
        &[0.0; 3],
        &RewardConfig::default(),
        0,
        &mut out,
    );
    assert!(
        matches!(e, Err(GraphError::NonFiniteState { row: 0, col: 0, .. })),
        "{e:?}"
    );
}

#[test]
fn hand_built_episode_gives_the_known_shortest_path() {
    // A(0) -> B -> C -> D -> A again(4) -> E(5). With d tiny only the exact revisit of A is a
    // proximity edge, so the shortest path to E is 0 -> 4 -> 5: a no-op hop and one step.
    let robot = RobotModel::default();
    let a = J0;
    let b = [0.1, -1.5, 1.5];
    let c = [0.2, -1.45, 1.5];
    let d = [0.1, -1.4, 1.5];
    let e = [0.0, -1.5, 1.6];
    let goal = [0.0, 0.7, 0.5];
    let ep = states(&robot, &[a, b, c, d, a, e], FAR_BOX, goal);
    let cfg = SilpPlanConfig {
        d: 1e-6,
        ..SilpPlanConfig::default()
    };
    let (demo, plan) = plan_demos(&ep, &robot, &cfg).unwrap();
    assert_eq!(plan.path, vec![0, 4, 5]);
    assert_eq!(plan.source, DemoSource::Planned);
    assert_eq!(plan.goal_index, 5);
    assert!(plan.relabelled);
    assert_eq!(plan.goal, robot.tcp_position(&e));
    let ee = |j: &[f64; 3]| robot.tcp_position(j);
    assert!((plan.path_cost - silp_env::distance(&ee(&a), &ee(&e))).abs() < 1e-15);
    assert_eq!(demo.len(), 1);
    assert!(
        (demo.actions[2] - 0.8).abs() < 1e-12 && demo.actions[0] == 0.0 && demo.actions[1] == 0.0
    );
    assert_eq!((demo.rewards[0], demo.dones[0]), (1.0, true));
    check_demo(&robot, &ep, &plan, &demo, 0, true);

    // With the default d = 0.15 m every state is a neighbour of the start: one hop.
    let (demo, plan) = plan_demos(&ep, &robot, &SilpPlanConfig::default()).unwrap();
    assert_eq!(plan.path, vec![0, 5]);
    assert_eq!(demo.len(), 1);
}

#[test]
fn a_demo_longer_than_the_raw_segment_falls_back_to_it() {
    // Three full pan steps (TCP radius ~0.54 m, 6.7 cm per step, so no state but the last is
    // within the 5 cm success radius): with d = 0.3 m, A* takes the direct hop 0 -> 3, but its
    // action (3, 0, 0) splits into 4 InsertNodes steps (0.75, 0.5625, 0.84375, 0.84375) where
    // the agent took 3.
    let robot = RobotModel::default();
    let js: Vec<[f64; 3]> = (0..4).map(|k| [0.125 * k as f64, J0[1], J0[2]]).collect();
    let ep = states(&robot, &js, FAR_BOX, [0.0, 0.7, 0.5]);
    let cfg = SilpPlanConfig {
        d: 0.3,
        ..SilpPlanConfig::default()
    };
    let (demo, plan) = plan_demos(&ep, &robot, &cfg).unwrap();
    assert_eq!(plan.path, vec![0, 3]);
    assert_eq!(plan.source, DemoSource::RawSegment);
    assert_eq!(demo.len(), 3);
    assert!(demo
        .actions
        .chunks(3)
        .all(|a| (a[0] - 1.0).abs() < 1e-12 && a[1] == 0.0 && a[2] == 0.0));
    check_demo(&robot, &ep, &plan, &demo, 0, true);
}
