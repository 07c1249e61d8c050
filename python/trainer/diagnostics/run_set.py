"""The final policies of several runs played on one shared episode set: the options and
helpers ``clean-success`` and ``failure-overlap`` share."""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from trainer.evaluate import Evaluator
from trainer.logs import policy_name


def run_set_parser(name: str, doc: str) -> argparse.ArgumentParser:
    """The options of ``silp-train diagnose NAME``, which plays the final policies of several
    runs on one shared episode set: the run folders, ``--episodes``, ``--seed`` (the
    trainer's test set by default) and ``--out``."""
    p = argparse.ArgumentParser(prog=f"silp-train diagnose {name}", description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", type=Path, nargs="+")
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--seed", type=int, default=2021)
    p.add_argument("--out", type=Path, default=None)
    return p


def final_policies(cfg, agent) -> list[tuple[str, torch.nn.Module]]:
    """The final actor and each actor average of a run's last checkpoint, by policy name."""
    return [("actor", agent.export_actor())] + [
        (policy_name(f"eval_ema{r}/"), agent.export_actor(e)) for r, e in zip(cfg.eval.actor_ema, agent.actor_emas)
    ]


def episode_set_key(cfg) -> tuple:
    """What decides the episodes a run's evaluation plays, besides their number and seed."""
    return (*cfg.eval_env_config().to_dict().items(), cfg.eval.eval_reachable_only)


def episode_set(cfg, episodes: int, seed: int) -> Evaluator:
    """``episodes`` episodes of seed ``seed`` as the run of ``cfg`` evaluates them."""
    return Evaluator(cfg.eval_env_config(), episodes, seed, cfg.eval.eval_reachable_only)
