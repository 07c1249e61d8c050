"""Env-step throughput of silp from Python, in the anchors' JSON-line format.

Replays the anchors' shared random walk (``walk_deltas.f64``: float64 rows of joint
deltas, uniform ±0.05 rad) as actions ``a = delta / 0.125`` on a fixed scene: the
anchors' box (centre (0.45, 0.15, 0.1), half extents (0.06, 0.06, 0.1)) and goal
(0.5, -0.2, 0.3), from a gripper-down start above the table. Our step is the paper's
(FK, collision with the table and box, workspace check, dense reward, step-back and
a random collision-free recovery action on collision), so it does at least the work
of the anchors' step.

Usage:
    python benches/bench_env.py [--walk PATH] [--modes vecenv,task2,gym,env] [--reps 5] [--batch 256] [--steps N]

Prints one JSON line per mode: {"kind": "rate", "sim": "silp", "mode": ..., "median": ...}.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import silp

BOX = np.array([0.45 - 0.06, 0.45 + 0.06, 0.15 - 0.06, 0.15 + 0.06, 0.0, 0.2])
GOAL = np.array([0.5, -0.2, 0.3])
START_TCP = np.array([0.45, -0.1, 0.25])


def load_walk(path: str | None, rows: int) -> np.ndarray:
    if path and os.path.exists(path):
        walk = np.fromfile(path, "<f8").reshape(-1, 3)[:rows]
    else:
        walk = np.random.default_rng(0).uniform(-0.05, 0.05, (rows, 3))
    return np.ascontiguousarray(walk / silp.ACTION_SCALE)


def timed(fn) -> tuple[float, float]:
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w0, time.process_time() - c0


def bench_vecenv(actions: np.ndarray, batch: int, reps: int) -> dict:
    v = silp.VecEnv(task=2, num_envs=batch, seed=0, max_steps=silp.MAX_EPISODE_STEPS)
    start = silp.Robot().ik(START_TCP)[0]
    calls = len(actions) // batch
    acts = actions[: calls * batch].reshape(calls, batch, 3)
    rates, cpu, coll = [], [], 0.0
    for _ in range(reps):
        for i in range(batch):
            v.reset_to(i, start, BOX, GOAL)
        n_coll = 0

        def run():
            nonlocal n_coll
            for k in range(calls):
                _, _, _, _, c, _ = v.step(acts[k])
                n_coll += int(c.sum())

        w, c = timed(run)
        rates.append(calls * batch / w)
        cpu.append(calls * batch / c)
        coll = n_coll / (calls * batch)
    return {"mode": f"vecenv_batch{batch}", "steps": calls * batch, "reps": rates, "cpu_reps": cpu, "coll_frac": coll}


def bench_task2_random(batch: int, reps: int, calls: int = 400) -> dict:
    """The training workload: Task 2 episodes (T = 100, auto-reset with the sampler) under
    uniform random actions; includes episode sampling and a realistic collision rate."""
    v = silp.VecEnv(task=2, num_envs=batch, seed=0)
    acts = np.random.default_rng(1).uniform(-1, 1, (calls, batch, 3))
    rates, cpu, coll = [], [], 0.0
    for r in range(reps):
        v.reset(seed=r)
        n_coll = 0

        def run():
            nonlocal n_coll
            for k in range(calls):
                n_coll += int(v.step(acts[k])[4].sum())

        w, c = timed(run)
        rates.append(calls * batch / w)
        cpu.append(calls * batch / c)
        coll = n_coll / (calls * batch)
    return {"mode": f"vecenv_task2_random_batch{batch}", "steps": calls * batch, "reps": rates, "cpu_reps": cpu, "coll_frac": coll}


def bench_single(actions: np.ndarray, reps: int, gym_api: bool) -> dict:
    if gym_api:
        env = silp.SilpReachEnv(task=2, max_steps=silp.MAX_EPISODE_STEPS)
        native = env.native
    else:
        native = silp.Env(task=2, max_steps=silp.MAX_EPISODE_STEPS)
        env = None
    start = silp.Robot().ik(START_TCP)[0]
    rows = [np.ascontiguousarray(a) for a in actions]
    rates, cpu = [], []
    for _ in range(reps):
        native.reset_to(start, BOX, GOAL)
        if gym_api:
            step = env.step

            def run():
                for a in rows:
                    _, _, term, _, _ = step(a)
                    if term:
                        native.reset_to(start, BOX, GOAL)
        else:
            step = native.step

            def run():
                for a in rows:
                    if step(a)[2]:
                        native.reset_to(start, BOX, GOAL)

        w, c = timed(run)
        rates.append(len(rows) / w)
        cpu.append(len(rows) / c)
    return {"mode": "gym_step_dict" if gym_api else "env_step", "steps": len(rows), "reps": rates, "cpu_reps": cpu}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--walk", default=os.environ.get("SILP_WALK", os.path.expanduser("~/anchors/walk_deltas.f64")))
    p.add_argument("--modes", default="vecenv,task2,gym,env")
    p.add_argument("--reps", type=int, default=5)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--steps", type=int, default=None,
                   help="steps per rep (default: 200000 for vecenv, 400 calls x batch for task2, 50000 for gym and env)")
    args = p.parse_args(argv)
    for mode in args.modes.split(","):
        if mode == "vecenv":
            r = bench_vecenv(load_walk(args.walk, args.steps or 200_000), args.batch, args.reps)
        elif mode == "task2":
            r = bench_task2_random(args.batch, args.reps, (args.steps or 400 * args.batch) // args.batch)
        elif mode == "gym":
            r = bench_single(load_walk(args.walk, args.steps or 50_000), args.reps, gym_api=True)
        elif mode == "env":
            r = bench_single(load_walk(args.walk, args.steps or 50_000), args.reps, gym_api=False)
        else:
            raise SystemExit(f"unknown mode {mode!r}; valid: vecenv, task2, gym, env")
        med = float(np.median(r["reps"]))
        line = {
            "kind": "rate",
            "sim": "silp",
            "arm": "ur5e_silp",
            "median": med,
            "cpu_median": float(np.median(r.pop("cpu_reps"))),
            "us_per_step": 1e6 / med,
            **r,
        }
        print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
