"""Fuzzing the public Python API: hostile arguments in every position of every entry point.

Each example calls one entry point (a constructor, a method on a fresh object, a module
function) with some arguments replaced by hostile values: huge and negative integers, NaN and
infinity, strings, None, nested lists, arrays of odd shapes and dtypes. The contract checked:
the call returns, or raises a ``silp.errors.SilpError``, or Python's ``TypeError`` for an
argument of the wrong type (``silp.errors``' documented split); never a panic, another builtin
exception, or a non-finite number in what it returns.
"""

from __future__ import annotations

import inspect
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import silp

INTS = st.sampled_from([-(2**70), -1, 0, 1, 2, 3, 7, 2**31, 2**63, 2**64 - 1, 2**64, 2**100])
FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64) | st.sampled_from([0.0, 0.05, 0.5, 1e300, -1e-300])
NAMES = st.sampled_from(["", "store", "skip", "static", "jump", "clip", "strict", "final", "random", "task2", "collision", "stay", "\x00", "é" * 3])
ARRAYS = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.bool_, np.complex128]),
    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=16),
)
GOOD_VECTORS = st.sampled_from([3, 6, 15]).flatmap(
    lambda n: hnp.arrays(np.float64, (n,), elements=st.floats(-2.0, 2.0) | st.sampled_from([math.nan, math.inf]))
)
HOSTILE = st.one_of(
    st.none(),
    st.booleans(),
    INTS,
    FLOATS,
    NAMES,
    st.text(max_size=6),
    st.binary(max_size=6),
    st.lists(FLOATS, max_size=16),
    st.lists(st.lists(FLOATS, max_size=4), max_size=4),
    ARRAYS,
    GOOD_VECTORS,
    st.just(object()),
)


def episode():
    env = silp.Env(task=2, seed=0)
    env.reset()
    return env.episode


EP = episode()


def fresh_env():
    env = silp.Env(task=2, seed=1, max_steps=5)
    env.reset()
    return env


def fresh_venv():
    venv = silp.VecEnv(task=2, num_envs=2, seed=1, max_steps=5)
    venv.reset()
    return venv


def policy_returning(value):
    return lambda obs: value


# entry point -> (callable, the arguments it is called with when not replaced)
ENTRY_POINTS = {
    "Env": (silp.Env, dict(task=2, seed=0, max_steps=5)),
    "Env.reset": (lambda **kw: fresh_env().reset(**kw), dict(seed=3)),
    "Env.reset_to": (lambda **kw: fresh_env().reset_to(**kw), dict(start_joints=EP["start_joints"], obstacle=EP["obstacle"], goal=EP["goal"])),
    "Env.step": (lambda **kw: fresh_env().step(**kw), dict(action=np.zeros(3))),
    "Env.collides": (lambda **kw: fresh_env().collides(**kw), dict(joints=EP["start_joints"])),
    "VecEnv": (silp.VecEnv, dict(task=2, num_envs=2, seed=0, max_steps=5)),
    "VecEnv.reset": (lambda **kw: fresh_venv().reset(**kw), dict(seed=3)),
    "VecEnv.reset_seeds": (lambda **kw: fresh_venv().reset_seeds(**kw), dict(seeds=[1, 2])),
    "VecEnv.reset_to": (
        lambda **kw: fresh_venv().reset_to(**kw),
        dict(index=1, start_joints=EP["start_joints"], obstacle=EP["obstacle"], goal=EP["goal"]),
    ),
    "VecEnv.step": (lambda **kw: fresh_venv().step(**kw), dict(actions=np.zeros((2, 3)))),
    "VecEnv.valid_actions": (lambda **kw: fresh_venv().valid_actions(**kw), dict(actions=np.zeros((2, 3)))),
    "Robot": (silp.Robot, dict()),
    "Robot.fk": (lambda **kw: silp.Robot().fk(**kw), dict(q=np.zeros(6))),
    "Robot.tcp": (lambda **kw: silp.Robot().tcp(**kw), dict(joints=np.zeros(3))),
    "Robot.ik": (lambda **kw: silp.Robot().ik(**kw), dict(position=EP["goal"])),
    "Robot.jacobian": (lambda **kw: silp.Robot().jacobian(**kw), dict(joints=np.zeros(3))),
    "Robot.f_s": (lambda **kw: silp.Robot().f_s(**kw), dict(state=silp.Env(task=2).reset(), action=np.zeros(3))),
    "Robot.f_a": (lambda **kw: silp.Robot().f_a(**kw), dict(state=silp.Env(task=2).reset(), next_state=silp.Env(task=2).reset())),
    "Robot.full_joints": (lambda **kw: silp.Robot().full_joints(**kw), dict(joints=np.zeros(3))),
    "prm_plan": (silp.prm_plan, dict(start_joints=EP["start_joints"], obstacle=EP["obstacle"], goal=EP["goal"], samples=30, k=3)),
    "plan_demos_batch": (
        silp.plan_demos_batch,
        dict(states=np.tile(silp.Env(task=2).reset(), (4, 1)), offsets=np.array([0, 2, 4], dtype=np.int64)),
    ),
    "split_seed": (silp.split_seed, dict(seed=1, index=2)),
    "reward_batch": (silp.reward_batch, dict(achieved=np.zeros((4, 3)), desired=np.ones((4, 3)), collided=np.zeros(4, bool))),
    "success_batch": (silp.success_batch, dict(achieved=np.zeros((4, 3)), desired=np.ones((4, 3)))),
    "NativePolicy": (silp.NativePolicy, dict(path="/nonexistent/actor.safetensors")),
    "SilpReachEnv": (lambda **kw: silp.SilpReachEnv(**kw).reset(seed=0), dict(task=2, max_steps=5)),
}


