"""``silp-train planning-time``: pure PRM against a learned policy on the same episodes.

The episodes are the trainer's evaluation set: draw ``k`` is the one
``silp.Env(task).reset(split_seed(seed, k))`` gives, and by default only reachable draws
count (``trainer.evaluate.reachable_draws``, as ``eval_reachable_only``); ``--all-draws``
takes draws ``0 .. episodes-1`` as the first runs' evaluation did. With the default seed both
are measured on the evaluation episodes of every run.

- **PRM**: ``silp.prm_plan`` with ``samples`` configurations (the paper: 100) builds a roadmap
  for the episode's obstacle and queries start -> goal. Time: wall time of that call.
  Success: a path was found *and* stepping its actions through the env reaches the goal
  (no step limit but the path's length); ``found_rate`` counts paths found.
- **Policy**: the deterministic actor, one forward and one env step per step, at most
  ``max_steps`` steps. Time: wall time of the episode. Success: the env reports success.

Writes ``--out`` (JSON) and the same name with ``.md`` (the table rows), and prints both.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from silp import DEFAULT_SUCCESS_RADIUS
from trainer.paper import PLANNING_TIME


def episode(env, seed: int, i: int) -> dict:
    import silp

    env.reset(silp.split_seed(seed, i))
    return env.episode


def run_prm(config, draws: list[int], seed: int, samples: int, k: int) -> dict:
    """PRM on each draw of the env ``config`` (a ``silp.EnvConfig``); a found path is
    stepped without the episode limit."""
    import silp

    env = silp.Env(seed=seed, config=config.replace(max_steps=100_000))
    times: list[float] = []
    found, reached = 0, 0
    outcomes: dict[str, int] = {}
    n = len(draws)
    for i in draws:
        ep = episode(env, seed, i)
        t0 = time.perf_counter()
        r = silp.prm_plan(ep["start_joints"], ep["obstacle"], ep["goal"], samples=samples, k=k, seed=i, env=config)
        times.append(time.perf_counter() - t0)
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
        if r["outcome"] != "found":
            continue
        found += 1
        for a in r["actions"]:
            *_, success, _clipped = env.step(np.ascontiguousarray(a))
            if success:
                reached += 1
                break
    return {"samples": samples, "k": k, "s_per_episode_mean": statistics.fmean(times), "s_per_episode_median": statistics.median(times),
            "success_rate": reached / n, "found_rate": found / n, "outcomes": outcomes}


def run_policy(actor_path: Path, config, draws: list[int], seed: int) -> dict:
    """The deterministic actor on each draw of the env ``config`` (a ``silp.EnvConfig``)."""
    import torch

    import silp
    from trainer.checkpoint import load_actor

    torch.set_num_threads(1)
    actor = load_actor(actor_path)
    env = silp.Env(seed=seed, config=config)
    max_steps = config.max_steps
    times, successes, steps = [], 0, []
    n = len(draws)
    for i in draws:
        t0 = time.perf_counter()
        obs = env.reset(silp.split_seed(seed, i))
        for t in range(max_steps):
            with torch.no_grad():
                a = actor(torch.as_tensor(obs[None], dtype=torch.float32))[0].numpy().astype(np.float64)
            obs, _r, term, trunc, _coll, success, _clip = env.step(np.clip(a, -1.0, 1.0))
            if term or trunc:
                break
        times.append(time.perf_counter() - t0)
        successes += bool(success)
        steps.append(t + 1)
    return {"actor": str(actor_path), "s_per_episode_mean": statistics.fmean(times), "s_per_episode_median": statistics.median(times),
            "success_rate": successes / n, "steps_mean": statistics.fmean(steps)}


def markdown(res: dict) -> str:
    p, q, paper = res["prm"], res["policy"], res["paper"]
    return "\n".join([
        f"| Task {res['task']}, {res['episodes']} episodes | time per episode, ours (s) | paper (s) | success, ours (%) | paper (%) |",
        "|---|---:|---:|---:|---:|",
        f"| pure PRM, {p['samples']} samples | {p['s_per_episode_mean']:.4f} | {paper['prm_s_per_episode']:g} | {100 * p['success_rate']:.1f} | {100 * paper['prm_success_rate']:g} |",
        f"| learned policy ({Path(q['actor']).parent.name or q['actor']}) | {q['s_per_episode_mean']:.4f} | {paper['policy_s_per_episode']:g} | {100 * q['success_rate']:.1f} | — |",
    ])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="silp-train planning-time", description=__doc__.splitlines()[0])
    ap.add_argument("--actor", type=Path, required=True, help="actor.safetensors of a trained run")
    ap.add_argument("--task", default="2", help="1, 2, 3, or task2-wide / task3-wide (the first reading)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=12345, help="episode seed (default: the trainer's eval_seed)")
    ap.add_argument("--samples", type=int, default=PLANNING_TIME["prm_samples"], help="PRM roadmap size (default: 100, the paper's)")
    ap.add_argument("--k", type=int, default=10, help="PRM neighbours per node")
    ap.add_argument("--max-steps", type=int, default=100, help="policy episode limit T")
    ap.add_argument("--success-radius", type=float, default=DEFAULT_SUCCESS_RADIUS)
    ap.add_argument("--workspace-exit", default="collision", help="collision or stay, as the actor was trained")
    ap.add_argument("--collision-handling", default="store", help="store, skip, terminate or in-step, as the actor was trained")
    ap.add_argument("--all-draws", action="store_true", help="the first EPISODES draws, reachable or not (default: reachable ones only)")
    ap.add_argument("--out", type=Path, default=None, help="JSON output (default: planning_time.json beside the actor)")
    a = ap.parse_args(argv)
    if min(a.episodes, a.samples, a.max_steps) < 1:
        print("silp-train planning-time: --episodes, --samples and --max-steps must be at least 1", file=sys.stderr)
        return 2
    import silp
    from trainer.checkpoint import CheckpointError
    from trainer.evaluate import reachable_draws

    task = int(a.task) if a.task.isdigit() else a.task
    try:
        config = silp.EnvConfig(
            task, max_steps=a.max_steps, success_radius=a.success_radius, workspace_exit=a.workspace_exit,
            collision_handling=a.collision_handling,
        )
    except silp.SilpError as e:
        print(f"silp-train planning-time: {e}", file=sys.stderr)
        return 2
    draws = list(range(a.episodes)) if a.all_draws else list(reachable_draws(config.task, a.episodes, a.seed)[0])
    try:
        policy = run_policy(a.actor, config, draws, a.seed)
    except CheckpointError as e:
        print(f"silp-train planning-time: {e}", file=sys.stderr)
        return 2
    prm = run_prm(config, draws, a.seed, a.samples, a.k)
    res = {"task": task, "episodes": a.episodes, "seed": a.seed, "max_steps": a.max_steps, "success_radius": a.success_radius,
           "workspace_exit": config.workspace_exit, "collision_handling": config.collision_handling,
           "reachable_only": not a.all_draws, "draws": draws, "prm": prm, "policy": policy, "paper": PLANNING_TIME}
    out = a.out or a.actor.parent / "planning_time.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1) + "\n")
    md = markdown(res)
    out.with_suffix(".md").write_text(md + "\n")
    print(json.dumps(res))
    print(md)
    print(f"wrote {out} and {out.with_suffix('.md')}")
    return 0
