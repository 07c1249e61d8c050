"""Cost of building the reachable evaluation set: ``reachable_draws(task, episodes, seed)``
(the PRM ladder of trainer/evaluate.py on draws in seed order until ``episodes`` are kept),
cold, a few times per task.

Usage: python benches/bench_reachable.py [--tasks 1,2,3] [--episodes 100] [--reps 3]
Prints one JSON line per task: draws kept, draws skipped, wall times and their median.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from trainer.evaluate import reachable_draws


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--tasks", default="1,2,3")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--reps", type=int, default=3)
    a = p.parse_args(argv)
    for task in (int(t) for t in a.tasks.split(",")):
        times = []
        for _ in range(a.reps):
            reachable_draws.cache_clear()
            t0 = time.perf_counter()
            kept, skipped = reachable_draws(task, a.episodes, a.seed)
            times.append(time.perf_counter() - t0)
        print(json.dumps({"task": task, "kept": len(kept), "skipped": list(skipped), "wall_s": [round(t, 3) for t in times],
                          "median_s": round(statistics.median(times), 3)}), flush=True)


if __name__ == "__main__":
    main()
