"""Why a trained policy stalls near the goal: what its critic thinks of the actions that
would reach it.

For each episode of the fixed evaluation set, the deterministic policy runs until it is
"stalled": after step 60 and between 5 and 12 cm from the goal. There the script samples
actions uniformly, finds with the env's own f_s and collision check which of them land
inside the success radius without a collision (their true Q is exactly +1: a terminal
step), and compares the critic's min(Q1, Q2) at those actions with its value at the
policy's action.

Usage: python benches/stall_probe.py RUN_DIR [--episodes 100] [--samples 400]
(RUN_DIR holds config.json and checkpoint.pt.) Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

import silp
from trainer import checkpoint as ckpt_io


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("run", type=Path)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--samples", type=int, default=400)
    a = p.parse_args()
    torch.set_num_threads(1)
    cfg, agent = ckpt_io.load_agent(a.run)
    env = silp.Env(task=cfg.task, seed=0, max_steps=cfg.max_steps, success_radius=cfg.success_radius)
    robot, rng = env.robot, np.random.default_rng(0)
    acts = rng.uniform(-1.0, 1.0, (a.samples, 3))
    rows = []
    for ep in range(a.episodes):
        o = env.reset(silp.split_seed(cfg.eval_seed, ep))
        for t in range(cfg.max_steps):
            with torch.no_grad():
                obs = agent.norm(torch.as_tensor(o, dtype=torch.float32)[None])
                pi = agent.actor(obs)[0].numpy().astype(np.float64)
            d = float(np.linalg.norm(o[3:6] - o[12:15]))
            if t > 60 and 0.05 < d < 0.12:
                nxt = np.array([robot.f_s(o, x) for x in acts])
                reach = np.linalg.norm(nxt[:, 3:6] - o[12:15], axis=1) < cfg.success_radius
                reach &= ~np.array([env.collides(s[:3]) for s in nxt])
                with torch.no_grad():
                    q = agent.q_min(agent.critics, obs.expand(len(acts), -1), torch.as_tensor(acts, dtype=torch.float32)).numpy()
                    q_pi = agent.q_min(agent.critics, obs, torch.as_tensor(pi, dtype=torch.float32)[None]).item()
                rows.append({
                    "distance": d, "pi_max_abs": float(np.abs(pi).max()), "q_pi": q_pi,
                    "q_reaching": float(q[reach].mean()) if reach.any() else float("nan"),
                    "reaching_fraction": float(reach.mean()),
                })
                break
            o, _, term, trunc, *_ = env.step(pi)
            if term or trunc:
                break
    med = lambda k: float(np.nanmedian([r[k] for r in rows])) if rows else float("nan")  # noqa: E731
    can = [r for r in rows if r["reaching_fraction"] > 0]
    print(json.dumps({
        "run": str(a.run), "episodes": a.episodes, "stalled": len(rows), "stalled_with_a_reaching_action": len(can),
        "median_distance": med("distance"), "median_pi_max_abs": med("pi_max_abs"),
        "median_q_pi": med("q_pi"), "median_q_reaching": med("q_reaching"),
        "fraction_critic_prefers_reaching": float(np.mean([r["q_reaching"] > r["q_pi"] for r in can])) if can else float("nan"),
    }))


if __name__ == "__main__":
    main()
