"""Zero-action rows: for visited states s, the transition ``(s, 0, r(s), s)`` that the
paper's own model gives without a collision check (``f_s(s, 0) = s``, and s was visited, so
it is free). Option ``stay_fraction`` (ours, not the paper's).

Why: the policies of our SAC-SILP Task 2 runs fail by stalling: the deterministic action is
exactly 0 at a fixed point 6 cm to 55 cm from the goal. There the critic rates standing
still far above its true worth: -3.8 against -18.9 at a stall 43 cm out, +0.62 against -2.6 at
one 6 cm out (benches/final_state_probe.py, a probe since removed; git history; docs/DESIGN.md).
Standing still forever is worth ``-d / (1 - gamma)``; the behaviour policy explores, so such
transitions are rare in the replay data and the critic extrapolates from neighbours whose
episodes went on to the goal.
These rows give the TD targets ``r(s) + gamma Q(s, pi(s))`` at ``a = 0`` directly.
"""

from __future__ import annotations

import numpy as np

import silp
from silp.obs import EE, GOAL


def stay_rows(obs: np.ndarray, fraction: float, rng: np.random.Generator, success_radius: float) -> tuple[np.ndarray, ...]:
    """Rows ``(s, 0, r, s, done)`` for a random ``fraction`` of the states ``obs`` (in their
    order), with the env's reward and goal flag for a step that ends in s
    (``silp.compute_reward``; done where it is ``silp.SUCCESS_REWARD``): ``+1`` and done
    within ``success_radius`` of the goal, else ``-|ee - g|``."""
    keep = rng.random(len(obs)) < fraction
    s = obs[keep]
    rew = silp.compute_reward(s[:, EE], s[:, GOAL], None, success_radius)
    done = rew == silp.SUCCESS_REWARD
    return s, np.zeros((len(s), 3)), rew, s.copy(), done.astype(np.float64)
