"""What the critics of a run think at its near-goal stalls: for every ``near_stall`` line of
``benches/failure_modes.py``'s output, replay the episode with the run's checkpointed actor,
then score a grid of actions at the final state with the twin-critic minimum.

Usage: python benches/stall_q_probe.py RUN_DIR FAILURES.jsonl [--grid 21]
(FAILURES.jsonl: ``python benches/failure_modes.py RUN_DIR/actor.safetensors > FAILURES.jsonl``.)
Prints one JSON line per stall: Q of the policy's action, the largest Q on the grid, the
largest Q among the grid actions that land in the goal ball without a collision (their
true Q is +1: the step ends the episode), whether the grid's argmax is one of them, Q along
the straight action towards the goal's nearest IK solution (11 points from 0 to that action,
clipped to [-1, 1]), and the critic's action gradient at the policy's action (its norm and
its cosine with that goal action).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

import silp
from trainer.checkpoint import load_agent
from trainer.model_features import ACTION_SCALE

sys.path.insert(0, str(Path(__file__).parent))
from failure_modes import action_grid, reaching_actions, replay_to_final  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("run_dir")
    p.add_argument("failures")
    p.add_argument("--grid", type=int, default=21)
    a = p.parse_args()
    torch.set_num_threads(1)
    cfg, agent = load_agent(a.run_dir)
    env = silp.Env(task=cfg.task)
    lower, upper = env.robot.active_limits[:, 0], env.robot.active_limits[:, 1]
    grid = action_grid(a.grid)
    for line in open(a.failures):
        d = json.loads(line)
        if d.get("kind") != "near_stall":
            continue
        obs = replay_to_final(agent, env, silp.split_seed(cfg.eval_seed, d["draw"]))
        reach = reaching_actions(env, obs, grid)
        # the networks' input: normalised states, as in Agent.update (identity with obs_norm off)
        o = agent.norm(torch.as_tensor(np.repeat(obs[None], len(grid), 0), dtype=torch.float32))
        with torch.no_grad():
            q = agent.q_min(agent.critics, o, torch.as_tensor(grid, dtype=torch.float32)).numpy()
            q_pi = agent.q_min(agent.critics, o[:1], agent.actor(o[:1])).item()
        ik = np.atleast_2d(env.robot.ik(obs[12:15]))
        a_goal = (ik[np.argmin(np.abs(ik - obs[:3]).sum(1))] - obs[:3]) / ACTION_SCALE
        line = torch.as_tensor(np.clip(np.linspace(0.0, 1.0, 11)[:, None] * a_goal, -1.0, 1.0), dtype=torch.float32)
        a_pi = agent.actor(o[:1]).detach().requires_grad_(True)
        agent.q_min(agent.critics, o[:1], a_pi).sum().backward()
        g = a_pi.grad[0].numpy().astype(np.float64)
        with torch.no_grad():
            q_line = agent.q_min(agent.critics, o[:11], line).numpy()
        print(json.dumps({"draw": d["draw"], "final_dist": d["final_dist"], "q_policy": round(q_pi, 3),
                          "q_max_grid": round(float(q.max()), 3), "q_max_reaching": round(float(q[reach].max()), 3) if reach.any() else None,
                          "reaching_actions": int(reach.sum()), "argmax_reaches": bool(reach[q.argmax()]),
                          "goal_action_max": round(float(np.abs(a_goal).max()), 2),
                          "goal_action_free": not env.collides(np.clip(obs[:3] + ACTION_SCALE * np.clip(a_goal, -1, 1), lower, upper)),
                          "q_along_goal_action": [round(float(x), 2) for x in q_line],
                          "dq_da_norm": round(float(np.linalg.norm(g)), 3),
                          "dq_da_cos_goal": round(float(g @ a_goal / (np.linalg.norm(g) * np.linalg.norm(a_goal) + 1e-12)), 2)}))


if __name__ == "__main__":
    main()
