"""Command-line entry points: ``silp-train`` (one run, or the subcommands ``sweep``,
``report``, ``planning-time``, ``dynamic`` and ``diagnose``) and ``silp-eval``."""

from __future__ import annotations

import importlib
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import tyro

from silp import DEFAULT_SUCCESS_RADIUS

from trainer.config import CLI_STYLE, ConfigError, TrainConfig, preset_config, split_preset

SUBCOMMANDS = {
    "sweep": "trainer.sweep",
    "report": "trainer.report",
    "planning-time": "trainer.planning_time",
    "dynamic": "trainer.dynamic",
    "diagnose": "trainer.diagnose",
}
"""``silp-train NAME ...`` runs ``main(argv)`` of these modules; anything else is one training run."""


def split_seeds(argv: list[str]) -> tuple[list[int] | None, list[str]]:
    """``--seeds 0 1 2`` (or ``--seeds 0,1,2``) taken out of ``argv``: the seeds (None
    without the flag) and the other arguments.

    Raises:
        ConfigError: no seeds, a seed that is not an integer, a seed twice, or ``--seed`` too.
    """
    if "--seeds" not in argv:
        return None, argv
    i = argv.index("--seeds")
    j = i + 1
    while j < len(argv) and not argv[j].startswith("--"):
        j += 1
    tokens = [t for a in argv[i + 1 : j] for t in a.split(",") if t]
    rest = argv[:i] + argv[j:]
    if not tokens:
        raise ConfigError("--seeds needs at least one seed, e.g. --seeds 0 1 2")
    try:
        seeds = [int(t) for t in tokens]
    except ValueError:
        raise ConfigError(f"--seeds takes integers, got {' '.join(tokens)}") from None
    if len(set(seeds)) != len(seeds):
        raise ConfigError(f"--seeds names a seed twice: {' '.join(tokens)}")
    if any(a == "--seed" or a.startswith("--seed=") for a in rest) or "--seeds" in rest:
        raise ConfigError("give either --seed S (one run) or --seeds once (a population), not both")
    if any(a == "--run-name" or a.startswith("--run-name=") for a in rest):
        raise ConfigError("--run-name names one run; a population's runs are named task{T}_{algo}_{method}_s{seed}")
    return seeds, rest


