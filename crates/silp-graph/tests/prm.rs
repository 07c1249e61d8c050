use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silp_env::{distance, Aabb, ArmCollision, EnvConfig, Episode, TaskId, TaskSampler, WORKSPACE};
use silp_graph::{prm_actions, GraphError, PrmConfig, PrmOutcome, PrmPlanner};
use silp_kin::RobotModel;

fn task2_episodes(n: usize, seed: u64) -> (ArmCollision, Vec<Episode>) {
    let arm = EnvConfig::default().build_arm().unwrap();
    let mut s = TaskSampler::new(TaskId::Task2, silp_env::DEFAULT_SUCCESS_RADIUS);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let eps = (0..n).map(|_| s.sample(&mut rng, &arm).unwrap()).collect();
    (arm, eps)
}

/// Every configuration of the segment `a -> b` at `step` rad is valid.
fn dense_free(arm: &ArmCollision, obstacle: &Aabb, a: &[f64; 3], b: &[f64; 3], step: f64) -> bool {
    let m = (0..3).map(|k| (b[k] - a[k]).abs()).fold(0.0, f64::max);
    let n = (m / step).ceil().max(1.0) as usize;
    (0..=n).all(|k| {
        let t = k as f64 / n as f64;
        let q: [f64; 3] = std::array::from_fn(|j| a[j] + t * (b[j] - a[j]));
        WORKSPACE.contains(&arm.robot().tcp_position(&q)) && !arm.check(&q, obstacle).is_collision()
    })
}

#[test]
fn prm_paths_are_collision_free_and_found_on_most_task2_episodes() {
    let (arm, eps) = task2_episodes(30, 1);
    let robot: &RobotModel = arm.robot();
    let cfg = PrmConfig {
        samples: 600,
        ..PrmConfig::default()
    };
    let (mut found, mut segments, mut grazes) = (0, 0, 0);
    for (e, ep) in eps.iter().enumerate() {
        let prm = PrmPlanner::build(
            &arm,
            ep.obstacle,
            &PrmConfig {
                seed: e as u64,
                ..cfg.clone()
            },
        )
        .unwrap();
        let st = prm.stats();
        assert_eq!(st.samples, 600);
        assert!(st.nodes > 0 && st.edges <= st.candidate_edges);
        for q in prm.nodes() {
            assert!(prm.checker().config_free(q, &ep.obstacle));
        }
        let res = prm.query(&ep.start_joints, &ep.goal).unwrap();
        let Some(path) = res.path() else {
            continue;
        };
        found += 1;
        let w = &path.waypoints;
        assert_eq!(w[0], ep.start_joints);
        assert!(
            distance(&robot.tcp_position(&w[w.len() - 1]), &ep.goal) < 1e-9,
            "ends at the goal"
        );
        let mut cost = 0.0;
        for s in w.windows(2) {
            segments += 1;
            // The edge check's contract is at its own configurations, at most 0.02 rad
            // apart (asserted exactly for the stepped expert below); a 4× finer scan may
            // find a graze between two of them, rarely.
            grazes += usize::from(!dense_free(&arm, &ep.obstacle, &s[0], &s[1], 0.005));
            cost += distance(&s[0], &s[1]);
        }
        assert!((cost - path.cost).abs() < 1e-9);
        // The scripted expert: actions in the box that visit every waypoint, through valid
        // configurations only.
        let actions = prm_actions(w);
        let mut q = w[0];
        let mut next = 1;
        for a in &actions {
            assert!(a.iter().all(|v| (-1.0..=1.0).contains(v)));
            q = robot.step_joints(&q, a);
            assert!(
                prm.checker().config_free(&q, &ep.obstacle),
                "episode {e}: the expert collides"
            );
            if next < w.len() && distance(&q, &w[next]) < 1e-9 {
                next += 1;
            }
        }
        assert_eq!(next, w.len(), "episode {e}: every waypoint visited");
    }
    assert!(
        grazes * 20 <= segments,
        "{grazes} of {segments} path segments touch something between checked configurations"
    );
    // With the pan limited to [−π/2, π] every valid configuration is in one connected set
    // (docs/DESIGN.md), so the PRM should solve nearly every episode.
    assert!(
        found * 10 >= eps.len() * 9,
        "PRM solved only {found} of {} Task 2 episodes",
        eps.len()
    );
}

#[test]
fn prm_actions_split_segments_evenly() {
    let a = prm_actions(&[
        [0.0, 0.0, 0.0],
        [0.3, -0.1, 0.0],
        [0.3, -0.1, 0.0],
        [0.3, -0.1, 0.125],
    ]);
    assert_eq!(a.len(), 3 + 1);
    for s in &a[..3] {
        assert!((s[0] - 0.8).abs() < 1e-12 && (s[1] + 0.8 / 3.0).abs() < 1e-12 && s[2] == 0.0);
    }
    assert_eq!(a[3], [0.0, 0.0, 1.0]);
    assert!(prm_actions(&[[0.0; 3]]).is_empty());
}

