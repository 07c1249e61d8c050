"""``silp-train diagnose clean-success``: how often a run's final policies reach the goal
*without a collision on the way*.

Clean success, beside the paper's success, of the final actor and each actor average of
the run's last checkpoint, and of the exported ``actor.safetensors`` (the
validation-selected policy where the run had a validation set), each on one shared set of
episodes (by default the trainer's 1000-episode test set, ``--test-episodes 1000``, seed
2021), built once.

For runs from before the ``clean_success_rate`` column existed, whose ``metrics.csv``
holds the success and collision rates but not their joint.

Usage: silp-train diagnose clean-success RUN_DIR [RUN_DIR ...] [--episodes 1000] [--seed 2021] [--out FILE.jsonl]
Prints (and with ``--out`` appends) one JSON line per policy: success, clean success and
collision rate (episodes with a collision); then the mean over the runs per policy.
"""

from __future__ import annotations

import json

import numpy as np
import torch

from trainer import checkpoint as ckpt_io
from trainer.diagnostics.run_set import episode_set, episode_set_key, final_policies, run_set_parser
from trainer.evaluate import Evaluator


def main(argv: list[str] | None = None) -> int:
    a = run_set_parser("clean-success", __doc__).parse_args(argv)
    torch.set_num_threads(1)
    evaluators: dict[tuple, Evaluator] = {}
    by_policy: dict[str, list[dict]] = {}
    for run in a.runs:
        cfg, agent = ckpt_io.load_agent(run)
        key = episode_set_key(cfg)
        if key not in evaluators:
            evaluators[key] = episode_set(cfg, a.episodes, a.seed)
        ev = evaluators[key]
        policies = final_policies(cfg, agent) + [("exported", ckpt_io.load_actor(run / "actor.safetensors"))]
        for name, actor in policies:
            res = ev(ckpt_io.actor_policy(actor))
            line = {"run": str(run), "policy": name, "episodes": len(ev.draws), "seed": a.seed,
                    **{k: round(res["eval/" + k], 4) for k in ("success_rate", "clean_success_rate", "collision_rate")}}
            by_policy.setdefault(name, []).append(line)
            print(json.dumps(line), flush=True)
            if a.out is not None:
                with a.out.open("a") as f:
                    f.write(json.dumps(line) + "\n")
    for name, lines in by_policy.items():
        mean = {k: round(float(np.mean([x[k] for x in lines])), 4) for k in ("success_rate", "clean_success_rate", "collision_rate")}
        print(json.dumps({"policy": name, "runs": len(lines), **mean}))
    return 0
