"""How often a run's final policies reach the goal *without a collision on the way* (clean
success), beside the paper's success: the final actor and each actor average of the run's
last checkpoint, and the exported ``actor.safetensors`` (the validation-selected policy
where the run had a validation set), each on one shared set of episodes (by default the
trainer's 1000-episode test set, ``--test-episodes 1000``, seed 2021), built once.

For runs from before the ``clean_success_rate`` column existed , whose
``metrics.csv`` holds the success and collision rates but not their joint.

Usage: python benches/clean_success.py RUN_DIR [RUN_DIR ...] [--episodes 1000] [--seed 2021] [--out FILE.jsonl]
Prints (and with ``--out`` appends) one JSON line per policy: success, clean success and
collision rate (episodes with a collision); then the mean over the runs per policy.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from trainer import checkpoint as ckpt_io
from trainer.evaluate import Evaluator
from trainer.logs import policy_name


def run_set_parser(doc: str) -> argparse.ArgumentParser:
    """The options of a script that plays the final policies of several runs on one shared
    episode set: the run folders, ``--episodes``, ``--seed`` (the trainer's test set by
    default) and ``--out``."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("runs", type=Path, nargs="+")
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--seed", type=int, default=2021)
    p.add_argument("--out", type=Path, default=None)
    return p


def final_policies(cfg, agent) -> list[tuple[str, torch.nn.Module]]:
    """The final actor and each actor average of a run's last checkpoint, by policy name."""
    return [("actor", agent.export_actor())] + [
        (policy_name(f"eval_ema{r}/"), agent.export_actor(e)) for r, e in zip(cfg.actor_ema, agent.actor_emas)
    ]


def episode_set_key(cfg) -> tuple:
    """What decides the episodes a run's evaluation plays, besides their number and seed."""
    return (cfg.env_task, cfg.max_steps, cfg.eval_radius, cfg.eval_reachable_only, *cfg.step_kwargs().values())


def episode_set(cfg, episodes: int, seed: int) -> Evaluator:
    """``episodes`` episodes of seed ``seed`` as the run of ``cfg`` evaluates them."""
    return Evaluator(cfg.env_task, episodes, seed, cfg.max_steps, cfg.eval_radius, cfg.eval_reachable_only, **cfg.step_kwargs())


def main() -> None:
    a = run_set_parser(__doc__).parse_args()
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


if __name__ == "__main__":
    main()
