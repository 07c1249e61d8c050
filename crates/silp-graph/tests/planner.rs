use std::f64::consts::PI;

use proptest::prelude::*;
use silp_env::{distance, RewardConfig};
use silp_graph::{
    plan_demos, plan_demos_batch, DemoBatch, DemoSource, GraphError, HindsightStrategy,
    SilpPlanConfig, SilpPlanner,
};
use silp_kin::{RobotModel, STATE_DIM};

use crate::support::{check_demo, random_episode, state, states, FAR_BOX};

fn strategies() -> [HindsightStrategy; 3] {
    [
        HindsightStrategy::Final,
        HindsightStrategy::Closest,
        HindsightStrategy::Random,
    ]
}

#[test]
fn random_task2_episodes_plan_with_consistent_demos() {
    let robot = RobotModel::default();
    let mut sources = std::collections::HashMap::new();
    let (mut shorter, mut reached) = (0, 0);
    for seed in 0..40 {
        let (ep, done) = random_episode(seed);
        reached += done as usize;
        for strategy in strategies() {
            for check_edges in [false, true] {
                let cfg = SilpPlanConfig {
                    strategy,
                    check_edges,
                    seed,
                    ..SilpPlanConfig::default()
                };
                let (demo, plan) = plan_demos(&ep, &robot, &cfg).unwrap();
                assert_eq!(plan.states * STATE_DIM, ep.len());
                assert_eq!(plan.transitions, demo.len());
                assert_eq!(plan.relabelled, !done);
                if !done {
                    let g = plan.goal_index;
                    assert_eq!(
                        plan.goal,
                        robot.tcp_position(&[ep[g * 15], ep[g * 15 + 1], ep[g * 15 + 2]])
                    );
                } else {
                    assert_eq!(&plan.goal[..], &ep[12..15]);
                }
                assert!(
                    plan.path_cost <= plan.raw_cost + 1e-12,
                    "A* is no longer than the trajectory"
                );
                if !check_edges {
                    assert_eq!(plan.edges_checked, 0);
                }
                check_demo(&robot, &ep, &plan, &demo, 0, true);
                shorter += (demo.len() < plan.goal_index) as usize;
                *sources.entry(format!("{:?}", plan.source)).or_insert(0) += 1;
            }
        }
    }
    assert!(shorter > 100, "planning shortens most demos ({shorter})");
    assert!(sources.contains_key("Planned"), "{sources:?}");
    eprintln!("sources {sources:?}, {reached}/40 episodes reached the goal");
}

#[test]
fn checked_edges_never_cross_the_obstacle() {
    // With check_edges, every demo state is valid in the env's sense.
    let robot = RobotModel::default();
    let arm = silp_env::ArmCollision::new(&robot).unwrap();
    let cfg = SilpPlanConfig {
        check_edges: true,
        ..SilpPlanConfig::default()
    };
    let mut rejected = 0;
    for seed in 100..130 {
        let (ep, _) = random_episode(seed);
        let obstacle = silp_env::Aabb::from_paper(&ep[6..12]);
        let (demo, plan) = plan_demos(&ep, &robot, &cfg).unwrap();
        rejected += plan.edges_rejected;
        for t in 0..demo.len() {
            let s = demo.next_obs_row(t).unwrap();
            let q = [s[0], s[1], s[2]];
            assert!(
                !arm.check(&q, &obstacle).is_collision(),
                "seed {seed}: demo state {t} collides"
            );
            assert!(
                cfg.workspace.contains(&robot.tcp_position(&q)),
                "seed {seed}: demo state {t} leaves the workspace"
            );
        }
    }
    eprintln!("{rejected} proximity edges rejected over 30 episodes");
}

#[test]
fn batch_equals_episodes_planned_one_by_one() {
    let robot = RobotModel::default();
    let eps: Vec<Vec<f64>> = (0..6).map(|s| random_episode(200 + s).0).collect();
    let mut all = Vec::new();
    let mut offsets = vec![0];
    for e in &eps {
        all.extend_from_slice(e);
        offsets.push(all.len() / STATE_DIM);
    }
    for strategy in strategies() {
        let cfg = SilpPlanConfig {
            strategy,
            seed: 42,
            ..SilpPlanConfig::default()
        };
        let (batch, plans) = plan_demos_batch(&all, &offsets, None, &robot, &cfg).unwrap();
        let (again, _) = plan_demos_batch(&all, &offsets, None, &robot, &cfg).unwrap();
        assert_eq!(batch, again, "deterministic");
        assert_eq!(plans.len(), eps.len());
        let mut first = 0;
        for (e, (ep, plan)) in eps.iter().zip(&plans).enumerate() {
            assert_eq!(plan.episode, e);
            check_demo(&robot, ep, plan, &batch, first, true);
            first += plan.transitions;
        }
        assert_eq!(first, batch.len());
        // Episode 0 of a batch is what a single call plans.
        let (single, plan0) = plan_demos(&eps[0], &robot, &cfg).unwrap();
        assert_eq!(plan0, plans[0]);
        assert_eq!(single.obs[..], batch.obs[..single.obs.len()]);
    }
    // `reached` overrides the success test.
    let cfg = SilpPlanConfig::default();
    let flags = vec![true; eps.len()];
    let (_, plans) = plan_demos_batch(&all, &offsets, Some(&flags), &robot, &cfg).unwrap();
    assert!(plans
        .iter()
        .all(|p| !p.relabelled && p.goal_index + 1 == p.states));
}

