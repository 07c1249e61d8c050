use proptest::prelude::*;
use silp_env::{
    distance, ActionMode, EnvConfig, EnvError, ReachEnv, RewardConfig, TaskId, WorkspaceExit,
    WORKSPACE,
};

/// A reproducible action in [−1, 1]^3 from a linear congruential stream.
fn lcg_action(k: &mut u64) -> [f64; 3] {
    *k = k
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    std::array::from_fn(|i| (((*k >> (16 * i + 8)) & 0xffff) as f64 / 32767.5) - 1.0)
}

fn rollout(seed: u64, steps: usize) -> Vec<(Vec<u64>, u64, bool)> {
    let mut env = ReachEnv::new(EnvConfig::default(), seed).unwrap();
    env.reset(None).unwrap();
    let mut out = Vec::new();
    let mut k = 0u64;
    for _ in 0..steps {
        let a = lcg_action(&mut k);
        let info = env.step(&a).unwrap();
        out.push((
            env.observation().iter().map(|v| v.to_bits()).collect(),
            info.reward.to_bits(),
            info.collided,
        ));
        if info.terminated || info.truncated {
            env.reset(None).unwrap();
        }
    }
    out
}

#[test]
fn same_seed_gives_bit_identical_episodes() {
    let (a, b) = (rollout(5, 600), rollout(5, 600));
    assert_eq!(a, b);
    assert_ne!(a, rollout(6, 600));
    assert!(
        a.iter().any(|s| s.2),
        "the walk includes collisions, so recovery is covered"
    );
}

#[test]
fn reward_semantics() {
    let r = RewardConfig::default();
    assert_eq!(r.reward(&[0.0, 0.0, 0.0], &[0.3, 0.4, 0.0], false), -0.5);
    assert_eq!(r.reward(&[0.0, 0.0, 0.0], &[0.03, 0.0, 0.0], false), 1.0);
    assert_eq!(r.reward(&[0.0, 0.0, 0.0], &[0.03, 0.0, 0.0], true), -10.0);
}

#[test]
fn collision_steps_back_then_recovers_collision_free() {
    let mut env = ReachEnv::new(EnvConfig::default(), 3).unwrap();
    env.reset(None).unwrap();
    let mut seen = 0;
    for _ in 0..5000 {
        let before = env.joints();
        // Push down: the arm soon hits the table or the obstacle.
        let info = env.step(&[0.3, 1.0, -1.0]).unwrap();
        if info.collided {
            seen += 1;
            assert_eq!(info.reward, -10.0);
            let after = env.joints();
            match info.recovery_action {
                Some(ar) => {
                    let expect = env.robot().step_joints(&before, &ar);
                    assert_eq!(
                        after, expect,
                        "continued with the recovery action from the stepped-back state"
                    );
                }
                None => assert_eq!(after, before),
            }
            let ep = env.episode().unwrap();
            assert!(!env.arm().check(&after, &ep.obstacle).is_collision());
        }
        if info.terminated || info.truncated {
            env.reset(None).unwrap();
        }
    }
    assert!(seen > 10, "{seen}");
}

/// One step of [`exit_walk`]: (commanded TCP outside the workspace, commanded motion
/// touches something, joints before, joints after, info).
type ExitStep = (bool, bool, [f64; 3], [f64; 3], silp_env::StepInfo);

/// Random-action walk under `exit`, one [`ExitStep`] per step.
fn exit_walk(exit: WorkspaceExit, seed: u64, steps: usize) -> Vec<ExitStep> {
    let cfg = EnvConfig {
        workspace_exit: exit,
        ..EnvConfig::default()
    };
    let mut env = ReachEnv::new(cfg, seed).unwrap();
    env.reset(None).unwrap();
    let mut k = seed;
    let mut out = Vec::new();
    for _ in 0..steps {
        let a = lcg_action(&mut k);
        let before = env.joints();
        let next = env.robot().step_joints(&before, &a);
        let outside = !WORKSPACE.contains(&env.robot().tcp_position(&next));
        let touches = env
            .arm()
            .check(&next, &env.episode().unwrap().obstacle)
            .is_collision();
        let info = env.step(&a).unwrap();
        out.push((outside, touches, before, env.joints(), info));
        if info.terminated || info.truncated {
            env.reset(None).unwrap();
        }
    }
    out
}

#[test]
fn workspace_exit_stay_refuses_the_motion_without_a_collision() {
    let steps = exit_walk(WorkspaceExit::Stay, 11, 4000);
    let (mut blocked, mut contacts) = (0, 0);
    for (outside, touches, before, after, info) in &steps {
        if *touches {
            contacts += 1;
            assert!(
                info.collided && !info.blocked && info.reward == -10.0,
                "contact stays a collision"
            );
        } else if *outside {
            blocked += 1;
            assert!(info.blocked && !info.collided && info.recovery_action.is_none());
            assert_eq!(after, before, "the arm did not move");
            assert!(
                info.reward < 0.0 && info.reward > -2.0,
                "the usual -|ee - g|: {}",
                info.reward
            );
        } else {
            assert!(!info.blocked && !info.collided);
        }
    }
    assert!(
        blocked > 50 && contacts > 5,
        "blocked {blocked}, contacts {contacts}"
    );
    // The same walk under the default: every exit is a collision with -10.
    let first_exit = steps.iter().position(|s| s.0 && !s.1).unwrap();
    let default = exit_walk(WorkspaceExit::Collision, 11, first_exit + 1);
    let last = default.last().unwrap();
    assert!(last.0 && last.4.collided && !last.4.blocked && last.4.reward == -10.0);
    for (d, s) in default.iter().zip(&steps).take(first_exit) {
        assert_eq!(d.3, s.3, "identical until the first exit");
    }
}

