"""Replay buffers: flat numpy storage of transitions, with HER relabelling (future strategy).

Each transition keeps how many rows of its episode follow it, so HER can draw a future
achieved goal from the same episode. Rewards of relabelled transitions come from
``silp.compute_reward`` (the env's own function), so they equal what the env would give.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

import silp

OBS, ACT = 15, 3
EE, GOAL = slice(3, 6), slice(12, 15)


class Batch(NamedTuple):
    """A batch of transitions, float32 numpy arrays (done is 1.0 where the goal was reached)."""

    obs: np.ndarray
    act: np.ndarray
    rew: np.ndarray
    next_obs: np.ndarray
    done: np.ndarray

    @staticmethod
    def cat(a: "Batch", b: "Batch") -> "Batch":
        return Batch(*(np.concatenate([x, y]) for x, y in zip(a, b)))


class ReplayBuffer:
    """Ring buffer of transitions."""

    FIELDS = ("obs", "act", "rew", "next_obs", "done", "collided", "ep_left")

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.obs = np.zeros((capacity, OBS), np.float32)
        self.act = np.zeros((capacity, ACT), np.float32)
        self.rew = np.zeros(capacity, np.float32)
        self.next_obs = np.zeros((capacity, OBS), np.float32)
        self.done = np.zeros(capacity, np.float32)
        self.collided = np.zeros(capacity, bool)
        self.ep_left = np.zeros(capacity, np.int64)  # rows of the same episode after this one
        self.count = 0  # transitions ever added

    def __len__(self) -> int:
        return min(self.count, self.capacity)

    def add_episode(self, obs, act, rew, next_obs, done, collided=None) -> None:
        """Adds one episode's transitions (rows in time order)."""
        n = len(obs)
        if n == 0:
            return
        idx = (self.count + np.arange(n)) % self.capacity
        self.obs[idx], self.act[idx], self.rew[idx] = obs, act, rew
        self.next_obs[idx], self.done[idx] = next_obs, done
        self.collided[idx] = False if collided is None else collided
        self.ep_left[idx] = np.arange(n - 1, -1, -1)
        self.count += n

    def sample(self, rng: np.random.Generator, n: int) -> Batch:
        i = rng.integers(0, len(self), n)
        return Batch(self.obs[i], self.act[i], self.rew[i], self.next_obs[i], self.done[i])

    def sample_her(self, rng: np.random.Generator, n: int, k: int, success_radius: float) -> Batch:
        """HER 'future' strategy: with probability k/(k+1) the goal is replaced by the
        achieved goal of a later transition of the same episode (inclusive, as SB3)."""
        i = rng.integers(0, len(self), n)
        obs, next_obs = self.obs[i].copy(), self.next_obs[i].copy()
        relabel = rng.random(n) < k / (k + 1)
        future = (i + np.floor(rng.random(n) * (self.ep_left[i] + 1)).astype(np.int64)) % self.capacity
        goal = np.where(relabel[:, None], self.next_obs[future][:, EE], obs[:, GOAL])
        obs[:, GOAL] = goal
        next_obs[:, GOAL] = goal
        info = {"collided": self.collided[i]}
        rew = silp.compute_reward(next_obs[:, EE], goal, info, success_radius).astype(np.float32)
        done = ((np.linalg.norm(next_obs[:, EE] - goal, axis=-1) < success_radius) & ~self.collided[i]).astype(np.float32)
        return Batch(obs, self.act[i], rew, next_obs, done)

    def state(self) -> dict[str, np.ndarray]:
        n = len(self)
        d = {f: getattr(self, f)[:n] for f in self.FIELDS}
        d["count"] = np.array(self.count)
        return d

    def load_state(self, d: dict[str, np.ndarray]) -> None:
        n = len(d["obs"])
        for f in self.FIELDS:
            getattr(self, f)[:n] = d[f]
        self.count = int(d["count"])
