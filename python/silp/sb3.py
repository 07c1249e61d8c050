"""Stable-Baselines3's ``VecEnv`` interface over the native ``silp.VecEnv``: every env steps in
one Rust call (GIL released), instead of SB3's ``DummyVecEnv`` looping over gymnasium envs
in Python. Needs ``stable-baselines3`` (``pip install stable-baselines3``).

Observations are the goal-conditioned dicts of :class:`silp.SilpReachEnv` (``observation``,
``achieved_goal``, ``desired_goal``), so SB3's ``MultiInputPolicy`` and ``HerReplayBuffer``
work unchanged: HER calls ``env_method("compute_reward", ...)``, answered by
:func:`silp.compute_reward`. SB3's conventions: ``dones = terminated | truncated``; a finished
env's ``infos[i]`` carries ``terminal_observation`` and ``TimeLimit.truncated``, and the
returned observation is its next episode's first (same-step auto-reset, as the native env).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from silp import _silp
from silp.gym_env import _spaces, _split, compute_reward
from silp.render import render_rgb


class SB3VecEnv(VecEnv):
    """``num_envs`` SILP envs of ``task`` as one SB3 ``VecEnv``; ``env_kwargs`` go to
    ``silp.VecEnv`` (``config=silp.EnvConfig(...)`` or its keywords). Env i plays the
    episodes of ``split_seed(seed, i)`` as in ``silp.VecEnv``."""

    def __init__(self, task: int | str | None = None, num_envs: int = 1, seed: int = 0, **env_kwargs: Any) -> None:
        self.render_mode = "rgb_array"  # get_images() draws silp.render frames
        self._venv = _silp.VecEnv(task, num_envs=num_envs, seed=seed, **env_kwargs)
        self._robot = self._venv.config.robot()
        super().__init__(num_envs, _spaces(self._robot), spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32))
        self.success_radius = self._venv.success_radius
        self._seed = seed
        self._actions: np.ndarray | None = None
        self._state: np.ndarray | None = None

    @property
    def native(self) -> _silp.VecEnv:
        """The underlying ``silp.VecEnv``."""
        return self._venv

    def reset(self) -> dict[str, np.ndarray]:
        seeds = [s for s in self._seeds if s is not None] if self._seeds else []
        seed = seeds[0] if seeds else self._seed
        self._reset_seeds()
        self._state = self._venv.reset(seed).copy()
        return _split(self._state)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 3)

    def step_wait(self) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, list[dict]]:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        obs, reward, terminated, truncated, collided, final_obs = self._venv.step(self._actions)
        self._actions = None
        done = terminated | truncated
        infos: list[dict] = []
        final = _split(final_obs)
        for i in range(self.num_envs):
            info: dict[str, Any] = {"is_success": bool(terminated[i] and not collided[i]), "collided": bool(collided[i])}
            if done[i]:
                info["terminal_observation"] = {k: v[i].copy() for k, v in final.items()}
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos.append(info)
        self._state = obs.copy()
        return _split(self._state), reward.astype(np.float32), done.copy(), infos

    def close(self) -> None:
        pass

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self._state is None:
            return [None] * self.num_envs
        return [render_rgb(self._robot, s, self.success_radius) for s in self._state]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        if method_name != "compute_reward":
            raise AttributeError(f"SB3VecEnv answers env_method only for compute_reward, not {method_name!r}")
        achieved, desired, info = method_args
        r = compute_reward(achieved, desired, info, self.success_radius)
        return [r for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
