"""Where a sweep's runs execute: local worker slots, or Ray tasks.

Both backends call the same per-run function, :func:`run_one`, which runs one
``silp-train`` in a child process (one torch thread) with its output appended to a log file.
A backend has ``capacity`` (runs in flight at most), ``submit(spec)``, ``wait()`` (blocks
until at least one run has ended and returns their results) and ``close(interrupted)``.
"""

from __future__ import annotations

import os
import shlex
import socket
import subprocess
import sys
import time
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from datetime import datetime, timezone
from typing import Callable, Optional

BACKENDS = ("local", "ray")
OBJECT_STORE_BYTES = 128 * 1024**2
RAY_MISSING = "the ray backend needs the ray package: install silp[ray] (pip install 'silp[ray]', or pip install ray)"


class BackendError(RuntimeError):
    """A backend cannot start (e.g. ray is not installed or the cluster is unreachable)."""


@dataclass(frozen=True)
class RunSpec:
    """One ``silp-train`` invocation: its run name, arguments and log file (absolute path)."""

    name: str
    args: tuple[str, ...]
    log: str


@dataclass(frozen=True)
class RunResult:
    name: str
    returncode: int
    wall_s: float
    host: str
    error: str = ""
    """Set when the child could not be started or the backend lost the task."""


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def run_one(spec: RunSpec, on_start: Optional[Callable[[str, subprocess.Popen], None]] = None, pass_fds: tuple[int, ...] = ()) -> RunResult:
    """Runs ``python -m trainer *spec.args`` to completion; never raises for a failed run."""
    cmd = [sys.executable, "-m", "trainer", *spec.args]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    host = socket.gethostname()
    os.makedirs(os.path.dirname(spec.log), exist_ok=True)
    t0 = time.perf_counter()
    with open(spec.log, "a") as log:
        log.write(f"# {now()} on {host}: {shlex.join(cmd)}\n")
        log.flush()
        try:
            p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env, pass_fds=pass_fds)
        except OSError as e:
            return RunResult(spec.name, -1, 0.0, host, f"cannot start {cmd[0]}: {e}")
        if on_start is not None:
            on_start(spec.name, p)
        rc = p.wait()
        log.write(f"# {now()}: exit code {rc}\n")
    return RunResult(spec.name, rc, time.perf_counter() - t0, host)


class LocalBackend:
    """``jobs`` runs at a time on this machine, each a child process."""

    def __init__(self, jobs: int, pass_fds: tuple[int, ...] = ()) -> None:
        self.capacity = jobs
        self.pass_fds = pass_fds
        self.pool = ThreadPoolExecutor(jobs, thread_name_prefix="run")
        self.futures: dict[Future, str] = {}
        self.procs: dict[str, subprocess.Popen] = {}

    def describe(self) -> str:
        return f"local, {self.capacity} job{'s' if self.capacity > 1 else ''}"

    def _started(self, name: str, p: subprocess.Popen) -> None:
        self.procs[name] = p

    def submit(self, spec: RunSpec) -> None:
        self.futures[self.pool.submit(run_one, spec, self._started, self.pass_fds)] = spec.name

    def wait(self) -> list[RunResult]:
        done, _ = wait(list(self.futures), return_when=FIRST_COMPLETED)
        out = []
        for f in done:
            name = self.futures.pop(f)
            self.procs.pop(name, None)
            try:
                out.append(f.result())
            except Exception as e:  # run_one only raises on bugs or I/O errors writing the log
                out.append(RunResult(name, -1, 0.0, socket.gethostname(), f"{type(e).__name__}: {e}"))
        return out

    def close(self, interrupted: bool = False) -> None:
        if interrupted:
            for p in list(self.procs.values()):
                p.terminate()
            for p in list(self.procs.values()):
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
        self.pool.shutdown(wait=True, cancel_futures=True)


class RayBackend:
    """Each run a Ray task (``num_cpus=1``) calling :func:`run_one` on some node.

    ``address`` None starts a local Ray instance (``num_cpus=jobs`` when given, no dashboard);
    otherwise it connects to that cluster. Every node needs silp installed and the sweep's
    ``--out`` folder at the same path (a shared filesystem).
    """

    def __init__(self, address: str | None, jobs: int | None) -> None:
        try:
            import ray
        except ImportError as e:
            raise BackendError(RAY_MISSING) from e
        self.ray = ray
        try:
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                # Runs exchange only small specs and results: a small object store is enough.
                ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False, object_store_memory=OBJECT_STORE_BYTES)
        except Exception as e:  # ray raises ConnectionError, RuntimeError, ValueError...
            raise BackendError(f"cannot start Ray ({'address ' + address if address else 'local instance'}): {e}") from e
        self.address = address
        self.capacity = jobs or 1_000_000
        self.remote = ray.remote(num_cpus=1, max_retries=0)(run_one)
        self.refs: dict = {}

    def describe(self) -> str:
        cpus = int(self.ray.cluster_resources().get("CPU", 0))
        return f"ray {self.address or 'local instance'}, {cpus} CPUs"

    def submit(self, spec: RunSpec) -> None:
        self.refs[self.remote.remote(spec)] = spec.name

    def wait(self) -> list[RunResult]:
        ready, _ = self.ray.wait(list(self.refs), num_returns=1)
        out = []
        for ref in ready:
            name = self.refs.pop(ref)
            try:
                out.append(self.ray.get(ref))
            except Exception as e:  # RayTaskError, WorkerCrashedError, ...
                out.append(RunResult(name, -1, 0.0, "?", f"ray task failed: {type(e).__name__}: {e}"))
        return out

    def close(self, interrupted: bool = False) -> None:
        if interrupted:
            for ref in self.refs:
                self.ray.cancel(ref, force=True)
        self.ray.shutdown()