#[test]
fn an_interrupted_batch_stops_before_the_next_episode() {
    let robot = RobotModel::default();
    let mut all = Vec::new();
    let mut offsets = vec![0];
    for s in 0..6 {
        all.extend_from_slice(&random_episode(300 + s).0);
        offsets.push(all.len() / STATE_DIM);
    }
    let planner = SilpPlanner::new(&robot, SilpPlanConfig::default()).unwrap();
    // Asked once per episode: answering `true` at the fourth question stops after three.
    let mut asked = 0;
    let e = planner
        .plan_batch_interruptible(&all, &offsets, None, &mut || {
            asked += 1;
            asked == 4
        })
        .unwrap_err();
    assert!(matches!(e, GraphError::Interrupted), "{e}");
    assert_eq!(asked, 4);
    let mut never = 0;
    let (batch, plans) = planner
        .plan_batch_interruptible(&all, &offsets, None, &mut || {
            never += 1;
            false
        })
        .unwrap();
    assert_eq!((never, plans.len()), (6, 6));
    assert_eq!(batch, planner.plan_batch(&all, &offsets, None).unwrap().0);
}

#[test]
fn episodes_longer_than_max_plan_states_are_rejected() {
    use silp_graph::MAX_PLAN_STATES;
    let robot = RobotModel::default();
    let (ep, _) = random_episode(7);
    let one = &ep[..STATE_DIM];
    let long: Vec<f64> = one.repeat(MAX_PLAN_STATES + 1);
    let planner = SilpPlanner::new(&robot, SilpPlanConfig::default()).unwrap();
    let e = planner
        .plan_batch(&long, &[0, MAX_PLAN_STATES + 1], None)
        .unwrap_err();
    assert!(
        matches!(
            e,
            GraphError::InvalidConfig {
                field: "states",
                ..
            }
        ),
        "{e}"
    );
    let (_, plans) = planner
        .plan_batch(
            &long[..MAX_PLAN_STATES * STATE_DIM],
            &[0, MAX_PLAN_STATES],
            None,
        )
        .unwrap();
    assert_eq!(plans[0].states, MAX_PLAN_STATES);
}

#[test]
fn plan_to_a_chosen_goal_node() {
    let robot = RobotModel::default();
    let (ep, _) = random_episode(3);
    let planner = SilpPlanner::new(&robot, SilpPlanConfig::default()).unwrap();
    let mut out = DemoBatch::new();
    let plan = planner.plan_to(&ep, 20, None, &mut out).unwrap();
    assert_eq!((plan.goal_index, plan.relabelled), (20, true));
    check_demo(&robot, &ep, &plan, &out, 0, true);
    let real = [ep[12], ep[13], ep[14]];
    let plan = planner.plan_to(&ep, 20, Some(real), &mut out).unwrap();
    assert_eq!(plan.goal, real);
    let plan = planner.plan_to(&ep, 0, None, &mut out).unwrap();
    assert_eq!((plan.source, plan.transitions), (DemoSource::Empty, 0));
    let rows = ep.len() / STATE_DIM;
    let e = planner.plan_to(&ep, rows, None, &mut out).unwrap_err();
    assert!(
        matches!(e, GraphError::GoalIndexOutOfRange { index, len } if index == rows && len == rows),
        "{e}"
    );
}

