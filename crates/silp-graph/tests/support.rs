//! Shared helpers: episodes from the real env, hand-built states, demo checks.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::{distance, EnvConfig, ReachEnv};
use silp_graph::{DemoBatch, EpisodePlan};
use silp_kin::{RobotModel, STATE_DIM};

/// One Task 2 episode of uniformly random actions: its observation rows (start first),
/// flattened, and whether it reached the goal.
pub fn random_episode(seed: u64) -> (Vec<f64>, bool) {
    let mut env = ReachEnv::new(EnvConfig::default(), seed).unwrap();
    env.reset(None).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xA5A5);
    let mut states = env.observation().to_vec();
    loop {
        let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
        let info = env.step(&a).unwrap();
        states.extend_from_slice(&env.observation());
        if info.terminated || info.truncated {
            return (states, info.terminated);
        }
    }
}

/// A state row for `joints` with FK end effector, `obstacle` (paper encoding) and `goal`.
pub fn state(
    robot: &RobotModel,
    joints: [f64; 3],
    obstacle: [f64; 6],
    goal: [f64; 3],
) -> [f64; STATE_DIM] {
    let mut s = [0.0; STATE_DIM];
    s[0..3].copy_from_slice(&joints);
    s[3..6].copy_from_slice(&robot.tcp_position(&joints));
    s[6..12].copy_from_slice(&obstacle);
    s[12..15].copy_from_slice(&goal);
    s
}

/// Rows of `state` for each joint configuration, flattened.
pub fn states(
    robot: &RobotModel,
    joints: &[[f64; 3]],
    obstacle: [f64; 6],
    goal: [f64; 3],
) -> Vec<f64> {
    joints
        .iter()
        .flat_map(|j| state(robot, *j, obstacle, goal))
        .collect()
}

/// An obstacle far from everything used in hand-built episodes.
pub const FAR_BOX: [f64; 6] = [0.6, 0.8, 0.6, 0.8, 0.0, 0.3];

/// Checks the invariants every demo of one episode must hold, against the episode's
/// `states` and its `plan`: actions in the box, replay through `f_s` reproducing every
/// state, chained states, goal slices, rewards, dones, and never longer than the raw
/// trajectory to the goal node. `first` is the demo's first transition in `demo`.
/// `env_like`: consecutive states are one in-range action apart (as in env rollouts), so the
/// raw segment has `goal_index` transitions and the ee length `raw_cost`.
pub fn check_demo(
    robot: &RobotModel,
    states: &[f64],
    plan: &EpisodePlan,
    demo: &DemoBatch,
    first: usize,
    env_like: bool,
) {
    let reward = silp_env::RewardConfig::default();
    let n = plan.transitions;
    assert!(first + n <= demo.len());
    if n == 0 {
        return;
    }
    let start = &states[..STATE_DIM];
    let s0 = demo.obs_row(first).unwrap();
    assert_eq!(
        &s0[0..3],
        &start[0..3],
        "the demo starts at the episode's start"
    );
    assert_eq!(&s0[6..12], &start[6..12], "obstacle kept");
    let mut replay: [f64; STATE_DIM] = s0.try_into().unwrap();
    let mut ee_len = 0.0;
    for t in first..first + n {
        assert_eq!(demo.episode[t] as usize, plan.episode);
        let a: [f64; 3] = demo.action_row(t).unwrap().try_into().unwrap();
        assert!(
            a.iter().all(|v| (-1.0..=1.0).contains(v)),
            "action {a:?} outside the box"
        );
        let s = demo.obs_row(t).unwrap();
        let sn = demo.next_obs_row(t).unwrap();
        for (k, (x, y)) in replay.iter().zip(s).enumerate() {
            assert!(
                (x - y).abs() <= 1e-9,
                "replayed state {t} col {k}: {x} vs {y}"
            );
        }
        replay = robot.f_s(&replay, &a);
        for (k, (x, y)) in replay.iter().zip(sn).enumerate() {
            assert!(
                (x - y).abs() <= 1e-9,
                "replayed next state {t} col {k}: {x} vs {y}"
            );
        }
        assert_eq!(&s[12..15], &plan.goal, "goal slice");
        assert_eq!(&sn[12..15], &plan.goal, "goal slice");
        let fk = robot.tcp_position(&[sn[0], sn[1], sn[2]]);
        assert!(
            distance(&fk, &sn[3..6]) <= 1e-12,
            "ee consistent with the joints"
        );
        assert_eq!(demo.rewards[t], reward.reward(&sn[3..6], &plan.goal, false));
        assert_eq!(demo.dones[t], reward.is_success(&sn[3..6], &plan.goal));
        assert!(
            !demo.dones[t] || t + 1 == first + n,
            "the demo stops at its first done"
        );
        if t + 1 < first + n {
            assert_eq!(
                demo.next_obs_row(t),
                demo.obs_row(t + 1),
                "transitions chain"
            );
        }
        ee_len += distance(&s[3..6], &sn[3..6]);
    }
    assert!(demo.dones[first + n - 1], "the demo ends at the goal");
    if env_like {
        assert!(
            n <= plan.goal_index,
            "{n} transitions for a raw segment of {} steps",
            plan.goal_index
        );
        assert!(
            ee_len <= plan.raw_cost + 1e-9,
            "demo ee length {ee_len} > raw {}",
            plan.raw_cost
        );
    }
}
