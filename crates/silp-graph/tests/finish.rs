use silp_env::{distance, Aabb, ArmCollision, RewardConfig, WORKSPACE};
use silp_graph::{
    finish_demos, plan_demos, DemoBatch, FinishConfig, FinishStats, GraphError, MotionChecker,
    SilpPlanConfig,
};
use silp_kin::{RobotModel, ACTION_SCALE, STATE_DIM};

use crate::support::{random_episode, states, FAR_BOX};

fn checker(robot: &RobotModel) -> MotionChecker {
    MotionChecker::new(ArmCollision::new(robot).unwrap(), WORKSPACE, 0.02).unwrap()
}

fn ees(robot: &RobotModel, rows: &[f64]) -> Vec<[f64; 3]> {
    rows.chunks_exact(STATE_DIM)
        .map(|s| robot.tcp_position(&[s[0], s[1], s[2]]))
        .collect()
}

/// [`finish_demos`] on the episode `rows` with the default robot, checker and reward.
fn finish(rows: &[f64], cfg: &FinishConfig, tag: u32, out: &mut DemoBatch) -> FinishStats {
    let robot = RobotModel::default();
    let c = checker(&robot);
    finish_demos(
        &robot,
        &c,
        rows,
        &ees(&robot, rows),
        cfg,
        &RewardConfig::default(),
        tag,
        out,
    )
    .unwrap()
}

/// Every segment replays through f_s from a visited state, keeps the real goal, stays
/// collision-free at every state, and ends with the success reward at the first state in
/// the ball.
fn check_segments(robot: &RobotModel, episode: &[f64], demo: &DemoBatch, first: usize) {
    let reward = RewardConfig::default();
    let c = checker(robot);
    let goal = &episode[12..15];
    let obstacle = Aabb::from_paper(&episode[6..12]);
    let mut t = first;
    while t < demo.len() {
        let s0 = demo.obs_row(t).unwrap();
        assert!(
            episode.chunks_exact(STATE_DIM).any(|v| v[..3] == s0[..3]),
            "a segment starts at a visited state"
        );
        let mut replay: [f64; STATE_DIM] = s0.try_into().unwrap();
        loop {
            let a: [f64; 3] = demo.action_row(t).unwrap().try_into().unwrap();
            assert!(a.iter().all(|v| (-1.0..=1.0).contains(v)));
            replay = robot.f_s(&replay, &a);
            let sn = demo.next_obs_row(t).unwrap();
            assert!(replay.iter().zip(sn).all(|(x, y)| (x - y).abs() <= 1e-9));
            assert_eq!(&sn[12..15], goal);
            assert!(c.config_free(&[sn[0], sn[1], sn[2]], &obstacle));
            assert_eq!(demo.rewards[t], reward.reward(&sn[3..6], goal, false));
            t += 1;
            if demo.dones[t - 1] {
                assert_eq!(demo.rewards[t - 1], 1.0);
                break;
            }
            assert!(t < demo.len(), "a segment ends at the goal");
        }
    }
}

#[test]
fn finish_segments_from_real_episodes_replay_and_reach_the_real_goal() {
    let robot = RobotModel::default();
    let (mut with_segments, mut total) = (0, 0);
    for seed in 0..40 {
        let (mut ep, _) = random_episode(seed);
        // Put the goal 8 cm from a state in the middle of the episode, so some states are near it.
        let n = ep.len() / STATE_DIM;
        let m = n / 2;
        let mut g = [
            ep[m * STATE_DIM + 3],
            ep[m * STATE_DIM + 4],
            ep[m * STATE_DIM + 5],
        ];
        g[2] += 0.08;
        if robot.ik_gripper_down(&g).unwrap().is_empty() {
            continue;
        }
        for row in ep.chunks_exact_mut(STATE_DIM) {
            row[12..15].copy_from_slice(&g);
        }
        let cfg = SilpPlanConfig {
            finish: Some(FinishConfig::default()),
            ..SilpPlanConfig::default()
        };
        let plain = plan_demos(&ep, &robot, &SilpPlanConfig::default()).unwrap();
        let (demo, plan) = plan_demos(&ep, &robot, &cfg).unwrap();
        assert_eq!(
            plan.transitions, plain.1.transitions,
            "the SILP demo itself is unchanged"
        );
        assert_eq!(demo.len(), plan.transitions + plan.finish_transitions);
        check_segments(&robot, &ep, &demo, plan.transitions);
        with_segments += (plan.finish_transitions > 0) as usize;
        total += 1;
    }
    assert!(total >= 20, "{total} usable episodes");
    assert!(
        with_segments * 2 >= total,
        "{with_segments} of {total} episodes got segments"
    );
}

