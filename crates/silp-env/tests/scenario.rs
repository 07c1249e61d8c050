//! Dynamic scenarios: deterministic per seed, jumps of the set length at the set step,
//! drifts at the set speed in one direction, and a moving scene that stays valid.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::{EnvConfig, EnvError, ReachEnv, Scenario, ScenarioKind, TaskId, WORKSPACE};

/// Random-action episodes; per step: (observation bits, scene_moved, collided).
fn run(kind: ScenarioKind, seed: u64, episodes: usize) -> Vec<Vec<(Vec<u64>, bool, bool)>> {
    let cfg = EnvConfig {
        task: TaskId::Task2,
        scenario: Scenario::of(kind),
        ..EnvConfig::default()
    };
    let mut env = ReachEnv::new(cfg, seed).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    let mut out = Vec::new();
    for _ in 0..episodes {
        env.reset(None).unwrap();
        let mut ep = vec![(env.observation().map(f64::to_bits).to_vec(), false, false)];
        loop {
            let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.3..=0.3));
            let info = env.step(&a).unwrap();
            ep.push((
                env.observation().map(f64::to_bits).to_vec(),
                info.scene_moved,
                info.collided,
            ));
            if info.scene_moved {
                // the moved scene is valid where the arm stands
                let sc = env.scene().unwrap();
                assert!(
                    !env.arm().check(&env.joints(), &sc.obstacle).is_collision(),
                    "{kind}: obstacle moved into the arm"
                );
                assert!(WORKSPACE.contains(&sc.goal));
                let c = sc.obstacle.center();
                assert!((0..2).all(|k| c[k] >= WORKSPACE.min[k] && c[k] <= WORKSPACE.max[k]));
            }
            if info.terminated || info.truncated {
                break;
            }
        }
        out.push(ep);
    }
    out
}

fn obstacle(o: &[u64]) -> [f64; 6] {
    std::array::from_fn(|k| f64::from_bits(o[6 + k]))
}
fn goal(o: &[u64]) -> [f64; 3] {
    std::array::from_fn(|k| f64::from_bits(o[12 + k]))
}

#[test]
fn every_scenario_is_deterministic_per_seed() {
    for kind in ScenarioKind::ALL {
        let a = run(kind, 7, 6);
        assert_eq!(a, run(kind, 7, 6), "{kind}");
        assert_ne!(a, run(kind, 8, 6), "{kind}");
    }
}

#[test]
fn static_moves_nothing() {
    for ep in run(ScenarioKind::Static, 3, 10) {
        assert!(ep.iter().all(|s| !s.1 && s.0[6..15] == ep[0].0[6..15]));
    }
}

#[test]
fn jumps_happen_once_at_the_set_step_by_the_set_length() {
    let sc = Scenario::default();
    for (kind, obs_moves, goal_moves) in [
        (ScenarioKind::ObstacleJump, true, false),
        (ScenarioKind::GoalJump, false, true),
        (ScenarioKind::Jump, true, true),
    ] {
        let mut jumped = 0;
        for ep in run(kind, 5, 20) {
            for (t, s) in ep.iter().enumerate().skip(1) {
                let prev = &ep[t - 1].0;
                let (o0, o1, g0, g1) = (obstacle(prev), obstacle(&s.0), goal(prev), goal(&s.0));
                if !s.1 {
                    assert_eq!(
                        (o0, g0),
                        (o1, g1),
                        "{kind}: scene changed without scene_moved at step {t}"
                    );
                    continue;
                }
                assert_eq!(t as u32, sc.jump_step, "{kind}: moved at step {t}");
                jumped += 1;
                let (dox, doy) = (o1[0] - o0[0], o1[2] - o0[2]); // paper layout: xmin,xmax,ymin,ymax,zmin,zmax
                let (dgx, dgy) = (g1[0] - g0[0], g1[1] - g0[1]);
                let (od, gd) = (
                    (dox * dox + doy * doy).sqrt(),
                    (dgx * dgx + dgy * dgy).sqrt(),
                );
                assert_eq!(o1[4..6], o0[4..6], "heights unchanged");
                assert_eq!(g1[2], g0[2]);
                if !obs_moves {
                    assert_eq!(od, 0.0);
                }
                if !goal_moves {
                    assert_eq!(gd, 0.0);
                }
                assert!(
                    od < 1e-12 || (od - sc.jump_distance).abs() < 1e-12,
                    "{kind}: obstacle jumped {od}"
                );
                assert!(
                    gd < 1e-12 || (gd - sc.jump_distance).abs() < 1e-12,
                    "{kind}: goal jumped {gd}"
                );
                assert!(od > 0.0 || gd > 0.0);
            }
        }
        assert!(jumped >= 10, "{kind}: only {jumped} of 20 episodes jumped");
    }
}

#[test]
fn drifts_move_at_constant_velocity_or_wait() {
    let sc = Scenario::default();
    for kind in [ScenarioKind::ObstacleDrift, ScenarioKind::GoalDrift] {
        let mut moves = 0;
        for ep in run(kind, 9, 10) {
            let mut dir: Option<[f64; 2]> = None;
            for (t, s) in ep.iter().enumerate().skip(1) {
                let prev = &ep[t - 1].0;
                let d = if kind == ScenarioKind::ObstacleDrift {
                    let (a, b) = (obstacle(prev), obstacle(&s.0));
                    [b[0] - a[0], b[2] - a[2]]
                } else {
                    let (a, b) = (goal(prev), goal(&s.0));
                    [b[0] - a[0], b[1] - a[1]]
                };
                let len = d[0].hypot(d[1]);
                if !s.1 {
                    assert_eq!(len, 0.0);
                    continue;
                }
                moves += 1;
                assert!(
                    (len - sc.drift_speed).abs() < 1e-12,
                    "{kind}: step {t} moved {len}"
                );
                let u = [d[0] / len, d[1] / len];
                if let Some(v) = dir {
                    assert!(
                        (u[0] - v[0]).abs() < 1e-9 && (u[1] - v[1]).abs() < 1e-9,
                        "{kind}: direction changed"
                    );
                }
                dir = Some(u);
            }
        }
        assert!(moves > 200, "{kind}: only {moves} moving steps");
    }
}

#[test]
fn names_and_settings() {
    for kind in ScenarioKind::ALL {
        assert_eq!(kind.name().parse::<ScenarioKind>().unwrap(), kind);
    }
    assert_eq!(
        "Obstacle_Jump".parse::<ScenarioKind>().unwrap(),
        ScenarioKind::ObstacleJump
    );
    match "teleport".parse::<ScenarioKind>() {
        Err(EnvError::UnknownName { valid, .. }) => assert!(valid.contains("obstacle-drift")),
        other => panic!("{other:?}"),
    }
    let bad = Scenario {
        drift_speed: -1.0,
        ..Scenario::of(ScenarioKind::ObstacleDrift)
    };
    assert!(ReachEnv::new(
        EnvConfig {
            scenario: bad,
            ..EnvConfig::default()
        },
        0
    )
    .is_err());
}
