"""Where one SAC update's time goes: torch.profiler over 100 updates of the trainer's
``Agent.update`` (batch 256, one thread), SB3's network by default.

Usage: python benches/profile_update.py [--hidden 256 256] [--precision fp32] [--method baseline] [--impl auto]
       [--gemm torch] [--n 100] [--warmup 50]
Prints the top ops by self CPU time, then one JSON line: the share of the matrix products
(aten::mm, aten::addmm) in the profiled time, their floating-point operations per update
(the profiler's count) and the op calls per update. The GEMMs are the work a faster update
cannot avoid; the rest is per-op overhead. Products that ``--gemm openblas`` hands to numpy
(trainer/gemm.py) are invisible to the profiler: pass ``--gemm torch`` to see them all.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch
from torch.profiler import ProfilerActivity, profile

sys.path.insert(0, str(Path(__file__).parent))
from bench_updates import filled  # noqa: E402

from trainer.agent import Agent  # noqa: E402
from trainer.config import TrainConfig  # noqa: E402
from trainer.replay import Batch  # noqa: E402


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--hidden", type=int, nargs="+", default=[256, 256])
    p.add_argument("--precision", default="fp32")
    p.add_argument("--method", default="baseline", choices=["baseline", "silp"])
    p.add_argument("--n", type=int, default=100, help="profiled updates")
    p.add_argument("--warmup", type=int, default=50, help="unprofiled updates first")
    p.add_argument("--impl", default="auto", choices=["auto", "manual", "autograd"], help="silp-train --update-impl")
    p.add_argument("--gemm", default=None, choices=["auto", "torch", "openblas"], help="silp-train --gemm (default: the config's)")
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    # --gemm only when given, so that the script also profiles trainers from before the setting
    extra = {} if a.gemm is None else {"gemm": a.gemm}
    cfg = TrainConfig.of(algo="sac", hidden=tuple(a.hidden), method=a.method, matmul_precision=a.precision, update_impl=a.impl, **extra)
    agent = Agent(cfg, torch.device("cpu"))
    buf, demos = filled(100_000, rng), filled(10_000, rng)
    n_demo = cfg.method.demo_batch if a.method == "silp" else 0

    def batch() -> Batch:
        b = buf.sample(rng, cfg.algo.batch_size - n_demo)
        return Batch.cat(b, demos.sample(rng, n_demo)) if n_demo else b

    for _ in range(a.warmup):
        agent.update(batch(), n_demo)
    batches = [batch() for _ in range(a.n)]
    with profile(activities=[ProfilerActivity.CPU], with_flops=True) as prof:
        for b in batches:
            agent.update(b, n_demo)
    ka = prof.key_averages()
    print(ka.table(sort_by="self_cpu_time_total", row_limit=15))
    total = sum(e.self_cpu_time_total for e in ka)
    gemm = sum(e.self_cpu_time_total for e in ka if e.key in ("aten::mm", "aten::addmm"))
    calls = sum(e.count for e in ka if e.key.startswith("aten::"))
    gemms = sum(e.count for e in ka if e.key in ("aten::mm", "aten::addmm"))
    print(json.dumps({"hidden": a.hidden, "precision": a.precision, "method": a.method, "update_impl": "manual" if cfg.manual_update else "autograd",
                      "gemm_share": round(gemm / total, 3),
                      "gemm_gflop_per_update": round(sum(e.flops for e in ka if e.key in ("aten::mm", "aten::addmm")) / a.n / 1e9, 4),
                      "gemms_per_update": gemms / a.n, "aten_calls_per_update": calls / a.n,
                      "profiled_ms_per_update": round(total / 1000 / a.n, 2)}))


if __name__ == "__main__":
    main()
