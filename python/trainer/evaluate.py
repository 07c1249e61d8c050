"""Evaluation on a fixed, seeded set of episodes shared by every method."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

import silp
from silp.obs import GOAL, JOINTS, OBSTACLE
from trainer.rollout import Policy, run_episodes

REACH_LADDER = ((500, 0), (2000, 0), (2000, 1), (8000, 0), (8000, 1))
"""(samples, seed) of the PRM attempts that decide whether an episode is reachable, cheapest
first; the first path found ends the search. On Task 2's first 110 draws 500 samples settle
103, 2000 three more, and no attempt finds the other four (~1.4 s for the 110 on this machine)."""


def reachable(obs: np.ndarray) -> bool:
    """Whether some PRM of :data:`REACH_LADDER` finds a collision-free path from the state's
    start configuration to its goal (silp.prm_plan: the three active joints within their
    limits, the end effector inside the workspace, edges checked every 0.02 rad)."""
    return any(
        silp.prm_plan(obs[JOINTS], obs[OBSTACLE], obs[GOAL], samples=n, seed=s)["outcome"] == "found" for n, s in REACH_LADDER
    )


@lru_cache(maxsize=16)
def reachable_draws(task: int | str, episodes: int, seed: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The indices ``k`` of the first ``episodes`` draws ``split_seed(seed, k)`` of ``task``
    that are :func:`reachable`, and the indices skipped on the way. The draw does not depend
    on the episode limit or the goal tolerance, so neither is a key."""
    env = silp.Env(task=task, seed=seed)
    kept: list[int] = []
    skipped: list[int] = []
    k = 0
    while len(kept) < episodes:
        if k > 2 * episodes + 100:
            raise silp.InvalidInputError(
                f"task {task}: only {len(kept)} of the first {k} evaluation draws are reachable; cannot fill {episodes}"
            )
        (kept if reachable(env.reset(silp.split_seed(seed, k))) else skipped).append(k)
        k += 1
    return tuple(kept), tuple(skipped)


class Evaluator:
    """Runs the deterministic policy on ``episodes`` fixed episodes of the env ``env``
    (a ``silp.EnvConfig``): the same start/goal/obstacle draws for every method and every
    evaluation (seed ``seed``).

    With ``reachable_only`` the set is the first ``episodes`` draws whose goal a PRM can
    reach (:func:`reachable_draws`; :attr:`skipped` lists the draws left out); otherwise
    draws ``0 .. episodes-1``, reachable or not."""

    def __init__(self, env: silp.EnvConfig, episodes: int, seed: int, reachable_only: bool = False) -> None:
        self.venv = silp.VecEnv(num_envs=episodes, seed=seed, config=env)
        self.seed = seed
        self.reachable_only = reachable_only
        self.draws: tuple[int, ...] = tuple(range(episodes))
        self.skipped: tuple[int, ...] = ()
        if reachable_only:
            self.draws, self.skipped = reachable_draws(env.task, episodes, seed)

    def __call__(self, policy: Policy) -> dict[str, float]:
        e = run_episodes(self.venv, self.seed, policy, self.draws if self.reachable_only else None)
        n = len(e.length)
        coll = np.array([e.collided[: e.length[i], i].sum() for i in range(n)])
        return {
            "eval/success_rate": float(e.success.mean()),
            "eval/clean_success_rate": float((e.success & (coll == 0)).mean()),
            "eval/collision_rate": float((coll > 0).mean()),
            "eval/collisions_per_episode": float(coll.mean()),
            "eval/episode_length": float(e.length.mean()),
        }
