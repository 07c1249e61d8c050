"""Replay buffers: flat numpy storage of transitions, with HER relabelling (future strategy)
and optional n-step returns.

Each transition keeps how many rows of its episode follow it, so HER can draw a future
achieved goal from the same episode. Rewards of relabelled transitions come from
``silp.compute_reward`` (the env's own function), so they equal what the env would give.

With ``n_step = n > 1`` each stored row is the n-step transition
``(s_t, a_t, sum_{k<m} gamma^k r_{t+k}, s_{t+m}, done_{t+m-1}, m)`` (Sutton & Barto 2018,
§7.1), where the chain stops early (m < n) at the goal, at a collision (the env put the arm
back, so the next row starts elsewhere) and at the episode's last row. The critic target is
then ``rew + gamma^m (1 - done) Q(s_{t+m}, .)``; with n = 1 it is the usual one-step target.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

import silp
from silp.obs import EE, GOAL

OBS, ACT = 15, 3


class Batch(NamedTuple):
    """A batch of transitions, float32 numpy arrays (done is 1.0 where the goal was reached;
    steps is the number m of rewards summed into rew, so the target discounts by gamma^m;
    demo_return is the discounted return of the rest of a demo row's path, which ends in
    the goal, where it is known and used (option ``q_filter_return``), else -inf)."""

    obs: np.ndarray
    act: np.ndarray
    rew: np.ndarray
    next_obs: np.ndarray
    done: np.ndarray
    steps: np.ndarray
    demo_return: np.ndarray

    @staticmethod
    def cat(a: "Batch", b: "Batch") -> "Batch":
        return Batch(*(np.concatenate([x, y]) for x, y in zip(a, b)))


class ReplayBuffer:
    """Ring buffer of transitions; ``n_step > 1`` stores n-step transitions (needs ``gamma``)."""

    FIELDS = ("obs", "act", "rew", "next_obs", "done", "collided", "ep_left", "steps", "demo_return")

    def __init__(self, capacity: int, n_step: int = 1, gamma: float | None = None) -> None:
        if n_step < 1:
            raise ValueError(f"n_step must be at least 1, got {n_step}")
        if n_step > 1 and (gamma is None or not 0 < gamma < 1):
            raise ValueError(f"n_step {n_step} needs a discount gamma in (0, 1), got {gamma}")
        self.capacity, self.n_step, self.gamma = capacity, n_step, gamma
        self.obs = np.zeros((capacity, OBS), np.float32)
        self.act = np.zeros((capacity, ACT), np.float32)
        self.rew = np.zeros(capacity, np.float32)
        self.next_obs = np.zeros((capacity, OBS), np.float32)
        self.done = np.zeros(capacity, np.float32)
        self.collided = np.zeros(capacity, bool)
        self.ep_left = np.zeros(capacity, np.int64)  # rows of the same episode after this one
        self.steps = np.ones(capacity, np.float32)  # rewards summed into rew (n-step)
        self.demo_return = np.full(capacity, -np.inf, np.float32)  # see Batch.demo_return
        self.count = 0  # transitions ever added

    def __len__(self) -> int:
        return min(self.count, self.capacity)

    def add_episode(self, obs, act, rew, next_obs, done, collided=None, demo_return=None) -> None:
        """Adds one episode's transitions (rows in time order). Several demos may be added
        as one "episode": each ends in ``done``, which stops an n-step chain.
        ``demo_return`` (per row, default -inf: unknown) is Batch.demo_return."""
        n = len(obs)
        if n == 0:
            return
        collided = np.zeros(n, bool) if collided is None else np.asarray(collided, bool)
        ret, nxt, dn, steps = self._n_step(np.asarray(rew), np.asarray(next_obs), np.asarray(done), collided)
        idx = (self.count + np.arange(n)) % self.capacity
        self.obs[idx], self.act[idx], self.rew[idx] = obs, act, ret
        self.next_obs[idx], self.done[idx], self.steps[idx] = nxt, dn, steps
        self.collided[idx] = collided
        self.demo_return[idx] = -np.inf if demo_return is None else np.asarray(demo_return, np.float32)
        self.ep_left[idx] = np.arange(n - 1, -1, -1)
        self.count += n

    def _n_step(self, rew, next_obs, done, collided):
        """n-step returns of one episode's rows (see the module doc); identity for n = 1."""
        n = len(rew)
        if self.n_step == 1:
            return rew, next_obs, done, np.ones(n, np.float32)
        assert self.gamma is not None
        end = (done > 0) | collided  # the chain may not run past these rows
        end[-1] = True
        ret = np.zeros(n)
        last = np.arange(n)  # row whose next_obs is bootstrapped from
        open_ = np.ones(n, bool)  # chain still accumulating
        for k in range(self.n_step):
            j = np.minimum(np.arange(n) + k, n - 1)
            ret += np.where(open_, self.gamma**k * rew[j], 0.0)
            last = np.where(open_, j, last)
            open_ &= ~end[j]
        steps = (last - np.arange(n) + 1).astype(np.float32)
        return ret, next_obs[last], done[last], steps

    def sample(self, rng: np.random.Generator, n: int) -> Batch:
        i = rng.integers(0, len(self), n)
        return Batch(self.obs[i], self.act[i], self.rew[i], self.next_obs[i], self.done[i], self.steps[i], self.demo_return[i])

    def sample_her(self, rng: np.random.Generator, n: int, k: int, success_radius: float) -> Batch:
        """HER 'future' strategy: with probability k/(k+1) the goal is replaced by the
        achieved goal of a later transition of the same episode (inclusive, as SB3).
        One-step transitions only (relabelled rewards are recomputed per step)."""
        if self.n_step != 1:
            raise ValueError("HER relabelling needs a one-step buffer (n_step = 1)")
        i = rng.integers(0, len(self), n)
        obs, next_obs = self.obs[i].copy(), self.next_obs[i].copy()
        relabel = rng.random(n) < k / (k + 1)
        future = (i + np.floor(rng.random(n) * (self.ep_left[i] + 1)).astype(np.int64)) % self.capacity
        goal = np.where(relabel[:, None], self.next_obs[future][:, EE], obs[:, GOAL])
        obs[:, GOAL] = goal
        next_obs[:, GOAL] = goal
        info = {"collided": self.collided[i]}
        rew = silp.compute_reward(next_obs[:, EE], goal, info, success_radius)
        done = (rew == silp.SUCCESS_REWARD).astype(np.float32)  # reached, and no collision
        rew = rew.astype(np.float32)
        return Batch(obs, self.act[i], rew, next_obs, done, self.steps[i], self.demo_return[i])

    def state(self) -> dict[str, np.ndarray]:
        n = len(self)
        d = {f: getattr(self, f)[:n] for f in self.FIELDS}
        d["count"] = np.array(self.count)
        return d

    def load_state(self, d: dict[str, np.ndarray]) -> None:
        n = len(d["obs"])
        for f in self.FIELDS:
            if f == "steps" and f not in d:  # checkpoints from before n-step returns
                self.steps[:n] = 1.0
                continue
            if f == "demo_return" and f not in d:  # checkpoints from before it: none was used
                self.demo_return[:n] = -np.inf
                continue
            getattr(self, f)[:n] = d[f]
        self.count = int(d["count"])
