"""What a hand-written update costs besides its matrix products: the same update (replay
sampling, the manual SAC step, Polyak and averages included, as ``bench_updates.py`` times
it) once as it is and once with every product of ``trainer/gemm.py`` replaced by a cached
output of the right shape (no arithmetic, no allocation), in alternating blocks in one
process, one thread.

The difference is what the products take in place; the second figure is the floor any
faster BLAS leaves: the elementwise work, the bias sums, the optimiser steps, the sampling
and the per-op overhead. Results of the free-product update are garbage (its numbers are
not a training run); only its time means something.

Usage: python benches/bench_update_overhead.py [--only sac-256,sac-paper] [--methods baseline,silp] [--block 40] [--pairs 8]
Prints one JSON line per (network, method): median ms per update of each, over the pairs.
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
from bench_updates import update_step  # noqa: E402

from trainer.agent import Agent  # noqa: E402
from trainer.config import TrainConfig  # noqa: E402
from trainer.gemm import Gemm  # noqa: E402

NETWORKS = {"sac-256": (256, 256), "sac-paper": (512, 256, 64)}


class FreeProducts(Gemm):
    """``mm`` and ``linear`` that return a cached tensor of the product's shape."""

    def __init__(self) -> None:
        super().__init__("torch")
        self.cache: dict[tuple[int, int], torch.Tensor] = {}

    def out(self, m: int, n: int) -> torch.Tensor:
        if (m, n) not in self.cache:
            self.cache[(m, n)] = 0.01 * torch.randn(m, n)
        return self.cache[(m, n)]

    def mm(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return self.out(a.shape[0], b.shape[1])

    def linear(self, x: torch.Tensor, w: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
        return self.out(x.shape[0], w.shape[0])


def stepper(hidden: tuple[int, ...], method: str, free: bool):
    torch.manual_seed(0)
    cfg = TrainConfig.of(algo="sac", hidden=hidden, method=method, matmul_precision="fp32", update_impl="manual", gemm="torch")
    agent = Agent(cfg, torch.device("cpu"))
    if agent.manual is None:
        raise SystemExit("the manual SAC update does not cover this configuration")
    step = update_step(agent, np.random.default_rng(0))
    for _ in range(30):
        step()
    if free:
        agent.manual.gemm = FreeProducts()
    for _ in range(10):
        step()
    return step


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", default="sac-256,sac-paper", help=f"networks, of {', '.join(NETWORKS)}")
    p.add_argument("--methods", default="baseline,silp")
    p.add_argument("--block", type=int, default=40, help="updates per timed block")
    p.add_argument("--pairs", type=int, default=8, help="alternating (real, free) block pairs")
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    for net in a.only.split(","):
        if net not in NETWORKS:
            raise SystemExit(f"unknown network {net!r}; valid: {', '.join(NETWORKS)}")
        for method in a.methods.split(","):
            steps = {free: stepper(NETWORKS[net], method, free) for free in (False, True)}
            ms: dict[bool, list[float]] = {False: [], True: []}
            for _ in range(a.pairs):
                for free, step in steps.items():
                    t0 = time.perf_counter()
                    for _ in range(a.block):
                        step()
                    ms[free].append(1000 * (time.perf_counter() - t0) / a.block)
            real, floor = float(np.median(ms[False])), float(np.median(ms[True]))
            print(json.dumps({"network": net, "hidden": list(NETWORKS[net]), "method": method, "update_ms": round(real, 2),
                              "without_products_ms": round(floor, 2), "products_ms": round(real - floor, 2),
                              "pairs": a.pairs, "block": a.block}), flush=True)


if __name__ == "__main__":
    main()
