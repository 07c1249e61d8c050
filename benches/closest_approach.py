"""How close an exported actor gets to the goal on the fixed evaluation set.

Usage: python benches/closest_approach.py ACTOR.safetensors [--task 2] [--episodes 100] [--seed 12345]
Prints the success rate and quantiles of each episode's closest TCP-goal distance.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

import silp
from trainer.checkpoint import load_actor
from trainer.rollout import run_episodes


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("actor")
    p.add_argument("--task", type=int, default=2)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=12345)
    a = p.parse_args()
    torch.set_num_threads(1)
    actor = load_actor(a.actor)

    def pol(o: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return actor(torch.as_tensor(o, dtype=torch.float32)).numpy().astype(np.float64)

    e = run_episodes(silp.VecEnv(task=a.task, num_envs=a.episodes, seed=a.seed), a.seed, pol)
    d = np.array([
        np.linalg.norm(e.visited[: e.length[i] + 1, i, 3:6] - e.visited[0, i, 12:15], axis=1).min() for i in range(a.episodes)
    ])
    print(json.dumps({
        "success_rate": float(e.success.mean()),
        "closest_m_quantiles_10_25_50_75_90": [round(float(x), 3) for x in np.quantile(d, [0.1, 0.25, 0.5, 0.75, 0.9])],
        "within_0.10": float((d < 0.10).mean()), "within_0.15": float((d < 0.15).mean()),
    }))


if __name__ == "__main__":
    main()
