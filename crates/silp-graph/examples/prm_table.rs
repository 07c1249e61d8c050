//! PRM baseline on Task 2: success rate and median build/query time per sample budget.
//!
//! `cargo run --release -p silp-graph --example prm_table [episodes]`

use std::time::Duration;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use silp_env::{EnvConfig, TaskId, TaskSampler};
use silp_graph::{PrmConfig, PrmOutcome, PrmPlanner};

fn median(v: &mut [Duration]) -> Duration {
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or_default()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let episodes: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(50);
    let arm = EnvConfig::default().build_arm()?;
    let mut sampler = TaskSampler::new(TaskId::Task2, silp_env::DEFAULT_SUCCESS_RADIUS);
    let mut rng = ChaCha8Rng::seed_from_u64(2021);
    let eps = (0..episodes)
        .map(|_| sampler.sample(&mut rng, &arm))
        .collect::<Result<Vec<_>, _>>()?;
    println!("Task 2, {episodes} episodes, k = 10, resolution 0.02 rad (one build + one query per episode)");
    println!("samples  nodes  edges  success  no_path  goal_invalid  build_ms(med)  query_ms(med)  total_ms(med)");
    for samples in [100, 500, 2000] {
        let (mut build, mut query, mut total) = (Vec::new(), Vec::new(), Vec::new());
        let (mut ok, mut no_path, mut goal_bad, mut nodes, mut edges) = (0, 0, 0, 0, 0);
        for (e, ep) in eps.iter().enumerate() {
            let cfg = PrmConfig {
                samples,
                seed: e as u64,
                ..PrmConfig::default()
            };
            let prm = PrmPlanner::build(&arm, ep.obstacle, &cfg)?;
            let q = prm.query(&ep.start_joints, &ep.goal)?;
            build.push(prm.stats().build_time);
            query.push(q.time);
            total.push(prm.stats().build_time + q.time);
            nodes += prm.stats().nodes;
            edges += prm.stats().edges;
            match q.outcome {
                PrmOutcome::Found(_) => ok += 1,
                PrmOutcome::NoPath => no_path += 1,
                _ => goal_bad += 1,
            }
        }
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        println!(
            "{samples:>7}  {:>5}  {:>5}  {:>6.0}%  {no_path:>7}  {goal_bad:>12}  {:>13.3}  {:>13.3}  {:>13.3}",
            nodes / episodes.max(1),
            edges / episodes.max(1),
            100.0 * ok as f64 / episodes.max(1) as f64,
            ms(median(&mut build)),
            ms(median(&mut query)),
            ms(median(&mut total)),
        );
        if samples >= 500 {
            assert!(ok * 10 >= episodes * 9, "the PRM misses episodes");
        }
    }
    Ok(())
}
