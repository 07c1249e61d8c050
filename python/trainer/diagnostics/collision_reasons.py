"""``silp-train diagnose collision-reasons``: where the -10s come from.

Plays the reachable evaluation draws with uniform random actions or an exported actor and
splits the collisions into workspace exits (the commanded TCP, f_s of the step, leaves the
paper's workspace) and contacts (everything else).

Usage: silp-train diagnose collision-reasons [random | ACTOR.safetensors ...] [--task 2]
       [--episodes 100] [--workspace-exit collision|stay]
Prints one JSON line per policy.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

import silp
from silp.obs import EE
from trainer.checkpoint import load_actor
from trainer.evaluate import reachable_draws

WS_LO, WS_HI = np.array([0.0, -0.3, 0.0]), np.array([0.8, 0.8, 0.6])
"""The paper's end-effector workspace (docs/DESIGN.md)."""


def tally(policy: str, task: int, episodes: int, seed: int, workspace_exit: str) -> dict:
    robot, env = silp.Robot(), silp.Env(task=task, workspace_exit=workspace_exit)
    actor = None if policy == "random" else load_actor(policy)
    rng = np.random.default_rng(0)
    steps = successes = exits = contacts = 0
    for k in reachable_draws(task, episodes, seed)[0]:
        obs = env.reset(silp.split_seed(seed, k))
        for _ in range(env.max_steps):
            if actor is None:
                act = rng.uniform(-1.0, 1.0, 3)
            else:
                with torch.no_grad():
                    act = actor(torch.as_tensor(obs[None], dtype=torch.float32))[0].numpy().astype(np.float64)
            ee = robot.f_s(obs, act)[EE]
            outside = bool((ee < WS_LO).any() or (ee > WS_HI).any())
            obs, _r, term, trunc, coll, success, _clip = env.step(act)
            steps += 1
            if coll:
                exits += outside
                contacts += not outside
            if term or trunc:
                successes += bool(success)
                break
    return {"policy": policy, "task": task, "workspace_exit": workspace_exit, "episodes": episodes, "steps": steps,
            "successes": successes, "collisions_workspace_exit": exits, "collisions_contact": contacts}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="silp-train diagnose collision-reasons", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("policies", nargs="*", default=["random"])
    p.add_argument("--task", type=int, default=2)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--workspace-exit", default="collision")
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    for pol in a.policies:
        print(json.dumps(tally(pol, a.task, a.episodes, a.seed, a.workspace_exit)), flush=True)
    return 0
