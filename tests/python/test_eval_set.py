"""The fixed evaluation set: reachable-only draws (the paper assumes reachable goals),
their order, and that an evaluation replays the same episodes with the same recoveries."""

from __future__ import annotations

import json

import numpy as np
import pytest

import silp
from trainer.config import TrainConfig
from trainer.evaluate import REACH_LADDER, Evaluator, reachable_draws
from trainer.rollout import run_episodes

SEED = 12345
TASK = "task2-wide"
"""Task 2 with the obstacle anywhere: its evaluation draws include unreachable goals (3, 19,
46, 55 of the first 60), which the authors' region (none in the first 60) does not."""


def draw(env: silp.Env, k: int) -> np.ndarray:
    return env.reset(silp.split_seed(SEED, k))


def test_kept_draws_are_reached_by_executing_the_prm_path():
    kept, skipped = reachable_draws(TASK, 30, SEED)
    assert len(kept) == 30 and len(set(kept) | set(skipped)) == len(kept) + len(skipped)
    assert sorted(kept + skipped) == list(range(len(kept) + len(skipped))), "draws are taken in order, none left out"
    env = silp.Env(task=TASK, seed=0, max_steps=200)
    for k in kept:
        o = draw(env, k)
        plan = next(p for n, s in REACH_LADDER if (p := silp.prm_plan(o[:3], o[6:12], o[12:15], samples=n, seed=s))["outcome"] == "found")
        term = False
        for a in plan["actions"]:
            o, _, term, trunc, coll, _, _ = env.step(a)
            assert not coll, f"draw {k}: the PRM path collides"
            if term or trunc:
                break
        assert term and np.linalg.norm(o[3:6] - o[12:15]) < 0.05, f"draw {k}: the PRM path does not end in the goal"


def test_skipped_draws_defeat_a_denser_planner_too():
    _, skipped = reachable_draws(TASK, 60, SEED)
    assert skipped, "Task 2's first 60 draws hold unreachable goals (3, 19, 46, 55 by an earlier, denser PRM scan)"
    env = silp.Env(task=TASK, seed=0)
    for k in skipped:
        o = draw(env, k)
        for seed in (7, 8):
            assert silp.prm_plan(o[:3], o[6:12], o[12:15], samples=16000, seed=seed)["outcome"] == "no_path", k


@pytest.mark.parametrize("reachable_only", [False, True])
def test_evaluator_starts_the_listed_draws_and_replays_them_exactly(reachable_only):
    ev = Evaluator(silp.EnvConfig(TASK, max_steps=40), 12, SEED, reachable_only=reachable_only)
    assert ev.draws == (tuple(range(12)) if not reachable_only else reachable_draws(TASK, 12, SEED)[0])
    assert (3 in ev.skipped) == reachable_only and (3 in ev.draws) != reachable_only
    env = silp.Env(task=TASK, seed=0)
    want = np.stack([draw(env, k) for k in ev.draws])
    # A policy that drives into things: collisions, so the env's seeded random recoveries run.
    push = lambda o: np.tile([1.0, 1.0, -1.0], (len(o), 1))  # noqa: E731
    draws = ev.draws if reachable_only else None
    a = run_episodes(ev.venv, ev.seed, push, draws)
    b = run_episodes(ev.venv, ev.seed, push, draws)
    np.testing.assert_array_equal(a.visited[0], want)
    assert a.collided.any()
    for f in ("obs", "next_obs", "rew", "collided", "length"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert ev(push) == ev(push)


def test_evaluator_episodes_equal_single_env_replays():
    """Env i of the evaluator plays draw k exactly as ``Env.reset(split_seed(seed, k))``
    does, the seeded random recoveries after collisions included."""
    ev = Evaluator(silp.EnvConfig(TASK, max_steps=30), 8, SEED, reachable_only=True)
    push = lambda o: np.tile([1.0, -1.0, 1.0], (len(o), 1))  # noqa: E731
    e = run_episodes(ev.venv, ev.seed, push, ev.draws)
    env = silp.Env(task=TASK, seed=0, max_steps=30)
    for i, k in enumerate(ev.draws):
        o = draw(env, k)
        for t in range(e.length[i]):
            np.testing.assert_array_equal(e.obs[t, i], o, err_msg=f"draw {k} step {t}")
            o, _, term, trunc, coll, _, _ = env.step(push(o[None])[0])
            assert coll == e.collided[t, i]
        assert term or trunc


def test_wrong_number_of_draws_is_an_error():
    ev = Evaluator(silp.EnvConfig(TASK, max_steps=20), 4, SEED, reachable_only=True)
    with pytest.raises(ValueError, match="draws has 3 entries for 4 envs"):
        run_episodes(ev.venv, ev.seed, lambda o: np.zeros((len(o), 3)), ev.draws[:3])
    with pytest.raises(silp.ShapeError):
        ev.venv.reset_seeds([1, 2, 3])


def test_runs_before_the_option_keep_the_full_set():
    assert TrainConfig().eval.eval_reachable_only
    old = json.loads(TrainConfig().to_json())
    del old["eval_reachable_only"]
    assert not TrainConfig.from_json(json.dumps(old)).eval.eval_reachable_only