#[test]
fn finish_respects_reach_repeats_and_the_obstacle() {
    let robot = RobotModel::default();
    let q_goal = [2.8, -1.2, 1.4];
    let goal = robot.tcp_position(&q_goal);
    // One action away (0.12 rad on the shoulder lift, 7.5 cm), repeated five times: one
    // segment, one step.
    let near = [2.8, -1.08, 1.4];
    assert!(distance(&robot.tcp_position(&near), &goal) < 0.15);
    let ep = states(&robot, &[near; 5], FAR_BOX, goal);
    let mut out = DemoBatch::new();
    let st = finish(&ep, &FinishConfig::default(), 7, &mut out);
    assert_eq!((st.candidates, st.segments, st.transitions), (1, 1, 1));
    assert_eq!(out.episode[0], 7);
    assert!(out.dones[0] && out.rewards[0] == 1.0);
    let a = out.action_row(0).unwrap();
    assert!((a[1] + 0.12 / ACTION_SCALE).abs() < 1e-9 && a[0].abs() < 1e-9 && a[2].abs() < 1e-9);
    // A state two actions away (0.24 rad on the elbow, 9.4 cm) with a reach of one: no segment.
    let far = [2.8, -1.2, 1.16];
    let ep2 = states(&robot, &[far], FAR_BOX, goal);
    let short = FinishConfig {
        max_actions: 1,
        ..FinishConfig::default()
    };
    let mut out2 = DemoBatch::new();
    let st2 = finish(&ep2, &short, 0, &mut out2);
    assert_eq!((st2.candidates, st2.segments, out2.len()), (1, 0, 0));
    let st3 = finish(&ep2, &FinishConfig::default(), 0, &mut out2);
    assert_eq!(st3.segments, 1);
    assert!(st3.transitions >= 1 && out2.dones[out2.len() - 1]);
    // A box around the goal itself: no goal configuration is free, nothing is emitted.
    let boxed = [
        goal[0] - 0.1,
        goal[0] + 0.1,
        goal[1] - 0.1,
        goal[1] + 0.1,
        0.0,
        goal[2] + 0.05,
    ];
    let ep4 = states(&robot, &[far], boxed, goal);
    let mut out4 = DemoBatch::new();
    let st4 = finish(&ep4, &FinishConfig::default(), 0, &mut out4);
    assert_eq!((st4.segments, out4.len()), (0, 0));
    // States outside the radius are not candidates.
    let tight = FinishConfig {
        radius: 0.01,
        ..FinishConfig::default()
    };
    let st5 = finish(&ep2, &tight, 0, &mut out4);
    assert_eq!(st5.candidates, 0);
}

#[test]
fn finish_settings_are_validated() {
    let robot = RobotModel::default();
    for (radius, max_actions, field) in [
        (0.0, 4, "finish_radius"),
        (f64::NAN, 4, "finish_radius"),
        (0.1, 0, "finish_max_actions"),
    ] {
        let cfg = SilpPlanConfig {
            finish: Some(FinishConfig {
                radius,
                max_actions,
            }),
            ..SilpPlanConfig::default()
        };
        match silp_graph::SilpPlanner::new(&robot, cfg) {
            Err(GraphError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
            other => panic!("expected InvalidConfig for {field}, got {other:?}"),
        }
    }
}
