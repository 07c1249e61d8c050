"""Gradient-update throughput of the trainer, one torch thread, batch 256, updates drawn
from a filled replay buffer exactly as the training loop does (sampling included).

Compare with Stable-Baselines3 on the same machine and core:
    python shared/anchors/bench_sb3.py sac 1 --warm 1200 --window 2000              (SAC [256,256])
    python shared/anchors/bench_sb3.py ddpg 1 --arch 400,300 --warm 1200 --window 2000

Usage: python benches/bench_updates.py [--n 600] [--reps 3] [--precisions fp32,bf16] [--only sac-256] [--compile]
       [--impls auto,autograd] [--gemms torch,openblas] [--warmup 50]
Prints one JSON line per (algo, hidden, method, matmul precision, update_impl). ``--compile``
runs every network through ``torch.compile`` (inductor; forward and backward graphs) first.
``--impls``: ``update_impl`` values (auto: the manual SAC update, trainer/manual_sac.py,
where it applies; autograd: the autograd one). ``--gemms``: ``gemm`` values for the
manual updates (trainer/gemm.py: torch's MKL or numpy's OpenBLAS).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import numpy as np
import torch

from trainer.agent import Agent
from trainer.config import TrainConfig
from trainer.replay import Batch, ReplayBuffer


def filled(n: int, rng: np.random.Generator) -> ReplayBuffer:
    b = ReplayBuffer(n)
    b.add_episode(rng.normal(size=(n, 15)), rng.uniform(-1, 1, (n, 3)), -rng.random(n), rng.normal(size=(n, 15)), np.zeros(n))
    return b


def update_step(agent: Agent, rng: np.random.Generator) -> Callable[[], None]:
    """One update of ``agent`` on a batch drawn from random-filled buffers: 224 rows from an
    interaction buffer and 32 from a demo buffer for SILP (the batch mix), 256 otherwise."""
    cfg = agent.cfg
    buf, demos = filled(100_000, rng), filled(10_000, rng)
    n_demo = cfg.method.demo_batch if cfg.method.name == "silp" else 0

    def step() -> None:
        b = buf.sample(rng, cfg.algo.batch_size - n_demo)
        if n_demo:
            b = Batch.cat(b, demos.sample(rng, n_demo))
        agent.update(b, n_demo)

    return step


def run(
    algo: str, hidden: tuple[int, ...], method: str, n: int, reps: int, precision: str, compile: bool = False, impl: str = "auto",
    gemm: str = "auto", warmup: int = 50,
) -> dict:
    torch.set_num_threads(1)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    cfg = TrainConfig.of(algo=algo, hidden=hidden, method=method, matmul_precision=precision, update_impl=impl, gemm=gemm)
    agent = Agent(cfg, torch.device("cpu"))
    if compile:
        for net in [agent.actor, *agent.critics, *agent.critics_target, *([agent.actor_target] if agent.actor_target else [])]:
            net.compile(dynamic=False)
    step = update_step(agent, rng)
    for _ in range(warmup):
        step()
    rates, cpu = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(n):
            step()
        rates.append(n / (time.perf_counter() - t0))
        cpu.append(n / (time.process_time() - c0))
    return {
        "algo": algo, "hidden": list(hidden), "method": method, "precision": precision, "compiled": compile, "update_impl": "manual" if cfg.manual_update else "autograd",
        "gemm": agent.manual.gemm.backend if agent.manual is not None else "torch", "updates_per_s": float(np.median(rates)),
        "updates_per_cpu_s": float(np.median(cpu)), "reps": rates,
    }


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=600)
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--precisions", default="fp32", help="comma list of fp32, bf16 (silp-train --matmul-precision)")
    p.add_argument("--compile", action="store_true", help="torch.compile every network first")
    p.add_argument("--impls", default="auto", help="comma list of silp-train --update-impl values: auto, manual, autograd")
    p.add_argument("--gemms", default="auto", help="comma list of silp-train --gemm values: auto, torch, openblas (manual updates only)")
    p.add_argument("--only", default="", help="comma list of algo-net keys, e.g. sac-256,sac-paper (default: all)")
    p.add_argument("--warmup", type=int, default=50, help="untimed updates first")
    a = p.parse_args(argv)
    nets = {"sac-256": ("sac", (256, 256)), "ddpg-400": ("ddpg", (400, 300)), "sac-paper": ("sac", (512, 256, 64)), "ddpg-paper": ("ddpg", (512, 256, 64))}
    keys = a.only.split(",") if a.only else list(nets)
    for key in keys:
        if key not in nets:
            raise SystemExit(f"unknown --only key {key!r}; valid: {', '.join(nets)}")
    for key in keys:
        algo, hidden = nets[key]
        for method in ("baseline", "silp"):
            for precision in a.precisions.split(","):
                for impl in a.impls.split(","):
                    for gemm in a.gemms.split(",") if impl != "autograd" else ["auto"]:
                        print(json.dumps(run(algo, hidden, method, a.n, a.reps, precision, a.compile, impl, gemm, a.warmup)), flush=True)


if __name__ == "__main__":
    main()
