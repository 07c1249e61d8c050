//! Demonstration transitions in flat buffers, ready to copy into a replay buffer.

use silp_kin::{ACTION_DIM, STATE_DIM};

/// Transitions `(s, a, r, s', done)` stored column-wise in flat vectors: row `i` of `obs`
/// is `obs[15 i .. 15 i + 15]`, of `actions` is `actions[3 i .. 3 i + 3]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DemoBatch {
    /// States, `len() × 15`.
    pub obs: Vec<f64>,
    /// Actions in `[−1, 1]^3`, `len() × 3`.
    pub actions: Vec<f64>,
    /// Rewards, `len()`.
    pub rewards: Vec<f64>,
    /// Next states, `len() × 15`.
    pub next_obs: Vec<f64>,
    /// Whether the next state reaches the goal, `len()`.
    pub dones: Vec<bool>,
    /// Episode index (position in the batch) of each transition, `len()`.
    pub episode: Vec<u32>,
}

impl DemoBatch {
    /// An empty batch.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether the batch holds no transition.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Appends one transition.
    pub fn push(
        &mut self,
        s: &[f64; STATE_DIM],
        a: &[f64; ACTION_DIM],
        r: f64,
        s_next: &[f64; STATE_DIM],
        done: bool,
        episode: u32,
    ) {
        self.obs.extend_from_slice(s);
        self.actions.extend_from_slice(a);
        self.rewards.push(r);
        self.next_obs.extend_from_slice(s_next);
        self.dones.push(done);
        self.episode.push(episode);
    }

    /// Keeps the first `n` transitions (no-op when `n >= len()`).
    pub fn truncate(&mut self, n: usize) {
        if n >= self.len() {
            return;
        }
        self.obs.truncate(n * STATE_DIM);
        self.actions.truncate(n * ACTION_DIM);
        self.rewards.truncate(n);
        self.next_obs.truncate(n * STATE_DIM);
        self.dones.truncate(n);
        self.episode.truncate(n);
    }

    /// Moves every transition of `other` to the end of `self`.
    pub fn append(&mut self, other: &mut DemoBatch) {
        self.obs.append(&mut other.obs);
        self.actions.append(&mut other.actions);
        self.rewards.append(&mut other.rewards);
        self.next_obs.append(&mut other.next_obs);
        self.dones.append(&mut other.dones);
        self.episode.append(&mut other.episode);
    }

    /// State of transition `i`.
    pub fn obs_row(&self, i: usize) -> Option<&[f64]> {
        self.obs.get(i * STATE_DIM..(i + 1) * STATE_DIM)
    }

    /// Next state of transition `i`.
    pub fn next_obs_row(&self, i: usize) -> Option<&[f64]> {
        self.next_obs.get(i * STATE_DIM..(i + 1) * STATE_DIM)
    }

    /// Action of transition `i`.
    pub fn action_row(&self, i: usize) -> Option<&[f64]> {
        self.actions.get(i * ACTION_DIM..(i + 1) * ACTION_DIM)
    }
}
