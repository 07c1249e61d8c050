"""``silp-train diagnose far-stall-q``: what the critics of a run think at its far stalls.

For every ``far_stall`` line of ``silp-train diagnose failure-modes``'s output, replay the
episode with the run's checkpointed actor (deterministic) to its final state s, then compare

- ``q_pi``: the twin-critic minimum at the policy's own action there (|a| ~ 0: it stays),
  against ``g_stay`` = -|ee - g| / (1 - gamma), the true return of staying forever;
- ``q_prm``: the critics' value of the first action of a PRM path from s to the goal
  (``silp.prm_plan``, ``--samples``), against ``g_prm``, the true discounted return of that
  path stepped through the env (it reaches the goal: +1 at the end).

A critic that ranks ``q_pi`` above ``q_prm`` although ``g_prm`` > ``g_stay`` prefers standing
still to a path it could be shown; one that ranks them right while the actor still stays
is an actor that does not follow its critic.

Usage: silp-train diagnose far-stall-q RUN_DIR FAILURES.jsonl [--samples 500] [--task 2]
Prints one JSON line per far stall.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

import silp
from silp.obs import EE, GOAL, JOINTS, OBSTACLE
from trainer.checkpoint import load_agent
from trainer.diagnostics.failure_modes import replay_to_final


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="silp-train diagnose far-stall-q", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run_dir")
    p.add_argument("failures")
    p.add_argument("--samples", type=int, default=500)
    p.add_argument("--task", type=int, default=2)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--success-radius", type=float, default=silp.DEFAULT_SUCCESS_RADIUS)
    a = p.parse_args(argv)
    torch.set_num_threads(1)
    cfg, agent = load_agent(a.run_dir)
    env = silp.Env(task=a.task, max_steps=cfg.env.max_steps, success_radius=a.success_radius)
    path_env = silp.Env(task=a.task, max_steps=100_000, success_radius=a.success_radius)

    def q(s: np.ndarray, act: np.ndarray) -> float:
        o = agent.norm(torch.as_tensor(s[None], dtype=torch.float32))
        with torch.no_grad():
            return float(agent.q_min(agent.critics, o, torch.as_tensor(act[None], dtype=torch.float32))[0])

    with open(a.failures) as f:
        failures = [json.loads(line) for line in f if line.strip()]
    for d in failures:
        if d.get("kind") != "far_stall":
            continue
        s = replay_to_final(agent, env, silp.split_seed(a.seed, d["draw"])).copy()
        a_pi = agent.act(s[None], False, np.random.default_rng(0))[0]
        out = {"draw": d["draw"], "dist": round(float(np.linalg.norm(s[EE] - s[GOAL])), 3), "a_pi_max": round(float(np.abs(a_pi).max()), 4),
               "q_pi": round(q(s, a_pi), 2), "g_stay": round(-float(np.linalg.norm(s[EE] - s[GOAL])) / (1 - cfg.algo.gamma), 2)}
        plan = silp.prm_plan(s[JOINTS], s[OBSTACLE], s[GOAL], samples=a.samples, seed=0)
        if plan["outcome"] == "found":
            path_env.reset_to(s[JOINTS], s[OBSTACLE], s[GOAL])
            rews, term = [], False
            for act in plan["actions"]:
                _o, r, term, _t, _c, _s, _cl = path_env.step(np.ascontiguousarray(act))
                rews.append(r)
                if term:
                    break
            out.update({"prm_actions": len(rews), "prm_reaches": bool(term), "q_prm": round(q(s, np.asarray(plan["actions"][0])), 2),
                        "g_prm": round(float(sum(cfg.algo.gamma**k * r for k, r in enumerate(rews))), 2)})
        else:
            out["prm"] = plan["outcome"]
        print(json.dumps(out), flush=True)
    return 0
