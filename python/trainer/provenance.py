"""What a run was computed with: library versions, CPU features, the source commit.

Same seed, same result holds for the same build: the same config and seed give the same
metrics to the step on one machine and installation, but another torch release can change
the float results of the same operations (kernels, bf16 rounding), and with them a whole
learning curve. Each start and each ``--resume`` of a run appends one entry to the run
folder's ``environment.json``, so a result can be traced to its build and a resume under a
different one is flagged.
"""

from __future__ import annotations

import json
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import torch

SOURCE_ROOT = Path(__file__).resolve().parents[2]
"""The repository root when the trainer runs from a checkout (python/trainer/ inside it)."""

COMPARED = ("python", "torch", "numpy", "cpu_capability", "source_commit")
"""Fields whose change between two entries of a run is reported on resume."""


def source_commit(root: Path = SOURCE_ROOT) -> str | None:
    """``git rev-parse HEAD`` of ``root`` (with ``+dirty`` if tracked files differ), or None
    where ``root`` is not a git checkout or git is missing."""
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True, timeout=10)
        return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.TimeoutExpired):
        return None


def environment() -> dict:
    """The versions and machine facts that can change a run's numbers."""
    return {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "numpy": np.__version__,
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "machine": platform.machine(),
        "source_commit": source_commit(),
    }


def record(run_dir: Path, epoch: int) -> list[str]:
    """Appends ``{"epoch": epoch, **environment()}`` to ``run_dir/environment.json`` (a
    JSON list, rewritten atomically) and returns, for a resume, the fields in
    :data:`COMPARED` that differ from the previous entry (empty when none do). A start at
    epoch 0 begins a new list (a run folder left by a start that never checkpointed)."""
    path = run_dir / "environment.json"
    entries: list[dict] = []
    if path.exists() and epoch > 0:
        try:
            loaded = json.loads(path.read_text())
            entries = loaded if isinstance(loaded, list) else []
        except json.JSONDecodeError:
            print(f"warning: {path} is not valid JSON; starting a new one", file=sys.stderr)
    now = {"epoch": epoch, **environment()}
    changed = [k for k in COMPARED if entries and entries[-1].get(k) != now[k]]
    entries.append(now)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(entries, indent=1))
    tmp.replace(path)
    return changed
