"""silp.EnvConfig: the one home of the env settings, and how Env, VecEnv, record_mcap and
the planners take it."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import silp
from silp import obs


def test_defaults_are_the_papers_env():
    c = silp.EnvConfig()
    assert c.task == "task2"
    assert c.max_steps == 100
    assert c.success_radius == silp.DEFAULT_SUCCESS_RADIUS
    assert (c.action_mode, c.scenario, c.workspace_exit, c.collision_handling) == ("clip", "static", "collision", "store")
    assert c.tool_length is None and c.urdf is None and c.recovery_tries == 100
    assert not c.safety_filter and c.safety_margin is None
    assert (c.collision_reward, c.success_reward) == (silp.COLLISION_REWARD, silp.SUCCESS_REWARD)
    lo, hi = np.array(c.workspace[0::2]), np.array(c.workspace[1::2])
    ee = silp.VecEnv(num_envs=50, seed=3, config=c).reset(3)[:, obs.EE]
    assert (lo < hi).all() and ((ee >= lo) & (ee <= hi)).all()  # every start lies in the box
    assert silp.EnvConfig(3).task == "task3" and silp.EnvConfig("task2-wide").task == "task2-wide"


def test_to_dict_replace_pickle_and_repr_round_trip():
    c = silp.EnvConfig(3, max_steps=40, success_radius=0.03, safety_filter=True, safety_margin=0.05, collision_handling="skip")
    assert silp.EnvConfig(**c.to_dict()) == c
    assert pickle.loads(pickle.dumps(c)) == c
    assert c != silp.EnvConfig(3)
    r = c.replace(max_steps=60)
    assert r.max_steps == 60 and r.success_radius == 0.03 and r.safety_margin == 0.05 and c.max_steps == 40
    assert repr(c).startswith("EnvConfig(task='task3', max_steps=40, success_radius=0.03")
    assert "urdf" not in repr(c)  # unset settings are left out
    with pytest.raises(silp.InvalidConfigError, match="max_steps"):
        c.replace(max_steps=0)
    off = c.replace(safety_filter=False)  # turning the filter off drops its margin
    assert not off.safety_filter and off.safety_margin is None
    assert off.replace(safety_filter=True).safety_margin == 0.02


def test_a_safety_margin_without_the_filter_is_refused():
    for make in (silp.EnvConfig, silp.Env, lambda **k: silp.VecEnv(num_envs=2, **k)):
        with pytest.raises(silp.InvalidConfigError, match="safety_filter=True"):
            make(safety_margin=0.05)
    with pytest.raises(silp.InvalidConfigError, match="safety_filter=True"):
        silp.EnvConfig(safety_filter=True, safety_margin=0.05).replace(safety_filter=False, safety_margin=0.05)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"max_steps": 0}, silp.InvalidConfigError, "max_steps"),
        ({"max_steps": 2**40}, silp.InvalidConfigError, "max_steps"),
        ({"recovery_tries": -1}, silp.InvalidConfigError, "recovery_tries"),
        ({"success_radius": -0.1}, silp.InvalidConfigError, "success_radius"),
        ({"tool_length": float("nan")}, silp.InvalidConfigError, "tool_length"),
        ({"workspace_exit": "bounce"}, silp.UnknownNameError, "workspace_exit.*collision, stay"),
        ({"action_mode": "wrap"}, silp.UnknownNameError, "action_mode.*clip, strict"),
        ({"scenario": "teleport"}, silp.UnknownNameError, "teleport"),
        ({"collision_handling": "ignore"}, silp.UnknownNameError, "ignore"),
        ({"max_step": 10}, TypeError, "max_step"),
    ],
)
def test_bad_settings_are_named(kwargs, error, match):
    with pytest.raises(error, match=match):
        silp.EnvConfig(2, **kwargs)
    # Env, VecEnv and record_mcap read their keywords through the same constructor.
    with pytest.raises(error, match=match):
        silp.Env(2, **kwargs)
    with pytest.raises(error, match=match):
        silp.VecEnv(2, num_envs=2, **kwargs)


def test_config_or_keywords_give_the_same_env():
    c = silp.EnvConfig(3, max_steps=30, success_radius=0.2, workspace_exit="stay")
    by_config, by_keywords = silp.Env(seed=7, config=c), silp.Env(3, seed=7, max_steps=30, success_radius=0.2, workspace_exit="stay")
    assert by_config.config == by_keywords.config == c
    rng = np.random.default_rng(0)
    a, b = by_config.reset(), by_keywords.reset()
    for _ in range(30):
        np.testing.assert_array_equal(a, b)
        act = rng.uniform(-1, 1, 3)
        (a, ra, *_), (b, rb, *_) = by_config.step(act), by_keywords.step(act)
        assert ra == rb
    v = silp.VecEnv(num_envs=3, seed=7, config=c)
    assert v.config == c and v.max_steps == 30 and v.success_radius == 0.2


def test_config_and_keywords_together_are_refused():
    c = silp.EnvConfig(2)
    for make in (lambda **k: silp.Env(**k), lambda **k: silp.VecEnv(num_envs=2, **k)):
        with pytest.raises(silp.InvalidConfigError, match="not both"):
            make(config=c, max_steps=10)
        with pytest.raises(silp.InvalidConfigError, match="not both"):
            make(task=3, config=c)
    with pytest.raises(silp.InvalidConfigError, match="not both"):
        silp.record_mcap("never-written.mcap", lambda s: np.zeros(3), config=c, max_steps=5)


def test_record_mcap_takes_the_config(tmp_path):
    c = silp.EnvConfig(2, max_steps=5)
    out = silp.record_mcap(tmp_path / "a.mcap", lambda s: np.zeros(3), episodes=3, config=c)
    assert out["episodes"] == 3 and out["steps"] == 15  # the zero action never reaches: T = 5 each
    assert not (tmp_path / "never-written.mcap").exists()


def test_the_configs_robot_is_the_one_the_env_steps():
    c = silp.EnvConfig(2, tool_length=0.30)
    env = silp.Env(seed=1, config=c)
    s = env.reset()
    np.testing.assert_allclose(c.robot().tcp(s[obs.JOINTS]), s[obs.EE], atol=1e-12)
    assert np.linalg.norm(silp.Robot().tcp(s[obs.JOINTS]) - s[obs.EE]) > 0.06
    with pytest.raises(silp.UrdfNotFoundError, match="nowhere.urdf"):
        silp.EnvConfig(urdf="nowhere.urdf").robot()
