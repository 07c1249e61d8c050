"""Paired A/B of the hand-written update on torch's BLAS and on numpy's OpenBLAS
(``gemm``, trainer/gemm.py): one process, one agent per backend from the same seed,
blocks of updates alternating between them, so that the host's drift (this machine is
shared) falls on both alike. Batch 256, one thread, batches drawn as bench_updates.py does.

Usage: python benches/bench_gemm_ab.py [--only sac-paper,sac-256] [--method silp] [--block 60] [--pairs 15]
Prints one JSON line per network: each backend's median updates/s over its blocks and the
median of the per-pair ratios (openblas / torch).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from bench_updates import filled  # noqa: E402

from trainer.agent import Agent  # noqa: E402
from trainer.config import TrainConfig  # noqa: E402
from trainer.replay import Batch  # noqa: E402

NETS = {"sac-256": ("sac", (256, 256)), "sac-paper": ("sac", (512, 256, 64)), "ddpg-paper": ("ddpg", (512, 256, 64))}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--only", default="sac-paper,sac-256", help=f"comma list of {', '.join(NETS)}")
    p.add_argument("--method", default="silp", choices=["baseline", "silp"])
    p.add_argument("--block", type=int, default=60, help="updates per block")
    p.add_argument("--pairs", type=int, default=15, help="blocks per backend")
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    for key in a.only.split(","):
        if key not in NETS:
            raise SystemExit(f"unknown --only key {key!r}; valid: {', '.join(NETS)}")
        algo, hidden = NETS[key]
        rng = np.random.default_rng(0)
        buf, demos = filled(100_000, rng), filled(10_000, rng)
        agents = {}
        for gemm in ("torch", "openblas"):
            torch.manual_seed(0)
            agents[gemm] = Agent(TrainConfig.of(algo=algo, hidden=hidden, method=a.method, gemm=gemm, update_impl="manual"), torch.device("cpu"))
        n_demo = agents["torch"].cfg.method.demo_batch if a.method == "silp" else 0

        def block(agent: Agent, n: int) -> float:
            bs = [buf.sample(rng, 256 - n_demo) for _ in range(n)]
            if n_demo:
                bs = [Batch.cat(b, demos.sample(rng, n_demo)) for b in bs]
            t = time.perf_counter()
            for b in bs:
                agent.update(b, n_demo)
            return n / (time.perf_counter() - t)

        for agent in agents.values():
            block(agent, 30)  # warm-up (optimiser state, allocator)
        rates: dict[str, list[float]] = {g: [] for g in agents}
        for i in range(a.pairs):
            order = ["torch", "openblas"] if i % 2 == 0 else ["openblas", "torch"]
            for g in order:
                rates[g].append(block(agents[g], a.block))
        ratios = [o / t for o, t in zip(rates["openblas"], rates["torch"])]
        print(json.dumps({
            "net": key, "hidden": list(hidden), "method": a.method, "block": a.block, "pairs": a.pairs,
            "torch_updates_per_s": round(float(np.median(rates["torch"])), 2),
            "openblas_updates_per_s": round(float(np.median(rates["openblas"])), 2),
            "ratio_median": round(float(np.median(ratios)), 3), "ratio_min": round(min(ratios), 3), "ratio_max": round(max(ratios), 3),
        }), flush=True)


if __name__ == "__main__":
    main()