#[test]
fn bad_inputs_give_named_errors() {
    let robot = RobotModel::default();
    let cfg = SilpPlanConfig::default();
    let good = states(
        &robot,
        &[[0.0, -1.5, 1.5], [0.1, -1.5, 1.5]],
        FAR_BOX,
        [0.0, 0.7, 0.5],
    );

    assert!(matches!(
        plan_demos(&[], &robot, &cfg),
        Err(GraphError::EmptyEpisode { episode: 0 })
    ));
    assert!(matches!(
        plan_demos(&good[..20], &robot, &cfg),
        Err(GraphError::WrongLength { got: 20, .. })
    ));
    let mut nan = good.clone();
    nan[15 + 7] = f64::NAN;
    assert!(matches!(
        plan_demos(&nan, &robot, &cfg),
        Err(GraphError::NonFiniteState { row: 1, col: 7, .. })
    ));
    let mut inf = good.clone();
    inf[2] = f64::NEG_INFINITY;
    assert!(matches!(
        plan_demos(&inf, &robot, &cfg),
        Err(GraphError::NonFiniteState { row: 0, col: 2, .. })
    ));
    for d in [0.0, -1.0, f64::NAN] {
        let c = SilpPlanConfig { d, ..cfg.clone() };
        assert!(
            matches!(
                plan_demos(&good, &robot, &c),
                Err(GraphError::InvalidDistance { .. })
            ),
            "{d}"
        );
    }
    let c = SilpPlanConfig {
        edge_resolution: 0.0,
        ..cfg.clone()
    };
    assert!(matches!(
        plan_demos(&good, &robot, &c),
        Err(GraphError::InvalidConfig {
            field: "edge_resolution",
            ..
        })
    ));
    let mut lim = good.clone();
    lim[15 + 1] = 0.5; // shoulder lift above its upper limit 0
    assert!(matches!(
        plan_demos(&lim, &robot, &cfg),
        Err(GraphError::JointOutOfLimits {
            row: 1,
            joint: 1,
            ..
        })
    ));
    let mut ee = good.clone();
    ee[15 + 4] += 0.01;
    assert!(matches!(
        plan_demos(&ee, &robot, &cfg),
        Err(GraphError::InconsistentEe { row: 1, .. })
    ));
    let mut mixed = good.clone();
    mixed[15 + 13] += 0.1;
    assert!(matches!(
        plan_demos(&mixed, &robot, &cfg),
        Err(GraphError::EpisodeMismatch {
            row: 1,
            col: 13,
            ..
        })
    ));

    // Batches.
    let two: Vec<f64> = good.iter().chain(&good).copied().collect();
    let e = plan_demos_batch(&two, &[0, 2, 2, 4], None, &robot, &cfg).unwrap_err();
    assert!(matches!(e, GraphError::EmptyEpisode { episode: 1 }), "{e}");
    for offsets in [&[0, 3, 2, 4][..], &[1, 4], &[0, 2, 3], &[0, 5]] {
        let e = plan_demos_batch(&two, offsets, None, &robot, &cfg).unwrap_err();
        assert!(
            matches!(e, GraphError::InvalidOffsets { .. }),
            "{offsets:?}: {e}"
        );
    }
    assert!(matches!(
        plan_demos_batch(&two, &[0], None, &robot, &cfg),
        Err(GraphError::WrongLength { .. })
    ));
    let e = plan_demos_batch(&two, &[0, 2, 4], Some(&[true]), &robot, &cfg).unwrap_err();
    assert!(
        matches!(
            e,
            GraphError::WrongLength {
                what: "reached",
                expected: 2,
                got: 1
            }
        ),
        "{e}"
    );
    let mut nan2 = two.clone();
    nan2[3 * 15] = f64::NAN;
    let e = plan_demos_batch(&nan2, &[0, 2, 4], None, &robot, &cfg).unwrap_err();
    assert!(
        matches!(e, GraphError::NonFiniteState { row: 3, col: 0, .. }),
        "rows count the whole buffer: {e}"
    );
    // Messages carry the numbers.
    assert!(e.to_string().contains("row 3"), "{e}");
}

#[test]
fn one_state_and_reached_goal_episodes() {
    let robot = RobotModel::default();
    let cfg = SilpPlanConfig::default();
    let j = [0.0, -1.5, 1.5];
    let one = states(&robot, &[j], FAR_BOX, [0.0, 0.7, 0.5]);
    let (demo, plan) = plan_demos(&one, &robot, &cfg).unwrap();
    assert!(demo.is_empty());
    assert_eq!(plan.source, DemoSource::Empty);
    // The last state is at the real goal: no relabelling, the demo ends at the first done,
    // which may come before the last state.
    let js = [j, [0.1, -1.5, 1.5], [0.2, -1.5, 1.5], [0.25, -1.5, 1.5]];
    let goal = robot.tcp_position(&js[3]);
    let ep = states(&robot, &js, FAR_BOX, goal);
    let (demo, plan) = plan_demos(&ep, &robot, &cfg).unwrap();
    assert!(!plan.relabelled);
    assert_eq!(plan.goal, goal);
    assert!(demo.dones[demo.len() - 1]);
    assert!(demo
        .rewards
        .iter()
        .zip(&demo.dones)
        .all(|(r, d)| (*r == 1.0) == *d));
    check_demo(&robot, &ep, &plan, &demo, 0, true);
}

