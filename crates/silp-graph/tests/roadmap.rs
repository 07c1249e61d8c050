use std::collections::BTreeSet;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::distance;
use silp_graph::{dijkstra, Adjacency, Graph, GraphError, Roadmap, DEFAULT_D};

fn walk(rng: &mut ChaCha8Rng, n: usize, step: f64) -> Vec<[f64; 3]> {
    let mut p = [0.4, 0.2, 0.3];
    (0..n)
        .map(|_| {
            for v in &mut p {
                *v += rng.random_range(-step..=step);
            }
            p
        })
        .collect()
}

fn edge_set(r: &Roadmap) -> BTreeSet<(usize, usize)> {
    r.edges().map(|(i, j, _)| (i.min(j), i.max(j))).collect()
}

#[test]
fn edges_are_the_trajectory_plus_pairs_closer_than_d() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for n in [0, 1, 2, 30, 150] {
        let ee = walk(&mut rng, n, 0.08);
        let r = Roadmap::build(&ee, DEFAULT_D).unwrap();
        let mut want = BTreeSet::new();
        for i in 0..n {
            for j in i + 1..n {
                if j == i + 1 || distance(&ee[i], &ee[j]) < DEFAULT_D {
                    want.insert((i, j));
                }
            }
        }
        assert_eq!(edge_set(&r), want, "n = {n}");
        assert_eq!(r.edge_count(), want.len(), "no duplicate edges");
        for (i, j, c) in r.edges() {
            assert!(i < j && r.has_edge(j, i));
            assert_eq!(r.is_trajectory_edge(i, j), j == i + 1);
            assert!(
                (c - distance(&ee[i], &ee[j])).abs() < 1e-15,
                "cost is the ee distance"
            );
        }
        // The search sees exactly these edges, from both ends, with unique ids.
        let mut seen = BTreeSet::new();
        for u in 0..n {
            r.for_each_neighbor(u, |v, c, id| {
                assert!(
                    want.contains(&(u.min(v), u.max(v))),
                    "{u}-{v} is not an edge"
                );
                assert_eq!(id, r.edge_id(u, v));
                assert!((c - distance(&ee[u], &ee[v])).abs() < 1e-15);
                seen.insert((u.min(v), u.max(v)));
            });
        }
        assert_eq!(seen, want);
        assert!(!r.has_edge(0, 0) && !r.has_edge(0, n));
    }
}

#[test]
fn long_transitions_are_kept() {
    let ee = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
    let r = Roadmap::build(&ee, 0.1).unwrap();
    assert_eq!(edge_set(&r), BTreeSet::from([(0, 1), (1, 2)]));
    let p = r.shortest_path(0, 2).unwrap();
    assert_eq!(p.nodes, vec![0, 1, 2]);
    assert!((p.cost - 2.0).abs() < 1e-15);
    // Undirected: the reverse query walks the same edges.
    assert_eq!(r.shortest_path(2, 0).unwrap().nodes, vec![2, 1, 0]);
}

#[test]
fn bad_inputs() {
    let ee = [[0.0; 3]; 3];
    for d in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(
                Roadmap::build(&ee, d),
                Err(GraphError::InvalidDistance { .. })
            ),
            "{d}"
        );
    }
    let bad = [[0.0; 3], [0.0, f64::NAN, 0.0]];
    assert!(matches!(
        Roadmap::build(&bad, 0.1),
        Err(GraphError::NonFiniteState { row: 1, col: 4, .. })
    ));
    let r = Roadmap::build(&ee, 0.1).unwrap();
    assert!(r.shortest_path(0, 3).is_none());
}

#[test]
fn lazy_checked_search_equals_eager_pruning() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for trial in 0..60 {
        let ee = walk(&mut rng, 80, 0.06);
        let r = Roadmap::build(&ee, DEFAULT_D).unwrap();
        // A fixed pseudo-random verdict per edge.
        let salt: u64 = rng.random();
        let verdict = |i: usize, j: usize| {
            let (a, b) = (i.min(j) as u64, i.max(j) as u64);
            (a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_mul(0xBF58_476D_1CE4_E5B9) ^ salt)
                % 3
                != 0
        };
        let goal = rng.random_range(1..80);
        let mut calls = BTreeSet::new();
        let (lazy, stats) = r.shortest_path_checked(0, goal, |i, j| {
            assert!(
                calls.insert((i.min(j), i.max(j))),
                "edge {i}-{j} checked twice"
            );
            assert!(i.abs_diff(j) != 1, "a trajectory edge was checked");
            verdict(i, j)
        });
        let lazy = lazy.unwrap();
        let kept: Vec<_> = r
            .edges()
            .filter(|&(i, j, _)| j == i + 1 || verdict(i, j))
            .collect();
        let eager = dijkstra(&Adjacency::from_edges(ee.len(), &kept), 0, goal).unwrap();
        assert!(
            (lazy.cost - eager.cost).abs() < 1e-9,
            "trial {trial}: lazy {} vs eager {}",
            lazy.cost,
            eager.cost
        );
        assert!(lazy
            .nodes
            .windows(2)
            .all(|w| w[0].abs_diff(w[1]) == 1 || verdict(w[0], w[1])));
        assert_eq!(stats.checked, calls.len());
        assert!(
            stats.checked < kept.len(),
            "lazy checks fewer edges than eager"
        );
    }
}

#[test]
fn implicit_astar_matches_dijkstra_on_the_explicit_graph() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for trial in 0..100 {
        let n = rng.random_range(2..120);
        let ee = walk(&mut rng, n, [0.03, 0.08, 0.2][trial % 3]);
        let r = Roadmap::build(&ee, DEFAULT_D).unwrap();
        let explicit = Adjacency::from_edges(n, &r.edges().collect::<Vec<_>>());
        let (s, g) = (rng.random_range(0..n), rng.random_range(0..n));
        let a = r.shortest_path(s, g).unwrap();
        let d = dijkstra(&explicit, s, g).unwrap();
        assert!(
            (a.cost - d.cost).abs() < 1e-9,
            "trial {trial}: {} vs {}",
            a.cost,
            d.cost
        );
        assert!(a.nodes.windows(2).all(|w| r.has_edge(w[0], w[1])));
    }
}
