//! Criterion benchmarks of the control cycle of issue 6: the native policy alone
//! (single-state actions), the safety filter alone (no-QP and QP cases), and one cycle
//! observation → action → filter on states a rollout visits.
#![allow(missing_docs)]
//!
//! `cargo bench -p silp-env --bench control`

use std::collections::HashMap;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{serialize, TensorView};
use safetensors::Dtype;
use silp_env::{Aabb, EnvConfig, FilterOutcome, NativePolicy, ReachEnv, SafetyFilter, WORKSPACE};

/// A random actor with torch's state_dict names, as safetensors bytes.
fn actor_bytes(hidden: &[usize]) -> Vec<u8> {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut t: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
    let mut prev = 15;
    let mut layer = |name: String, o: usize, i: usize, t: &mut Vec<_>| {
        let s = 1.0 / (i as f32).sqrt();
        let w: Vec<u8> = (0..o * i)
            .flat_map(|_| rng.random_range(-s..s).to_le_bytes())
            .collect();
        let b: Vec<u8> = (0..o)
            .flat_map(|_| rng.random_range(-s..s).to_le_bytes())
            .collect();
        t.push((format!("{name}.weight"), vec![o, i], w));
        t.push((format!("{name}.bias"), vec![o], b));
    };
    for (k, &h) in hidden.iter().enumerate() {
        layer(format!("body.{}", 2 * k), h, prev, &mut t);
        prev = h;
    }
    layer("mu".into(), 3, prev, &mut t);
    layer("log_std".into(), 3, prev, &mut t);
    let views: Vec<(String, TensorView<'_>)> = t
        .iter()
        .map(|(n, s, b)| {
            (
                n.clone(),
                TensorView::new(Dtype::F32, s.clone(), b).unwrap_or_else(|e| panic!("{e}")),
            )
        })
        .collect();
    let meta = HashMap::from([
        ("algo".to_string(), "\"sac\"".to_string()),
        (
            "hidden".to_string(),
            serde_json::to_string(hidden).unwrap_or_default(),
        ),
    ]);
    serialize(views, Some(meta)).unwrap_or_else(|e| panic!("{e}"))
}

/// A visited state: joints, obstacle, observation.
type Visited = ([f64; 3], Aabb, [f64; 15]);

/// States visited by random actions on Task 2.
fn visited(n: usize) -> (ReachEnv, Vec<Visited>) {
    let mut env = ReachEnv::new(EnvConfig::default(), 5).unwrap_or_else(|e| panic!("{e}"));
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    env.reset(None).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
        let info = env.step(&a).unwrap_or_else(|e| panic!("{e}"));
        let ob = env
            .scene()
            .map(|s| s.obstacle)
            .unwrap_or_else(|| panic!("no scene"));
        out.push((env.joints(), ob, env.observation()));
        if info.terminated || info.truncated {
            env.reset(None).unwrap_or_else(|e| panic!("{e}"));
        }
    }
    (env, out)
}

fn bench(c: &mut Criterion) {
    let (env, states) = visited(4096);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let actions: Vec<[f64; 3]> = (0..states.len())
        .map(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0)))
        .collect();

    for hidden in [vec![512, 256, 64], vec![256, 256]] {
        let mut p = NativePolicy::from_bytes(&actor_bytes(&hidden), "bench")
            .unwrap_or_else(|e| panic!("{e}"));
        let name = format!(
            "policy_act_{}",
            hidden
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join("x")
        );
        let mut k = 0usize;
        c.bench_function(&name, |b| {
            b.iter(|| {
                k = (k + 1) % states.len();
                black_box(p.act_unchecked(&states[k].2))
            })
        });
    }

    let filter = SafetyFilter::default();
    let arm = env.arm();
    // split the visited states by what the filter does with the random action
    let (mut free, mut qp) = (Vec::new(), Vec::new());
    for (s, a) in states.iter().zip(&actions) {
        let f = filter
            .filter(arm, &s.0, a, &s.1, &WORKSPACE)
            .unwrap_or_else(|e| panic!("{e}"));
        match f.outcome {
            FilterOutcome::Unchanged => free.push((s.0, s.1, *a)),
            _ => qp.push((s.0, s.1, *a)),
        }
    }
    eprintln!(
        "filter cases: {} unchanged, {} QP ({} states)",
        free.len(),
        qp.len(),
        states.len()
    );
    for (name, set) in [
        ("safety_filter_unchanged", &free),
        ("safety_filter_qp", &qp),
    ] {
        let mut k = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % set.len();
                let (j, ob, a) = &set[k];
                black_box(
                    filter
                        .filter(arm, j, a, ob, &WORKSPACE)
                        .map(|f| f.action)
                        .unwrap_or_default(),
                )
            })
        });
    }

    // one control cycle: observation -> native action (paper net) -> filter
    let mut p = NativePolicy::from_bytes(&actor_bytes(&[512, 256, 64]), "bench")
        .unwrap_or_else(|e| panic!("{e}"));
    let mut k = 0usize;
    c.bench_function("control_cycle_512x256x64", |b| {
        b.iter(|| {
            k = (k + 1) % states.len();
            let (j, ob, obs) = &states[k];
            let a = p.act_unchecked(obs);
            black_box(
                filter
                    .filter(arm, j, &a, ob, &WORKSPACE)
                    .map(|f| f.action)
                    .unwrap_or_default(),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