fn hostile_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -4.0..4.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-f64::INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-0.0),
        1 => any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Arbitrary numbers never panic; they plan or give an error.
    #[test]
    fn hostile_states_never_panic(
        values in prop::collection::vec(hostile_value(), 0..200),
        d in prop_oneof![Just(0.15), -1.0..2.0f64, Just(f64::NAN)],
        strategy in 0..3usize,
        check_edges in any::<bool>(),
    ) {
        let robot = RobotModel::default();
        let cfg = SilpPlanConfig { d, strategy: strategies()[strategy], check_edges, ..SilpPlanConfig::default() };
        let _ = plan_demos(&values, &robot, &cfg);
        let rows = values.len() / STATE_DIM;
        let _ = plan_demos_batch(&values[..rows * STATE_DIM], &[0, rows / 2, rows], None, &robot, &cfg);
    }

    /// Valid but arbitrary episodes (joints anywhere within the limits, jumps of any size,
    /// any obstacle and goal) always plan, with consistent demos.
    #[test]
    fn arbitrary_valid_episodes_plan(
        joints in prop::collection::vec((-PI / 2.0..=PI, -PI..=0.0, -PI..=PI), 1..40),
        obstacle in prop::array::uniform6(-1.0f64..1.0),
        goal in prop::array::uniform3(-1.0f64..1.0),
        d in 0.01f64..1.0,
        strategy in 0..3usize,
        check_edges in any::<bool>(),
    ) {
        let robot = RobotModel::default();
        let js: Vec<[f64; 3]> = joints.iter().map(|&(a, b, c)| [a, b, c]).collect();
        let ep: Vec<f64> = js.iter().flat_map(|j| state(&robot, *j, obstacle, goal)).collect();
        let cfg = SilpPlanConfig { d, strategy: strategies()[strategy], check_edges, ..SilpPlanConfig::default() };
        let (demo, plan) = plan_demos(&ep, &robot, &cfg).unwrap();
        check_demo(&robot, &ep, &plan, &demo, 0, false);
        let r = RewardConfig::default();
        for t in 0..demo.len() {
            let sn = demo.next_obs_row(t).unwrap();
            prop_assert_eq!(demo.rewards[t], r.reward(&sn[3..6], &plan.goal, false));
        }
        prop_assert!(plan.path_cost <= plan.raw_cost + 1e-9);
        let _ = distance(&goal, &plan.goal);
    }
}

#[test]
fn check_edges_rejects_a_shortcut_through_the_obstacle() {
    // Low on one side of the box, up, over, down on the other side. With d = 1 m the start
    // and the end are neighbours, but the arm would sweep through the box between them.
    let robot = RobotModel::default();
    let obstacle = silp_env::Aabb::from_center_size([0.35, 0.1, 0.1], [0.2, 0.1, 0.2]);
    let ees = [
        [0.35, -0.05, 0.05],
        [0.35, -0.05, 0.35],
        [0.35, 0.1, 0.35],
        [0.35, 0.25, 0.35],
        [0.35, 0.25, 0.05],
    ];
    let js: Vec<[f64; 3]> = ees
        .iter()
        .map(|p| robot.ik_gripper_down(p).unwrap()[0].joints)
        .collect();
    let arm = silp_env::ArmCollision::new(&robot).unwrap();
    assert!(js.iter().all(|q| !arm.check(q, &obstacle).is_collision()));
    let ep = states(&robot, &js, obstacle.to_paper(), [0.0, 0.7, 0.5]);
    let loose = SilpPlanConfig {
        d: 1.0,
        ..SilpPlanConfig::default()
    };
    let (_, plan) = plan_demos(&ep, &robot, &loose).unwrap();
    assert_eq!(plan.path, vec![0, 4], "unchecked, the shortcut is taken");
    let checked = SilpPlanConfig {
        check_edges: true,
        ..loose
    };
    let (demo, plan) = plan_demos(&ep, &robot, &checked).unwrap();
    assert!(plan.edges_rejected >= 1, "{plan:?}");
    assert_ne!(plan.path, vec![0, 4]);
    for t in 0..demo.len() {
        let s = demo.next_obs_row(t).unwrap();
        assert!(
            !arm.check(&[s[0], s[1], s[2]], &obstacle).is_collision(),
            "demo state {t} collides"
        );
    }
    check_demo(&robot, &ep, &plan, &demo, 0, false);
}
