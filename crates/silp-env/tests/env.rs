use proptest::prelude::*;
use silp_env::{
    distance, ActionMode, CollisionHandling, EnvConfig, EnvError, EnvSettings, ReachEnv,
    RewardConfig, TaskId, VecEnv, WorkspaceExit, WORKSPACE,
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

fn with_handling(collision_handling: CollisionHandling) -> EnvConfig {
    EnvConfig {
        collision_handling,
        ..EnvConfig::default()
    }
}

#[test]
fn in_step_collision_steps_back_then_recovers_collision_free() {
    let mut env = ReachEnv::new(with_handling(CollisionHandling::InStep), 3).unwrap();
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

/// One step of a walk that pushes the arm down: (joints before, commanded action,
/// recovering before the step, joints after, info).
type PushStep = ([f64; 3], [f64; 3], bool, [f64; 3], silp_env::StepInfo);

/// `episodes` episodes of seed `seed` under `handling`, commanding a downward push
/// (which soon hits the table or the obstacle) with a little variation.
fn push_walk(handling: CollisionHandling, seed: u64, episodes: usize) -> Vec<Vec<PushStep>> {
    let mut env = ReachEnv::new(with_handling(handling), seed).unwrap();
    let mut k = seed;
    let mut out = Vec::new();
    for _ in 0..episodes {
        env.reset(None).unwrap();
        let mut steps = Vec::new();
        while !env.is_done() {
            let noise = lcg_action(&mut k);
            let a = [0.3 * noise[0], 1.0, -1.0 + 0.2 * noise[2].abs()];
            let (before, recovering) = (env.joints(), env.is_recovering());
            let info = env.step(&a).unwrap();
            assert_eq!(env.elapsed() as usize, steps.len() + 1, "every step counts");
            steps.push((before, a, recovering, env.joints(), info));
        }
        out.push(steps);
    }
    out
}

/// SILP+ type-2: a collision is a −10 step back to the pre-collision state, and the
/// following steps execute random actions (each a real step) until one is collision-free.
#[test]
fn store_collision_is_a_step_back_and_the_next_steps_are_random_recoveries() {
    let eps = push_walk(CollisionHandling::Store, 3, 20);
    let robot = silp_kin::RobotModel::default();
    let (mut collisions, mut recoveries, mut chained) = (0, 0, 0);
    for ep in &eps {
        assert!(ep.len() <= 100);
        let mut prev_collided = false;
        for (before, a, recovering, after, info) in ep {
            assert_eq!(
                *recovering, prev_collided,
                "recovery follows exactly the collisions"
            );
            assert_eq!(info.recovery, prev_collided);
            if info.recovery {
                recoveries += 1;
                chained += usize::from(info.collided);
                assert_ne!(
                    &info.action, a,
                    "a recovery step ignores the commanded action"
                );
                assert!(info.action.iter().all(|v| v.abs() <= 1.0));
            } else {
                assert_eq!(&info.action, a);
            }
            if info.collided {
                collisions += 1;
                assert_eq!(info.reward, -10.0);
                assert_eq!(after, before, "stepped back to the pre-collision state");
                assert!(info.recovery_action.is_none(), "no free in-step recovery");
                assert!(!info.terminated);
            } else {
                assert!(!info.blocked);
                let expect = robot.step_joints(before, &info.action);
                assert_eq!(*after, expect, "the executed action moved the arm");
            }
            prev_collided = info.collided;
        }
    }
    assert!(
        collisions > 50 && recoveries > 50,
        "{collisions} {recoveries}"
    );
    assert!(
        chained > 0,
        "a random recovery may collide again, and is retried: {chained}"
    );
    // A recovery pending at the episode's end does not leak into the next episode.
    assert!(eps.iter().skip(1).all(|ep| !ep[0].2));
}

/// SILP+ type-1 differs from type-2 only in what a learner stores: the same dynamics.
#[test]
fn skip_has_the_dynamics_of_store() {
    let (a, b) = (
        push_walk(CollisionHandling::Skip, 4, 8),
        push_walk(CollisionHandling::Store, 4, 8),
    );
    let key = |w: &Vec<Vec<PushStep>>| -> Vec<(u64, u64, bool)> {
        w.iter()
            .flatten()
            .map(|s| (s.3[0].to_bits(), s.4.reward.to_bits(), s.4.collided))
            .collect()
    };
    assert_eq!(key(&a), key(&b));
    assert!(CollisionHandling::Store.stores_collisions());
    assert!(!CollisionHandling::Skip.stores_collisions());
}

/// SILP+ type-0: the colliding step ends the episode, as a failure.
#[test]
fn terminate_ends_the_episode_at_the_first_collision() {
    let eps = push_walk(CollisionHandling::Terminate, 5, 20);
    let mut ended_by_collision = 0;
    for ep in &eps {
        let (last, rest) = ep.split_last().unwrap();
        assert!(rest.iter().all(|s| !s.4.collided && !s.4.recovery));
        if last.4.collided {
            ended_by_collision += 1;
            assert!(last.4.terminated && !last.4.success && !last.4.truncated);
            assert_eq!(last.4.reward, -10.0);
            assert_eq!(last.3, last.0);
        }
    }
    assert!(ended_by_collision > 10, "{ended_by_collision}");
}

/// `VecEnv::executed_actions` reports what each env ran, recovery actions included, the
/// same as the single env with the same seed.
#[test]
fn vec_env_reports_the_executed_actions() {
    let n = 4;
    let mut venv = VecEnv::new(EnvConfig::default(), n, 9).unwrap();
    let mut envs: Vec<ReachEnv> = (0..n)
        .map(|i| ReachEnv::new(EnvConfig::default(), silp_env::split_seed(9, i as u64)).unwrap())
        .collect();
    let mut obs = vec![0.0; n * 15];
    let mut fin = vec![0.0; n * 15];
    venv.reset(None, &mut obs).unwrap();
    for e in envs.iter_mut() {
        e.reset(None).unwrap();
    }
    let (mut r, mut te, mut tr, mut co) =
        (vec![0.0; n], vec![false; n], vec![false; n], vec![false; n]);
    let mut recoveries = 0;
    for _ in 0..300 {
        let actions: Vec<f64> = (0..n).flat_map(|_| [0.2, 1.0, -1.0]).collect();
        let bufs = silp_env::StepBuffers {
            obs: &mut obs,
            reward: &mut r,
            terminated: &mut te,
            truncated: &mut tr,
            collided: &mut co,
            final_obs: &mut fin,
        };
        venv.step_into(&actions, bufs).unwrap();
        for (i, e) in envs.iter_mut().enumerate() {
            let info = e.step(&actions[3 * i..3 * i + 3]).unwrap();
            recoveries += usize::from(info.recovery);
            assert_eq!(&venv.executed_actions()[3 * i..3 * i + 3], &info.action);
            assert_eq!(co[i], info.collided);
            if info.terminated || info.truncated {
                e.reset(None).unwrap();
            }
        }
    }
    assert!(recoveries > 10, "{recoveries}");
}

/// One step of [`exit_walk`]: (commanded TCP outside the workspace, commanded motion
/// touches something, joints before, joints after, info).
type ExitStep = (bool, bool, [f64; 3], [f64; 3], silp_env::StepInfo);

/// Random-action walk under `exit`, one [`ExitStep`] per step.
fn exit_walk(exit: WorkspaceExit, seed: u64, steps: usize) -> Vec<ExitStep> {
    let cfg = EnvConfig {
        workspace_exit: exit,
        // Every step executes its commanded action, so the walk knows each step's motion.
        collision_handling: CollisionHandling::InStep,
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

#[test]
fn distances_of_huge_coordinates_are_finite() {
    let d = distance(&[1e200, 0.0, 0.0], &[0.0, 0.0, 0.0]);
    assert_eq!(d, 1e200);
    let d = distance(&[3e160, 4e160, 0.0], &[0.0, 0.0, 0.0]);
    assert!((d / 5e160 - 1.0).abs() < 1e-15, "{d}");
    assert_eq!(distance(&[0.3, 0.4, 0.0], &[0.0, 0.0, 0.0]), 0.5);
}

#[test]
fn action_mode_names_round_trip_and_unknown_ones_list_the_valid() {
    for m in ActionMode::ALL {
        assert_eq!(m.name().parse::<ActionMode>().unwrap(), m);
    }
    assert_eq!(
        " Strict ".parse::<ActionMode>().unwrap(),
        ActionMode::Strict
    );
    let e = "wrap".parse::<ActionMode>().unwrap_err().to_string();
    assert_eq!(e, "unknown action_mode \"wrap\"; valid: clip, strict");
}

#[test]
fn env_settings_fill_the_defaults_and_refuse_a_margin_without_the_filter() {
    assert_eq!(
        EnvSettings::default().build().unwrap(),
        EnvConfig::default()
    );
    let c = EnvSettings {
        max_steps: Some(40),
        safety_filter: true,
        safety_margin: Some(0.05),
        ..EnvSettings::default()
    }
    .build()
    .unwrap();
    assert_eq!(c.max_steps, 40);
    assert_eq!(c.safety_filter.map(|f| f.margin), Some(0.05));
    let e = EnvSettings {
        safety_margin: Some(0.05),
        ..EnvSettings::default()
    }
    .build()
    .unwrap_err();
    assert!(
        matches!(
            e,
            EnvError::InvalidConfig {
                field: "safety_margin",
                ..
            }
        ),
        "{e}"
    );
    let e = EnvSettings {
        max_steps: Some(0),
        ..EnvSettings::default()
    }
    .build()
    .unwrap_err();
    assert!(
        matches!(
            e,
            EnvError::InvalidConfig {
                field: "max_steps",
                ..
            }
        ),
        "{e}"
    );
}
