"""The float32 products of an update on torch's BLAS (MKL in the x86 wheels) and on numpy's
(OpenBLAS), one thread, at the shapes of the paper's networks and SB3's at batch 256
(trainer/gemm.py).

Usage: python benches/bench_gemm.py [--n 300] [--reps 7]
Prints one JSON line per shape (m x k x n): the median time per product of each backend,
its GFLOP/s and the ratio. Each backend cycles through 8 operand pairs, so that like an
update's products they do not start from a warm cache.
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from trainer.gemm import Gemm

SHAPES = [(256, 256, 256), (320, 256, 256), (512, 256, 256), (256, 512, 256), (256, 256, 512), (256, 256, 64), (256, 64, 256)]
"""Hidden-layer products: forward (rows x in x out), weight gradient (out x rows x in) and
input gradient (rows x out x in) of the 512-256-64 and 256-256 networks; 320 and 512 rows
are the actor-loss pass with demos and the actor's pass over [s'; s]."""


def median_time(f, n: int, reps: int) -> float:
    for _ in range(20):
        f()
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        for _ in range(n):
            f()
        ts.append((time.perf_counter() - t) / n)
    return sorted(ts)[len(ts) // 2]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=300)
    p.add_argument("--reps", type=int, default=7)
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    backends = {"torch": Gemm("torch"), "openblas": Gemm("openblas", threads=1)}
    for m, k, n in SHAPES:
        g = torch.Generator().manual_seed(m + k + n)
        pairs = [(torch.randn(m, k, generator=g), torch.randn(k, n, generator=g)) for _ in range(8)]
        row: dict = {"shape": [m, k, n]}
        for name, gemm in backends.items():
            i = [0]

            def f(gemm=gemm, i=i) -> torch.Tensor:
                i[0] = (i[0] + 1) % len(pairs)
                return gemm.mm(*pairs[i[0]])

            t = median_time(f, a.n, a.reps)
            row[f"{name}_us"] = round(t * 1e6, 1)
            row[f"{name}_gflops"] = round(2 * m * k * n / t / 1e9, 1)
        row["ratio"] = round(row["torch_us"] / row["openblas_us"], 3)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