#[test]
fn prm_query_outcomes_and_errors() {
    let (arm, eps) = task2_episodes(1, 5);
    let ep = eps[0];
    let prm = PrmPlanner::build(&arm, ep.obstacle, &PrmConfig::default()).unwrap();
    let far = prm.query(&ep.start_joints, &[3.0, 3.0, 3.0]).unwrap();
    assert_eq!(far.outcome, PrmOutcome::GoalUnreachable);
    // A start configuration inside the table.
    let low = [0.0, -0.1, 0.1];
    assert!(!prm.checker().config_free(&low, &ep.obstacle));
    assert_eq!(
        prm.query(&low, &ep.goal).unwrap().outcome,
        PrmOutcome::StartInvalid
    );
    assert!(matches!(
        prm.query(&[f64::NAN, 0.0, 0.0], &ep.goal),
        Err(GraphError::Kin(_))
    ));
    assert!(matches!(
        prm.query(&[0.0, 1.0, 0.0], &ep.goal),
        Err(GraphError::Kin(_))
    ));
    assert!(matches!(
        prm.query(&ep.start_joints, &[f64::NAN, 0.0, 0.0]),
        Err(GraphError::Kin(_))
    ));
    // An empty roadmap still connects start and goal directly when the segment is free.
    let empty = PrmPlanner::build(
        &arm,
        ep.obstacle,
        &PrmConfig {
            samples: 0,
            ..PrmConfig::default()
        },
    )
    .unwrap();
    let q = empty.query(&ep.start_joints, &ep.goal).unwrap();
    assert!(matches!(
        q.outcome,
        PrmOutcome::Found(_) | PrmOutcome::NoPath
    ));
    for (cfg, field) in [
        (
            PrmConfig {
                k: 0,
                ..PrmConfig::default()
            },
            "k",
        ),
        (
            PrmConfig {
                resolution: -1.0,
                ..PrmConfig::default()
            },
            "resolution",
        ),
    ] {
        let e = PrmPlanner::build(&arm, ep.obstacle, &cfg).unwrap_err();
        assert!(
            matches!(e, GraphError::InvalidConfig { field: f, .. } if f == field),
            "{e}"
        );
    }
}

#[test]
fn an_interrupted_build_stops_and_an_uninterrupted_one_is_unchanged() {
    let (arm, eps) = task2_episodes(1, 5);
    let cfg = PrmConfig {
        samples: 3 * silp_graph::INTERRUPT_EVERY,
        ..PrmConfig::default()
    };
    // Stops at the first `true`, wherever the build is (sampling, neighbours, edges).
    for stop_at in [1, 2, 3, 50, 500] {
        let mut asked = 0;
        let e = PrmPlanner::build_interruptible(&arm, eps[0].obstacle, &cfg, &mut || {
            asked += 1;
            asked == stop_at
        })
        .unwrap_err();
        assert!(matches!(e, GraphError::Interrupted), "{e}");
        assert_eq!(asked, stop_at);
    }
    let mut asked = 0;
    let prm = PrmPlanner::build_interruptible(&arm, eps[0].obstacle, &cfg, &mut || {
        asked += 1;
        false
    })
    .unwrap();
    let plain = PrmPlanner::build(&arm, eps[0].obstacle, &cfg).unwrap();
    assert_eq!(prm.nodes(), plain.nodes());
    assert_eq!(prm.stats().edges, plain.stats().edges);
    // 3 sampling checks, one per node, one per candidate edge.
    let st = prm.stats();
    assert_eq!(asked, 3 + st.nodes + st.candidate_edges);
}

/// Every size argument is checked against its bound before anything is allocated: named
/// errors at the bound + 1 and at the largest values, none at the bound.
#[test]
fn prm_sizes_beyond_their_bounds_are_named_errors() {
    use silp_graph::{MAX_PRM_EDGES, MAX_PRM_K, MAX_PRM_SAMPLES, MIN_PRM_RESOLUTION};
    let bad = |cfg: PrmConfig, field: &str| match cfg.validate() {
        Err(GraphError::InvalidConfig { field: f, .. }) => assert_eq!(f, field, "{cfg:?}"),
        other => panic!("{cfg:?}: expected InvalidConfig on {field}, got {other:?}"),
    };
    let d = PrmConfig::default;
    for k in [0, MAX_PRM_K + 1, 1 << 31, 1 << 40, usize::MAX] {
        bad(PrmConfig { k, ..d() }, "k");
    }
    for samples in [MAX_PRM_SAMPLES + 1, 1 << 40, usize::MAX] {
        bad(PrmConfig { samples, ..d() }, "samples");
    }
    bad(
        PrmConfig {
            samples: MAX_PRM_SAMPLES,
            k: MAX_PRM_EDGES / MAX_PRM_SAMPLES + 1,
            ..d()
        },
        "k",
    );
    for resolution in [0.0, 1e-9, MIN_PRM_RESOLUTION / 2.0, f64::NAN, f64::INFINITY] {
        bad(PrmConfig { resolution, ..d() }, "resolution");
    }
    for ok in [
        PrmConfig {
            k: MAX_PRM_K,
            samples: MAX_PRM_EDGES / MAX_PRM_K,
            ..d()
        },
        PrmConfig {
            samples: MAX_PRM_SAMPLES,
            k: MAX_PRM_EDGES / MAX_PRM_SAMPLES,
            ..d()
        },
        PrmConfig {
            resolution: MIN_PRM_RESOLUTION,
            samples: 0,
            ..d()
        },
    ] {
        ok.validate().unwrap();
    }
}
