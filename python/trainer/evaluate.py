"""Evaluation on a fixed, seeded set of episodes shared by every method."""

from __future__ import annotations

import numpy as np

import silp
from trainer.rollout import Policy, run_episodes


class Evaluator:
    """Runs the deterministic policy on ``episodes`` fixed episodes of ``task``: the same
    start/goal/obstacle draws for every method and every evaluation (seed ``seed``)."""

    def __init__(self, task: int, episodes: int, seed: int, max_steps: int, success_radius: float, **env_kwargs) -> None:
        """``env_kwargs`` go to ``silp.VecEnv`` (e.g. ``scenario``, ``safety_filter``)."""
        self.venv = silp.VecEnv(task=task, num_envs=episodes, seed=seed, max_steps=max_steps, success_radius=success_radius, **env_kwargs)
        self.seed = seed

    def __call__(self, policy: Policy) -> dict[str, float]:
        e = run_episodes(self.venv, self.seed, policy)
        n = len(e.length)
        coll = np.array([e.collided[: e.length[i], i].sum() for i in range(n)])
        return {
            "eval/success_rate": float(e.success.mean()),
            "eval/collision_rate": float((coll > 0).mean()),
            "eval/collisions_per_episode": float(coll.mean()),
            "eval/episode_length": float(e.length.mean()),
        }
