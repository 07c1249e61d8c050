"""Demonstrations: planned by SILP from each episode (Rust batch API), or collected from
trained policies for the BC baseline."""

from __future__ import annotations

import numpy as np

import silp
from silp.obs import GOAL, JOINTS, OBSTACLE
from trainer.checkpoint import actor_policy, load_actor
from trainer.config import TrainConfig
from trainer.rollout import Episodes, run_episodes


def plan_silp_demos(e: Episodes, cfg: TrainConfig, seed: int) -> tuple[np.ndarray, ...]:
    """Plans one demo per episode on its visited states (paper Alg. 1) in one native call.

    Returns (obs, act, rew, next_obs, done, demo_return) rows of all demos, in episode
    order; ``demo_return`` is :func:`path_returns` on the rows ``cfg.method.q_filter_return`` names
    ("finish": the goal-completion rows, "all": every row), -inf elsewhere.
    """
    states = [e.visited_states(i) for i in range(len(e.length))]
    offsets = np.cumsum([0] + [len(s) for s in states]).astype(np.int64)
    out = silp.plan_demos_batch(
        np.ascontiguousarray(np.concatenate(states)), offsets, reached=np.ascontiguousarray(e.success),
        d=cfg.method.silp_d, strategy=cfg.method.silp_strategy,
        check_edges=cfg.method.silp_check_edges, env=cfg.env_config(), seed=seed,
        finish_radius=cfg.method.silp_finish_radius,
    )
    done = out["done"].astype(np.float64)
    g = np.full(len(done), -np.inf)
    if cfg.method.q_filter_return != "off":
        g = path_returns(out["rew"], done, out["obs"], out["next_obs"], out["episode"], cfg.algo.gamma)
        if cfg.method.q_filter_return == "finish":
            g[~finish_rows(out["episode"], out["finish_transitions"])] = -np.inf
    return out["obs"], out["act"], out["rew"], out["next_obs"], done, g


def finish_rows(episode: np.ndarray, finish_transitions: np.ndarray) -> np.ndarray:
    """Which rows of ``plan_demos_batch``'s output are goal-completion rows: rows come grouped
    by episode, and each episode's ``finish_transitions[e]`` of them come last."""
    counts = np.bincount(episode, minlength=len(finish_transitions))
    ends = np.cumsum(counts)
    ep = episode.astype(np.int64)
    from_end = ends[ep] - 1 - np.arange(len(episode))
    return from_end < np.asarray(finish_transitions)[ep]


def path_returns(rew: np.ndarray, done: np.ndarray, obs: np.ndarray, next_obs: np.ndarray, episode: np.ndarray, gamma: float) -> np.ndarray:
    """Per row, the discounted return ``sum_k gamma^k r_{i+k}`` of the rest of its path, up
    to and including the row that reaches the goal (``done``). A path is a run of rows of
    one episode, each starting where the one before ended, up to a done row; rows of a run
    that ends without one (what follows is unknown) get -inf."""
    g = np.full(len(rew), -np.inf)
    acc = -np.inf
    for i in range(len(rew) - 1, -1, -1):
        if done[i] > 0:
            acc = float(rew[i])
        elif i + 1 < len(rew) and episode[i + 1] == episode[i] and np.array_equal(next_obs[i], obs[i + 1]):
            acc = float(rew[i]) + gamma * acc
        else:
            acc = -np.inf
        g[i] = acc
    return g


def collect_policy_demos(cfg: TrainConfig) -> tuple[np.ndarray, ...]:
    """The paper's BC data: ``cfg.method.bc_demos`` transitions from successful episodes of the
    given trained policies, an equal share from each (deterministic actions)."""
    share = int(np.ceil(cfg.method.bc_demos / len(cfg.method.bc_policies)))
    parts: list[tuple[np.ndarray, ...]] = []
    venv = silp.VecEnv(num_envs=50, seed=cfg.run.seed, config=cfg.env_config())
    for k, path in enumerate(cfg.method.bc_policies):
        actor = load_actor(path)
        got, rounds = 0, 0
        while got < share:
            rounds += 1
            if rounds > 1000:
                raise RuntimeError(f"policy {path} produced only {got} of {share} demo transitions in 1000 rounds of 50 episodes")

            e = run_episodes(venv, silp.split_seed(cfg.run.seed + 7919 * k, rounds), actor_policy(actor))
            for i in np.flatnonzero(e.success):
                ep = e.episode(int(i))[:5]
                parts.append(ep)
                got += len(ep[0])
    cat = [np.concatenate([p[j] for p in parts])[: cfg.method.bc_demos] for j in range(5)]
    return tuple(cat)


