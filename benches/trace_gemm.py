"""Where the hand-written SAC update's matrix products spend their time, per backend:
every ``Gemm.mm`` / ``Gemm.linear`` call of ``Agent.update`` timed in place (the operands'
cache state is the update's own), grouped by call, shape and operand layout.

Usage: python benches/trace_gemm.py [--hidden 512 256 64] [--method baseline] [--n 100] [--warmup 30]
Prints one line per (call, m x k x n, layout) with its calls and milliseconds per update
on torch's BLAS and on numpy's OpenBLAS (trainer/gemm.py), largest first, then one JSON
line with the totals. ``rows-split``: the products of the actor loss's per-critic row
split, whose row count varies from update to update, summed. Layout: C contiguous, T
transposed (column-major). Products with a side below ``gemm.MIN_SIDE`` stay in torch on
both backends; their rows show it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from bench_updates import update_step  # noqa: E402

from trainer.agent import Agent  # noqa: E402
from trainer.config import TrainConfig  # noqa: E402


def layout(t: torch.Tensor) -> str:
    return "C" if t.is_contiguous() else "T" if t.dim() == 2 and t.stride(0) == 1 else "X"


def trace(hidden: tuple[int, ...], method: str, backend: str, n: int, warmup: int = 30) -> tuple[dict[str, float], dict[str, float], float]:
    """(ms per update, calls per update) per product key, and ms per whole update."""
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    cfg = TrainConfig.of(hidden=hidden, method=method, gemm=backend, update_impl="manual")
    agent = Agent(cfg, torch.device("cpu"))
    assert agent.manual is not None
    g = agent.manual.gemm
    spent: dict[str, float] = defaultdict(float)
    calls: dict[str, int] = defaultdict(int)
    mm, linear = g.mm, g.linear

    def timed_mm(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        t = time.perf_counter()
        out = mm(a, b)
        key = f"mm {a.shape[0]}x{a.shape[1]}x{b.shape[1]} {layout(a)}{layout(b)}"
        spent[key] += time.perf_counter() - t
        calls[key] += 1
        return out

    def timed_linear(x: torch.Tensor, w: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
        t = time.perf_counter()
        out = linear(x, w, bias)
        key = f"linear {x.shape[0]}x{x.shape[1]}x{w.shape[0]} {layout(x)}T"
        spent[key] += time.perf_counter() - t
        calls[key] += 1
        return out

    g.mm, g.linear = timed_mm, timed_linear  # type: ignore[method-assign]
    step = update_step(agent, rng)
    for _ in range(warmup):
        step()
    spent.clear()
    calls.clear()
    t0 = time.perf_counter()
    for _ in range(n):
        step()
    total = (time.perf_counter() - t0) / n
    return {k: 1e3 * v / n for k, v in spent.items()}, {k: v / n for k, v in calls.items()}, 1e3 * total


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--hidden", type=int, nargs="+", default=[512, 256, 64])
    p.add_argument("--method", default="baseline", choices=["baseline", "silp"])
    p.add_argument("--n", type=int, default=100, help="traced updates")
    p.add_argument("--warmup", type=int, default=30, help="untraced updates first")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    hidden = tuple(args.hidden)
    res = {b: trace(hidden, args.method, b, args.n, args.warmup) for b in ("torch", "openblas")}
    def fold(k: str, per_update: float) -> str:
        """Products seen less than once per update have a side that varies (each critic's rows
        of the actor loss): one ``rows-split`` line per call and layout."""
        op, shape, lay = k.split()
        return f"{op} {'rows-split' if per_update < 0.5 else shape} {lay}"

    ms: dict[str, dict[str, float]] = {b: defaultdict(float) for b in res}
    calls: dict[str, float] = defaultdict(float)
    for b, (spent, cnt, _) in res.items():
        for k, v in spent.items():
            ms[b][fold(k, cnt[k])] += v
            if b == "torch":
                calls[fold(k, cnt[k])] += cnt[k]
    keys = sorted(ms["torch"], key=lambda k: -ms["torch"][k])
    print(f"{'product':36s} {'calls':>6s} {'torch ms':>9s} {'openblas ms':>12s}")
    for k in keys:
        print(f"{k:36s} {calls[k]:6.1f} {ms['torch'][k]:9.3f} {ms['openblas'].get(k, 0.0):12.3f}")
    print(json.dumps({
        "hidden": list(hidden), "method": args.method,
        "products_ms": {b: round(sum(ms[b].values()), 2) for b in ms}, "update_ms": {b: round(res[b][2], 2) for b in res},
    }))


if __name__ == "__main__":
    main()
