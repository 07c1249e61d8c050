"""``silp-train sweep``: every (task, algo, method, seed) of Table I as its own run folder.

Contract:
- Each run is ``silp-train`` with the sweep's per-run budget (any ``silp-train`` setting
  given after the sweep's own options, e.g. ``--epochs 200``; unset ones keep the paper's
  defaults) in ``OUT/task{T}_{algo}_{method}_s{seed}``.
- A run already finished with this configuration is skipped, one with a checkpoint is
  continued with ``--resume``, the rest start (see :mod:`trainer.runstate`); a folder holding
  another configuration is never touched (reported as failed).
- ``bc`` runs once per (task, seed), with algo ``sac`` (the paper's single BC row), after the
  other methods of that task and seed have ended; its demonstrations come from their
  ``actor.safetensors`` (every finished baseline/her/silp run of the sweep's algos, task and
  seed whose final evaluation success rate is above zero). With none, it is *blocked*.
- ``OUT/sweep_status.json`` is rewritten whenever a run starts or ends; each run's output
  goes to ``OUT/logs/NAME.log``; one progress line is printed per run.
- ``--population N`` packs up to N fresh runs of one (task, algo, method) into one job,
  ``silp-train --seeds ...`` (trainer/population_trainer.py), where a population implements
  the configuration; a job takes one slot, and its members share its log. Runs to resume
  and configurations a population does not implement go one at a time. Default 1 (no
  packing): on the CPUs measured, a run in a population costs 1.1-1.2x a single run
  (BENCHMARKS.md "Many runs as one population").
- Exit code 0 when every run is finished, 1 when any failed or was blocked, 2 on bad
  arguments, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from trainer.backends import BACKENDS, BackendError, LocalBackend, RayBackend, RunResult, RunSpec, now
from trainer.config import ALGOS, CLI_STYLE, METHODS, ConfigError, TrainConfig, preset_config, split_preset
from trainer.population import unsupported
from trainer.runstate import CONFLICT, FINISHED, RESUME, START, last_row, run_state

TASKS = (1, 2, 3)
BC_SOURCES = ("baseline", "her", "silp")
BC_ALGO = "sac"
SET_BY_SWEEP = {"task", "algo", "method", "seed", "out", "run-name", "resume", "bc-policies", "no-resume"}
STATUS_FILE = "sweep_status.json"


class SweepError(ValueError):
    """Bad sweep arguments; the message lists valid values."""


def parse_names(text: str, valid: tuple, what: str) -> list:
    """``"all"`` or a comma list of ``valid`` values (ints for tasks), in the given order."""
    if text.strip() == "all":
        return list(valid)
    out = []
    for tok in (t.strip() for t in text.split(",")):
        v = int(tok) if isinstance(valid[0], int) and tok.lstrip("-").isdigit() else tok
        if v not in valid:
            raise SweepError(f"unknown {what} {tok!r}; valid: {', '.join(map(str, valid))} (or all)")
        if v not in out:
            out.append(v)
    return out


@dataclass
class Run:
    """One planned run and what happened to it (a row of the status file)."""

    cfg: TrainConfig
    deps: tuple[str, ...] = ()
    """Runs that must end first (bc: the other methods of its task and seed)."""
    state: str = "pending"
    """pending, running, finished, skipped, failed, blocked or interrupted."""
    action: str = ""
    """start or resume, once submitted."""
    log: str = ""
    started: str = ""
    ended: str = ""
    wall_s: float = 0.0
    host: str = ""
    error: str = ""

    @property
    def name(self) -> str:
        return self.cfg.name

    @property
    def ended_ok(self) -> bool:
        return self.state in ("finished", "skipped")

    def record(self) -> dict:
        c = self.cfg
        rec: dict[str, object] = {"name": self.name, "task": c.env.task, "algo": c.algo.name, "method": c.method.name, "seed": c.run.seed, "state": self.state,
               "action": self.action, "epochs": c.run.epochs, "log": self.log, "started": self.started, "ended": self.ended,
               "wall_s": round(self.wall_s, 2), "host": self.host, "error": self.error}
        if c.method.name == "bc":
            rec["bc_policies"] = list(c.method.bc_policies)
        rec.update(final_metrics(c.run_dir) if self.ended_ok else {})
        return rec


def final_metrics(run_dir: Path) -> dict:
    """epoch, env_steps and success_rate (final evaluation) of a run folder ({} when it has no metrics)."""
    r = last_row(run_dir / "metrics.csv")
    if not {"epoch", "env_steps", "eval/success_rate"} <= set(r):
        return {}
    return {"epoch": int(r["epoch"]), "env_steps": int(r["env_steps"]), "success_rate": r["eval/success_rate"]}


def plan(tasks: list[int], algos: list[str], methods: list[str], seeds: list[int], base: TrainConfig) -> list[Run]:
    """Runs in the order they are started: seed by seed, task by task, bc last in its group."""
    runs = []
    for seed in seeds:
        for task in tasks:
            group = [Run(base.replace(task=task, algo=a, method=m, seed=seed)) for a in algos for m in methods if m != "bc"]
            runs += group
            if "bc" in methods:
                deps = tuple(r.name for r in group)
                runs.append(Run(base.replace(task=task, algo=BC_ALGO, method="bc", seed=seed, bc_policies=()), deps))
    return runs


def bc_sources(run: Run, algos: list[str]) -> list[str]:
    """Actors of the finished baseline/her/silp runs of ``run``'s task and seed that succeed at least once."""
    out = []
    for a in algos:
        for m in BC_SOURCES:
            cfg = run.cfg.replace(algo=a, method=m, bc_policies=())
            if run_state(cfg).kind == FINISHED and final_metrics(cfg.run_dir).get("success_rate", 0.0) > 0.0:
                out.append(str(cfg.run_dir / "actor.safetensors"))
    return out


