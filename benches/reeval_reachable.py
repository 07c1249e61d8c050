"""Final success of finished runs on both evaluation sets: the first 100 draws (every run
before the reachable set, 2026-12-15) and the first 100 reachable draws
(``eval_reachable_only``, the default since). Each run's exported actor
(``actor.safetensors``, the policy after its last epoch) is evaluated deterministically on
the run's own task; the full-set figure must equal the last row of its ``metrics.csv``
(printed beside it as a check).

Usage: python benches/reeval_reachable.py RUNS_DIR [RUNS_DIR ...] [--episodes 100]
Prints one JSON line per run, then a Markdown table grouped by (task, algo, method).
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

from trainer.checkpoint import actor_policy, load_actor
from trainer.evaluate import Evaluator


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("roots", nargs="+", type=Path)
    p.add_argument("--episodes", type=int, default=100)
    a = p.parse_args()
    torch.set_num_threads(1)
    evaluators: dict[tuple, Evaluator] = {}
    groups: dict[tuple, list[tuple[float, float]]] = defaultdict(list)
    for root in a.roots:
        for actor_path in sorted(root.rglob("actor.safetensors")):
            run = actor_path.parent
            cfg = json.loads((run / "config.json").read_text())
            with (run / "metrics.csv").open() as f:
                last = list(csv.DictReader(f))[-1]
            actor = load_actor(actor_path)

            pol = actor_policy(actor)
            res = {}
            for reach in (False, True):
                key = (cfg["task"], a.episodes, cfg["eval_seed"], cfg["max_steps"], cfg["success_radius"], reach)
                if key not in evaluators:
                    evaluators[key] = Evaluator(*key[:5], reachable_only=reach)
                res[reach] = evaluators[key](pol)["eval/success_rate"]
            row = {
                "run": str(run), "task": cfg["task"], "algo": cfg["algo"], "method": cfg["method"], "seed": cfg["seed"],
                "epoch": int(last["epoch"]), "metrics_last_success": float(last["eval/success_rate"]),
                "eval_reachable_only_in_run": cfg.get("eval_reachable_only", False),
                "success_all_draws": res[False], "success_reachable": res[True],
            }
            print(json.dumps(row), flush=True)
            groups[(cfg["task"], cfg["algo"], cfg["method"])].append((res[False], res[True]))
    print("\n| task | method | seeds | final success, first 100 draws (%) | final success, 100 reachable draws (%) |")
    print("|---|---|---:|---:|---:|")
    for (task, algo, method), v in sorted(groups.items()):
        x = 100 * np.array(v)
        sd = lambda c: f" ± {x[:, c].std():.1f}" if len(x) > 1 else ""  # noqa: E731
        print(f"| {task} | {algo.upper()}-{method} | {len(x)} | {x[:, 0].mean():.1f}{sd(0)} | {x[:, 1].mean():.1f}{sd(1)} |")


if __name__ == "__main__":
    main()
