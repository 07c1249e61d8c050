"""silp: Self-Imitation Learning by Planning (Luo, Kasaei, Schomaker, ICRA 2021).

The simulator, kinematics and planner run in Rust (``silp._silp``); this package
re-exports them and adds gymnasium environments. Importing it registers the ids
``silp/Reach-Task1-v0``, ``silp/Reach-Task2-v0`` and ``silp/Reach-Task3-v0``.
"""

from silp._silp import ACTION_SCALE, DEFAULT_SUCCESS_RADIUS, STATE_DIM, Env, NativePolicy, Robot, VecEnv, __version__, plan_demos_batch, prm_plan, record_mcap, split_seed
from silp.errors import (
    EpisodeOverError,
    InvalidConfigError,
    InvalidInputError,
    JointLimitError,
    NonFiniteError,
    OutputError,
    PolicyFormatError,
    PolicyNotFoundError,
    SafetyFilterError,
    SamplerError,
    ShapeError,
    SilpError,
    UnknownNameError,
    UrdfError,
    UrdfNotFoundError,
)
from silp.gym_env import SilpReachEnv, SilpVectorEnv, compute_reward, register_envs

register_envs()

__all__ = [
    "ACTION_SCALE",
    "DEFAULT_SUCCESS_RADIUS",
    "STATE_DIM",
    "Env",
    "NativePolicy",
    "Robot",
    "VecEnv",
    "SilpReachEnv",
    "SilpVectorEnv",
    "compute_reward",
    "register_envs",
    "split_seed",
    "record_mcap",
    "plan_demos_batch",
    "prm_plan",
    "__version__",
    "SilpError",
    "InvalidInputError",
    "NonFiniteError",
    "ShapeError",
    "UnknownNameError",
    "JointLimitError",
    "InvalidConfigError",
    "UrdfError",
    "UrdfNotFoundError",
    "EpisodeOverError",
    "SamplerError",
    "OutputError",
    "PolicyNotFoundError",
    "PolicyFormatError",
    "SafetyFilterError",
]
