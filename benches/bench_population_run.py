"""Training time per run and epoch: a population of R runs (``silp-train --seeds``,
trainer/population_trainer.py) against single runs (``Trainer``, the hand-written update
that single runs use by default on the CPU), on the paper's protocol (``--preset paper``, Task 2
SAC-SILP unless told: 10 episodes, SILP's planning and 64 updates of batch 256 an epoch, the
paper's networks, one torch thread), the policy acting after ``--random-epochs`` (1).

Every contender trains ``--epochs`` epochs from scratch in a fresh folder (one evaluation,
at the end, untimed: only the epochs' wall time counts, the ``wall_s`` the runs log), and
the contenders take turns within a round. The table gives medians over rounds of the
seconds an epoch costs per run, and of the per-round ratio single / population per run
(> 1: the population is faster).

Usage: python benches/bench_population_run.py [--runs 1,2,5] [--epochs 10] [--rounds 1]
       [--task 2] [--method silp] [--random-epochs 1] [--device cpu] [--out results.jsonl]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

import torch

from trainer.config import preset_config
from trainer.population_trainer import PopulationTrainer
from trainer.train import Trainer


def seconds_per_run_epoch(runs: int, single: bool, args: argparse.Namespace, folder: Path) -> float:
    """Trains ``runs`` runs (a population, or one ``Trainer`` when ``single``) for
    ``args.epochs`` epochs in ``folder``; returns the wall seconds of an epoch per run."""
    base = preset_config("paper").replace(
        task=args.task, method=args.method, epochs=args.epochs, eval_every=args.epochs, eval_episodes=args.eval_episodes,
        checkpoint_every=args.epochs, random_epochs=args.random_epochs, progress=False, out=folder, device=args.device,
    )
    if single:
        t = Trainer(base.replace(seed=0))
        t.run()
        return t.wall / args.epochs
    pop = PopulationTrainer([base.replace(seed=s) for s in range(runs)])
    pop.run()
    return pop.trainers[0].wall / args.epochs / runs


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--runs", default="1,2,5", help="comma list of population sizes R")
    p.add_argument("--epochs", type=int, default=10, help="epochs each contender trains per round")
    p.add_argument("--rounds", type=int, default=1)
    p.add_argument("--task", type=int, default=2)
    p.add_argument("--method", default="silp")
    p.add_argument("--eval-episodes", type=int, default=10, help="episodes of the one (untimed) evaluation")
    p.add_argument("--random-epochs", type=int, default=1, help="epochs of random actions first (the paper's runs: 50 of 1000)")
    p.add_argument("--device", default="cpu", help="torch device of the networks and updates: cpu or cuda")
    p.add_argument("--out", type=Path, default=None, help="also append each round's figures to this JSON-lines file")
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    sizes = [int(r) for r in a.runs.split(",")]
    contenders = {"single run": (1, True), **{f"population R={r}": (r, False) for r in sizes}}
    per: dict[str, list[float]] = {name: [] for name in contenders}
    ratio: dict[str, list[float]] = {name: [] for name in contenders}
    for k in range(a.rounds):
        got = {}
        for name, (runs, single) in contenders.items():
            with tempfile.TemporaryDirectory() as d:
                got[name] = seconds_per_run_epoch(runs, single, a, Path(d))
            per[name].append(got[name])
            ratio[name].append(got["single run"] / got[name])
        if a.out is not None:
            with a.out.open("a") as f:
                f.write(json.dumps({"round": k, "device": a.device, "task": a.task, "method": a.method, "epochs": a.epochs, "s_per_run_epoch": got}) + "\n")
    print(f"| contender | s per epoch per run (median of {a.rounds}) | single / this |")
    print("|---|---:|---:|")
    for name in contenders:
        print(f"| {name} | {statistics.median(per[name]):.3f} | {statistics.median(ratio[name]):.2f} |")


if __name__ == "__main__":
    main()
