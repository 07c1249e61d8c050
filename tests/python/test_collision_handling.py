"""SILP+'s collision types (Algorithm 1, §4.3) through the Python API and into the trainer's
replay buffer, and the authors' obstacle region of Tasks 2 and 3 (§4.1)."""

from __future__ import annotations

import numpy as np
import pytest

import silp
from trainer.config import ConfigError, TrainConfig
from trainer.rollout import run_episodes
from trainer.train import Trainer

PUSH = np.array([0.3, 1.0, -1.0])
"""Drives the arm down into the table or the obstacle: a collision within a few steps."""


def push(obs: np.ndarray) -> np.ndarray:
    return np.tile(PUSH, (len(obs), 1))


def test_store_recovers_by_random_steps_that_the_env_reports():
    env = silp.Env(task=2, seed=3)
    assert env.collision_handling == "store" and env.last_action is None
    collided = recoveries = 0
    for ep in range(5):
        env.reset()
        prev = False
        while True:
            s = env.observation()
            assert env.recovering == prev
            o, r, term, trunc, coll, _succ, _clip = env.step(PUSH)
            a = env.last_action
            if prev:
                recoveries += 1
                assert np.abs(a - PUSH).max() > 0, "a recovery step runs a random action"
            else:
                np.testing.assert_array_equal(a, PUSH)
            if coll:
                collided += 1
                assert r == -10.0
                np.testing.assert_array_equal(o, s, err_msg="stepped back")
            prev = coll
            if term or trunc:
                break
        assert env.elapsed <= 100
    assert collided > 20 and recoveries > 20, (collided, recoveries)


@pytest.mark.parametrize("handling", ["store", "skip", "terminate", "in-step"])
def test_vec_env_executed_actions_match_single_env_replays(handling):
    n = 6
    venv = silp.VecEnv(task=2, num_envs=n, seed=5, max_steps=40, collision_handling=handling)
    e = run_episodes(venv, 5, push)
    assert venv.collision_handling == handling
    assert e.collided.any()
    replayed = 0
    for i in range(n):
        env = silp.Env(task=2, seed=0, max_steps=40, collision_handling=handling)
        o = env.reset(silp.split_seed(5, i))
        for t in range(e.length[i]):
            np.testing.assert_array_equal(e.obs[t, i], o)
            o, r, term, trunc, coll, _, _ = env.step(PUSH)
            np.testing.assert_array_equal(e.act[t, i], env.last_action, err_msg=f"env {i} step {t}")
            assert coll == e.collided[t, i] and r == e.rew[t, i]
            replayed += 1
        assert term or trunc
        if handling == "terminate" and e.collided[: e.length[i], i].any():
            assert e.collided[e.length[i] - 1, i] and not e.success[i], "a collision ends the episode as a failure"
    assert replayed > n
    recovery_rows = np.abs(e.act - PUSH).max(axis=-1) > 0
    assert recovery_rows[: e.length.max()].any() == (handling in ("store", "skip"))


def test_trainer_stores_collisions_under_store_and_not_under_skip(tmp_path):
    """Type-2 stores the -10 rows and the random recovery rows with the actions they ran;
    type-1 stores the recovery rows only."""
    stored = {}
    for handling in ("store", "skip"):
        cfg = TrainConfig.of(
            hidden=(16,), out=tmp_path / handling, progress=False, random_epochs=1, random_actions="uniform", collision_handling=handling, seed=2,
        )
        t = Trainer(cfg)
        t.collect()
        b, n = t.buffer, len(t.buffer)
        stored[handling] = (n, int(b.collided[:n].sum()))
        # Every stored non-collision row is the model's transition under its stored action.
        free = ~b.collided[:n]
        robot = silp.Robot()
        for k in np.flatnonzero(free)[:200]:
            s2 = robot.f_s(b.obs[k].astype(np.float64), b.act[k].astype(np.float64))
            np.testing.assert_allclose(b.next_obs[k, :6], s2[:6], atol=1e-4)
    (n_store, c_store), (n_skip, c_skip) = stored["store"], stored["skip"]
    assert c_store > 0 and c_skip == 0
    assert n_store - n_skip == c_store, "the same episodes, less their collision rows"
    with pytest.raises(ConfigError, match="in-step"):
        TrainConfig.of(collision_handling="type-3").validate()
    with pytest.raises(ConfigError, match="n_step 1"):
        TrainConfig.of(collision_handling="skip", n_step=3).validate()


@pytest.mark.parametrize("task", [2, 3])
def test_tasks_2_and_3_draw_the_obstacle_in_the_authors_region(task):
    region = lambda c: 0.3 <= c[0] <= 0.7 and 0.1 <= c[1] <= 0.4  # noqa: E731
    env, wide = silp.Env(task=task, seed=0), silp.Env(task=f"task{task}-wide", seed=0)
    inside_wide = 0
    for k in range(200):
        o, ow = env.reset(k), wide.reset(k)
        c = [(o[6] + o[7]) / 2, (o[8] + o[9]) / 2, (o[10] + o[11]) / 2]
        assert region(c) and c[2] == pytest.approx((o[11] - o[10]) / 2), c
        inside_wide += region([(ow[6] + ow[7]) / 2, (ow[8] + ow[9]) / 2])
    assert inside_wide < 100, inside_wide
    assert TrainConfig.of(task=task, obstacle_region="wide").env_task == f"task{task}-wide"
    assert TrainConfig.of(task=task).env_task == task
    with pytest.raises(ConfigError, match="Task 1"):
        TrainConfig.of(task=1, obstacle_region="wide").validate()


