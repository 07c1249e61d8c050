"""SILP planning and the PRM baseline through the binding."""

import numpy as np
import pytest

import silp


def rollouts(n=6, seed=0, steps=60):
    env = silp.Env(task=2, seed=seed, max_steps=steps)
    rng = np.random.default_rng(seed)
    eps, reached = [], []
    for _ in range(n):
        s = [env.reset()]
        while True:
            st, r, term, trunc, coll, succ, _ = env.step(rng.uniform(-1, 1, 3))
            s.append(st)
            if term or trunc:
                break
        eps.append(np.array(s))
        reached.append(term)
    return eps, np.array(reached)


def pack(eps):
    return np.ascontiguousarray(np.concatenate(eps)), np.cumsum([0] + [len(e) for e in eps]).astype(np.int64)


@pytest.mark.parametrize("strategy", ["final", "closest", "random"])
def test_demos_replay_through_f_s_and_rewards_match(strategy):
    eps, reached = rollouts()
    states, offsets = pack(eps)
    out = silp.plan_demos_batch(states, offsets, reached=reached, strategy=strategy, seed=3)
    n = len(out["rew"])
    assert n > 0 and out["obs"].shape == (n, 15) and out["act"].shape == (n, 3)
    assert np.abs(out["act"]).max() <= 1.0 + 1e-9
    robot = silp.Robot()
    np.testing.assert_allclose(robot.f_s(out["obs"], out["act"]), out["next_obs"], atol=1e-9)
    # consecutive transitions of one demo chain: next_obs[t] == obs[t+1]
    same = out["episode"][1:] == out["episode"][:-1]
    np.testing.assert_allclose(out["next_obs"][:-1][same], out["obs"][1:][same], atol=1e-12)
    goal = out["obs"][:, 12:15]
    expect = silp.compute_reward(out["next_obs"][:, 3:6], goal, None)
    np.testing.assert_array_equal(out["rew"], expect)
    # a demo is never longer than the raw trajectory to its goal node
    for e in range(len(eps)):
        assert (out["episode"] == e).sum() <= out["goal_index"][e]
    assert set(out["source"]) <= {"planned", "raw_segment", "empty"}


def test_planners_plan_for_the_envs_tool_length_and_urdf(tmp_path):
    """States from an env with a 0.30 m tool: planned with tool_length=0.30 the demos replay
    through that robot's f_s; the planner of the shipped 0.235 m tool refuses them (their
    TCP is 6.5 cm from its FK)."""
    config = silp.EnvConfig(2, max_steps=40, tool_length=0.30)
    env = silp.Env(seed=4, config=config)
    rng = np.random.default_rng(4)
    eps = []
    for _ in range(4):
        s = [env.reset()]
        while True:
            st, _, term, trunc, *_ = env.step(rng.uniform(-1, 1, 3))
            s.append(st)
            if term or trunc:
                break
        eps.append(np.array(s))
    states, offsets = pack(eps)
    out = silp.plan_demos_batch(states, offsets, env=env.config)
    assert len(out["rew"]) > 0
    long_tool = silp.Robot(tool_length=0.30)
    np.testing.assert_allclose(long_tool.f_s(out["obs"], out["act"]), out["next_obs"], atol=1e-9)
    with pytest.raises(silp.InvalidInputError, match=r"0\.06499"):
        silp.plan_demos_batch(states, offsets)
    # The same config picks the robot of prm_plan, and a missing URDF is named.
    ep = env.episode
    found = silp.prm_plan(ep["start_joints"], ep["obstacle"], ep["goal"], samples=300, env=config)
    assert found["outcome"] == "found"
    np.testing.assert_allclose(long_tool.tcp(found["waypoints"][-1]), ep["goal"], atol=1e-6)
    shipped = silp.prm_plan(ep["start_joints"], ep["obstacle"], ep["goal"], samples=300)
    assert np.linalg.norm(long_tool.tcp(shipped["waypoints"][-1]) - ep["goal"]) > 0.06
    with pytest.raises(silp.UrdfNotFoundError, match="nowhere.urdf"):
        silp.prm_plan(ep["start_joints"], ep["obstacle"], ep["goal"], env=silp.EnvConfig(urdf=tmp_path / "nowhere.urdf"))
    with pytest.raises(silp.UrdfNotFoundError, match="nowhere.urdf"):
        silp.plan_demos_batch(states, offsets, env=silp.EnvConfig(urdf=tmp_path / "nowhere.urdf"))


