"""Time of one SAC update per run: a population of R runs updated as one
(trainer/population.py) against the single-run ``Agent`` update, hand-written
(``update_impl="manual"``) and autograd. The paper's networks (512, 256, 64), batch 256,
method baseline, one torch thread.

Each round runs one block of updates of every contender, side by side; the table gives
medians over rounds of the ms an update costs per run, and of the per-round ratio of each
single-run update's time to the population's time per run (> 1: the population is faster).
Batches are drawn before timing; the timed work includes turning them into tensors.

On ``--device cuda`` the hand-written update is left out (it is CPU code's answer to
per-op overhead) and each block ends with a ``torch.cuda.synchronize()``.

Usage: python benches/bench_population.py [--runs 1,2,5,10] [--block 5] [--rounds 5] [--warmup 3] [--device cpu]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import torch

from trainer.agent import Agent
from trainer.config import TrainConfig
from trainer.population import Population, stack_batches
from trainer.replay import Batch

BATCH = 256


def random_batch(rng: np.random.Generator) -> Batch:
    """A batch of the trainer's shapes and ranges (states ~ N(0, 1), rewards in [-1, 0])."""
    n = BATCH
    f = np.float32
    return Batch(rng.normal(size=(n, 15)).astype(f), rng.uniform(-1, 1, (n, 3)).astype(f), -rng.random(n, dtype=f),
                 rng.normal(size=(n, 15)).astype(f), (rng.random(n) < 0.05).astype(f), np.ones(n, f), np.full(n, -np.inf, f))


def agent(seed: int, impl: str, device: torch.device) -> Agent:
    torch.manual_seed(seed)
    return Agent(TrainConfig.of(method="baseline", seed=seed, update_impl=impl, device=device.type), device)


def single_run(impl: str, batches: list[Batch], device: torch.device) -> Callable[[int], object]:
    """Updates ``k`` of one ``Agent``, cycling through ``batches``."""
    a = agent(0, impl, device)
    return lambda k: a.update(batches[k % len(batches)])


def population(runs: int, batches: list[list[Batch]], device: torch.device) -> Callable[[int], object]:
    """Update ``k`` of a population of ``runs`` runs, run i cycling through ``batches[i]``."""
    pop = Population.from_agents([agent(seed, "autograd", device) for seed in range(runs)])
    return lambda k: pop.update(stack_batches([bs[k % len(bs)] for bs in batches[:runs]], device))


def block_ms(update: Callable[[int], object], start: int, n: int, device: torch.device) -> float:
    t0 = time.perf_counter()
    for k in range(start, start + n):
        update(k)
    if device.type == "cuda":
        torch.cuda.synchronize()
    return (time.perf_counter() - t0) * 1e3 / n


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--runs", default="1,2,5,10", help="comma list of population sizes R")
    p.add_argument("--block", type=int, default=5, help="updates per timed block")
    p.add_argument("--rounds", type=int, default=5, help="blocks per contender (one per round)")
    p.add_argument("--warmup", type=int, default=3, help="untimed updates per contender first")
    p.add_argument("--device", default="cpu", help="torch device: cpu or cuda")
    a = p.parse_args(argv)
    device = torch.device(a.device)
    torch.set_num_threads(1)
    sizes = [int(r) for r in a.runs.split(",")]
    rng = np.random.default_rng(0)
    batches = [[random_batch(rng) for _ in range(a.block)] for _ in range(max(sizes))]
    # name -> (update, runs it serves)
    singles = ("single manual", "single autograd") if device.type == "cpu" else ("single autograd",)
    contenders = {name: (single_run(name.split()[1], batches[0], device), 1) for name in singles}
    contenders |= {f"population R={r}": (population(r, batches, device), r) for r in sizes}
    for update, _ in contenders.values():
        for k in range(a.warmup):
            update(k)
    per_run: dict[str, list[float]] = {name: [] for name in contenders}
    for i in range(a.rounds):
        for name, (update, runs) in contenders.items():
            per_run[name].append(block_ms(update, a.warmup + i * a.block, a.block, device) / runs)
    print(f"{a.device}, one torch thread, hidden (512, 256, 64), batch {BATCH}, {a.rounds} rounds of {a.block} updates; medians over rounds")
    print(f"{'contender':<18} {'ms/update/run':>14} {'manual / this':>14} {'autograd / this':>16}")
    for name, times in per_run.items():
        ratios = [f"{statistics.median([s / t for s, t in zip(per_run[single], times)]):.2f}" if single in per_run else "n/a"
                  for single in ("single manual", "single autograd")]
        print(f"{name:<18} {statistics.median(times):>14.2f} {ratios[0]:>14} {ratios[1]:>16}")


if __name__ == "__main__":
    main()
