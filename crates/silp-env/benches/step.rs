//! Criterion benchmarks of the env step and its parts on random Task 2 states.
#![allow(missing_docs)]
//!
//! `cargo bench -p silp-env --bench step`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use silp_env::{EnvConfig, Episode, ReachEnv, TaskId, TaskSampler};

fn episodes(n: usize) -> (Vec<Episode>, silp_env::ArmCollision) {
    let arm = EnvConfig::default()
        .build_arm()
        .unwrap_or_else(|e| panic!("{e}"));
    let mut s = TaskSampler::new(TaskId::Task2, silp_env::DEFAULT_SUCCESS_RADIUS);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    (
        (0..n)
            .map(|_| s.sample(&mut rng, &arm).unwrap_or_else(|e| panic!("{e}")))
            .collect(),
        arm,
    )
}

fn bench(c: &mut Criterion) {
    let (eps, arm) = episodes(256);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let actions: Vec<[f64; 3]> = (0..4096)
        .map(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0)))
        .collect();

    let cfg = EnvConfig {
        max_steps: silp_env::MAX_EPISODE_STEPS,
        ..EnvConfig::default()
    };
    let mut env = ReachEnv::new(cfg, 0).unwrap_or_else(|e| panic!("{e}"));
    let (mut k, mut e) = (0usize, 0usize);
    env.reset_to(eps[0]).unwrap_or_else(|e| panic!("{e}"));
    c.bench_function("env_step_task2", |b| {
        b.iter(|| {
            k = (k + 1) & 4095;
            let info = env.step(&actions[k]).unwrap_or_else(|e| panic!("{e}"));
            // New random Task 2 state every 100 steps (and on success), as episodes do.
            if info.terminated || k % 100 == 0 {
                e = (e + 1) % eps.len();
                env.reset_to(eps[e]).unwrap_or_else(|e| panic!("{e}"));
            }
            info.reward
        })
    });

    let joints: Vec<([f64; 3], usize)> = (0..4096)
        .map(|i| {
            let l = arm.robot().active_limits();
            (
                std::array::from_fn(|j| rng.random_range(l[j].lower..=l[j].upper)),
                i % eps.len(),
            )
        })
        .collect();
    let mut i = 0usize;
    c.bench_function("collision_check_fast", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            arm.check(&joints[i].0, &eps[joints[i].1].obstacle)
        })
    });
    c.bench_function("collision_check_parry_generic", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            arm.check_parry(&joints[i].0, &eps[joints[i].1].obstacle)
        })
    });
    c.bench_function("tcp_closed_form", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            arm.robot().tcp_position(&joints[i].0)
        })
    });
    c.bench_function("fk_all_frames", |b| {
        let mut out = [nalgebra::Isometry3::identity(); 16];
        let n = arm.robot().link_names().len();
        b.iter(|| {
            i = (i + 1) & 4095;
            arm.robot()
                .fk_frames_into(&silp_kin::full_joints(&joints[i].0), &mut out[..n]);
            out[n - 1]
        })
    });
    let mut sampler = TaskSampler::new(TaskId::Task2, silp_env::DEFAULT_SUCCESS_RADIUS);
    c.bench_function("sample_task2_episode", |b| {
        b.iter_batched(
            || (),
            |_| {
                sampler
                    .sample(&mut rng, &arm)
                    .map(|e| e.goal[0])
                    .unwrap_or(0.0)
            },
            BatchSize::SmallInput,
        )
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
