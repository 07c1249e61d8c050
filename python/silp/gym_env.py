"""Gymnasium environments over the native simulator.

Observations are goal-conditioned dicts, as gymnasium-robotics' ``GoalEnv`` and
Stable-Baselines3's ``HerReplayBuffer`` expect:

- ``observation`` (12,): joints j1..j3 (rad), end-effector xyz (m), obstacle box
  (xmin, xmax, ymin, ymax, zmin, zmax);
- ``achieved_goal`` (3,): end-effector xyz;
- ``desired_goal`` (3,): goal xyz.

Actions are in [-1, 1]^3 (joint change 0.125·a rad). Finite out-of-range actions are
clipped (as gymnasium's ``ClipAction`` wrapper would) and flagged in ``info["clipped"]``;
pass ``action_mode="strict"`` to raise ``ShapeError`` instead. NaN or inf raises
``NonFiniteError``. The env truncates itself after ``max_steps`` (default 100), so it
is registered without a ``TimeLimit`` wrapper.
"""

from __future__ import annotations

import secrets
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from silp import _silp
from silp import obs
from silp.render import render_rgb

__all__ = ["SilpReachEnv", "SilpVectorEnv", "compute_reward", "is_success", "register_envs"]


def compute_reward(achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any, success_radius: float = _silp.DEFAULT_SUCCESS_RADIUS) -> np.ndarray:
    """The paper's reward for (batches of) achieved and desired goals, computed by the env's
    own function (:func:`silp.reward_batch`).

    ``silp.SUCCESS_REWARD`` (+1) within ``success_radius``, ``silp.COLLISION_REWARD`` (-10)
    where ``info`` says the step collided, ``-|achieved - desired|`` otherwise. Goals may have
    any leading shape; ``info`` may be one dict, a sequence/array of dicts (as SB3's
    ``HerReplayBuffer`` passes), or None.
    """
    ag, dg, shape = _points(achieved_goal, desired_goal)
    collided = np.ascontiguousarray(_collided(info, shape), dtype=bool).reshape(-1)
    return _silp.reward_batch(ag, dg, collided, success_radius).reshape(shape)


def is_success(achieved_goal: np.ndarray, desired_goal: np.ndarray, success_radius: float = _silp.DEFAULT_SUCCESS_RADIUS) -> np.ndarray:
    """Whether each achieved goal is within ``success_radius`` of its desired goal (the env's
    success test, :func:`silp.success_batch`), for any leading shape."""
    ag, dg, shape = _points(achieved_goal, desired_goal)
    return _silp.success_batch(ag, dg, success_radius).reshape(shape)