def test_runs_written_before_the_settings_load_with_the_first_reading():
    """A config.json without the keys was written by a run with the wide obstacle and the
    in-step recovery, and loads so."""
    old = TrainConfig().to_json().replace('"collision_handling": "store",', "").replace('"obstacle_region": "authors",', "")
    old = old.replace('"random_actions": "valid",', "")
    cfg = TrainConfig.from_json(old)
    assert (cfg.env.collision_handling, cfg.env.obstacle_region, cfg.algo.random_actions) == ("in-step", "wide", "uniform")
    with pytest.raises(ConfigError, match="does not know: obstacle_shape"):
        TrainConfig.from_json(TrainConfig().to_json().replace('"algo"', '"obstacle_shape": 1, "algo"'))


@pytest.mark.parametrize("exit_mode", ["collision", "stay"])
def test_valid_actions_predict_the_steps_collisions(exit_mode):
    """``VecEnv.valid_actions`` says which commanded motions the step would collide on,
    without changing the envs (in-step handling: every step executes its command)."""
    n, rng = 16, np.random.default_rng(1)
    venv = silp.VecEnv(task=2, num_envs=n, seed=3, workspace_exit=exit_mode, collision_handling="in-step")
    venv.reset(3)
    invalid = 0
    for _ in range(60):
        a = rng.uniform(-1, 1, (n, 3))
        valid = venv.valid_actions(a)
        np.testing.assert_array_equal(venv.valid_actions(a), valid)
        coll = venv.step(a)[4]
        np.testing.assert_array_equal(coll, ~valid)
        invalid += int((~valid).sum())
    assert invalid > 30, invalid
    with pytest.raises(silp.ShapeError):
        venv.valid_actions(np.zeros((n - 1, 3)))
    with pytest.raises(silp.NonFiniteError):
        venv.valid_actions(np.full((n, 3), np.nan))


def test_random_phase_explores_with_valid_actions(tmp_path):
    """The paper's random exploration "with valid actions" stores no collision; uniform
    random actions (our first reading) collide often."""
    collisions = {}
    for mode in ("valid", "uniform"):
        t = Trainer(TrainConfig.of(hidden=(16,), out=tmp_path / mode, progress=False, random_epochs=2, random_actions=mode))
        t.collect()
        collisions[mode] = int(t.buffer.collided[: len(t.buffer)].sum())
    assert collisions["valid"] == 0 and collisions["uniform"] > 20, collisions
    with pytest.raises(ConfigError, match="valid, uniform"):
        TrainConfig.of(random_actions="gaussian").validate()


@pytest.mark.parametrize("handling", ["store", "skip", "terminate", "in-step"])
def test_planner_mcap_safety_filter_and_moving_scenes_work_under_every_collision_type(tmp_path, handling):
    from trainer.demos import plan_silp_demos

    rng = np.random.default_rng(0)
    moving = silp.VecEnv(task=2, num_envs=6, seed=1, max_steps=40, collision_handling=handling, scenario="jump")
    em = run_episodes(moving, 1, lambda o: rng.uniform(-1, 1, (len(o), 3)))
    moved = [(em.visited[1 : em.length[i] + 1, i, 6:15] != em.visited[0, i, 6:15]).any() for i in range(6)]
    assert em.collided.any() and any(moved)
    # The planner takes static scenes (one obstacle and goal per episode).
    venv = silp.VecEnv(task=2, num_envs=6, seed=1, max_steps=40, collision_handling=handling)
    e = run_episodes(venv, 1, lambda o: rng.uniform(-1, 1, (len(o), 3)))
    assert e.collided.any()
    obs, act, rew, next_obs, done, _ = plan_silp_demos(e, TrainConfig.of(collision_handling=handling), seed=0)
    assert len(obs) > 0 and np.isfinite(rew).all() and (np.abs(act) <= 1 + 1e-9).all()
    safe = silp.VecEnv(task=2, num_envs=6, seed=1, max_steps=40, collision_handling=handling, safety_filter=True)
    e2 = run_episodes(safe, 1, lambda o: rng.uniform(-1, 1, (len(o), 3)))
    assert e2.collided.sum() < e.collided.sum() and safe.filter_stats()["steps"] == int(e2.length.sum())
    out = tmp_path / "x.mcap"
    stats = silp.record_mcap(str(out), lambda o: np.array([0.3, 1.0, -1.0]), task=2, episodes=2, max_steps=30, collision_handling=handling)
    assert stats["collisions"] > 0 and out.stat().st_size > 0
