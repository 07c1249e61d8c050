use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silp_graph::{choose_goal, GraphError, HindsightStrategy, STRATEGY_NAMES};

#[test]
fn names_parse_and_print() {
    for (name, s) in [
        ("final", HindsightStrategy::Final),
        ("closest", HindsightStrategy::Closest),
        ("random", HindsightStrategy::Random),
    ] {
        assert_eq!(name.parse::<HindsightStrategy>().unwrap(), s);
        assert_eq!(s.to_string(), name);
        assert_eq!(
            format!(" {} ", name.to_uppercase())
                .parse::<HindsightStrategy>()
                .unwrap(),
            s
        );
    }
    assert_eq!(HindsightStrategy::default(), HindsightStrategy::Final);
}

#[test]
fn unknown_name_lists_the_valid_ones() {
    let e = "future".parse::<HindsightStrategy>().unwrap_err();
    assert!(
        matches!(&e, GraphError::UnknownStrategy { given, valid } if given == "future" && *valid == STRATEGY_NAMES)
    );
    let msg = e.to_string();
    for n in ["future", "final", "closest", "random"] {
        assert!(msg.contains(n), "{msg}");
    }
}

#[test]
fn goal_choices() {
    let ee = [
        [0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0],
        [0.9, 0.0, 0.0],
        [0.2, 0.0, 0.0],
    ];
    let goal = [1.0, 0.0, 0.0];
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let c = choose_goal(HindsightStrategy::Final, &ee, &goal, false, &mut rng);
    assert_eq!((c.index, c.goal, c.relabelled), (3, ee[3], true));
    let c = choose_goal(HindsightStrategy::Closest, &ee, &goal, false, &mut rng);
    assert_eq!((c.index, c.goal), (2, ee[2]));
    for s in [
        HindsightStrategy::Final,
        HindsightStrategy::Closest,
        HindsightStrategy::Random,
    ] {
        let c = choose_goal(s, &ee, &goal, true, &mut rng);
        assert_eq!(
            (c.index, c.goal, c.relabelled),
            (3, goal, false),
            "{s}: a reached goal is kept"
        );
    }
    let mut seen = [0usize; 4];
    for _ in 0..300 {
        seen[choose_goal(HindsightStrategy::Random, &ee, &goal, false, &mut rng).index] += 1;
    }
    assert_eq!(seen[0], 0, "random never picks the start");
    assert!(seen[1..].iter().all(|&k| k > 60), "{seen:?}");
    let a = choose_goal(
        HindsightStrategy::Random,
        &ee,
        &goal,
        false,
        &mut ChaCha8Rng::seed_from_u64(5),
    );
    let b = choose_goal(
        HindsightStrategy::Random,
        &ee,
        &goal,
        false,
        &mut ChaCha8Rng::seed_from_u64(5),
    );
    assert_eq!(a, b, "seeded");
    let one = choose_goal(HindsightStrategy::Random, &ee[..1], &goal, false, &mut rng);
    assert_eq!(
        one.index, 0,
        "a one-state episode has nothing to demonstrate"
    );
}