class Sweep:
    """Schedules the planned runs on a backend and keeps the status file current."""

    def __init__(self, runs: list[Run], out: Path, overrides: list[str], algos: list[str], argv: list[str], population: int = 1) -> None:
        self.runs = runs
        self.population = population
        self.jobs: dict[str, list[Run]] = {}
        """The runs of each submitted job (one, or a population's), by job name."""
        self.by_name = {r.name: r for r in runs}
        self.out = out
        self.overrides = overrides
        self.algos = algos
        self.argv = argv
        self.done = 0
        self.backend_name = ""

    # ---- status ---------------------------------------------------------------------------
    def write_status(self) -> None:
        counts: dict[str, int] = {}
        for r in self.runs:
            counts[r.state] = counts.get(r.state, 0) + 1
        doc = {"updated": now(), "command": ["silp-train", "sweep", *self.argv], "backend": self.backend_name,
               "budget": self.overrides, "counts": counts, "runs": [r.record() for r in self.runs]}
        tmp = self.out / (STATUS_FILE + ".tmp")
        tmp.write_text(json.dumps(doc, indent=1) + "\n")
        os.replace(tmp, self.out / STATUS_FILE)

    def line(self, r: Run, msg: str) -> None:
        self.done += 1
        w = len(str(len(self.runs)))
        print(f"[{self.done:>{w}}/{len(self.runs)}] {r.name}: {msg}", flush=True)

    # ---- one run --------------------------------------------------------------------------
    def spec(self, r: Run, resume: bool, mates: list[Run] | None = None) -> RunSpec:
        """The job of ``r`` alone, or of ``r`` and ``mates`` as one population (fresh runs of
        one task, algo and method): ``--seeds`` instead of ``--seed``, named
        ``task{T}_{algo}_{method}_s{a}+{b}+...``."""
        c = r.cfg
        group = [r, *(mates or [])]
        seeds = ["--seed", str(c.run.seed)] if len(group) == 1 else ["--seeds", *(str(q.cfg.run.seed) for q in group)]
        name = r.name if len(group) == 1 else f"{r.name}+" + "+".join(str(q.cfg.run.seed) for q in group[1:])
        args = [*self.overrides, "--task", str(c.env.task), "--algo", c.algo.name, "--method", c.method.name, *seeds,
                "--out", str(self.out), "--no-progress"]
        if c.method.bc_policies:
            args += ["--bc-policies", *c.method.bc_policies]
        if resume:
            args.append("--resume")
        return RunSpec(name, tuple(args), str(self.out / "logs" / f"{name}.log"))

    def mates(self, r: Run, pending: list[Run]) -> list[Run]:
        """Up to ``population - 1`` pending runs to train with ``r`` (taken out of
        ``pending``): fresh runs of its task, algo and method, when ``r`` starts fresh and a
        population implements its configuration."""
        if self.population < 2 or r.deps or unsupported(r.cfg) or run_state(r.cfg).kind != START:
            return []
        key = (r.cfg.env.task, r.cfg.algo.name, r.cfg.method.name)
        out = [q for q in pending if not q.deps and (q.cfg.env.task, q.cfg.algo.name, q.cfg.method.name) == key
               and run_state(q.cfg).kind == START][: self.population - 1]
        for q in out:
            pending.remove(q)
        return out

    def submit(self, backend, r: Run, pending: list[Run]) -> str | None:
        """Prepares ``r`` (and its population mates) and submits the job; returns its name
        (None when ``r`` ended here: skipped, failed or blocked)."""
        mates = self.mates(r, pending)
        spec = self.prepare(r)
        if spec is None:
            return None
        if mates:
            for q in mates:
                self.prepare(q)
            spec = self.spec(r, resume=False, mates=mates)
            for q in (r, *mates):
                q.log = spec.log
        self.jobs[spec.name] = [r, *mates]
        backend.submit(spec)
        return spec.name

    def prepare(self, r: Run) -> RunSpec | None:
        """Decides what to do with ``r``; returns the spec to submit, or None if it ended here."""
        if r.cfg.method.name == "bc":
            failed_deps = [d for d in r.deps if not self.by_name[d].ended_ok]
            src = bc_sources(r, self.algos)
            if not src:
                why = f" ({', '.join(failed_deps)} did not finish)" if failed_deps else ""
                r.state, r.error = "blocked", f"no finished baseline/her/silp policy of task {r.cfg.env.task} seed {r.cfg.run.seed} with success > 0 to collect demos from{why}"
                self.line(r, f"blocked: {r.error}")
                return None
            r.cfg = r.cfg.replace(bc_policies=tuple(src))
        st = run_state(r.cfg)
        if st.kind == FINISHED:
            r.state = "skipped"
            self.line(r, f"skipped (already finished at epoch {st.epoch})")
            return None
        if st.kind == CONFLICT:
            r.state, r.error = "failed", st.detail
            self.line(r, f"FAILED: {st.detail}")
            return None
        r.action = "resume" if st.kind == RESUME else "start"
        spec = self.spec(r, resume=st.kind == RESUME)
        r.log, r.state, r.started = spec.log, "running", now()
        print(f"  resuming {r.name} from its checkpoint (metrics up to epoch {st.epoch})" if st.kind == RESUME else f"  starting {r.name}", flush=True)
        return spec

    def finish(self, r: Run, res: RunResult) -> None:
        r.ended, r.wall_s, r.host = now(), res.wall_s, res.host
        st = run_state(r.cfg)
        if res.returncode == 0 and st.kind == FINISHED:
            r.state = "finished"
            m = final_metrics(r.cfg.run_dir)
            self.line(r, f"finished{' (resumed)' if r.action == 'resume' else ''} in {res.wall_s:.1f} s, epoch {m.get('epoch')}, "
                         f"success {m.get('success_rate', float('nan')):.2f}, {m.get('env_steps', 0):,} env steps")
            return
        r.state = "failed"
        if res.error:
            r.error = res.error
        elif res.returncode != 0:
            r.error = f"exit code {res.returncode}: {last_line(Path(r.log))}"
        else:
            r.error = f"exited 0 but the run folder is not finished ({st.kind} {st.detail})"
        self.line(r, f"FAILED: {r.error} (log: {r.log})")

    # ---- the loop -------------------------------------------------------------------------
    def run(self, backend) -> int:
        self.backend_name = backend.describe()
        print(f"sweep: {len(self.runs)} runs in {self.out} on {self.backend_name}", flush=True)
        pending = list(self.runs)
        running: set[str] = set()
        interrupted = False
        self.write_status()
        try:
            while pending or running:
                for r in list(pending):
                    if len(running) >= backend.capacity:
                        break
                    if any(self.by_name[d].state in ("pending", "running") for d in r.deps):
                        continue
                    pending.remove(r)
                    job = self.submit(backend, r, pending)
                    if job is not None:
                        running.add(job)
                    self.write_status()
                if not running:
                    continue
                for res in backend.wait():
                    running.discard(res.name)
                    for member in self.jobs[res.name]:
                        self.finish(member, res)
                    self.write_status()
        except KeyboardInterrupt:
            interrupted = True
            for job in running:
                for member in self.jobs[job]:
                    member.state = "interrupted"
            print("sweep: interrupted; finished runs are kept, cut-off runs resume from their checkpoints next time", file=sys.stderr)
        finally:
            backend.close(interrupted)
            self.write_status()
        return 130 if interrupted else self.summary()

    def summary(self) -> int:
        counts = {s: sum(r.state == s for r in self.runs) for s in ("finished", "skipped", "failed", "blocked")}
        print(f"sweep: {len(self.runs)} runs: " + ", ".join(f"{n} {s}" for s, n in counts.items()) + f"; status in {self.out / STATUS_FILE}")
        for r in self.runs:
            if r.state in ("failed", "blocked"):
                print(f"  {r.state}: {r.name}: {r.error}" + (f" (log: {r.log})" if r.log else ""))
        return 1 if counts["failed"] or counts["blocked"] else 0


