"""``silp-train diagnose greedy-reach``: a learning-free reference on the fixed evaluation episodes.

The resolved-rate controller ``a = J^+ (g - ee) / 0.125`` (scaled into [-1, 1]^3), which
ignores the obstacle, plays draws ``0 .. episodes-1`` of the evaluation seed.

It shows how much of a task a policy could solve by heading straight for the goal, and
how much needs a detour or a change of IK family. Collisions cost the step (the env puts
the arm back and takes a random recovery action), so it can still succeed after one.

Usage: silp-train diagnose greedy-reach [--task 2] [--episodes 300] [--seed 12345]
Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import silp
from silp.obs import EE, GOAL, JOINTS


def greedy_action(robot: silp.Robot, obs: np.ndarray) -> np.ndarray:
    dq = np.linalg.lstsq(np.asarray(robot.jacobian(obs[JOINTS])), obs[GOAL] - obs[EE], rcond=None)[0] / 0.125
    m = np.abs(dq).max()
    return dq / m if m > 1.0 else dq


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="silp-train diagnose greedy-reach", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", type=int, default=2)
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--seed", type=int, default=12345)
    a = p.parse_args(argv)
    env = silp.Env(task=a.task, seed=0)
    success, collided, closest = 0, 0, []
    for ep in range(a.episodes):
        obs = env.reset(silp.split_seed(a.seed, ep))
        best, hit = np.inf, False
        while True:
            obs, _, term, trunc, coll, *_ = env.step(greedy_action(env.robot, obs))
            hit |= coll
            best = min(best, float(np.linalg.norm(obs[EE] - obs[GOAL])))
            if term or trunc:
                break
        success += term
        collided += hit
        closest.append(best)
    print(json.dumps({
        "task": a.task, "episodes": a.episodes, "success_rate": success / a.episodes,
        "episodes_with_collision": collided / a.episodes, "median_closest_m": float(np.median(closest)),
    }))
    return 0