def test_goal_completion_segments_replay_and_end_at_the_real_goal():
    eps, _ = rollouts(8, seed=2)
    for e in eps:  # a goal 7 cm above the middle state: some visited states lie near it
        e[:, 12:15] = e[len(e) // 2, 3:6] + [0.0, 0.0, 0.07]
    states, offsets = pack(eps)
    reached = np.zeros(len(eps), bool)
    plain = silp.plan_demos_batch(states, offsets, reached=reached)
    out = silp.plan_demos_batch(states, offsets, reached=reached, finish_radius=0.15)
    ft = out["finish_transitions"]
    assert (plain["finish_transitions"] == 0).all() and ft.sum() > 0
    assert len(out["rew"]) == len(plain["rew"]) + ft.sum()
    robot, env = silp.Robot(), silp.Env(task=2, seed=0)
    np.testing.assert_allclose(robot.f_s(out["obs"], out["act"]), out["next_obs"], atol=1e-9)
    assert np.abs(out["act"]).max() <= 1.0 + 1e-9
    for e in range(len(eps)):  # each episode: its SILP demo as before, then the segments
        rows = np.flatnonzero(out["episode"] == e)
        n_plain = int((plain["episode"] == e).sum())
        np.testing.assert_array_equal(out["act"][rows[:n_plain]], plain["act"][plain["episode"] == e])
        seg = rows[n_plain:]
        assert len(seg) == ft[e]
        if len(seg):
            np.testing.assert_array_equal(out["obs"][seg, 12:15], np.broadcast_to(eps[e][0, 12:15], (len(seg), 3)))
            assert out["done"][seg[-1]] and out["rew"][seg[-1]] == 1.0
            ends = seg[out["done"][seg]]
            assert (np.linalg.norm(out["next_obs"][ends, 3:6] - out["next_obs"][ends, 12:15], axis=1) < 0.05).all()
            env.reset_to(eps[e][0, :3], eps[e][0, 6:12], eps[e][0, 12:15])
            assert not any(env.collides(s[:3]) for s in out["next_obs"][seg])
    for bad in (-0.1, float("nan")):
        with pytest.raises(silp.InvalidConfigError, match="finish_radius"):
            silp.plan_demos_batch(states, offsets, finish_radius=bad)


def test_planner_errors_are_named():
    eps, reached = rollouts(2)
    states, offsets = pack(eps)
    with pytest.raises(silp.UnknownNameError, match="final"):
        silp.plan_demos_batch(states, offsets, strategy="future")
    with pytest.raises(silp.InvalidConfigError):
        silp.plan_demos_batch(states, offsets, d=0.0)
    bad = states.copy()
    bad[3, 4] = np.nan
    with pytest.raises(silp.NonFiniteError):
        silp.plan_demos_batch(bad, offsets)
    with pytest.raises(silp.ShapeError):
        silp.plan_demos_batch(states, np.array([0, 5, 2], dtype=np.int64))
    with pytest.raises(silp.ShapeError):
        silp.plan_demos_batch(states[:, :14], offsets)


def test_prm_finds_collision_free_paths():
    env = silp.Env(task=2, seed=5)
    found = 0
    for k in range(10):
        env.reset()
        ep = env.episode
        res = silp.prm_plan(ep["start_joints"], ep["obstacle"], ep["goal"], samples=300, seed=k)
        if res["outcome"] != "found":
            continue
        found += 1
        assert np.abs(res["actions"]).max() <= 1.0 + 1e-12
        # executing the scripted actions in the env reaches the goal without collisions
        env.reset_to(ep["start_joints"], ep["obstacle"], ep["goal"])
        for a in res["actions"]:
            _, r, term, trunc, coll, succ, _ = env.step(a)
            assert not coll
            if term:
                break
        assert term
    assert found >= 8
