"""Single-state policy inference from Python: torch (the anchor a user would otherwise
use, one thread, no_grad) against ``silp.NativePolicy`` (the Rust runtime called from
Python), on the same random actor and the same states; the Rust-only figures come from
``cargo bench -p silp-env --bench control``.

Usage: python benches/bench_policy.py [--n 20000] [--reps 5]
Prints one JSON line per (runtime, hidden) with the median over reps of actions/s.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

import silp
from trainer.checkpoint import export_actor
from trainer.networks import Actor


def rate(fn, states: np.ndarray, n: int) -> float:
    t0 = time.perf_counter()
    for i in range(n):
        fn(states[i % len(states)])
    return n / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    states = silp.VecEnv(2, num_envs=256, seed=1).reset(1).copy()
    for hidden in [(512, 256, 64), (256, 256)]:
        actor = Actor(15, 3, hidden, stochastic=True).eval()
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "actor.safetensors"
            export_actor(actor, path, {"algo": "sac", "hidden": list(hidden)})
            native = silp.NativePolicy(path)

        def torch_act(s: np.ndarray) -> np.ndarray:
            with torch.no_grad():
                return actor(torch.as_tensor(s, dtype=torch.float32)).numpy()

        for name, fn in [("torch", torch_act), ("silp.NativePolicy (from Python)", native.act)]:
            rates = [rate(fn, states, args.n) for _ in range(args.reps)]
            print(json.dumps({"runtime": name, "hidden": list(hidden), "actions_per_s": round(statistics.median(rates)),
                              "us_per_action": round(1e6 / statistics.median(rates), 2), "reps": args.reps}), flush=True)


if __name__ == "__main__":
    main()