def train_main(argv: list[str] | None = None) -> int:
    """``silp-train --task 2 --algo sac --method silp --seed 0 ...`` (one run), ``silp-train
    --seeds 0 1 2 ...`` (those runs as one population, trainer/population_trainer.py), or
    ``silp-train sweep|report|planning-time|dynamic|diagnose ...``."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in SUBCOMMANDS:
        return importlib.import_module(SUBCOMMANDS[argv[0]]).main(argv[1:])
    try:
        preset, argv = split_preset(argv)
        default = preset_config(preset) if preset else None
        seeds, argv = split_seeds(argv)
    except ConfigError as e:
        print(f"silp-train: {e}", file=sys.stderr)
        return 2
    cfg = tyro.cli(
        TrainConfig, args=argv, default=default, config=CLI_STYLE,
        description="Train SAC/DDPG with baseline, HER, SILP or BC on a SILP task. "
        "--preset paper (the paper's method as written) or --preset best (ours) sets the starting values. "
        "--seeds 0 1 2 ... instead of --seed trains those runs as one population in this process. "
        "Subcommands: silp-train sweep|report|planning-time|dynamic|diagnose --help.",
    )
    assert cfg is not None  # tyro returns a config when it does not exit
    from trainer.checkpoint import CheckpointError
    from trainer.population_trainer import PopulationTrainer
    from trainer.train import NanLossError, Trainer

    cfgs = [cfg] if seeds is None else [cfg.replace(seed=s) for s in seeds]
    try:
        lasts = [Trainer(cfg).run()] if seeds is None else PopulationTrainer(cfgs).run()
    except (ConfigError, CheckpointError, NanLossError) as e:
        print(f"silp-train: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a run folder cannot be written
        print(f"silp-train: cannot write the run folder under {cfg.run.out}: {e}", file=sys.stderr)
        return 2
    for c, last in zip(cfgs, lasts):
        keys = ["epoch", "env_steps", "updates", "wall_s", "eval/success_rate"] + [
            k for k in last if k.startswith(("eval_ema", "select/", "test")) and k.endswith(("/success_rate", "/epoch", "/policy"))
        ]
        print(json.dumps({k: last.get(k) for k in keys}))
        print(f"run folder: {c.run_dir}  (metrics.csv, curves.png, actor.safetensors, checkpoint.pt{', policy.mcap' if c.run.mcap_episodes else ''})")
    return 0


@dataclass
class EvalConfig:
    """Evaluate an exported actor on the fixed evaluation set of a task."""

    policy: Path
    """The actor .safetensors written by silp-train."""
    task: str = "2"
    """Task: 1, 2, 3, or task2-wide / task3-wide (the obstacle anywhere in the workspace)."""
    episodes: int = 100
    """Episodes in the evaluation set."""
    seed: int = 12345
    """Evaluation-set seed (silp-train's default eval_seed)."""
    reachable_only: bool = True
    """Only draws whose goal a PRM reaches from the start (silp-train's eval_reachable_only)."""
    max_steps: int = 100
    """Episode limit T."""
    success_radius: float = DEFAULT_SUCCESS_RADIUS
    """Goal tolerance (m)."""
    workspace_exit: str = "collision"
    """What a motion out of the workspace does: collision or stay (silp-train's workspace_exit)."""
    collision_handling: str = "store"
    """What follows a collision: store, skip, terminate or in-step (silp-train's collision_handling)."""
    mcap: Path | None = None
    """Also write the first 10 evaluation episodes to this MCAP file."""
    scenario: str = "static"
    """Dynamic scenario: static, obstacle-jump, goal-jump, jump, obstacle-drift, goal-drift."""
    safety_filter: bool = False
    """Pass every action through the QP safety filter."""
    safety_margin: float | None = None
    """Safety filter clearance (m; default 0.02); needs --safety-filter."""


def eval_main(argv: list[str] | None = None) -> int:
    cfg = tyro.cli(EvalConfig, args=argv)
    from trainer.checkpoint import CheckpointError, actor_policy, load_actor
    from trainer.evaluate import Evaluator

    try:
        actor = load_actor(cfg.policy)
    except CheckpointError as e:
        print(f"silp-eval: {e}", file=sys.stderr)
        return 2
    if cfg.mcap is not None:
        # fail before the evaluation, not after it
        folder = cfg.mcap.parent if str(cfg.mcap.parent) else Path(".")
        if cfg.mcap.is_dir() or not folder.is_dir() or not os.access(folder, os.W_OK):
            print(f"silp-eval: cannot write --mcap {cfg.mcap} (not a writable folder: {folder})", file=sys.stderr)
            return 2

    pol = actor_policy(actor)

    import silp

    try:
        env = silp.EnvConfig(
            cfg.task, max_steps=cfg.max_steps, success_radius=cfg.success_radius, scenario=cfg.scenario,
            safety_filter=cfg.safety_filter, safety_margin=cfg.safety_margin, workspace_exit=cfg.workspace_exit,
            collision_handling=cfg.collision_handling,
        )
        ev = Evaluator(env, cfg.episodes, cfg.seed, cfg.reachable_only)
    except silp.SilpError as e:
        print(f"silp-eval: {e}", file=sys.stderr)
        return 2
    res = {**ev(pol), "eval/skipped_unreachable": list(ev.skipped)}
    print(json.dumps(res))
    if cfg.mcap is not None:
        n = min(10, cfg.episodes)
        silp.record_mcap(
            str(cfg.mcap), pol, episodes=n, seed=cfg.seed, draws=list(ev.draws[:n]), config=env,
        )
        print(f"wrote {cfg.mcap}")
    return 0


def _train() -> None:
    sys.exit(train_main())


def _eval() -> None:
    sys.exit(eval_main())
