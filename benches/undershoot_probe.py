"""Does a trained policy undershoot the goal? Runs the fixed evaluation episodes with the
goal the policy sees moved k times as far from the end effector (same direction), for
several k, and prints the success rate against the real goal for each.

A policy whose failures are stalls just outside the success ball succeeds more often for
k > 1 (the 64 % SAC-SILP Task 2 policy of results/goal-delta/task2_sac_silp_gd_s1 reached 76 %
at k = 1.5). A diagnostic only: the trainer never does this.

Usage: python benches/undershoot_probe.py RUN_DIR [--episodes 100] [--k 1,1.5,2,3]
(RUN_DIR holds config.json and actor.safetensors.) Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

import silp
from trainer.checkpoint import load_actor
from trainer.config import TrainConfig


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("run", type=Path)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--k", default="1,1.5,2,3")
    a = p.parse_args()
    torch.set_num_threads(1)
    cfg = TrainConfig.from_json((a.run / "config.json").read_text())
    actor = load_actor(a.run / "actor.safetensors")
    env = silp.Env(task=cfg.task, seed=0, max_steps=cfg.max_steps, success_radius=cfg.success_radius)
    out = {"run": str(a.run), "episodes": a.episodes}
    for k in (float(x) for x in a.k.split(",")):
        success = 0
        for ep in range(a.episodes):
            o = env.reset(silp.split_seed(cfg.eval_seed, ep))
            for _ in range(cfg.max_steps):
                seen = o.copy()
                seen[12:15] = o[3:6] + k * (o[12:15] - o[3:6])
                with torch.no_grad():
                    act = actor(torch.as_tensor(seen, dtype=torch.float32)).numpy().astype(np.float64)
                o, _, term, trunc, *_ = env.step(act)
                if term or trunc:
                    success += int(term)
                    break
        out[f"success_k{k:g}"] = success / a.episodes
    print(json.dumps(out))


if __name__ == "__main__":
    main()
