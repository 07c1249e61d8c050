use silp_env::{EnvConfig, EnvError, ReachEnv, StepBuffers, VecEnv};
use silp_kin::STATE_DIM;

struct Bufs {
    obs: Vec<f64>,
    reward: Vec<f64>,
    term: Vec<bool>,
    trunc: Vec<bool>,
    coll: Vec<bool>,
    fin: Vec<f64>,
}
impl Bufs {
    fn new(n: usize) -> Self {
        Self {
            obs: vec![0.0; n * STATE_DIM],
            reward: vec![0.0; n],
            term: vec![false; n],
            trunc: vec![false; n],
            coll: vec![false; n],
            fin: vec![0.0; n * STATE_DIM],
        }
    }
    fn view(&mut self) -> StepBuffers<'_> {
        StepBuffers {
            obs: &mut self.obs,
            reward: &mut self.reward,
            terminated: &mut self.term,
            truncated: &mut self.trunc,
            collided: &mut self.coll,
            final_obs: &mut self.fin,
        }
    }
}

#[test]
fn vec_env_matches_independent_envs_with_auto_reset() {
    let n = 8;
    let cfg = EnvConfig {
        max_steps: 20,
        ..EnvConfig::default()
    };
    let mut venv = VecEnv::new(cfg.clone(), n, 42).unwrap();
    let mut singles: Vec<ReachEnv> = (0..n)
        .map(|i| ReachEnv::new(cfg.clone(), silp_env::split_seed(42, i as u64)).unwrap())
        .collect();
    let mut b = Bufs::new(n);
    venv.reset(None, &mut b.obs).unwrap();
    for s in singles.iter_mut() {
        s.reset(None).unwrap();
    }
    let mut resets = 0;
    for t in 0..100 {
        let actions: Vec<f64> = (0..n * 3)
            .map(|k| (((t * 31 + k * 17) % 200) as f64 / 100.0) - 1.0)
            .collect();
        venv.step_into(&actions, b.view()).unwrap();
        for (i, s) in singles.iter_mut().enumerate() {
            let info = s.step(&actions[3 * i..3 * i + 3]).unwrap();
            assert_eq!(b.reward[i], info.reward);
            assert_eq!(
                (b.term[i], b.trunc[i], b.coll[i]),
                (info.terminated, info.truncated, info.collided)
            );
            if info.terminated || info.truncated {
                assert_eq!(
                    &b.fin[i * STATE_DIM..(i + 1) * STATE_DIM],
                    &s.observation()[..]
                );
                s.reset(None).unwrap();
                resets += 1;
            }
            assert_eq!(
                &b.obs[i * STATE_DIM..(i + 1) * STATE_DIM],
                &s.observation()[..]
            );
        }
    }
    assert!(resets >= n * 4, "{resets}");
}

#[test]
fn a_bad_action_anywhere_leaves_every_env_untouched() {
    let n = 4;
    let mut venv = VecEnv::new(EnvConfig::default(), n, 1).unwrap();
    let mut b = Bufs::new(n);
    venv.reset(Some(9), &mut b.obs).unwrap();
    let before = b.obs.clone();
    let mut actions = vec![0.5; n * 3];
    actions[3 * 2 + 1] = f64::INFINITY;
    let e = venv.step_into(&actions, b.view()).unwrap_err();
    assert!(
        matches!(
            e,
            EnvError::NonFiniteAction {
                env: 2,
                index: 1,
                ..
            }
        ),
        "{e}"
    );
    for (i, env) in venv.envs().iter().enumerate() {
        assert_eq!(
            &env.observation()[..],
            &before[i * STATE_DIM..(i + 1) * STATE_DIM]
        );
        assert_eq!(env.elapsed(), 0);
    }
    let e = venv.step_into(&actions[..6], b.view()).unwrap_err();
    assert!(matches!(
        e,
        EnvError::WrongLength {
            what: "actions",
            expected: 12,
            got: 6
        }
    ));
    assert!(VecEnv::new(EnvConfig::default(), 0, 0).is_err());
}

#[test]
fn reset_with_seed_is_reproducible() {
    let mut v = VecEnv::new(EnvConfig::default(), 3, 0).unwrap();
    let (mut a, mut b) = (vec![0.0; 3 * STATE_DIM], vec![0.0; 3 * STATE_DIM]);
    v.reset(Some(77), &mut a).unwrap();
    v.reset(Some(77), &mut b).unwrap();
    assert_eq!(a, b);
}

#[test]
fn reset_seeds_plays_the_draws_of_single_envs_collisions_included() {
    let cfg = EnvConfig {
        max_steps: 40,
        ..EnvConfig::default()
    };
    let draws = [5u64, 2, 11];
    let seeds: Vec<u64> = draws.iter().map(|&k| silp_env::split_seed(7, k)).collect();
    let mut venv = VecEnv::new(cfg.clone(), draws.len(), 0).unwrap();
    let mut b = Bufs::new(draws.len());
    venv.reset_seeds(&seeds, &mut b.obs).unwrap();
    let mut singles: Vec<ReachEnv> = seeds
        .iter()
        .map(|&s| {
            let mut e = ReachEnv::new(cfg.clone(), 0).unwrap();
            e.reset(Some(s)).unwrap();
            e
        })
        .collect();
    for (i, s) in singles.iter().enumerate() {
        assert_eq!(
            &b.obs[i * STATE_DIM..(i + 1) * STATE_DIM],
            &s.observation()[..]
        );
    }
    // Full-speed pushes collide, so the seeded random recoveries must match too.
    let mut collisions = 0;
    for t in 0..40 {
        let actions: Vec<f64> = (0..draws.len() * 3)
            .map(|k| if (t + k) % 3 == 2 { -1.0 } else { 1.0 })
            .collect();
        venv.step_into(&actions, b.view()).unwrap();
        for (i, s) in singles.iter_mut().enumerate() {
            let info = s.step(&actions[3 * i..3 * i + 3]).unwrap();
            collisions += usize::from(info.collided);
            assert_eq!(b.coll[i], info.collided, "env {i} step {t}");
            if info.terminated || info.truncated {
                s.reset(None).unwrap();
            }
            assert_eq!(
                &b.obs[i * STATE_DIM..(i + 1) * STATE_DIM],
                &s.observation()[..],
                "env {i} step {t}"
            );
        }
    }
    assert!(collisions > 0, "the pushes should collide at least once");
    let err = venv.reset_seeds(&seeds[..2], &mut b.obs).unwrap_err();
    assert!(matches!(err, EnvError::WrongLength { .. }), "{err:?}");
}
