"""Issue 6 from Python and the CLI: the native policy agrees with torch, the safety filter
and dynamic scenarios are reachable from `silp.Env`/`VecEnv`, and the CLI runs an exported
actor natively under a moving scene into an MCAP that the official reader opens."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import torch
from test_cli_mcap import binary, read_mcap, run  # noqa: F401  (binary is a fixture)

import silp
from trainer.checkpoint import export_actor
from trainer.networks import Actor


def make_actor(path: Path, hidden: tuple[int, ...], algo: str, seed: int = 0) -> Actor:
    torch.manual_seed(seed)
    actor = Actor(15, 3, hidden, stochastic=algo == "sac")
    # larger weights than the default init so tanh is not near-linear everywhere
    with torch.no_grad():
        for p in actor.parameters():
            p.mul_(3.0)
    export_actor(actor, path, {"algo": algo, "hidden": list(hidden), "obs_dim": 15, "act_dim": 3})
    return actor.eval()


@pytest.mark.parametrize("hidden,algo", [((512, 256, 64), "sac"), ((256, 256), "ddpg"), ((37, 5), "sac")])
def test_native_actions_match_torch(tmp_path: Path, hidden: tuple[int, ...], algo: str) -> None:
    path = tmp_path / "actor.safetensors"
    actor = make_actor(path, hidden, algo)
    native = silp.NativePolicy(path)
    assert native.hidden == list(hidden) and native.algo == algo
    env = silp.VecEnv(2, num_envs=32, seed=4)
    states = np.concatenate([env.reset(4), np.random.default_rng(0).uniform(-3, 3, (500, 15))])
    with torch.no_grad():
        want = actor(torch.as_tensor(states, dtype=torch.float32)).numpy()
    got = native.act(states)
    assert got.shape == (532, 3) and got.dtype == np.float64
    assert np.abs(got - want).max() < 1e-5
    assert np.abs(want).max() > 0.5, "actions span a useful range"
    np.testing.assert_array_equal(native.act(states[7]), got[7])


def test_exports_of_the_same_actor_are_the_same_bytes(tmp_path: Path) -> None:
    # The safetensors writer orders the metadata by hash; the export sorts it.
    blobs = set()
    for i in range(6):
        path = tmp_path / f"a{i}.safetensors"
        make_actor(path, (16, 8), "sac")
        blobs.add(path.read_bytes())
        assert not path.with_suffix(".tmp").exists()
    assert len(blobs) == 1
    blob = blobs.pop()
    n = int.from_bytes(blob[:8], "little")
    header = json.loads(blob[8 : 8 + n])
    assert list(header["__metadata__"]) == sorted(header["__metadata__"]) == ["act_dim", "algo", "hidden", "obs_dim"]
    assert silp.NativePolicy(tmp_path / "a0.safetensors").hidden == [16, 8]


def test_bad_policy_files_raise_named_errors(tmp_path: Path) -> None:
    with pytest.raises(silp.PolicyNotFoundError):
        silp.NativePolicy(tmp_path / "missing.safetensors")
    from safetensors.torch import save_file

    bad = tmp_path / "bad.safetensors"
    actor = Actor(15, 3, (64, 32), stochastic=False)
    tensors = {k: v.contiguous() for k, v in actor.state_dict().items()}
    tensors["body.2.weight"] = torch.zeros(32, 63)
    save_file(tensors, str(bad), metadata={"algo": json.dumps("ddpg"), "hidden": json.dumps([64, 32])})
    with pytest.raises(silp.PolicyFormatError, match=r"body\.2\.weight.*\[32, 63\].*expected \[32, 64\]"):
        silp.NativePolicy(bad)
    garbage = tmp_path / "garbage.safetensors"
    garbage.write_bytes(b"\x00" * 40)
    with pytest.raises(silp.PolicyFormatError):
        silp.NativePolicy(garbage)
    make_actor(tmp_path / "ok.safetensors", (16,), "ddpg")
    native = silp.NativePolicy(tmp_path / "ok.safetensors")
    with pytest.raises(silp.ShapeError):
        native.act(np.zeros(14))
    with pytest.raises(silp.InvalidInputError):
        native.act(np.full(15, np.nan))


def random_rollout(env: silp.VecEnv, steps: int, seed: int) -> tuple[np.ndarray, int]:
    rng = np.random.default_rng(seed)
    obs = [env.reset(seed).copy()]
    collisions = 0
    for _ in range(steps):
        o, _r, _te, _tr, coll, _fin = env.step(rng.uniform(-1, 1, (env.num_envs, 3)))
        obs.append(o.copy())
        collisions += int(coll.sum())
    return np.stack(obs), collisions


def test_scenarios_from_python_are_deterministic_and_move_the_scene() -> None:
    for scenario in ("obstacle-jump", "goal-drift"):
        a, _ = random_rollout(silp.VecEnv(2, num_envs=8, seed=1, scenario=scenario), 60, 1)
        b, _ = random_rollout(silp.VecEnv(2, num_envs=8, seed=1, scenario=scenario), 60, 1)
        np.testing.assert_array_equal(a, b)
        static, _ = random_rollout(silp.VecEnv(2, num_envs=8, seed=1), 60, 1)
        assert not np.array_equal(a[:, :, 6:15], static[:, :, 6:15]), f"{scenario} moved nothing"
    with pytest.raises(silp.UnknownNameError, match="obstacle-drift"):
        silp.Env(2, scenario="teleport")


def test_safety_filter_from_python_cuts_random_collisions() -> None:
    _, off = random_rollout(silp.VecEnv(2, num_envs=16, seed=2), 100, 2)
    env = silp.VecEnv(2, num_envs=16, seed=2, safety_filter=True)
    _, on = random_rollout(env, 100, 2)
    stats = env.filter_stats()
    assert off > 50 and on <= 0.1 * off, (off, on)
    assert stats["steps"] == 1600 and stats["projected"] > 0
    with pytest.raises(silp.InvalidConfigError):
        silp.Env(2, safety_filter=True, safety_margin=-1.0)


def test_cli_runs_an_exported_actor_under_a_moving_scene(binary: Path, tmp_path: Path) -> None:  # noqa: F811
    actor = tmp_path / "actor.safetensors"
    make_actor(actor, (64, 64), "sac")
    out = tmp_path / "dyn.mcap"
    proc = run(binary, "rollout", "--task", "2", "--episodes", "4", "--seed", "3", "--policy", str(actor),
               "--scenario", "obstacle-jump", "--safety-filter", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "safety filter (margin 0.02 m)" in proc.stdout
    summary, messages = read_mcap(out)
    topics = Counter(t for t, _, _ in messages)
    assert topics["/episode"] == 4
    moved = [p for t, _, p in messages if t == "/scene" and {e["id"] for e in p["entities"]} == {"obstacle", "goal"}]
    assert moved, "the obstacle jump is logged as a /scene update"
    bad = run(binary, "rollout", "--task", "2", "--policy", "nonsense", "--out", str(tmp_path / "x.mcap"))
    assert bad.returncode != 0 and "random, prm, or a path" in bad.stderr
    missing = run(binary, "rollout", "--task", "2", "--policy", str(tmp_path / "none.safetensors"), "--out", str(tmp_path / "y.mcap"))
    assert missing.returncode != 0 and "cannot read policy" in missing.stderr


def test_dynamic_command_cells_match_the_evaluator(tmp_path: Path) -> None:
    import subprocess
    import sys

    actor_path = tmp_path / "run" / "actor.safetensors"
    actor_path.parent.mkdir()
    actor = make_actor(actor_path, (64, 64), "ddpg", seed=3)
    out = tmp_path / "dyn"
    proc = subprocess.run(
        [sys.executable, "-m", "trainer", "dynamic", "--actors", str(actor_path), "--episodes", "12",
         "--scenarios", "static,obstacle-jump", "--mcap-episodes", "2", "--out", str(out)],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads((out / "dynamic.json").read_text())
    assert {(r["policy"], r["scenario"], r["safety_filter"]) for r in rows} == {
        ("run", s, f) for s in ("static", "obstacle-jump") for f in (False, True)
    }
    from trainer.evaluate import Evaluator

    def pol(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return actor(torch.as_tensor(obs, dtype=torch.float32)).numpy().astype(np.float64)

    ref = Evaluator(silp.EnvConfig(2), 12, 12345)(pol)
    static_off = next(r for r in rows if r["scenario"] == "static" and not r["safety_filter"])
    assert static_off["success_rate"] == ref["eval/success_rate"]
    assert static_off["collisions_per_1000"] == pytest.approx(1000 * ref["eval/collisions_per_episode"])
    assert "| static |" in (out / "dynamic.md").read_text()
    assert (out / "trajectories.png").stat().st_size > 10_000
    from mcap.reader import make_reader

    with (out / "obstacle-jump.mcap").open("rb") as f:
        episodes = [m for _s, c, m in make_reader(f).iter_messages() if c.topic == "/episode"]
    assert len(episodes) == 2
    bad = subprocess.run([sys.executable, "-m", "trainer", "dynamic", "--actors", str(actor_path), "--scenarios", "teleport"],
                         capture_output=True, text=True, timeout=120, check=False)
    assert bad.returncode == 2 and "obstacle-drift" in bad.stderr


def test_exported_actor_folds_the_observation_normaliser(tmp_path: Path) -> None:
    from trainer.agent import Agent
    from trainer.config import TrainConfig

    agent = Agent(TrainConfig.of(hidden=(32, 32), obs_norm=True, goal_delta=False), torch.device("cpu"))
    rng = np.random.default_rng(0)
    agent.norm.update(rng.normal(0.3, 0.2, (500, 15)) * np.arange(1, 16))
    assert agent.norm.std_np.min() > 0.01
    states = rng.normal(0.3, 0.5, (200, 15)) * np.arange(1, 16)
    want = agent.act(states, explore=False, rng=rng)
    exported = agent.export_actor()
    export_path = tmp_path / "actor.safetensors"
    export_actor(exported, export_path, {"algo": "sac", "hidden": [32, 32]})
    with torch.no_grad():
        folded = exported(torch.as_tensor(states, dtype=torch.float32)).numpy()
    np.testing.assert_allclose(folded, want, atol=1e-5)
    np.testing.assert_allclose(silp.NativePolicy(export_path).act(states), want, atol=1e-5)


def test_silp_eval_switches_scenario_and_filter(tmp_path: Path) -> None:
    import subprocess
    import sys

    actor = tmp_path / "actor.safetensors"
    make_actor(actor, (64, 64), "sac", seed=5)

    def ev(*extra: str) -> dict:
        p = subprocess.run([sys.executable, "-c", "from trainer.cli import eval_main; import sys; sys.exit(eval_main(sys.argv[1:]))",
                            "--policy", str(actor), "--episodes", "30", *extra], capture_output=True, text=True, timeout=300, check=False)
        assert p.returncode == 0, p.stderr
        return json.loads(p.stdout.strip().splitlines()[0])

    off, on = ev("--scenario", "obstacle-drift"), ev("--scenario", "obstacle-drift", "--safety-filter")
    assert off["eval/collisions_per_episode"] > 0.5
    assert on["eval/collisions_per_episode"] <= 0.1 * off["eval/collisions_per_episode"]
