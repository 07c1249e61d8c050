"""Collecting episodes from ``silp.VecEnv`` with one batched policy forward per step."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

import silp

Policy = Callable[[np.ndarray], np.ndarray]


@dataclass
class Episodes:
    """The first episode of each of N envs, as padded (T, N, ...) arrays plus lengths.

    ``act`` is the action each step executed (``VecEnv.executed_actions``): the policy's,
    clipped, or the env's random one on a recovery step after a collision. ``next_obs`` is
    the state the transition led to for learning: the stepped-back state (= ``obs``) when
    the step collided, since the env put the arm back; ``visited`` is the sequence of
    states the arm was actually in (length + 1 rows), which the SILP planner turns into a
    roadmap. ``success``: the episode ended in the goal ball (under the ``terminate``
    collision handling a collision also ends it, as a failure).
    """

    obs: np.ndarray
    act: np.ndarray
    rew: np.ndarray
    next_obs: np.ndarray
    done: np.ndarray
    collided: np.ndarray
    visited: np.ndarray
    length: np.ndarray
    success: np.ndarray

    def episode(self, i: int) -> tuple[np.ndarray, ...]:
        n = self.length[i]
        return (self.obs[:n, i], self.act[:n, i], self.rew[:n, i], self.next_obs[:n, i], self.done[:n, i], self.collided[:n, i])

    def visited_states(self, i: int) -> np.ndarray:
        return self.visited[: self.length[i] + 1, i]


def run_episodes(venv: silp.VecEnv, seed: int, policy: Policy, draws: Sequence[int] | None = None) -> Episodes:
    """Resets ``venv`` with ``seed`` (env i plays draw i, ``split_seed(seed, i)``) and runs
    until every env has finished one episode. With ``draws`` (one per env) env i plays draw
    ``draws[i]`` instead: the episode and random stream of ``Env.reset(split_seed(seed,
    draws[i]))``, collision recoveries included."""
    n, t_max = venv.num_envs, venv.max_steps
    if draws is None:
        obs = venv.reset(seed).copy()
    else:
        if len(draws) != n:
            raise ValueError(f"draws has {len(draws)} entries for {n} envs")
        obs = venv.reset_seeds([silp.split_seed(seed, k) for k in draws]).copy()
    shape = (t_max, n)
    e = Episodes(
        obs=np.zeros((*shape, 15)), act=np.zeros((*shape, 3)), rew=np.zeros(shape), next_obs=np.zeros((*shape, 15)),
        done=np.zeros(shape), collided=np.zeros(shape, bool), visited=np.zeros((t_max + 1, n, 15)),
        length=np.zeros(n, np.int64), success=np.zeros(n, bool),
    )
    e.visited[0] = obs
    active = np.ones(n, bool)
    for t in range(t_max):
        a = np.clip(policy(obs), -1.0, 1.0)
        o2, r, term, trunc, coll, fin = venv.step(a)
        finished = term | trunc
        after = np.where(finished[:, None], fin, o2)
        e.obs[t], e.act[t], e.rew[t] = obs, venv.executed_actions(), r
        e.next_obs[t] = np.where(coll[:, None], obs, after)
        e.done[t] = term
        e.collided[t] = coll
        e.visited[t + 1] = after
        e.length[active] += 1
        e.success[active & term & ~coll] = True
        active &= ~finished
        obs = o2.copy()
        if not active.any():
            break
    return e
