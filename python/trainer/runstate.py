"""What a run folder holds, relative to the configuration a sweep wants it to have.

A run is **finished** for a configuration ``cfg`` when its ``config.json`` has the same
identity (:meth:`TrainConfig.identity`) and the same ``epochs``, the last row of
``metrics.csv`` is epoch ``cfg.run.epochs`` (the trainer always evaluates the final epoch), and
``actor.safetensors`` was exported at that epoch (its metadata). It is **resumable** when it
is not finished but has a ``checkpoint.pt`` from the same identity, trained to fewer epochs.
Anything else already in the folder under another identity, or trained past ``cfg.run.epochs``,
is a **conflict**: the sweep never overwrites it.
"""

from __future__ import annotations

import csv
import json
import struct
from dataclasses import dataclass
from pathlib import Path

from trainer.config import TrainConfig
from trainer.logs import read_cell

START, RESUME, FINISHED, CONFLICT = "start", "resume", "finished", "conflict"


@dataclass(frozen=True)
class RunState:
    kind: str
    """start, resume, finished or conflict."""
    detail: str = ""
    """Why, for conflicts; the epoch reached otherwise."""
    epoch: int = 0
    """Last epoch with a metrics row (0 when none)."""


def actor_epoch(path: Path) -> int | None:
    """The ``epoch`` in an exported actor's safetensors metadata, or None if unreadable.

    Reads only the JSON header (8-byte little-endian length, then the header), no torch.
    """
    try:
        with path.open("rb") as f:
            (n,) = struct.unpack("<Q", f.read(8))
            if n > 100_000_000:
                return None
            header = json.loads(f.read(n))
        return int(json.loads(header["__metadata__"]["epoch"]))
    except (OSError, ValueError, KeyError, TypeError, struct.error):
        return None


def last_row(metrics: Path) -> dict:
    """The last row of a metrics.csv (numbers as floats, NaN for empty cells, text columns as
    text: :func:`trainer.logs.read_cell`); {} when missing, empty or malformed."""
    try:
        with metrics.open(newline="") as f:
            rows = list(csv.DictReader(f))
        return {k: read_cell(v) for k, v in rows[-1].items()} if rows else {}
    except (OSError, ValueError, TypeError):
        return {}


def last_epoch(metrics: Path) -> int:
    """Epoch of the last row of a metrics.csv (0 when missing, empty or not a number)."""
    epoch = last_row(metrics).get("epoch", 0)
    return int(epoch) if isinstance(epoch, float) and epoch == epoch else 0


def identity_diff(a: dict, b: dict) -> list[str]:
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def run_state(cfg: TrainConfig) -> RunState:
    """Classifies ``cfg.run_dir`` against ``cfg`` (see the module docstring)."""
    d = cfg.run_dir
    ckpt = (d / "checkpoint.pt").exists()
    cfg_path = d / "config.json"
    if not cfg_path.exists():
        return RunState(RESUME if ckpt else START)
    try:
        have = TrainConfig.from_json(cfg_path.read_text())
    except (OSError, ValueError, TypeError) as e:
        return RunState(CONFLICT, f"{cfg_path} is unreadable ({e}); remove the folder to rerun it")
    diff = identity_diff(have.identity(), cfg.identity())
    if diff:
        return RunState(CONFLICT, f"{d} holds a run of another configuration (differs in: {', '.join(diff)}); remove it or use another --out")
    epoch = last_epoch(d / "metrics.csv")
    actor = actor_epoch(d / "actor.safetensors") or 0
    if max(epoch, actor) > cfg.run.epochs:
        return RunState(CONFLICT, f"{d} was trained to epoch {max(epoch, actor)}, past this sweep's --epochs {cfg.run.epochs}", epoch)
    if have.run.epochs == cfg.run.epochs and epoch == cfg.run.epochs and actor == cfg.run.epochs:
        return RunState(FINISHED, f"epoch {epoch}", epoch)
    return RunState(RESUME if ckpt else START, f"epoch {epoch}", epoch)
