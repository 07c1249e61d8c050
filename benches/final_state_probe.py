"""Where a trained policy ends when it fails, and what its critic thinks there.

For each failed episode of the fixed evaluation set (deterministic policy), at the final
state: the distance to the goal, the critic's min(Q1, Q2) at the policy's action, at the
zero action and at the resolved-rate step ``a = J^+ (g - ee) / 0.125`` (benches/
greedy_reach.py), and the true discounted returns (env rewards, gamma from the run) of
following the policy and of following the resolved-rate controller from that state for
``--horizon`` steps (collisions cost -10 and the env's random recovery, as in training).

Usage: python benches/final_state_probe.py RUN_DIR [--episodes 100] [--horizon 100]
(RUN_DIR holds config.json and checkpoint.pt.) Prints one JSON line per failed episode.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Callable

import numpy as np
import torch

import silp
from greedy_reach import greedy_action
from trainer import checkpoint as ckpt_io


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("run", type=Path)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--horizon", type=int, default=100)
    a = p.parse_args()
    torch.set_num_threads(1)
    cfg, agent = ckpt_io.load_agent(a.run)
    env = silp.Env(task=cfg.task, seed=0, max_steps=cfg.max_steps, success_radius=cfg.success_radius)

    def pi(o: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return agent.actor(agent.norm(torch.as_tensor(o, dtype=torch.float32)[None]))[0].numpy().astype(np.float64)

    def q(o: np.ndarray, act: np.ndarray) -> float:
        with torch.no_grad():
            obs = agent.norm(torch.as_tensor(o, dtype=torch.float32)[None])
            return agent.q_min(agent.critics, obs, torch.as_tensor(act, dtype=torch.float32)[None]).item()

    def ret(o0: np.ndarray, ctrl: Callable[[np.ndarray], np.ndarray]) -> tuple[float, bool]:
        o = env.reset_to(o0[:3], o0[6:12], o0[12:15])
        g, disc = 0.0, 1.0
        for _ in range(a.horizon):
            o, r, term, *_ = env.step(ctrl(o))
            g += disc * r
            disc *= cfg.gamma
            if term:
                return g, True
        return g, False

    for ep in range(a.episodes):
        o = env.reset(silp.split_seed(cfg.eval_seed, ep))
        while True:
            o, _, term, trunc, *_ = env.step(pi(o))
            if term or trunc:
                break
        if term:
            continue
        greedy = lambda x: greedy_action(env.robot, x)  # noqa: E731
        g_ret, g_ok = ret(o, greedy)
        p_ret, _ = ret(o, pi)
        print(json.dumps({
            "episode": ep, "distance": round(float(np.linalg.norm(o[3:6] - o[12:15])), 4),
            "q_policy": round(q(o, pi(o)), 3), "q_zero": round(q(o, np.zeros(3)), 3), "q_resolved_rate": round(q(o, greedy(o)), 3),
            "return_policy": round(p_ret, 3), "return_resolved_rate": round(g_ret, 3), "resolved_rate_reaches": g_ok,
        }))


if __name__ == "__main__":
    main()
