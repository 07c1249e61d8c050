//! Batched stepping of N environments with auto-reset, into caller-provided buffers.

use std::sync::Arc;

use silp_kin::STATE_DIM;

use crate::env::{EnvConfig, ReachEnv};
use crate::error::{EnvError, Result};

/// SplitMix64 (Steele, Lea, Flood 2014): derives independent per-env seeds from one seed.
pub fn split_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed.wrapping_add(index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The most envs one [`VecEnv`] holds (2^20); more is an [`EnvError::InvalidConfig`], never an
/// allocation failure.
pub const MAX_NUM_ENVS: usize = 1 << 20;

/// Output buffers of [`VecEnv::step_into`], one row per env.
pub struct StepBuffers<'a> {
    /// `n × 15` observations after the step (after auto-reset for finished envs).
    pub obs: &'a mut [f64],
    /// `n` rewards.
    pub reward: &'a mut [f64],
    /// `n` goal-reached flags.
    pub terminated: &'a mut [bool],
    /// `n` step-limit flags.
    pub truncated: &'a mut [bool],
    /// `n` collision flags.
    pub collided: &'a mut [bool],
    /// `n × 15` final observations of envs that finished this step (other rows untouched).
    pub final_obs: &'a mut [f64],
}

/// N [`ReachEnv`]s stepped together. Env `i` is seeded with `split_seed(seed, i)`.
/// An env whose episode ends is reset in the same call ("same-step" auto-reset): its
/// final observation goes to `final_obs` and `obs` holds the new episode's first one.
#[derive(Clone, Debug)]
pub struct VecEnv {
    envs: Vec<ReachEnv>,
    /// `n × 3` actions the last step executed (see [`crate::StepInfo::action`]).
    executed: Vec<f64>,
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<()> {
    if got != expected {
        return Err(EnvError::WrongLength {
            what,
            expected,
            got,
        });
    }
    Ok(())
}

impl VecEnv {
    /// `n ≥ 1` envs with the same settings.
    pub fn new(cfg: EnvConfig, n: usize, seed: u64) -> Result<Self> {
        if n == 0 || n > MAX_NUM_ENVS {
            return Err(EnvError::InvalidConfig {
                field: "num_envs",
                value: n.to_string(),
                reason: "must be between 1 and MAX_NUM_ENVS (2^20)",
            });
        }
        let arm = Arc::new(cfg.build_arm()?);
        let envs = (0..n)
            .map(|i| ReachEnv::with_arm(cfg.clone(), arm.clone(), split_seed(seed, i as u64)))
            .collect();
        Ok(Self {
            envs,
            executed: vec![0.0; 3 * n],
        })
    }

    /// Number of envs.
    pub fn len(&self) -> usize {
        self.envs.len()
    }
    /// Always false (a `VecEnv` has at least one env).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }
    /// `n × 3`: the action each env executed in the last step (zeros before the first):
    /// the clipped commanded action, or the random one of a recovery step.
    pub fn executed_actions(&self) -> &[f64] {
        &self.executed
    }
    /// Writes into `valid[i]` whether env `i`'s row of `actions` (`n × 3`) would move its
    /// arm without a collision ([`ReachEnv::motion_is_valid`]). Changes no env.
    pub fn valid_motions(&self, actions: &[f64], valid: &mut [bool]) -> Result<()> {
        let n = self.envs.len();
        check_len("actions", actions.len(), n * 3)?;
        check_len("valid", valid.len(), n)?;
        for (i, env) in self.envs.iter().enumerate() {
            valid[i] = env.motion_is_valid(&actions[3 * i..3 * i + 3])?;
        }
        Ok(())
    }
    /// The envs.
    pub fn envs(&self) -> &[ReachEnv] {
        &self.envs
    }
    /// The envs, mutably.
    pub fn envs_mut(&mut self) -> &mut [ReachEnv] {
        &mut self.envs
    }

    /// Resets every env (reseeding env `i` with `split_seed(seed, i)` when `seed` is
    /// given) and writes the `n × 15` observations.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> Result<()> {
        check_len("obs", obs.len(), self.envs.len() * STATE_DIM)?;
        for (i, (env, o)) in self
            .envs
            .iter_mut()
            .zip(obs.chunks_exact_mut(STATE_DIM))
            .enumerate()
        {
            env.reset(seed.map(|s| split_seed(s, i as u64)))?;
            env.observe(o);
        }
        Ok(())
    }

    /// Resets env `i` with the seed `seeds[i]` itself (not split), so it starts the episode,
    /// and the random stream, that a single env reset with `seeds[i]` would. A fixed
    /// evaluation set that skips draws uses it: env `i` plays draw `k_i` with
    /// `seeds[i] = split_seed(seed, k_i)`.
    pub fn reset_seeds(&mut self, seeds: &[u64], obs: &mut [f64]) -> Result<()> {
        check_len("seeds", seeds.len(), self.envs.len())?;
        check_len("obs", obs.len(), self.envs.len() * STATE_DIM)?;
        for ((env, o), &s) in self
            .envs
            .iter_mut()
            .zip(obs.chunks_exact_mut(STATE_DIM))
            .zip(seeds)
        {
            env.reset(Some(s))?;
            env.observe(o);
        }
        Ok(())
    }

    /// Steps every env with its row of `actions` (`n × 3`). All actions are checked before
    /// any env moves, so an error leaves every env as it was.
    pub fn step_into(&mut self, actions: &[f64], out: StepBuffers<'_>) -> Result<()> {
        let n = self.envs.len();
        check_len("actions", actions.len(), n * 3)?;
        check_len("obs", out.obs.len(), n * STATE_DIM)?;
        check_len("final_obs", out.final_obs.len(), n * STATE_DIM)?;
        check_len("reward", out.reward.len(), n)?;
        for (what, len) in [
            ("terminated", out.terminated.len()),
            ("truncated", out.truncated.len()),
            ("collided", out.collided.len()),
        ] {
            check_len(what, len, n)?;
        }
        for (i, env) in self.envs.iter().enumerate() {
            env.check_action(&actions[3 * i..3 * i + 3], i)?;
            if env.is_done() {
                return Err(EnvError::NeedsReset);
            }
        }
        for (i, env) in self.envs.iter_mut().enumerate() {
            let a = &actions[3 * i..3 * i + 3];
            let a = [
                a[0].clamp(-1.0, 1.0),
                a[1].clamp(-1.0, 1.0),
                a[2].clamp(-1.0, 1.0),
            ];
            let info = env.step_checked(&a, false)?;
            out.reward[i] = info.reward;
            out.terminated[i] = info.terminated;
            out.truncated[i] = info.truncated;
            out.collided[i] = info.collided;
            self.executed[3 * i..3 * i + 3].copy_from_slice(&info.action);
            let row = i * STATE_DIM..(i + 1) * STATE_DIM;
            if info.terminated || info.truncated {
                env.observe(&mut out.final_obs[row.clone()]);
                env.reset(None)?;
            }
            env.observe(&mut out.obs[row]);
        }
        Ok(())
    }
}
