"""Type stubs of the native module ``silp._silp`` (see the Rust crate ``silp-py``)."""

from os import PathLike
from typing import Any, Callable, Sequence, TypedDict, final


import numpy as np
import numpy.typing as npt

from typing_extensions import TypeAlias, Unpack

_F64: TypeAlias = npt.NDArray[np.float64]
_Bool: TypeAlias = npt.NDArray[np.bool_]
_ArrayLike: TypeAlias = npt.ArrayLike

STATE_DIM: int
ACTION_SCALE: float
DEFAULT_SUCCESS_RADIUS: float
COLLISION_REWARD: float
SUCCESS_REWARD: float
MAX_NUM_ENVS: int
MAX_EPISODE_STEPS: int
MAX_RECOVERY_TRIES: int
MAX_ROLLOUT_EPISODES: int
MAX_PRM_SAMPLES: int
MAX_PRM_K: int
MAX_PRM_EDGES: int
MAX_PLAN_STATES: int
__version__: str

class _EnvSettings(TypedDict, total=False):
    """The keywords of ``EnvConfig`` after ``task``, which ``Env``, ``VecEnv`` and
    ``record_mcap`` also accept in place of ``config=``."""

    max_steps: int | None
    success_radius: float | None
    action_mode: str | None
    tool_length: float | None
    urdf: str | PathLike[str] | None
    recovery_tries: int | None
    scenario: str | None
    safety_filter: bool
    safety_margin: float | None
    workspace_exit: str | None
    collision_handling: str | None

@final
class EnvConfig:
    """Every setting of a reaching environment, checked once; None takes the default."""

    def __new__(cls, task: int | str | None = None, **settings: Unpack[_EnvSettings]) -> EnvConfig: ...
    @property
    def task(self) -> str: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def success_radius(self) -> float: ...
    @property
    def action_mode(self) -> str: ...
    @property
    def tool_length(self) -> float | None: ...
    @property
    def urdf(self) -> str | None: ...
    @property
    def recovery_tries(self) -> int: ...
    @property
    def scenario(self) -> str: ...
    @property
    def safety_filter(self) -> bool: ...
    @property
    def safety_margin(self) -> float | None: ...
    @property
    def workspace_exit(self) -> str: ...
    @property
    def collision_handling(self) -> str: ...
    @property
    def workspace(self) -> list[float]: ...
    @property
    def collision_reward(self) -> float: ...
    @property
    def success_reward(self) -> float: ...
    def to_dict(self) -> dict[str, Any]: ...
    def replace(self, **changes: Any) -> EnvConfig: ...
    def robot(self) -> Robot: ...

def split_seed(seed: int, index: int) -> int:
    """Per-env seed derived from a base seed (SplitMix64), as ``VecEnv`` uses."""

def record_mcap(
    path: str | PathLike[str],
    policy: Callable[[_F64], _ArrayLike],
    task: int | str | None = None,
    episodes: int = 10,
    seed: int = 0,
    draws: Sequence[int] | None = None,
    *,
    config: EnvConfig | None = None,
    **settings: Unpack[_EnvSettings],
) -> dict[str, Any]:
    """Rolls out ``policy`` on the evaluation episodes of ``task`` (or the listed draws) and writes an MCAP file."""

def plan_demos_batch(
    states: _ArrayLike,
    offsets: npt.NDArray[np.int64],
    reached: npt.NDArray[np.bool_] | None = None,
    d: float = 0.15,
    strategy: str = "final",
    check_edges: bool = False,
    edge_resolution: float = 0.02,
    seed: int = 0,
    finish_radius: float = 0.0,
    finish_max_actions: int = 4,
    env: EnvConfig | None = None,
) -> dict[str, Any]:
    """Plans SILP demonstrations (paper Alg. 1) for a batch of episodes in one call."""

def prm_plan(
    start_joints: _ArrayLike,
    obstacle: _ArrayLike,
    goal: _ArrayLike,
    samples: int = 100,
    k: int = 10,
    resolution: float = 0.02,
    seed: int = 0,
    env: EnvConfig | None = None,
) -> dict[str, Any]:
    """The PRM baseline: roadmap of ``samples`` configurations, A* from start to goal."""

