//! The QP safety filter: gradients against finite differences of parry's distance,
//! constraints kept, optimality against sampled feasible actions, the action untouched
//! far from everything, and fewer collisions in the env.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::{
    ArmCollision, EnvConfig, FilterOutcome, LinearConstraint, ReachEnv, SafetyFilter,
    SafetyFilterConfig, TaskId, WORKSPACE,
};

/// Visited states of random-action episodes on Task 2: (joints, obstacle).
fn visited_states(n: usize, seed: u64) -> (ArmCollision, Vec<([f64; 3], silp_env::Aabb)>) {
    let mut env = ReachEnv::new(
        EnvConfig {
            task: TaskId::Task2,
            ..EnvConfig::default()
        },
        seed,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    env.reset(None).unwrap();
    while out.len() < n {
        let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
        let info = env.step(&a).unwrap();
        out.push((env.joints(), env.episode().unwrap().obstacle));
        if info.terminated || info.truncated {
            env.reset(None).unwrap();
        }
    }
    (env.arm().clone(), out)
}

fn random_action(rng: &mut ChaCha8Rng) -> [f64; 3] {
    std::array::from_fn(|_| rng.random_range(-1.0..=1.0))
}

#[test]
fn distance_gradients_match_finite_differences() {
    let (arm, states) = visited_states(3000, 1);
    let filter = SafetyFilter::default();
    let mut checked = 0;
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for (j, ob) in &states {
        let near = arm.proximities(j, ob, 0.2);
        for p in near.iter().filter(|p| p.distance > 0.01) {
            let cons = filter.constraints(&arm, j, ob, &WORKSPACE);
            let kind = if p.table {
                silp_env::ConstraintKind::Table { shape: p.shape }
            } else {
                silp_env::ConstraintKind::Obstacle { shape: p.shape }
            };
            let Some(c) = cons.iter().find(|c| c.kind == kind) else {
                continue;
            }; // dropped as redundant
               // a small step in a random direction; the distance after it, from parry
            let u: [f64; 3] = random_action(&mut rng).map(|v| v * 1e-3);
            let j2: [f64; 3] = std::array::from_fn(|k| j[k] + 0.125 * u[k]);
            let after = arm
                .proximities(&j2, ob, 0.3)
                .into_iter()
                .find(|q| q.shape == p.shape && q.table == p.table)
                .unwrap();
            let predicted = p.distance + (c.g[0] * u[0] + c.g[1] * u[1] + c.g[2] * u[2]);
            assert!(
                (after.distance - predicted).abs() < 2e-6,
                "shape {} d {} -> {} predicted {predicted}",
                p.shape,
                p.distance,
                after.distance
            );
            checked += 1;
        }
    }
    assert!(checked > 200, "only {checked} near pairs checked");
}

fn satisfied(cons: &[LinearConstraint], u: &[f64; 3]) -> bool {
    cons.iter().all(|c| c.residual(u) >= -1e-7)
}

#[test]
fn filtered_actions_keep_the_margin_and_are_nearest() {
    let (arm, states) = visited_states(4000, 3);
    let filter = SafetyFilter::default();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (mut projected, mut relaxed, mut unchanged, mut backtracked) = (0, 0, 0, 0);
    for (j, ob) in &states {
        let a = random_action(&mut rng);
        let f = filter.filter(&arm, j, &a, ob, &WORKSPACE).unwrap();
        let cons = filter.constraints(&arm, j, ob, &WORKSPACE);
        assert!(f.action.iter().all(|v| v.abs() <= 1.0));
        // whatever the outcome, the executed step is valid in the exact model
        let next = arm.robot().step_joints(j, &f.action);
        assert!(
            WORKSPACE.contains(&arm.robot().tcp_position(&next))
                && !arm.check(&next, ob).is_collision()
        );
        match f.outcome {
            FilterOutcome::Unchanged => {
                unchanged += 1;
                assert_eq!(f.action, a);
                assert!(satisfied(&cons, &a));
            }
            FilterOutcome::Projected => {
                projected += 1;
                assert!(
                    satisfied(&cons, &f.action),
                    "projected action violates a linearised margin"
                );
                // no feasible sampled action is closer to the policy's
                let d = |u: &[f64; 3]| (0..3).map(|k| (u[k] - a[k]).powi(2)).sum::<f64>();
                for _ in 0..200 {
                    let u = random_action(&mut rng);
                    if satisfied(&cons, &u) {
                        assert!(
                            d(&u) >= d(&f.action) - 1e-6,
                            "sampled feasible action closer than the QP's"
                        );
                    }
                }
            }
            FilterOutcome::Backtracked { scale } => {
                backtracked += 1;
                assert!([0.0, 0.125, 0.25, 0.5].contains(&scale));
            }
            FilterOutcome::Relaxed { violation } => {
                relaxed += 1;
                let worst = cons
                    .iter()
                    .map(|c| -c.residual(&f.action))
                    .fold(0.0f64, f64::max);
                assert!((worst - violation).abs() < 1e-9 && violation > 0.0);
            }
        }
    }
    assert!(
        projected > 50 && unchanged > 1000,
        "projected {projected} relaxed {relaxed} unchanged {unchanged} backtracked {backtracked}"
    );
}

#[test]
fn far_from_everything_the_action_is_returned_bit_for_bit() {
    let arm = ArmCollision::new(&silp_kin::RobotModel::default()).unwrap();
    let filter = SafetyFilter::default();
    // TCP mid-workspace, elbow up, obstacle far away in a corner
    let sols = arm.robot().ik_gripper_down(&[0.35, 0.2, 0.35]).unwrap();
    let j = sols.iter().find(|s| s.elbow_up && s.front).unwrap().joints;
    let ob = silp_env::Aabb {
        min: [0.7, 0.7, 0.0],
        max: [0.8, 0.8, 0.3],
    };
    // only shapes that no action in the bounds could bring within the margin are near
    // (e.g. the upper arm by the table): no constraint survives
    let cons = filter.constraints(&arm, &j, &ob, &WORKSPACE);
    assert!(cons.is_empty(), "{cons:?}");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..100 {
        let a = random_action(&mut rng);
        let f = filter.filter(&arm, &j, &a, &ob, &WORKSPACE).unwrap();
        assert_eq!((f.action, f.outcome), (a, FilterOutcome::Unchanged));
    }
}

fn collisions(filter: Option<SafetyFilterConfig>) -> (u32, u32) {
    let mut env = ReachEnv::new(
        EnvConfig {
            safety_filter: filter,
            ..EnvConfig::default()
        },
        11,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let (mut coll, mut relaxed) = (0, 0);
    for _ in 0..40 {
        env.reset(None).unwrap();
        loop {
            let info = env.step(&random_action(&mut rng)).unwrap();
            coll += u32::from(info.collided);
            relaxed += u32::from(matches!(
                info.filter.map(|f| f.outcome),
                Some(FilterOutcome::Relaxed { .. })
            ));
            if info.terminated || info.truncated {
                break;
            }
        }
    }
    (coll, relaxed)
}

#[test]
fn the_filter_removes_most_collisions_of_random_actions() {
    let (off, _) = collisions(None);
    let (on, relaxed) = collisions(Some(SafetyFilterConfig::default()));
    eprintln!("collisions off {off} on {on} relaxed {relaxed}");
    assert!(off > 100, "random actions collide often on Task 2 ({off})");
    assert!(
        f64::from(on) <= 0.1 * f64::from(off),
        "filter on: {on} collisions vs {off} off"
    );
}

#[test]
fn bad_settings_and_inputs_are_errors() {
    for cfg in [
        SafetyFilterConfig {
            margin: -0.1,
            ..Default::default()
        },
        SafetyFilterConfig {
            activation: 0.01,
            ..Default::default()
        },
        SafetyFilterConfig {
            slack_weight: f64::NAN,
            ..Default::default()
        },
    ] {
        assert!(SafetyFilter::new(cfg).is_err());
        assert!(ReachEnv::new(
            EnvConfig {
                safety_filter: Some(cfg),
                ..EnvConfig::default()
            },
            0
        )
        .is_err());
    }
    // A margin at or beyond the activation distance is reported as the margin's error.
    let e = SafetyFilter::new(SafetyFilterConfig {
        margin: 10.0,
        ..Default::default()
    })
    .unwrap_err();
    assert!(
        matches!(
            e,
            silp_env::EnvError::InvalidConfig {
                field: "safety margin",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("activation distance"), "{e}");
    let arm = ArmCollision::new(&silp_kin::RobotModel::default()).unwrap();
    let f = SafetyFilter::default();
    let ob = silp_env::Aabb {
        min: [0.7, 0.7, 0.0],
        max: [0.8, 0.8, 0.3],
    };
    assert!(f
        .filter(
            &arm,
            &[1.2, -1.6, 1.4_f64],
            &[f64::NAN, 0.0, 0.0],
            &ob,
            &WORKSPACE
        )
        .is_err());
    assert!(f
        .filter(
            &arm,
            &[1.2, -1.6, 1.4_f64],
            &[1.5, 0.0, 0.0],
            &ob,
            &WORKSPACE
        )
        .is_err());
}
