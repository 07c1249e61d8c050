"""The 15-d state layout (paper Sec. III-B; ``silp_env::ReachEnv::observe``), by name:
``state[..., silp.obs.EE]`` is the TCP position. Every Python module indexes states through
these slices."""

from __future__ import annotations

JOINTS = slice(0, 3)
"""The three active joints (rad)."""
EE = slice(3, 6)
"""The TCP (end-effector) position (m)."""
OBSTACLE = slice(6, 12)
"""The obstacle box as ``(xmin, xmax, ymin, ymax, zmin, zmax)`` (m)."""
GOAL = slice(12, 15)
"""The goal position (m)."""
SCENE = slice(6, 15)
"""Obstacle and goal together: what a moving scenario changes."""
OBSERVATION = slice(0, 12)
"""The goal-conditioned ``observation`` of the gymnasium envs: joints, TCP and obstacle."""
DIM = 15
"""Length of a state (``silp.STATE_DIM``)."""
