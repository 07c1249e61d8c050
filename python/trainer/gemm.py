"""The matrix products of the hand-written updates (trainer/manual_sac.py, manual_ddpg.py),
on torch's BLAS or on numpy's.

Why: torch's x86 CPU wheels multiply float32 through MKL, and on some AMD CPUs MKL's sgemm
is the slower of the two BLAS at hand: on one core of an AVX2 EPYC (torch
2.15.0, MKL 2024.2; a Zen 2, family 23 model 49, by the next machine of the same kind), the hidden-layer products of an update (256 x 512 x 256
and the like, operands not in cache) take 1.18-1.22x as long in MKL as in the OpenBLAS
that numpy's wheels carry, the 64-wide ones 1.03-1.04x (``benches/bench_gemm.py``). In a
whole update, with the rest of it and a training run on the other core, that is 1.05x the
updates/s on the paper's networks and none on SB3's 256-256 (``benches/bench_gemm_ab.py``;
BENCHMARKS.md).

The numpy backend hands each float32 CPU product to ``numpy.matmul`` on zero-copy views of
the tensors' memory and writes into a fresh tensor, so everything around it stays torch.
It gives other float rounding than MKL (different summation order): a run's results
depend on its backend as they do on its CPU, and one backend on one machine is
deterministic (OpenBLAS at one thread).

The gain is the CPU's, not the vendor's. On a Zen 1 EPYC (family 23, model 1)
the same OpenBLAS build (it runs its Haswell kernels on both cores, so the two give
bit-identical runs) multiplies the 256 x 256 products at ~9 GFLOP/s against MKL's ~30,
3.2-3.4x slower: SB3's 256-256 update runs 2.6x slower with it, the paper network's (which
has no such product) about as fast (BENCHMARKS.md).

Nor is it every later core's. On a Zen 3 EPYC (family 25, model 1; torch
2.16.0, whose wheels carry MKL 2026.2) both run the wide products at 72-78 GFLOP/s, the
core's nominal peak, and a whole update is about as fast on either: paired blocks of
updates in one process gave OpenBLAS / MKL = 0.99 and 0.96 on the paper's network, 0.93
and 1.06 on SB3's (``benches/bench_gemm_ab.py``); timed in place the products of a
paper-network update took 17.0 ms on MKL against 21.4 on OpenBLAS
(``benches/trace_gemm.py``; BENCHMARKS.md). An earlier round found the two even on that
CPU kind too.

``auto`` picks ``openblas`` where numpy's BLAS is OpenBLAS, the CPU is an AMD Zen 2 core
(family 23 from model 0x30, the kind it was measured faster on, as above) and
threadpoolctl (which holds OpenBLAS to the run's threads) is installed, ``torch``
otherwise (Zen 1 and Zen 3 measured, Zen 4 and 5 and Intel's cores, MKL's own target, not
measured against OpenBLAS here); :func:`resolve` says which.
"""

from __future__ import annotations

import importlib.util
from functools import cache

import numpy as np
import torch

from trainer.config import GEMM_BACKENDS


@cache
def cpu_id() -> tuple[str, int, int]:
    """``(vendor_id, cpu family, model)`` of the first processor in /proc/cpuinfo (e.g.
    ``("AuthenticAMD", 23, 49)``); ``""`` and ``-1`` for what cannot be read."""
    fields: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if not line.strip():
                    break  # the end of the first processor's block
                key, _, value = line.partition(":")
                fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass

    def number(key: str) -> int:
        try:
            return int(fields.get(key, ""))
        except ValueError:
            return -1

    return fields.get("vendor_id", ""), number("cpu family"), number("model")


def openblas_is_faster(vendor: str, family: int, model: int) -> bool:
    """Whether ``auto`` prefers numpy's OpenBLAS on this CPU: an AMD Zen 2 core (family 23,
    model 0x30 and up; the module doc says which CPUs were measured)."""
    return vendor == "AuthenticAMD" and family == 23 and model >= 0x30