def record(tmp: Path):
    return lambda **kw: silp.record_mcap(str(tmp / "r.mcap"), **kw)


def parameters(name: str, fn) -> list[str]:
    target = {
        "Env.reset": silp.Env.reset,
        "Env.reset_to": silp.Env.reset_to,
        "Env.step": silp.Env.step,
        "Env.collides": silp.Env.collides,
        "VecEnv.reset": silp.VecEnv.reset,
        "VecEnv.reset_seeds": silp.VecEnv.reset_seeds,
        "VecEnv.reset_to": silp.VecEnv.reset_to,
        "VecEnv.step": silp.VecEnv.step,
        "VecEnv.valid_actions": silp.VecEnv.valid_actions,
        "Robot.fk": silp.Robot.fk,
        "Robot.tcp": silp.Robot.tcp,
        "Robot.ik": silp.Robot.ik,
        "Robot.jacobian": silp.Robot.jacobian,
        "Robot.f_s": silp.Robot.f_s,
        "Robot.f_a": silp.Robot.f_a,
        "Robot.full_joints": silp.Robot.full_joints,
        "SilpReachEnv": silp.Env,
    }.get(name, fn)
    names = [p for p in inspect.signature(target).parameters if p not in ("self", "cls", "args", "kwargs", "render_mode")]
    if name in ("Env", "VecEnv", "SilpReachEnv"):
        names = [n for n in names if n != "urdf"]  # a path: fuzzed by NativePolicy's and the URDF tests
    return names


def finite_everywhere(value) -> bool:
    if isinstance(value, float):
        return math.isfinite(value) or value == math.inf  # cost of "no path" is inf by contract
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        return bool(np.isfinite(value).all())
    if isinstance(value, (tuple, list)):
        return all(finite_everywhere(v) for v in value)
    if isinstance(value, dict):
        return all(finite_everywhere(v) for k, v in value.items() if k != "cost")
    return True


def check_call(fn, kwargs):
    try:
        out = fn(**kwargs)
    except (silp.SilpError, TypeError):
        return
    except BaseException as e:  # PanicException derives from BaseException
        raise AssertionError(f"{type(e).__module__}.{type(e).__name__}: {e} from {kwargs!r}") from e
    assert finite_everywhere(out), f"non-finite result {out!r} from {kwargs!r}"


@settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), name=st.sampled_from(sorted(ENTRY_POINTS)))
def test_hostile_arguments_raise_only_named_errors(data, name):
    fn, base = ENTRY_POINTS[name]
    kwargs = dict(base)
    params = parameters(name, fn)
    for p in data.draw(st.lists(st.sampled_from(params), min_size=1, max_size=3, unique=True), label="replaced"):
        kwargs[p] = data.draw(HOSTILE, label=p)
    check_call(fn, kwargs)


@pytest.fixture(scope="module")
def mcap_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz_mcap")


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_hostile_record_mcap_arguments_and_policies(data, mcap_dir):
    fn = record(mcap_dir)
    kwargs = dict(policy=policy_returning(np.zeros(3)), task=2, episodes=1, max_steps=3)
    names = [p for p in inspect.signature(silp.record_mcap).parameters if p not in ("path",)]
    for p in data.draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True), label="replaced"):
        value = data.draw(HOSTILE, label=p)
        kwargs[p] = policy_returning(value) if p == "policy" and data.draw(st.booleans(), label="as policy output") else value
    check_call(fn, kwargs)
    # a failed recording leaves no file behind; a finished one is complete (has a footer)
    out = mcap_dir / "r.mcap"
    if out.exists():
        assert out.read_bytes()[-8:] == b"\x89MCAP0\r\n"
        out.unlink()
    assert list(mcap_dir.iterdir()) == [], "no temporary file left"


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | INTS | FLOATS | NAMES | st.text(max_size=6),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=3),
    max_leaves=8,
)


@settings(max_examples=400, deadline=None)
@given(data=st.data())
def test_hostile_config_json_is_a_config_error(data):
    """``config.json`` (resume, report, evaluation read it): a loaded configuration or a
    ``ConfigError``, whatever the file holds."""
    import json

    from trainer.config import ConfigError, TrainConfig

    good = json.loads(TrainConfig().to_json())
    kind = data.draw(st.sampled_from(["replace", "drop", "add", "truncate", "not-an-object"]), label="edit")
    if kind == "replace":
        for key in data.draw(st.lists(st.sampled_from(sorted(good)), min_size=1, max_size=3, unique=True), label="keys"):
            good[key] = data.draw(JSON_VALUES, label=key)
        text = json.dumps(good)
    elif kind == "drop":
        good.pop(data.draw(st.sampled_from(sorted(good)), label="key"))
        text = json.dumps(good)
    elif kind == "add":
        good[data.draw(st.text(max_size=8), label="key")] = data.draw(JSON_VALUES, label="value")
        text = json.dumps(good)
    elif kind == "truncate":
        full = json.dumps(good)
        text = full[: data.draw(st.integers(0, len(full) - 1), label="cut")]
    else:
        text = json.dumps(data.draw(JSON_VALUES, label="document"))
    try:
        cfg = TrainConfig.from_json(text)
    except ConfigError:
        return
    assert TrainConfig.from_json(cfg.to_json()) == cfg