#[test]
fn a_blocked_step_is_rewarded_at_the_unchanged_state() {
    let mut env = ReachEnv::new(
        EnvConfig {
            workspace_exit: WorkspaceExit::Stay,
            ..EnvConfig::default()
        },
        7,
    )
    .unwrap();
    env.reset(None).unwrap();
    for _ in 0..2000 {
        let (ee, goal) = (env.ee(), env.episode().unwrap().goal);
        let info = env.step(&[1.0, -0.2, 0.6]).unwrap();
        if info.blocked {
            assert_eq!(info.reward, -distance(&ee, &goal));
            assert_eq!(env.ee(), ee);
            return;
        }
        if info.terminated || info.truncated {
            env.reset(None).unwrap();
        }
    }
    panic!("no blocked step in 2000");
}

#[test]
fn episode_ends_at_max_steps_and_then_needs_reset() {
    let cfg = EnvConfig {
        max_steps: 5,
        ..EnvConfig::default()
    };
    let mut env = ReachEnv::new(cfg, 1).unwrap();
    assert!(matches!(env.step(&[0.0; 3]), Err(EnvError::NeedsReset)));
    env.reset(None).unwrap();
    for t in 1..=5 {
        let info = env.step(&[0.0; 3]).unwrap();
        assert_eq!(info.truncated, t == 5);
    }
    assert!(matches!(env.step(&[0.0; 3]), Err(EnvError::NeedsReset)));
}

#[test]
fn success_terminates_with_plus_one() {
    let mut env = ReachEnv::new(
        EnvConfig {
            task: TaskId::Task1,
            ..EnvConfig::default()
        },
        2,
    )
    .unwrap();
    env.reset(None).unwrap();
    let mut ep = *env.episode().unwrap();
    // Put the goal a few millimetres off the next TCP position.
    let next = env.robot().step_joints(&ep.start_joints, &[0.1, 0.0, 0.0]);
    let p = env.robot().tcp_position(&next);
    ep.goal = [p[0] + 0.01, p[1], p[2]];
    env.reset_to(ep).unwrap();
    let info = env.step(&[0.1, 0.0, 0.0]).unwrap();
    if !info.collided {
        assert!(info.terminated && info.success);
        assert_eq!(info.reward, 1.0);
    }
}

#[test]
fn bad_actions_are_errors_and_change_nothing() {
    let mut env = ReachEnv::new(EnvConfig::default(), 4).unwrap();
    env.reset(None).unwrap();
    let before = env.observation();
    let e = env.step(&[0.0, f64::NAN, 0.0]).unwrap_err();
    assert!(
        matches!(e, EnvError::NonFiniteAction { index: 1, .. }),
        "{e}"
    );
    assert!(matches!(
        env.step(&[0.0, 0.0]),
        Err(EnvError::WrongLength {
            expected: 3,
            got: 2,
            ..
        })
    ));
    assert_eq!(env.observation(), before);
    assert_eq!(env.elapsed(), 0);
    // Clip mode: out-of-range finite actions are clipped and reported.
    let info = env.step(&[2.0, 0.0, 0.0]).unwrap();
    assert!(info.clipped);
    // Strict mode rejects them.
    let mut strict = ReachEnv::new(
        EnvConfig {
            action_mode: ActionMode::Strict,
            ..EnvConfig::default()
        },
        4,
    )
    .unwrap();
    strict.reset(None).unwrap();
    assert!(matches!(
        strict.step(&[0.0, -1.5, 0.0]),
        Err(EnvError::ActionOutOfBounds { index: 1, .. })
    ));
}

#[test]
fn invalid_settings_are_rejected_by_name() {
    for (cfg, field) in [
        (
            EnvConfig {
                max_steps: 0,
                ..EnvConfig::default()
            },
            "max_steps",
        ),
        (
            EnvConfig {
                tool_length: Some(-0.1),
                ..EnvConfig::default()
            },
            "tool_length",
        ),
        (
            EnvConfig {
                reward: RewardConfig {
                    success_radius: f64::NAN,
                    ..RewardConfig::default()
                },
                ..EnvConfig::default()
            },
            "success_radius",
        ),
    ] {
        let e = ReachEnv::new(cfg, 0).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
    let e = ReachEnv::new(
        EnvConfig {
            urdf: Some("/no/such.urdf".into()),
            ..EnvConfig::default()
        },
        0,
    )
    .unwrap_err();
    assert!(e.to_string().contains("/no/such.urdf"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn hostile_actions_never_panic_nor_produce_nan(
        seed in any::<u64>(),
        actions in proptest::collection::vec(proptest::array::uniform3(prop_oneof![
            any::<f64>(), -1.0..1.0f64, Just(f64::NAN), Just(f64::INFINITY), Just(-1e300)
        ]), 1..60)
    ) {
        let mut env = ReachEnv::new(EnvConfig::default(), seed).unwrap();
        env.reset(None).unwrap();
        for a in actions {
            match env.step(&a) {
                Ok(info) => {
                    prop_assert!(env.observation().iter().all(|v| v.is_finite()));
                    prop_assert!(info.reward.is_finite());
                    if info.terminated || info.truncated { env.reset(None).unwrap(); }
                }
                Err(EnvError::NonFiniteAction { .. }) => prop_assert!(a.iter().any(|v| !v.is_finite())),
                Err(e) => prop_assert!(false, "unexpected error {e}"),
            }
        }
    }
}
