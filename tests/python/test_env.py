"""silp.Env / silp.VecEnv: determinism, semantics, errors, hostile inputs."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import silp


def run(env, seed, steps=300):
    rng = np.random.default_rng(seed)
    out = [env.reset(seed).copy()]
    for _ in range(steps):
        s, r, term, trunc, coll, succ, clip = env.step(rng.uniform(-1, 1, 3))
        out.append(np.append(s, [r, coll]))
        if term or trunc:
            out.append(env.reset())
    return np.concatenate(out)


def test_same_seed_same_episode_bit_identical():
    a = run(silp.Env(task=3), 7)
    b = run(silp.Env(task=3), 7)
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != run(silp.Env(task=3), 8).tobytes()


def test_unknown_task_lists_valid():
    with pytest.raises(silp.UnknownNameError, match="1, 2, 3"):
        silp.Env(task=9)
    with pytest.raises(silp.UnknownNameError):
        silp.Env(task="task4")
    with pytest.raises(silp.UnknownNameError, match="clip"):
        silp.Env(action_mode="wrap")
    with pytest.raises(silp.InvalidConfigError, match="max_steps"):
        silp.Env(max_steps=0)


def test_step_errors_change_nothing():
    env = silp.Env(seed=3)
    with pytest.raises(silp.EpisodeOverError):
        env.step(np.zeros(3))
    s0 = env.reset()
    with pytest.raises(silp.NonFiniteError):
        env.step(np.array([np.nan, 0, 0]))
    with pytest.raises(silp.ShapeError):
        env.step(np.zeros(4))
    with pytest.raises(silp.ShapeError):
        env.step(np.zeros((1, 3)))
    assert env.elapsed == 0
    np.testing.assert_array_equal(env.observation(), s0)
    strict = silp.Env(seed=3, action_mode="strict")
    strict.reset()
    with pytest.raises(silp.ShapeError, match="outside"):
        strict.step(np.array([0, 1.5, 0]))


def test_reset_to_validates():
    env = silp.Env()
    env.reset()
    ep = env.episode
    s = env.reset_to(ep["start_joints"], ep["obstacle"], ep["goal"])
    np.testing.assert_allclose(s[3:6], ep["start_ee"], atol=1e-12)
    with pytest.raises(silp.JointLimitError):
        env.reset_to(np.array([0.0, 1.0, 0.0]), ep["obstacle"], ep["goal"])
    with pytest.raises(silp.InvalidInputError, match="collides"):
        env.reset_to(ep["start_joints"], np.array([-1, 1, -1, 1, 0, 1.0]), ep["goal"])
    o, g = ep["obstacle"], ep["goal"]
    centre = np.array([(o[0] + o[1]) / 2, (o[2] + o[3]) / 2, (o[4] + o[5]) / 2])
    for goal, why in [
        ([1e200, 0.0, 0.0], "outside the workspace"), ([0.4, 0.2, -0.05], "outside the workspace"),
        (centre, "inside the obstacle"),
    ]:
        with pytest.raises(silp.InvalidInputError, match=why):
            env.reset_to(ep["start_joints"], o, np.asarray(goal))
    for box in ([0.5, 0.4, 0.1, 0.3, 0.0, 0.3], [0.3, 0.5, 0.1, 0.3, -0.2, 0.3]):
        with pytest.raises(silp.InvalidInputError, match="obstacle .* needs"):
            env.reset_to(ep["start_joints"], np.asarray(box), g)
    # A rejected episode changes nothing: the env still plays the last valid one.
    np.testing.assert_array_equal(env.observation(), s)


def test_vec_env_buffers_and_autoreset():
    v = silp.VecEnv(task=2, num_envs=16, seed=5, max_steps=10)
    obs = v.reset()
    assert obs.shape == (16, 15)
    rng = np.random.default_rng(0)
    finished = 0
    for _ in range(25):
        o, r, te, tr, co, fo = v.step(rng.uniform(-1, 1, (16, 3)))
        assert o is obs  # the object's own buffer, no per-step allocation
        done = te | tr
        finished += done.sum()
        assert np.isfinite(o).all() and np.isfinite(r).all()
        assert (r[co] == -10).all()
        if done.any():
            assert np.isfinite(fo[done]).all()
    assert finished >= 16 * 2
    assert (v.elapsed() < 10).all()


def test_vec_env_step_into_and_errors():
    n = 4
    v = silp.VecEnv(num_envs=n, seed=1)
    v.reset(seed=2)
    bufs = [np.zeros((n, 15)), np.zeros(n), np.zeros(n, bool), np.zeros(n, bool), np.zeros(n, bool), np.zeros((n, 15))]
    v.step_into(np.zeros((n, 3)), *bufs)
    assert np.isfinite(bufs[0]).all() and (bufs[0] != 0).any()
    with pytest.raises(silp.ShapeError):
        v.step(np.zeros((n + 1, 3)))
    a = np.zeros((n, 3))
    a[2, 1] = np.inf
    with pytest.raises(silp.NonFiniteError, match="env 2"):
        v.step(a)
    with pytest.raises(silp.ShapeError):
        v.step_into(np.zeros((n, 3)), np.zeros((n, 14)), *bufs[1:])
    with pytest.raises(silp.InvalidConfigError):
        silp.VecEnv(num_envs=0)


def test_vec_env_seeding_matches_single_envs():
    v = silp.VecEnv(task=1, num_envs=3, seed=11)
    obs = v.reset().copy()
    for i in range(3):
        e = silp.Env(task=1, seed=silp.split_seed(11, i))
        np.testing.assert_array_equal(e.reset(), obs[i])


WS_LO, WS_HI = np.array([0.0, -0.3, 0.0]), np.array([0.8, 0.8, 0.6])


def exit_walk(mode, steps=600):
    """Random actions on Task 2 (seed 5); per step: (commanded TCP outside the workspace,
    state before, step result). In-step collision handling, so that every step executes
    its commanded action."""
    robot, rng = silp.Robot(), np.random.default_rng(3)
    env = silp.Env(task=2, seed=5, workspace_exit=mode, collision_handling="in-step")
    o, out = env.reset(), []
    for _ in range(steps):
        a = rng.uniform(-1, 1, 3)
        ee = robot.f_s(o, a)[3:6]
        outside = bool((ee < WS_LO).any() or (ee > WS_HI).any())
        res = env.step(a)
        out.append((outside, o, res))
        o = env.reset() if res[2] or res[3] else res[0]
    return out


def test_workspace_exit_stay_refuses_the_motion_and_keeps_the_reward():
    stay, coll = exit_walk("stay"), exit_walk("collision")
    first = next(t for t, (outside, _, res) in enumerate(stay) if outside and not res[4])
    for t in range(first):  # identical until the first exit that touches nothing
        np.testing.assert_array_equal(stay[t][2][0], coll[t][2][0])
    assert coll[first][0] and coll[first][2][4] and coll[first][2][1] == -10.0
    blocked = 0
    for outside, o, (s, r, term, trunc, collided, succ, _clip) in stay:
        if outside and not collided:  # refused: the arm stays, the usual reward
            blocked += 1
            np.testing.assert_array_equal(s, o)
            assert r == pytest.approx(-np.linalg.norm(o[3:6] - o[12:15]), abs=1e-12)
        elif outside:  # it also touched the table or the obstacle: still a collision
            assert r == -10.0
    assert blocked > 20, blocked
    assert all(res[4] and res[1] == -10.0 for outside, _, res in coll if outside), "the default: every exit is a collision"
    with pytest.raises(silp.UnknownNameError, match="collision, stay"):
        silp.VecEnv(num_envs=2, workspace_exit="clip")


@given(hnp.arrays(np.float64, (8, 3), elements=st.floats(allow_nan=True, allow_infinity=True, width=64)))
def test_hostile_actions_never_nan(actions):
    v = silp.VecEnv(num_envs=8, seed=0)
    v.reset()
    if not np.isfinite(actions).all():
        with pytest.raises(silp.NonFiniteError):
            v.step(actions)
        return
    o, r, *_ = v.step(actions)
    assert np.isfinite(o).all() and np.isfinite(r).all()


@given(st.one_of(st.none(), st.text(max_size=5), st.lists(st.floats(), max_size=5), st.integers()))
def test_hostile_action_objects_raise_named_errors(obj):
    env = silp.Env()
    env.reset()
    try:
        env.step(obj)
    except silp.SilpError:
        pass


@pytest.mark.parametrize(
    "action", [np.array([0.1 + 1j, 0, 0]), ["0.1", "0", "0"], np.array(["0.1", "0", "0"]), [np.datetime64("2026-01-01")] * 3, [object()] * 3]
)
def test_non_real_actions_are_shape_errors_not_silent_casts(action):
    env = silp.Env(seed=0)
    s = env.reset(0)
    with pytest.raises(silp.ShapeError, match="real numbers"):
        env.step(action)
    np.testing.assert_array_equal(env.observation(), s)
    assert env.elapsed == 0
    env.step(np.array([1, 0, 0], np.int32))  # integers and bools are real numbers
    assert env.elapsed == 1
