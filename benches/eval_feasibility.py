"""Which episodes of the fixed evaluation set have a path at all: the PRM baseline
(silp.prm_plan: roadmap over the three active joints within their limits, edges checked
every 0.02 rad) with many samples and several seeds, from the episode's start
configuration to its goal. An episode where none of them finds a path is, as far as a
planner can tell, unsolvable within the joint limits; it caps every policy's success.

Usage: python benches/eval_feasibility.py [--task 2] [--episodes 100] [--samples 2000,8000] [--seeds 2]
Prints one JSON line per sample count.
"""

from __future__ import annotations

import argparse
import json

import silp


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--task", type=int, default=2)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--eval-seed", type=int, default=12345)
    p.add_argument("--samples", default="2000,8000")
    p.add_argument("--seeds", type=int, default=2)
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


if __name__ == "__main__":
    main()
