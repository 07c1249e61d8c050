"""Time of SILP demo planning from Python: one `plan_demos_batch` call for a batch of
episodes of random-policy Task 2 rollouts (T = 100, so ~100 states each), and the PRM
baseline per query at several sample counts.

Usage: python benches/bench_planner.py [--episodes 64] [--reps 20] [--prm-episodes 50] [--prm-samples 100,500,2000]
Prints one JSON line for the demo planner, then one per PRM sample count.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import silp


def rollouts(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = silp.VecEnv(task=2, num_envs=n, seed=seed)
    obs = v.reset(seed).copy()
    rng = np.random.default_rng(seed)
    states = [[o] for o in obs]
    done = np.zeros(n, bool)
    reached = np.zeros(n, bool)
    for _ in range(v.max_steps):
        o, r, te, tr, co, fo = v.step(rng.uniform(-1, 1, (n, 3)))
        for i in np.flatnonzero(~done):
            states[i].append(fo[i].copy() if (te[i] or tr[i]) else o[i].copy())
        reached |= te & ~done
        done |= te | tr
        if done.all():
            break
    flat = np.ascontiguousarray(np.concatenate([np.array(s) for s in states]))
    offsets = np.cumsum([0] + [len(s) for s in states]).astype(np.int64)
    return flat, offsets, reached


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--episodes", type=int, default=64)
    p.add_argument("--reps", type=int, default=20)
    p.add_argument("--prm-episodes", type=int, default=50, help="Task 2 episodes the PRM baseline plans")
    p.add_argument("--prm-samples", default="100,500,2000", help="comma list of PRM sample counts")
    args = p.parse_args(argv)
    flat, offsets, reached = rollouts(args.episodes, 0)
    times = []
    for _ in range(args.reps):
        t0 = time.perf_counter()
        out = silp.plan_demos_batch(flat, offsets, reached=reached)
        times.append(time.perf_counter() - t0)
    print(json.dumps({
        "bench": "plan_demos_batch", "episodes": args.episodes, "states": int(len(flat)),
        "demo_transitions": int(len(out["rew"])), "median_ms": 1e3 * float(np.median(times)),
        "min_ms": 1e3 * float(np.min(times)),
    }))
    env = silp.Env(task=2, seed=2021)
    eps = []
    for _ in range(args.prm_episodes):
        env.reset()
        eps.append(env.episode)
    for samples in (int(n) for n in args.prm_samples.split(",")):
        tot, found = [], 0
        for k, ep in enumerate(eps):
            r = silp.prm_plan(ep["start_joints"], ep["obstacle"], ep["goal"], samples=samples, seed=k)
            tot.append(r["build_s"] + r["query_s"])
            found += r["outcome"] == "found"
        print(json.dumps({"bench": "prm_task2", "samples": samples, "episodes": len(eps), "success_rate": found / len(eps),
                          "median_ms_per_query": 1e3 * float(np.median(tot))}))


if __name__ == "__main__":
    main()