def _points(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Broadcasts two goal arrays together and flattens them to (N, 3)."""
    ag, dg = np.broadcast_arrays(np.atleast_1d(np.asarray(achieved_goal, dtype=np.float64)), np.atleast_1d(np.asarray(desired_goal, dtype=np.float64)))
    shape = ag.shape[:-1]
    return ag.reshape(-1, ag.shape[-1]), dg.reshape(-1, dg.shape[-1]), shape


def _collided(info: Any, shape: tuple[int, ...]) -> np.ndarray:
    if info is None:
        return np.zeros(shape, dtype=bool)
    if isinstance(info, dict):
        c = info.get("collided", False)
        return np.broadcast_to(np.asarray(c, dtype=bool), shape)
    flat = np.asarray([bool(i.get("collided", False)) if isinstance(i, dict) else False for i in np.ravel(info)])
    return flat.reshape(shape)


def _spaces(robot: _silp.Robot) -> spaces.Dict:
    lim = robot.active_limits
    lo = np.concatenate([lim[:, 0], np.full(9, -2.0)])
    hi = np.concatenate([lim[:, 1], np.full(9, 2.0)])
    pos = spaces.Box(-2.0, 2.0, shape=(3,), dtype=np.float64)
    return spaces.Dict(
        {
            "observation": spaces.Box(lo, hi, dtype=np.float64),
            "achieved_goal": pos,
            "desired_goal": pos,
        }
    )


def _split(state: np.ndarray) -> dict[str, np.ndarray]:
    return {"observation": state[..., obs.OBSERVATION], "achieved_goal": state[..., obs.EE], "desired_goal": state[..., obs.GOAL]}


class SilpReachEnv(gym.Env):
    """The UR5e reaching task of SILP as a goal-conditioned gymnasium env.

    Args:
        task: 1, 2 or 3 (the paper's tasks), or "task2-wide" / "task3-wide"; None: 2, or
            the task of ``config``.
        render_mode: None or ``"rgb_array"`` (``render()`` returns a 240 x 320 RGB frame,
            :mod:`silp.render`; for recorded rollouts with every detail use MCAP).
        **kwargs: forwarded to ``silp.Env``: ``config=silp.EnvConfig(...)`` or its keywords
            (max_steps, success_radius, action_mode, tool_length, urdf, workspace_exit,
            collision_handling, recovery_tries, ...).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, task: int | str | None = None, render_mode: str | None = None, **kwargs: Any) -> None:
        _check_render_mode(render_mode)
        self.render_mode = render_mode
        self._env = _silp.Env(task, **kwargs)
        self._robot = self._env.robot
        self.observation_space = _spaces(self._env.robot)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.success_radius = self._env.success_radius
        self._seeded = False

    @property
    def native(self) -> _silp.Env:
        """The underlying ``silp.Env``."""
        return self._env

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(0, 2**63 - 1))
        self._seeded = True
        state = self._env.reset(seed)
        return _split(state), {"is_success": False}

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        state, reward, terminated, truncated, collided, success, clipped = self._env.step(action)
        info = {"is_success": success, "collided": collided, "clipped": clipped, "executed_action": self._env.last_action}
        return _split(state), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """The current state as a (240, 320, 3) uint8 frame with ``render_mode="rgb_array"``
        (the step clock is 10 Hz: one step is 0.1 s), else None."""
        if self.render_mode is None:
            return None
        return render_rgb(self._robot, self._env.observation(), self.success_radius)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Vectorised reward, equal to what ``step`` returns for the same goals and info."""
        return compute_reward(achieved_goal, desired_goal, info, self.success_radius)

    def compute_terminated(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Whether the goal is reached (the episode terminates)."""
        return is_success(achieved_goal, desired_goal, self.success_radius)

    def compute_truncated(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Never truncated by goals alone (the step limit is the env's own)."""
        return np.zeros(np.shape(achieved_goal)[:-1], dtype=bool)


class SilpVectorEnv(VectorEnv):
    """N SILP envs stepped in one native call (``silp.VecEnv``), same-step auto-reset.

    When env i finishes, ``infos["final_obs"]`` holds its last observation (a dict of
    (N, ...) arrays, valid where ``infos["_final_obs"]`` is True), ``infos["final_info"]``
    its last step's ``is_success`` / ``collided`` (valid where ``infos["_final_info"]``), and
    the returned observation is the first one of its next episode. Every info key ``k`` has
    gymnasium's mask ``_k``. Actions are float32 in the space (what SB3 and most libraries
    send); any float dtype is accepted.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self, num_envs: int = 1, task: int | str | None = None, max_episode_steps: int | None = None, render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        _check_render_mode(render_mode)
        self.render_mode = render_mode
        # gymnasium's make_vec passes the spec's step limit: it is the env's own T.
        if max_episode_steps is not None and kwargs.get("config") is None:
            kwargs.setdefault("max_steps", max_episode_steps)
        self._venv = _silp.VecEnv(task, num_envs=num_envs, **kwargs)
        self.num_envs = num_envs
        robot = self._venv.config.robot()
        self._robot = robot
        self._state: np.ndarray | None = None
        self.single_observation_space = _spaces(robot)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.success_radius = self._venv.success_radius
        self._seeded = False

    @property
    def native(self) -> _silp.VecEnv:
        """The underlying ``silp.VecEnv``."""
        return self._venv

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is None and not self._seeded:
            seed = secrets.randbits(63)  # fresh OS entropy, as gymnasium's unseeded reset
        self._seeded = True
        obs = self._venv.reset(seed).copy()
        self._state = obs
        return _split(obs), {}

    def step(self, actions: np.ndarray) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, dict]:
        obs, reward, terminated, truncated, collided, final_obs = self._venv.step(actions)
        done = terminated | truncated
        every = np.ones(self.num_envs, bool)
        success = terminated & ~collided
        infos: dict[str, Any] = {"is_success": success, "_is_success": every, "collided": collided.copy(), "_collided": every}
        if done.any():
            infos["final_obs"] = _split(final_obs.copy())
            infos["_final_obs"] = done.copy()
            infos["final_info"] = {"is_success": success & done, "_is_success": done.copy(), "collided": collided & done, "_collided": done.copy()}
            infos["_final_info"] = done.copy()
        self._state = obs.copy()
        return _split(self._state), reward.copy(), terminated.copy(), truncated.copy(), infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One (240, 320, 3) uint8 frame per env of the current states with
        ``render_mode="rgb_array"`` (a finished env shows its next episode's start), else None."""
        if self.render_mode is None or self._state is None:
            return None
        return tuple(render_rgb(self._robot, s, self.success_radius) for s in self._state)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Vectorised reward (see :func:`compute_reward`)."""
        return compute_reward(achieved_goal, desired_goal, info, self.success_radius)


def _check_render_mode(mode: str | None) -> None:
    if mode not in (None, "rgb_array"):
        raise _silp_errors().UnknownNameError(f"render_mode {mode!r}; valid: None, 'rgb_array' (the silp-env CLI writes MCAP for Foxglove)")


def _silp_errors() -> Any:
    from silp import errors

    return errors


def register_envs() -> None:
    """Registers ``silp/Reach-Task{1,2,3}-v0`` (single and vector entry points). Idempotent."""
    for task in (1, 2, 3):
        env_id = f"silp/Reach-Task{task}-v0"
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="silp.gym_env:SilpReachEnv",
            vector_entry_point="silp.gym_env:SilpVectorEnv",
            kwargs={"task": task},
            max_episode_steps=100,
            disable_env_checker=False,
        )
