use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::distance;
use silp_graph::{astar, dijkstra, Adjacency, Path};

/// A random geometric graph: `n` points in the unit cube, each pair joined with probability
/// `p` at a cost of at least their distance (so the distance heuristic is consistent).
fn random_graph(rng: &mut ChaCha8Rng, n: usize, p: f64) -> (Vec<[f64; 3]>, Adjacency) {
    let pts: Vec<[f64; 3]> = (0..n)
        .map(|_| std::array::from_fn(|_| rng.random::<f64>()))
        .collect();
    let mut edges = Vec::new();
    for i in 0..n {
        for j in i..n {
            if rng.random::<f64>() < p {
                let stretch = if rng.random::<bool>() {
                    1.0
                } else {
                    1.0 + rng.random::<f64>()
                };
                edges.push((i, j, distance(&pts[i], &pts[j]) * stretch));
            }
        }
    }
    (pts, Adjacency::from_edges(n, &edges))
}

fn check_path(adj: &Adjacency, p: &Path, start: usize, goal: usize) {
    assert_eq!(p.nodes.first(), Some(&start));
    assert_eq!(p.nodes.last(), Some(&goal));
    assert_eq!(p.edges.len() + 1, p.nodes.len());
    let mut cost = 0.0;
    for (k, &id) in p.edges.iter().enumerate() {
        let (i, j, c) = adj.edge(id).unwrap();
        let (a, b) = (p.nodes[k], p.nodes[k + 1]);
        assert!(
            (i, j) == (a, b) || (i, j) == (b, a),
            "edge {id} = {i}-{j} does not join {a}-{b}"
        );
        cost += c;
    }
    assert!((cost - p.cost).abs() < 1e-12);
}

#[test]
fn astar_matches_dijkstra_on_random_graphs() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut found, mut missing) = (0, 0);
    for trial in 0..400 {
        let n = rng.random_range(1..40);
        let p = [0.02, 0.08, 0.2, 0.6][trial % 4];
        let (pts, adj) = random_graph(&mut rng, n, p);
        let (s, g) = (rng.random_range(0..n), rng.random_range(0..n));
        let a = astar(&adj, s, |u| u == g, |u| distance(&pts[u], &pts[g]));
        let d = dijkstra(&adj, s, g);
        match (&a, &d) {
            (Some(a), Some(d)) => {
                assert!(
                    (a.cost - d.cost).abs() < 1e-9,
                    "trial {trial}: A* {} vs Dijkstra {}",
                    a.cost,
                    d.cost
                );
                check_path(&adj, a, s, g);
                check_path(&adj, d, s, g);
                assert!(
                    a.expanded <= d.expanded + 1,
                    "A* expands no more than Dijkstra (ties aside)"
                );
                found += 1;
            }
            (None, None) => missing += 1,
            _ => panic!("trial {trial}: A* {a:?} vs Dijkstra {d:?}"),
        }
    }
    assert!(
        found > 100 && missing > 30,
        "both cases covered: {found} found, {missing} without a path"
    );
}

#[test]
fn trivial_and_out_of_range_queries() {
    let adj = Adjacency::from_edges(3, &[(0, 1, 1.0), (1, 2, 2.0), (0, 7, 1.0)]);
    let p = astar(&adj, 1, |u| u == 1, |_| 0.0).unwrap();
    assert_eq!((p.nodes, p.cost), (vec![1], 0.0));
    assert!(astar(&adj, 3, |u| u == 0, |_| 0.0).is_none());
    assert!(dijkstra(&adj, 0, 3).is_none());
    assert_eq!(dijkstra(&adj, 0, 2).unwrap().nodes, vec![0, 1, 2]);
    assert_eq!(adj.degree(0), 1, "the edge to a missing node is left out");
    assert_eq!(adj.edge_count(), 3);
}

#[test]
fn multi_goal_astar_reaches_the_nearest_goal() {
    // A line 0 - 1 - 2 - 3 - 4; goals {0, 4}; from 1 the nearest is 0.
    let edges: Vec<_> = (0..4).map(|i| (i, i + 1, 1.0)).collect();
    let adj = Adjacency::from_edges(5, &edges);
    let h = |u: usize| (u as f64).min(4.0 - u as f64);
    let p = astar(&adj, 1, |u| u == 0 || u == 4, h).unwrap();
    assert_eq!(p.nodes, vec![1, 0]);
    let p = astar(&adj, 3, |u| u == 0 || u == 4, h).unwrap();
    assert_eq!(p.nodes, vec![3, 4]);
}