@cache
def numpy_blas() -> str:
    """The BLAS numpy was built with, lower case (``scipy-openblas``, ``openblas``, ``mkl``, ...)."""
    try:
        cfg = np.show_config(mode="dicts")
        return str(cfg["Build Dependencies"]["blas"]["name"]).lower()  # type: ignore[index]
    except Exception:  # numpy < 1.26 has no dict mode
        return ""


def resolve(backend: str) -> str:
    """``torch`` or ``openblas`` for a :data:`GEMM_BACKENDS` value (``auto`` decided as the
    module doc says). Raises ValueError for other names."""
    if backend not in GEMM_BACKENDS:
        raise ValueError(f"unknown gemm backend {backend!r}; valid: {', '.join(GEMM_BACKENDS)}")
    if backend != "auto":
        return backend
    usable = "openblas" in numpy_blas() and importlib.util.find_spec("threadpoolctl") is not None
    return "openblas" if usable and openblas_is_faster(*cpu_id()) else "torch"


def _array(a: torch.Tensor) -> np.ndarray:
    """A zero-copy numpy view of a float32 CPU tensor (of its data: parameters are read
    through ``detach``), copied first only if BLAS cannot read it as it lies (neither
    row- nor column-major)."""
    if a.requires_grad:
        a = a.detach()
    if a.stride(-1) != 1 and a.stride(-2) != 1:
        a = a.contiguous()
    return a.numpy()


MIN_SIDE = 32
"""Products with a side below this stay in torch on every backend: OpenBLAS is the slower
one for the narrow products of an update (a layer of 1-3 outputs or 18-21 inputs, 1.3-6x
slower at batch 256 on the AVX2 EPYC; at 64 and above it is the faster, BENCHMARKS.md)."""

F32 = torch.float32


class Gemm:
    """``mm(a, b) = a @ b`` and ``linear(x, w, bias) = x @ w.T + bias`` on one backend
    (:data:`GEMM_BACKENDS`). Products that are not float32 2-D CPU tensors (bfloat16
    layers, CUDA) or have a side below :data:`MIN_SIDE` always go through torch.

    An update makes ~40-80 of these calls, so the checks are kept to plain attribute reads
    (each costs microseconds beside a product of a few hundred)."""

    def __init__(self, backend: str = "torch", threads: int = 1) -> None:
        self.backend = resolve(backend)
        self._np = self.backend == "openblas"
        if self._np:
            # numpy's OpenBLAS starts one thread per core; the runs here are one thread each
            # (``threads``), like torch's.
            try:
                from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]
            except ImportError as e:
                raise ImportError("gemm backend openblas needs threadpoolctl (pip install threadpoolctl)") from e
            threadpool_limits(limits=threads, user_api="blas")

    def _numpy(self, a: torch.Tensor, b: torch.Tensor) -> bool:
        if not self._np or a.dtype is not F32 or b.dtype is not F32 or not (a.is_cpu and b.is_cpu) or a.dim() != 2 or b.dim() != 2:
            return False
        (m, k), n = a.shape, b.shape[1]
        return m >= MIN_SIDE and k >= MIN_SIDE and n >= MIN_SIDE

    def mm(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        if not self._numpy(a, b):
            return a.mm(b)
        out = torch.empty(a.shape[0], b.shape[1])
        np.matmul(_array(a), _array(b), out=out.numpy())
        return out

    def linear(self, x: torch.Tensor, w: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
        # w.T is read in place (a column-major view in numpy; torch's .t() costs more here)
        if not self._numpy(x, w) or w.shape[0] < MIN_SIDE:
            return torch.nn.functional.linear(x, w, bias)
        out = torch.empty(x.shape[0], w.shape[0])
        np.matmul(_array(x), _array(w).T, out=out.numpy())
        return out if bias is None else out.add_(bias)


TORCH = Gemm("torch")
"""Torch's own products (the default of :func:`trainer.manual_sac.forward` and ``backward``)."""
