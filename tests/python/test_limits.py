"""Integer and size arguments across their whole range, and Ctrl-C in long native calls.

Every integer argument is swept over {0, 1, limit, limit + 1, 2**31, 2**63, 2**64 - 1} (and
-1, 2**64, 2**100): values within the documented bound run, values outside it are a named
``InvalidConfigError``, and nothing panics, aborts or allocates without limit.
"""

import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import silp

SWEEP = (0, 1, 2**31, 2**63, 2**64 - 1)
BEYOND = (-1, 2**64, 2**100)


def episode():
    env = silp.Env(task=2, seed=0)
    env.reset()
    return env.episode


EP = episode()


def prm(**kw):
    return silp.prm_plan(EP["start_joints"], EP["obstacle"], EP["goal"], **{"samples": 50, **kw})


def fails_first(obs):
    raise RuntimeError("policy called")


# name -> (call with the value, smallest valid value, the bound, whether the bound is cheap to run)
SIZES = {
    "num_envs": (lambda v: silp.VecEnv(task=1, num_envs=v), 1, silp.MAX_NUM_ENVS, True),
    "max_steps": (lambda v: silp.Env(task=2, max_steps=v), 1, silp.MAX_EPISODE_STEPS, True),
    "recovery_tries": (lambda v: silp.Env(task=2, recovery_tries=v), 0, silp.MAX_RECOVERY_TRIES, True),
    "k": (lambda v: prm(k=v), 1, silp.MAX_PRM_K, True),
    # the bound itself is run (and interrupted) by test_ctrl_c_stops_a_long_prm_build
    "samples": (lambda v: prm(samples=v, k=1), 0, silp.MAX_PRM_SAMPLES, False),
}


@pytest.mark.parametrize("name", sorted(SIZES))
def test_size_arguments_are_checked_against_their_bounds(name):
    call, lowest, limit, cheap = SIZES[name]
    for v in sorted({*SWEEP, limit, limit + 1}):
        ok = lowest <= v <= limit
        if ok and (v >= limit and not cheap):
            continue
        if ok:
            call(v)
        else:
            with pytest.raises(silp.InvalidConfigError, match=name):
                call(v)
    for v in BEYOND:
        with pytest.raises(silp.InvalidConfigError, match=name):
            call(v)
    with pytest.raises(TypeError, match=name):
        call(1.5)


def test_record_mcap_episodes_up_to_the_bound(tmp_path):
    out = tmp_path / "r.mcap"
    # At the bound the recording starts (the policy's own error ends it) and leaves no file.
    with pytest.raises(RuntimeError, match="policy called"):
        silp.record_mcap(str(out), fails_first, task=2, episodes=silp.MAX_ROLLOUT_EPISODES, max_steps=2)
    assert not out.exists()
    for v in (silp.MAX_ROLLOUT_EPISODES + 1, 2**31, 2**63, 2**64 - 1, *BEYOND):
        with pytest.raises(silp.InvalidConfigError, match="episodes"):
            silp.record_mcap(str(out), fails_first, task=2, episodes=v, max_steps=2)
        assert not out.exists()
    stats = silp.record_mcap(str(out), lambda o: np.zeros(3), task=2, episodes=1, max_steps=2)
    assert (stats["episodes"], stats["steps"]) == (1, 2)
    with pytest.raises(silp.InvalidConfigError, match=r"draws\[1\]"):
        silp.record_mcap(str(out), fails_first, task=2, episodes=2, draws=[0, -3])


@pytest.mark.parametrize(
    "name, call",
    [
        ("seed", lambda v: silp.Env(task=2, seed=v)),
        ("seed", lambda v: silp.Env(task=2).reset(seed=v)),
        ("seed", lambda v: silp.VecEnv(task=2, num_envs=2, seed=v)),
        ("seeds", lambda v: silp.VecEnv(task=2, num_envs=2).reset_seeds([0, v])),
        ("seed", lambda v: prm(seed=v)),
        ("seed", lambda v: silp.split_seed(v, 3)),
        ("index", lambda v: silp.split_seed(3, v)),
    ],
)
def test_seeds_take_every_u64_and_nothing_else(name, call):
    for v in (0, 1, 2**31, 2**63, 2**64 - 1):
        call(v)
    for v in BEYOND:
        with pytest.raises(silp.InvalidConfigError, match=name):
            call(v)
    # numpy integers are integers; floats are not
    call(np.uint64(2**64 - 1))
    with pytest.raises(TypeError, match=name):
        call(2.0)


def test_reset_to_index_out_of_range_is_named():
    venv = silp.VecEnv(task=2, num_envs=2)
    for v in (2, 2**31, 2**63, 2**64 - 1):
        with pytest.raises(silp.InvalidInputError, match="index"):
            venv.reset_to(v, EP["start_joints"], EP["obstacle"], EP["goal"])
    for v in BEYOND:
        with pytest.raises(silp.InvalidConfigError, match="index"):
            venv.reset_to(v, EP["start_joints"], EP["obstacle"], EP["goal"])


def walk(rows, seed=0):
    """A (rows, 15) state sequence of one long episode (small random actions on Task 2)."""
    env = silp.Env(task=2, seed=seed, max_steps=silp.MAX_EPISODE_STEPS)
    env.reset()
    rng = np.random.default_rng(seed)
    out = [env.observation()]
    while len(out) < rows:
        obs, _, term, trunc, *_ = env.step(rng.uniform(-0.2, 0.2, 3))
        out.append(obs)
        assert not (term or trunc)
    return np.array(out)


def test_demo_episodes_up_to_max_plan_states():
    states = walk(silp.MAX_PLAN_STATES + 1)
    out = silp.plan_demos_batch(states[:-1], np.array([0, silp.MAX_PLAN_STATES], dtype=np.int64))
    assert len(out["source"]) == 1
    with pytest.raises(silp.InvalidConfigError, match="MAX_PLAN_STATES"):
        silp.plan_demos_batch(states, np.array([0, silp.MAX_PLAN_STATES + 1], dtype=np.int64))
    for v in BEYOND:
        with pytest.raises(silp.InvalidConfigError, match="finish_max_actions"):
            silp.plan_demos_batch(states[:5], np.array([0, 5], dtype=np.int64), finish_max_actions=v)


def interrupted_after(code, delay_s=1.0):
    """Runs `code` in a child interpreter, sends SIGINT after `delay_s`; returns (seconds from
    the signal to the child's exit, its stderr)."""
    with subprocess.Popen(
        [sys.executable, "-c", "import silp, sys\nprint('ready', flush=True)\n" + textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    ) as child:  # the pipes are closed whatever happens
        try:
            assert child.stdout.readline().strip() == "ready"
            time.sleep(delay_s)
            assert child.poll() is None, "the call ended before the signal"
            t0 = time.monotonic()
            child.send_signal(signal.SIGINT)
            _, err = child.communicate(timeout=30)
        finally:
            child.kill()
    return time.monotonic() - t0, err, child.returncode


def test_ctrl_c_stops_a_long_prm_build():
    # The largest roadmap the bounds allow: a brute-force neighbour search over ~10^6 nodes.
    took, err, rc = interrupted_after(
        """
        env = silp.Env(task=2, seed=0); env.reset(); ep = env.episode
        silp.prm_plan(ep["start_joints"], ep["obstacle"], ep["goal"], samples=silp.MAX_PRM_SAMPLES, k=1, resolution=1e-4)
        """
    )
    assert "KeyboardInterrupt" in err, err
    assert rc != 0
    assert took < 2.0, took