def last_line(log: Path) -> str:
    """The error line of the last attempt in a run log: silp-train's own message, else the
    last unindented line (a traceback's exception)."""
    try:
        text = log.read_text(errors="replace")
    except OSError:
        return "(no log)"
    all_lines = text.splitlines()
    starts = [i for i, ln in enumerate(all_lines) if ln.startswith("# ") and "-m trainer" in ln]
    attempt = all_lines[starts[-1] + 1:] if starts else all_lines
    lines = [ln for ln in attempt if ln.strip() and not ln.startswith(("# ", " "))]
    own = [ln for ln in lines if ln.startswith("silp-train: ")]
    return (own or lines or ["(empty log)"])[-1][:300]


def lock(out: Path) -> int:
    """Takes ``OUT/.sweep.lock`` (released when this process and its runs are gone)."""
    fd = os.open(out / ".sweep.lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise SweepError(f"another sweep (or one of its runs) is still working in {out} (lock {out / '.sweep.lock'})") from None
    return fd


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="silp-train sweep", allow_abbrev=False,
        description="Run every (task, algo, method, seed) of the paper's Table I as its own resumable run folder. "
        "Options not listed here are silp-train settings applied to every run (the per-run budget, "
        "e.g. --epochs 200 --eval-episodes 50); unset ones keep the paper's defaults.",
    )
    p.add_argument("--tasks", default="1,2,3", help="comma list of 1, 2, 3, or all (default: 1,2,3)")
    p.add_argument("--algos", default="sac,ddpg", help=f"comma list of {', '.join(ALGOS)}, or all (default: sac,ddpg)")
    p.add_argument("--methods", default="all", help=f"comma list of {', '.join(METHODS)}, or all (default: all); bc runs once per task and seed, with sac")
    p.add_argument("--seeds", type=int, default=5, help="number of seeds, first-seed .. first-seed + seeds - 1 (default: 5)")
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("runs/sweep"), help="parent folder of the run folders (default: runs/sweep)")
    p.add_argument("--jobs", type=int, default=None, help="runs at a time (default: one per core; ray: as many as the cluster takes)")
    p.add_argument("--population", type=int, default=1, help="train up to this many fresh seeds of one task, algo and method as one "
                   "population in one job (silp-train --seeds), where a population implements the configuration (default: 1, no packing)")
    p.add_argument("--backend", default="local", help=f"{' or '.join(BACKENDS)} (default: local)")
    p.add_argument("--ray-address", default=None, help="Ray cluster address (default: start a local Ray instance)")
    return p


