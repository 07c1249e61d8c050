"""What a run was computed with: library versions, CPU features, the source commit.

Same seed, same result holds for the same build: the same config and seed give the same
metrics to the step on one machine and installation, but another torch release can change
the float results of the same operations (kernels, bf16 rounding), and with them a whole
learning curve. Each start and each ``--resume`` of a run appends one entry to the run
folder's ``environment.json``, so a result can be traced to its build and a resume under a
different one is flagged.
"""

from __future__ import annotations

import ctypes
import json
import platform
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import torch

from trainer.gemm import cpu_id

SOURCE_ROOT = Path(__file__).resolve().parents[2]
"""The repository root when the trainer runs from a checkout (python/trainer/ inside it)."""

COMPARED = ("python", "torch", "numpy", "torch_mkl", "cpu_capability", "cpu_id", "source_commit", "gemm")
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


def cpu_model() -> str | None:
    """The CPU's marketing name (``model name`` of /proc/cpuinfo), or None where that file
    is missing (not Linux)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def cpu_id_text() -> str:
    """The CPU's vendor, family and model numbers (``"AuthenticAMD family 25 model 1"``, a Zen 3
    EPYC), which the marketing name of a VM often leaves out: the BLAS kernels (and with
    them a run's float rounding and speed) are chosen by them (trainer/gemm.py)."""
    vendor, family, model = cpu_id()
    return f"{vendor or '?'} family {family} model {model}"


def torch_mkl() -> str | None:
    """The MKL that torch's CPU library carries (its ``MKL_Get_Version_String``, e.g.
    ``"2026.2"`` in torch 2.16.0's x86 wheels; 2.15.0's carried 2024.2), or None where
    torch has no MKL or the library cannot be read. A newer MKL can change both the float
    rounding and the speed of the same products (BENCHMARKS.md)."""
    if not torch.backends.mkl.is_available():
        return None
    try:
        lib = ctypes.CDLL(str(Path(torch.__file__).parent / "lib" / "libtorch_cpu.so"))
        buf = ctypes.create_string_buffer(256)
        lib.MKL_Get_Version_String(buf, len(buf))
    except (OSError, AttributeError):
        return None
    found = re.search(rb"Version (\d+(?:\.\d+)*)", buf.value)
    return found[1].decode() if found else None


def cpu_bf16_native() -> bool:
    """Whether torch's CPU kernels multiply bfloat16 in hardware here (AVX512-BF16 or
    AMX; oneDNN's own check). Without it bf16 GEMMs are emulated: about 40x slower than fp32
    for a 256x256x256 product on an AVX2 AMD EPYC (BENCHMARKS.md)."""
    try:
        return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


def environment() -> dict:
    """The versions and machine facts that can change a run's numbers or its speed."""
    return {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "numpy": np.__version__,
        "torch_mkl": torch_mkl(),
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "cpu_model": cpu_model(),
        "cpu_id": cpu_id_text(),
        "cpu_bf16_native": cpu_bf16_native(),
        "machine": platform.machine(),
        "source_commit": source_commit(),
    }


def record(run_dir: Path, epoch: int, gemm: str | None = None) -> list[str]:
    """Appends ``{"epoch": epoch, **environment()}`` to ``run_dir/environment.json`` (a
    JSON list, rewritten atomically) and returns, for a resume, the fields in
    :data:`COMPARED` that differ from the previous entry (empty when none do). A start at
    epoch 0 begins a new list (a run folder left by a start that never checkpointed).
    ``gemm``: the BLAS backend the run's updates multiply with (trainer/gemm.py), recorded
    and compared too."""
    path = run_dir / "environment.json"
    entries: list[dict] = []
    if path.exists() and epoch > 0:
        try:
            loaded = json.loads(path.read_text())
            entries = loaded if isinstance(loaded, list) else []
        except json.JSONDecodeError:
            print(f"warning: {path} is not valid JSON; starting a new one", file=sys.stderr)
    now = {"epoch": epoch, **environment(), **({"gemm": gemm} if gemm is not None else {})}
    changed = [k for k in COMPARED if entries and k in now and entries[-1].get(k) != now[k]]
    entries.append(now)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(entries, indent=1))
    tmp.replace(path)
    return changed
