//! Criterion benchmarks of SILP's planning and the PRM baseline on Task 2.
#![allow(missing_docs)]
//!
//! `cargo bench -p silp-graph --bench plan`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::{distance, EnvConfig, ReachEnv, TaskId, TaskSampler};
use silp_graph::{
    astar, Adjacency, DemoBatch, PrmConfig, PrmPlanner, Roadmap, SilpPlanConfig, SilpPlanner,
};
use silp_kin::RobotModel;

/// A random-action Task 2 episode of exactly `n` states (or fewer if it reaches the goal).
fn episode(n: usize, seed: u64) -> Vec<f64> {
    let cfg = EnvConfig {
        max_steps: (n - 1) as u32,
        ..EnvConfig::default()
    };
    let mut env = ReachEnv::new(cfg, seed).unwrap_or_else(|e| panic!("{e}"));
    env.reset(None).unwrap_or_else(|e| panic!("{e}"));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut states = env.observation().to_vec();
    loop {
        let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
        let info = env.step(&a).unwrap_or_else(|e| panic!("{e}"));
        states.extend_from_slice(&env.observation());
        if info.terminated || info.truncated {
            return states;
        }
    }
}

fn ee_rows(states: &[f64]) -> Vec<[f64; 3]> {
    states.chunks(15).map(|s| [s[3], s[4], s[5]]).collect()
}

/// The roadmap's edge list built up front by brute force over all pairs (the alternative
/// to the implicit graph `Roadmap` searches).
fn edges_brute(ee: &[[f64; 3]], d: f64) -> Adjacency {
    let n = ee.len();
    let mut edges = Vec::with_capacity(4 * n);
    for i in 0..n {
        for j in i + 1..n {
            let q = distance(&ee[i], &ee[j]);
            if j == i + 1 || q < d {
                edges.push((i, j, q));
            }
        }
    }
    Adjacency::from_edges(n, &edges)
}

/// The same edge list by a sort-and-sweep along x.
fn edges_sweep(ee: &[[f64; 3]], d: f64) -> Adjacency {
    let n = ee.len();
    let mut edges: Vec<(usize, usize, f64)> = (1..n)
        .map(|t| (t - 1, t, distance(&ee[t - 1], &ee[t])))
        .collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_unstable_by(|&a, &b| ee[a][0].total_cmp(&ee[b][0]));
    for (p, &i) in order.iter().enumerate() {
        for &j in &order[p + 1..] {
            if ee[j][0] - ee[i][0] >= d {
                break;
            }
            let q = distance(&ee[i], &ee[j]);
            if i.abs_diff(j) != 1 && q < d {
                edges.push((i.min(j), i.max(j), q));
            }
        }
    }
    Adjacency::from_edges(n, &edges)
}

fn bench_roadmap(c: &mut Criterion) {
    let mut g = c.benchmark_group("roadmap_search");
    for n in [100, 300, 500] {
        let ee = ee_rows(&episode(n, 7));
        assert_eq!(ee.len(), n);
        let goal = n - 1;
        let h = |ee: &[[f64; 3]], u: usize| distance(&ee[u], &ee[goal]);
        g.bench_with_input(BenchmarkId::new("explicit_brute", n), &ee, |b, ee| {
            b.iter(|| {
                astar(
                    &edges_brute(black_box(ee), 0.15),
                    0,
                    |u| u == goal,
                    |u| h(ee, u),
                )
                .map(|p| p.cost)
            })
        });
        g.bench_with_input(BenchmarkId::new("explicit_sweep", n), &ee, |b, ee| {
            b.iter(|| {
                astar(
                    &edges_sweep(black_box(ee), 0.15),
                    0,
                    |u| u == goal,
                    |u| h(ee, u),
                )
                .map(|p| p.cost)
            })
        });
        g.bench_with_input(BenchmarkId::new("implicit", n), &ee, |b, ee| {
            b.iter(|| {
                Roadmap::build(black_box(ee), 0.15)
                    .ok()
                    .and_then(|r| r.shortest_path(0, goal))
                    .map(|p| p.cost)
            })
        });
    }
    g.finish();
}

fn bench_plan(c: &mut Criterion) {
    let robot = RobotModel::default();
    let eps: Vec<Vec<f64>> = (0..16).map(|s| episode(100, 100 + s)).collect();
    let mut g = c.benchmark_group("silp_plan_100_states");
    for (name, check_edges) in [("unchecked", false), ("check_edges", true)] {
        let planner = SilpPlanner::new(
            &robot,
            SilpPlanConfig {
                check_edges,
                ..SilpPlanConfig::default()
            },
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let mut out = DemoBatch::new();
        let mut k = 0usize;
        g.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % eps.len();
                out.truncate(0);
                planner
                    .plan_episode(black_box(&eps[k]), None, &mut out)
                    .map(|p| p.transitions)
            })
        });
    }
    g.finish();
}

fn bench_prm(c: &mut Criterion) {
    let arm = EnvConfig::default()
        .build_arm()
        .unwrap_or_else(|e| panic!("{e}"));
    let mut sampler = TaskSampler::new(TaskId::Task2, silp_env::DEFAULT_SUCCESS_RADIUS);
    let mut rng = ChaCha8Rng::seed_from_u64(2021);
    let eps: Vec<_> = (0..8)
        .map(|_| {
            sampler
                .sample(&mut rng, &arm)
                .unwrap_or_else(|e| panic!("{e}"))
        })
        .collect();
    let mut g = c.benchmark_group("prm_build_query");
    g.sample_size(10);
    for samples in [100, 500, 2000] {
        let mut k = 0usize;
        g.bench_function(BenchmarkId::from_parameter(samples), |b| {
            b.iter(|| {
                k = (k + 1) % eps.len();
                let ep = &eps[k];
                let cfg = PrmConfig {
                    samples,
                    seed: k as u64,
                    ..PrmConfig::default()
                };
                let prm =
                    PrmPlanner::build(&arm, ep.obstacle, &cfg).unwrap_or_else(|e| panic!("{e}"));
                prm.query(&ep.start_joints, &ep.goal)
                    .map(|q| q.path().is_some())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_roadmap, bench_plan, bench_prm);
criterion_main!(benches);