def base_config(overrides: list[str]) -> TrainConfig:
    """The per-run settings: silp-train's defaults with ``overrides`` applied (parsed by tyro)."""
    for tok in overrides:
        if tok.startswith("--"):
            key = tok[2:].split("=")[0].replace("_", "-")
            if key in SET_BY_SWEEP:
                raise SweepError(f"--{key} is set by the sweep for each run; use --tasks, --algos, --methods, --seeds, --first-seed or --out")
    import tyro

    preset, overrides = split_preset(overrides)
    default = preset_config(preset) if preset else None
    cfg = tyro.cli(TrainConfig, args=overrides, default=default, prog="silp-train", config=CLI_STYLE)  # its --help lists these settings
    assert cfg is not None  # tyro returns a config when it does not exit
    return cfg


def main(argv: list[str]) -> int:
    """``silp-train sweep ...``; returns the exit code."""
    args, overrides = parser().parse_known_args(argv)
    try:
        tasks = parse_names(args.tasks, TASKS, "task")
        algos = parse_names(args.algos, ALGOS, "algo")
        methods = parse_names(args.methods, METHODS, "method")
        if args.backend not in BACKENDS:
            raise SweepError(f"unknown backend {args.backend!r}; valid: {', '.join(BACKENDS)}")
        if args.seeds < 1 or args.first_seed < 0:
            raise SweepError("--seeds must be at least 1 and --first-seed at least 0")
        if args.jobs is not None and args.jobs < 1:
            raise SweepError("--jobs must be at least 1")
        if args.population < 1:
            raise SweepError("--population must be at least 1")
        base = base_config(overrides)
        out = args.out.resolve()
        base = base.replace(out=out, run_name="", resume=False, progress=False)
        runs = plan(tasks, algos, methods, list(range(args.first_seed, args.first_seed + args.seeds)), base)
        for r in runs:  # bc's policies are only known once its sources have finished
            r.cfg.replace(bc_policies=("(its sources)",)).validate()
        out.mkdir(parents=True, exist_ok=True)
        fd = lock(out)
    except (SweepError, ConfigError) as e:
        print(f"silp-train sweep: {e}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, _raise_interrupt)
    backend: LocalBackend | RayBackend
    try:
        if args.backend == "ray":
            backend = RayBackend(args.ray_address, args.jobs)
        else:
            jobs = args.jobs or (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
            backend = LocalBackend(jobs, pass_fds=(fd,))
    except BackendError as e:
        print(f"silp-train sweep: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    rc = Sweep(runs, out, overrides, algos, argv, args.population).run(backend)
    print(f"sweep: {time.perf_counter() - t0:.1f} s")
    return rc


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt
