"""The paper's transition model ``f_s`` in torch, for a critic that sees where an action
leads (option ``critic_model_features``).

SILP already assumes ``f_s`` is known (paper Sec. III-B: it relabels planned paths through
it). Here the critic gets, besides ``(s, a)``, the predicted next end-effector position
``ee' = FK(clamp(j + 0.125 a))`` and its offset to the goal ``ee' - g``. Both are fixed,
differentiable functions of ``(s, a)``, so the critic is still a function Q(s, a); the
features only spare it learning the kinematics before it can tell which actions reach the
5 cm goal ball. Ours, not the paper's.

TCP with the gripper down (crates/silp-kin/src/ik.rs, UR's DH table, base at the origin):
``p_xy = x (c1, s1) + d4 (s1, -c1)``, ``p_z = d1 + a2 s2 + a3 s23 - d6 - tool`` with
``x = a2 c2 + a3 c23 - d5``. tests/python/test_trainer.py checks it against ``silp.Robot``.
"""

from __future__ import annotations

import torch

import silp
from silp.obs import GOAL

ACTION_SCALE = 0.125
"""Joint change per unit action (rad), as ``silp_kin::ACTION_SCALE``."""
D1, A2, A3, D4, D5, D6 = 0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996
"""UR5e DH values (docs/DESIGN.md)."""
TOOL = 0.235
"""Flange to TCP of the shipped URDF (the env's default tool length)."""
FEATURES = 6
"""Extra critic inputs: ee' (3) and ee' - g (3)."""


def tcp(j: torch.Tensor) -> torch.Tensor:
    """TCP positions (..., 3) of active joints (..., 3), gripper down."""
    q1, q2, q3 = j.unbind(-1)
    x = A2 * torch.cos(q2) + A3 * torch.cos(q2 + q3) - D5
    c1, s1 = torch.cos(q1), torch.sin(q1)
    z = D1 + A2 * torch.sin(q2) + A3 * torch.sin(q2 + q3) - D6 - TOOL
    return torch.stack([x * c1 + D4 * s1, x * s1 - D4 * c1, z], -1)


class ModelFeatures(torch.nn.Module):
    """``(obs, act) -> [ee', ee' - g]`` with ``ee' = tcp(clamp(j + 0.125 a, limits))``."""

    def __init__(self) -> None:
        super().__init__()
        lim = torch.as_tensor(silp.Robot().active_limits, dtype=torch.float32)
        self.register_buffer("lower", lim[:, 0].clone())
        self.register_buffer("upper", lim[:, 1].clone())

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        j = torch.maximum(torch.minimum(obs[..., :3] + ACTION_SCALE * act, self.upper), self.lower)
        ee = tcp(j)
        return torch.cat([ee, ee - obs[..., GOAL]], -1)


def predicted_reward(features: torch.Tensor, success_radius: float) -> tuple[torch.Tensor, torch.Tensor]:
    """The env's reward and goal flag for the step that :class:`ModelFeatures` predicts,
    collision aside (DESIGN.md §1): ``(+1, 1)`` if ``|ee' - g| < err``, else
    ``(-|ee' - g|, 0)``. Differentiable in the action outside the goal ball (the distance
    has a 1e-12 floor under the root so its gradient is finite at 0)."""
    dist = torch.sqrt((features[..., 3:6] ** 2).sum(-1) + 1e-12)
    reached = (dist < success_radius).to(features.dtype)
    return torch.where(reached > 0, torch.ones_like(dist), -dist), reached