class PrmDemos:
    """Demos from the PRM baseline for the episodes a policy did not finish (``cfg.method.prm_demos``
    samples; ours, not the paper's). Episode ``i`` of a batch is planned by
    ``silp.prm_plan(joints, obstacle, goal, samples, seed=split_seed(seed + j, i))`` from its
    start state and/or its last visited state (``cfg.method.prm_demos_from``; j counts the plans of
    the episode), and each path is stepped through an env reset to the same episode
    (``Env.reset_to``), so every row is a real transition with the env's reward. A path is kept only if it reaches the goal
    without a collision or a clipped action; rows of every kept path come in episode order,
    as ``(obs, act, rew, next_obs, done, demo_return)`` like :func:`plan_silp_demos`.
    ``demo_return`` is :func:`path_returns` unless ``cfg.method.q_filter_return`` is "off" (-inf):
    like the goal-completion rows, these moves were checked (here: stepped in the env), so
    the return of the rest of the path is a true lower bound on Q*(s, a) under "finish" too.
    With ``cfg.method.prm_demos_filter`` off it is +inf: the Q-filter passes every PRM row."""

    def __init__(self, cfg: TrainConfig) -> None:
        self.cfg = cfg
        # No step limit but the path's own length: a path longer than an episode still
        # teaches each of its steps.
        self.env_config = cfg.env_config()
        self.env = silp.Env(config=self.env_config.replace(max_steps=1_000_000))
        self.paths_found = 0
        self.paths_kept = 0

    def __call__(self, e: Episodes, seed: int) -> tuple[np.ndarray, ...]:
        rows: list[list[np.ndarray]] = []
        where = self.cfg.method.prm_demos_from
        for i in np.flatnonzero(~e.success):
            starts = [0] if where == "start" else [int(e.length[i])] if where == "final" else [0, int(e.length[i])]
            for j, t in enumerate(starts):
                s0 = e.visited[t, i]
                roadmap = silp.split_seed(seed + j, int(i))
                plan = silp.prm_plan(s0[JOINTS], s0[OBSTACLE], s0[GOAL], samples=self.cfg.method.prm_demos, seed=roadmap, env=self.env_config)
                if plan["outcome"] != "found":
                    continue
                self.paths_found += 1
                path = self._step_path(s0, plan["actions"])
                if path is not None:
                    self.paths_kept += 1
                    rows.append(path)
        if not rows:
            return (np.zeros((0, 15)), np.zeros((0, 3)), np.zeros(0), np.zeros((0, 15)), np.zeros(0), np.zeros(0))
        obs, act, rew, next_obs, done = (np.concatenate([p[j] for p in rows]) for j in range(5))
        if not self.cfg.method.prm_demos_filter:  # cloned wherever they are drawn (config doc)
            return obs, act, rew, next_obs, done, np.full(len(rew), np.inf)
        g = np.full(len(rew), -np.inf)
        if self.cfg.method.q_filter_return != "off":  # stepped in the env: every row's return is known
            episode = np.concatenate([np.full(len(p[0]), k) for k, p in enumerate(rows)])
            g = path_returns(rew, done, obs, next_obs, episode, self.cfg.algo.gamma)
        return obs, act, rew, next_obs, done, g

    def _step_path(self, s0: np.ndarray, actions: np.ndarray) -> list[np.ndarray] | None:
        """The path's rows stepped from ``s0``, up to the step into the goal; None if it
        collides, clips an action or ends outside the goal."""
        obs = self.env.reset_to(s0[JOINTS], s0[OBSTACLE], s0[GOAL])
        out: list[list] = [[], [], [], [], []]
        for a in np.asarray(actions, dtype=np.float64):
            o2, r, term, _trunc, collided, success, clipped = self.env.step(np.ascontiguousarray(a))
            if collided or clipped:
                return None
            for j, v in enumerate((obs, a, r, o2, float(term))):
                out[j].append(v)
            if success:
                return [np.asarray(c, dtype=np.float64) for c in out]
            obs = o2
        return None
