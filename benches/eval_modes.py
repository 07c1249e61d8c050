"""The fixed evaluation episodes run with the deterministic policy (what training reports)
and with the stochastic SAC policy (actions sampled from the tanh-Gaussian), to see how
much of a policy's failure is a deterministic stall that sampling escapes.

Usage: python benches/eval_modes.py RUN_DIR [--episodes 100] [--seed 0]
(RUN_DIR holds config.json and actor.safetensors of a SAC run.) The episodes are the run's
own evaluation set: its reachable draws where the run used them (``eval_reachable_only``),
else the first draws. Prints one JSON line.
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
from trainer.evaluate import reachable_draws


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("run", type=Path)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0, help="torch seed of the sampled actions")
    a = p.parse_args()
    torch.set_num_threads(1)
    cfg = TrainConfig.from_json((a.run / "config.json").read_text())
    if cfg.algo != "sac":
        raise SystemExit(f"{a.run} is a {cfg.algo} run; only SAC policies are stochastic")
    actor = load_actor(a.run / "actor.safetensors")
    env = silp.Env(task=cfg.task, seed=0, max_steps=cfg.max_steps, success_radius=cfg.success_radius)
    torch.manual_seed(a.seed)
    draws = list(reachable_draws(cfg.task, a.episodes, cfg.eval_seed)[0]) if cfg.eval_reachable_only else list(range(a.episodes))
    out = {"run": str(a.run), "episodes": a.episodes, "reachable_only": cfg.eval_reachable_only}
    for mode in ("deterministic", "stochastic"):
        success = 0
        for ep in draws:
            obs = env.reset(silp.split_seed(cfg.eval_seed, ep))
            while True:
                with torch.no_grad():
                    o = torch.as_tensor(obs, dtype=torch.float32)[None]
                    act = actor.sample(o)[0] if mode == "stochastic" else actor(o)
                obs, _, term, trunc, *_ = env.step(act[0].numpy().astype(np.float64))
                if term or trunc:
                    break
            success += term
        out[f"{mode}_success_rate"] = success / a.episodes
    print(json.dumps(out))


if __name__ == "__main__":
    main()