def reward_batch(
    achieved: _ArrayLike,
    desired: _ArrayLike,
    collided: _Bool | None = None,
    success_radius: float | None = None,
) -> _F64:
    """The paper's reward for N transitions, as ``Env.step`` computes it."""

def success_batch(achieved: _ArrayLike, desired: _ArrayLike, success_radius: float | None = None) -> _Bool:
    """Whether each achieved point is within ``success_radius`` of its goal."""

@final
class Robot:
    """The UR5e model (gripper held down): FK, IK, Jacobian, f_s and f_a."""

    def __new__(cls, urdf: str | PathLike[str] | None = None, tool_length: float | None = None) -> Robot: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def active_limits(self) -> _F64: ...
    def full_joints(self, joints: _ArrayLike) -> _F64: ...
    def fk(self, q: _ArrayLike) -> _F64: ...
    def tcp(self, joints: _ArrayLike) -> _F64: ...
    def ik(self, position: _ArrayLike) -> _F64: ...
    def jacobian(self, joints: _ArrayLike) -> _F64: ...
    def f_s(self, state: _ArrayLike, action: _ArrayLike) -> _F64: ...
    def f_a(self, state: _ArrayLike, next_state: _ArrayLike) -> _F64: ...

@final
class Env:
    """One reaching environment (the paper's MDP)."""

    def __new__(
        cls,
        task: int | str | None = None,
        seed: int = 0,
        *,
        config: EnvConfig | None = None,
        **settings: Unpack[_EnvSettings],
    ) -> Env: ...
    def reset(self, seed: int | None = None) -> _F64: ...
    def reset_to(self, start_joints: _ArrayLike, obstacle: _ArrayLike, goal: _ArrayLike) -> _F64: ...
    def step(self, action: _ArrayLike) -> tuple[_F64, float, bool, bool, bool, bool, bool]: ...
    def observation(self) -> _F64: ...
    def collides(self, joints: _ArrayLike) -> bool: ...
    @property
    def last_action(self) -> _F64 | None: ...
    @property
    def recovering(self) -> bool: ...
    @property
    def collision_handling(self) -> str: ...
    @property
    def episode(self) -> dict[str, _F64] | None: ...
    @property
    def elapsed(self) -> int: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def success_radius(self) -> float: ...
    @property
    def task(self) -> int: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def config(self) -> EnvConfig: ...
    def sampler_stats(self) -> dict[str, int]: ...
    def filter_stats(self) -> dict[str, int]: ...

@final
class NativePolicy:
    """A trained actor (``actor.safetensors``) run in Rust without torch."""

    def __new__(cls, path: str | PathLike[str]) -> NativePolicy: ...
    @property
    def hidden(self) -> list[int]: ...
    @property
    def algo(self) -> str: ...
    def act(self, obs: _ArrayLike) -> _F64: ...

@final
class VecEnv:
    """N environments stepped in one call with same-step auto-reset."""

    def __new__(
        cls,
        task: int | str | None = None,
        num_envs: int = 1,
        seed: int = 0,
        *,
        config: EnvConfig | None = None,
        **settings: Unpack[_EnvSettings],
    ) -> VecEnv: ...
    def filter_stats(self) -> dict[str, int]: ...
    def executed_actions(self) -> _F64: ...
    def valid_actions(self, actions: _ArrayLike) -> _Bool: ...
    @property
    def collision_handling(self) -> str: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def success_radius(self) -> float: ...
    @property
    def config(self) -> EnvConfig: ...
    def reset(self, seed: int | None = None) -> _F64: ...
    def reset_seeds(self, seeds: Sequence[int]) -> _F64: ...
    def reset_to(self, index: int, start_joints: _ArrayLike, obstacle: _ArrayLike, goal: _ArrayLike) -> _F64: ...
    def step(self, actions: _ArrayLike) -> tuple[_F64, _F64, _Bool, _Bool, _Bool, _F64]: ...
    def step_into(
        self,
        actions: _ArrayLike,
        obs: _F64,
        reward: _F64,
        terminated: _Bool,
        truncated: _Bool,
        collided: _Bool,
        final_obs: _F64,
    ) -> None: ...
    def episodes(self) -> list[dict[str, _F64] | None]: ...
    def elapsed(self) -> npt.NDArray[np.uint32]: ...
    def sampler_stats(self) -> dict[str, int]: ...

