"""Frames per second of ``render_mode="rgb_array"`` (:func:`silp.render.render_rgb`, 320 x 240)
on states of a random Task 2 walk: median of ``--rounds`` rounds of ``--frames`` frames.

Usage: python benches/bench_render.py [--frames 500] [--rounds 5]
Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

import silp
from silp.render import HEIGHT, WIDTH, render_rgb


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser()
    p.add_argument("--frames", type=int, default=500)
    p.add_argument("--rounds", type=int, default=5)
    a = p.parse_args(argv)
    env, robot, rng = silp.Env(task=2, seed=0), silp.Robot(), np.random.default_rng(0)
    states, o = [], env.reset()
    for _ in range(a.frames):
        o, _r, term, trunc, *_ = env.step(rng.uniform(-1, 1, 3))
        states.append(o.copy())
        if term or trunc:
            o = env.reset()
    rates = []
    for _ in range(a.rounds):
        t0 = time.perf_counter()
        for s in states:
            render_rgb(robot, s)
        rates.append(len(states) / (time.perf_counter() - t0))
    res = {"frame": f"{WIDTH}x{HEIGHT}", "frames": len(states), "rounds": a.rounds, "fps_median": round(statistics.median(rates), 1),
           "fps_rounds": [round(r, 1) for r in rates]}
    print(json.dumps(res))
    return res


if __name__ == "__main__":
    main()
