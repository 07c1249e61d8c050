"""Which episodes of the fixed evaluation set have a path at all: the PRM baseline
(silp.prm_plan: roadmap over the three active joints within their limits, edges checked
every 0.02 rad) with many samples and several seeds, from the episode's start
configuration to its goal. An episode where none of them finds a path is, as far as a
planner can tell, unsolvable within the joint limits; it caps every policy's success.

With ``--actors A.safetensors ...`` it also runs each exported actor (deterministic) on
the same episodes and reports which it fails, and which every actor fails.

Usage: python benches/eval_feasibility.py [--task 2] [--episodes 100] [--samples 2000,8000] [--seeds 2]
       [--actors RUN/actor.safetensors ...]
Prints one JSON line per sample count, then one per actor and one for all actors.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import silp


def failed_episodes(actor_path: str, env: silp.Env, eval_seed: int, episodes: int) -> list[int]:
    """Episodes the exported actor's deterministic policy does not finish in the goal."""
    import torch

    from trainer.checkpoint import load_actor

    actor = load_actor(actor_path)
    failed = []
    for ep in range(episodes):
        obs = env.reset(silp.split_seed(eval_seed, ep))
        while True:
            with torch.no_grad():
                act = actor(torch.as_tensor(obs, dtype=torch.float32)[None])[0].numpy().astype(np.float64)
            obs, _, term, trunc, *_ = env.step(act)
            if term or trunc:
                break
        if not term:
            failed.append(ep)
    return failed


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--task", type=int, default=2)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--eval-seed", type=int, default=12345)
    p.add_argument("--samples", default="2000,8000")
    p.add_argument("--seeds", type=int, default=2)
    p.add_argument("--actors", nargs="*", default=[])
    a = p.parse_args()
    env = silp.Env(task=a.task, seed=0)
    for n in (int(x) for x in a.samples.split(",")):
        none = []
        for ep in range(a.episodes):
            obs = env.reset(silp.split_seed(a.eval_seed, ep))
            found = any(
                silp.prm_plan(obs[:3], obs[6:12], obs[12:15], samples=n, seed=s)["outcome"] == "found" for s in range(a.seeds)
            )
            if not found:
                none.append(ep)
        print(json.dumps({
            "task": a.task, "episodes": a.episodes, "samples": n, "prm_seeds": a.seeds,
            "no_path_episodes": none, "ceiling_success_rate": 1 - len(none) / a.episodes,
        }))
    if a.actors:
        fails = {path: failed_episodes(path, env, a.eval_seed, a.episodes) for path in a.actors}
        for path, f in fails.items():
            print(json.dumps({"actor": path, "failed_episodes": f, "success_rate": 1 - len(f) / a.episodes}))
        print(json.dumps({"failed_by_every_actor": sorted(set.intersection(*(set(f) for f in fails.values())))}))


if __name__ == "__main__":
    main()
