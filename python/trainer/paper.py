"""The numbers the paper reports, for side-by-side tables.

Luo, Kasaei, Schomaker, "Self-Imitation Learning by Planning", ICRA 2021: Table I (final
success rate, % over the test episodes, and training hours on Gazebo) and the planning-time
comparison in its experiments section (Task 2).
"""

from __future__ import annotations

# Table I: (final success rate %, training hours on Gazebo) per task; BC has no training time.
# Row labels are the ones trainer.report prints: "{ALGO}-{method}", and "BC".
TABLE_I: dict[str, dict[int, tuple[float, float | None]]] = {
    "DDPG-baseline": {1: (84.2, 11.86), 2: (79.0, 14.14), 3: (68.0, 16.9)},
    "DDPG-HER": {1: (88.6, 13.0), 2: (79.4, 14.95), 3: (50.0, 17.2)},
    "DDPG-SILP": {1: (98.8, 11.15), 2: (97.4, 13.12), 3: (92.0, 14.9)},
    "SAC-baseline": {1: (97.6, 9.16), 2: (86.4, 10.61), 3: (89.0, 11.54)},
    "SAC-HER": {1: (96.6, 9.65), 2: (87.2, 10.26), 3: (83.6, 11.53)},
    "SAC-SILP": {1: (98.6, 7.38), 2: (97.6, 8.43), 3: (93.8, 9.33)},
    "BC": {1: (87.5, None), 2: (72.5, None), 3: (70.07, None)},
}

# Task 2: pure PRM with 100 samples against the learned policy.
PLANNING_TIME = {
    "prm_samples": 100,
    "prm_s_per_episode": 18.988,
    "prm_success_rate": 0.80,
    "policy_s_per_episode": 0.131,
}
