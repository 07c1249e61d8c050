"""The Table I pipeline through the real CLI: ``silp-train sweep`` (local and Ray backends,
skip / resume / interrupt / failure), ``silp-train report`` on metrics with known numbers,
and ``silp-train planning-time``."""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("torch", reason="the sweep trains runs; it needs torch (scripts/setup.sh installs it)")

import silp  # noqa: E402
from trainer.cli import train_main  # noqa: E402
from trainer.logs import PERF_COLUMNS  # noqa: E402
from trainer.sweep import base_config  # noqa: E402

# Per-run budget: tiny, with a success radius large enough that untrained policies succeed
# sometimes (BC collects demos from successful episodes only).
TINY = [
    "--epochs", "2", "--episodes-per-epoch", "2", "--updates-per-epoch", "2", "--eval-every", "1",
    "--eval-episodes", "8", "--random-epochs", "1", "--hidden", "32", "32", "--max-steps", "20",
    "--batch-size", "32", "--demo-batch", "8", "--success-radius", "0.6", "--bc-demos", "200",
]
GRID = ["--tasks", "2", "--algos", "sac,ddpg", "--methods", "baseline,bc", "--seeds", "1", "--jobs", "2"]
NAMES = {"task2_sac_baseline_s0", "task2_ddpg_baseline_s0", "task2_sac_bc_s0"}
TIMING = set(PERF_COLUMNS)


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "trainer", *args], capture_output=True, text=True, env=env, timeout=900)  # a hang guard: Ray and torch start slowly on a loaded 2-core machine


def sweep(out: Path, *args: str) -> subprocess.CompletedProcess:
    return cli("sweep", "--out", str(out), *args)


def status(out: Path) -> dict:
    return {r["name"]: r for r in json.loads((out / "sweep_status.json").read_text())["runs"]}


def rows(run: Path) -> list[dict]:
    with (run / "metrics.csv").open(newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("local")
    p = sweep(out, *GRID, *TINY)
    assert p.returncode == 0, p.stdout + p.stderr
    (out / "first_stdout.txt").write_text(p.stdout)
    return out


def test_sweep_trains_every_run_and_bc_uses_the_other_actors(local_sweep):
    st = status(local_sweep)
    assert set(st) == NAMES
    assert {r["state"] for r in st.values()} == {"finished"}
    for name in NAMES:
        d = local_sweep / name
        assert [int(r["epoch"]) for r in rows(d)] == [1, 2]
        assert (d / "actor.safetensors").stat().st_size > 0
        assert Path(st[name]["log"]).is_file()
    bc = json.loads((local_sweep / "task2_sac_bc_s0" / "config.json").read_text())
    assert sorted(bc["bc_policies"]) == sorted(str(local_sweep / n / "actor.safetensors") for n in ("task2_sac_baseline_s0", "task2_ddpg_baseline_s0"))
    assert int(rows(local_sweep / "task2_sac_bc_s0")[-1]["demos"]) == 200
    # bc started only after both of its sources had ended
    assert st["task2_sac_bc_s0"]["started"] >= max(st[n]["ended"] for n in NAMES - {"task2_sac_bc_s0"})
    out = (local_sweep / "first_stdout.txt").read_text()
    assert sum(line.startswith("[") and "finished" in line for line in out.splitlines()) == 3


def test_second_sweep_trains_nothing(local_sweep):
    before = {n: [(local_sweep / n / f).stat().st_mtime_ns for f in ("metrics.csv", "actor.safetensors", "checkpoint.pt")] for n in NAMES}
    t0 = time.time()
    p = sweep(local_sweep, *GRID, *TINY)
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.count("skipped (already finished at epoch 2)") == 3 and "starting" not in p.stdout
    assert {r["state"] for r in status(local_sweep).values()} == {"skipped"}
    assert before == {n: [(local_sweep / n / f).stat().st_mtime_ns for f in ("metrics.csv", "actor.safetensors", "checkpoint.pt")] for n in NAMES}
    assert time.time() - t0 < 30  # no torch import, no training


def test_population_packs_fresh_seeds_of_one_configuration(tmp_path):
    """``--population 3``: the three fresh seeds of each of SAC- and DDPG-baseline train as
    one job (one log, ``--seeds 0 1 3``), into the folders ``silp-train --seeds 0 1 3``
    writes, while BC, which a population does not implement, goes one run at a time; seed 2,
    already finished alone, is skipped, not retrained."""
    grid = ["--tasks", "2", "--algos", "sac,ddpg", "--jobs", "1"]
    pre = sweep(tmp_path / "sw", *grid, "--methods", "baseline", "--seeds", "1", "--first-seed", "2", *TINY)
    assert pre.returncode == 0, pre.stdout + pre.stderr
    p = sweep(tmp_path / "sw", *grid, "--methods", "baseline,bc", "--seeds", "4", "--population", "3", *TINY)
    assert p.returncode == 0, p.stdout + p.stderr
    st = status(tmp_path / "sw")
    assert {n: r["state"] for n, r in st.items()} == {
        **{f"task2_{a}_baseline_s{s}": "finished" for a in ("sac", "ddpg") for s in (0, 1, 3)},
        "task2_sac_baseline_s2": "skipped", "task2_ddpg_baseline_s2": "skipped",
        **{f"task2_sac_bc_s{s}": "finished" for s in range(4)},
    }
    for a in ("sac", "ddpg"):
        log = tmp_path / "sw" / "logs" / f"task2_{a}_baseline_s0+1+3.log"
        assert {st[f"task2_{a}_baseline_s{s}"]["log"] for s in (0, 1, 3)} == {str(log)}
        assert "--seeds 0 1 3" in log.read_text()
    assert len({st[f"task2_sac_bc_s{s}"]["log"] for s in range(4)}) == 4
    alone = cli("--out", str(tmp_path / "cli"), "--task", "2", "--algo", "ddpg", "--method", "baseline", "--seeds", "0", "1", "3", *TINY)
    assert alone.returncode == 0, alone.stderr
    for s in (0, 1, 3):
        a, b = rows(tmp_path / "sw" / f"task2_ddpg_baseline_s{s}"), rows(tmp_path / "cli" / f"task2_ddpg_baseline_s{s}")
        assert [{k: v for k, v in r.items() if k not in TIMING} for r in a] == [{k: v for k, v in r.items() if k not in TIMING} for r in b]


def test_sweep_finishes_runs_with_a_validation_set(tmp_path):
    """A run with actor averages and a validation set (text column ``select/policy`` in its
    metrics) is reported finished, and a second sweep skips it."""
    args = ["--tasks", "2", "--algos", "sac", "--methods", "silp", "--seeds", "1", "--jobs", "1", *TINY,
            "--actor-ema", "0.5", "--validation-episodes", "4"]
    p = sweep(tmp_path, *args)
    assert p.returncode == 0, p.stdout + p.stderr
    assert status(tmp_path)["task2_sac_silp_s0"]["state"] == "finished"
    assert rows(tmp_path / "task2_sac_silp_s0")[-1]["select/policy"] in ("actor", "ema0.5")
    p = sweep(tmp_path, *args)
    assert p.returncode == 0 and "skipped (already finished at epoch 2)" in p.stdout, p.stdout + p.stderr


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="ray is not installed (pip install 'silp[ray]')")
def test_ray_backend_finishes_the_same_runs(local_sweep, tmp_path):
    # Ray runs in the sweep's own process (a subprocess here), so none of its warnings reach pytest.
    p = sweep(tmp_path, *GRID, *TINY, "--backend", "ray")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "on ray local instance, 2 CPUs" in p.stdout
    st = status(tmp_path)
    assert set(st) == NAMES and {r["state"] for r in st.values()} == {"finished"}
    for name in NAMES:  # same seeds, same runs: identical metrics but for timings
        a, b = rows(local_sweep / name), rows(tmp_path / name)
        assert [{k: v for k, v in r.items() if k not in TIMING} for r in a] == [{k: v for k, v in r.items() if k not in TIMING} for r in b]
    bc = json.loads((tmp_path / "task2_sac_bc_s0" / "config.json").read_text())
    assert len(bc["bc_policies"]) == 2 and all(x.startswith(str(tmp_path)) for x in bc["bc_policies"])


def test_ray_backend_without_ray_says_how_to_install(tmp_path):
    fake = tmp_path / "noray" / "ray"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ImportError('No module named ray')\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(fake.parent), os.environ.get("PYTHONPATH", "")])}
    p = cli("sweep", "--out", str(tmp_path / "o"), "--backend", "ray", "--tasks", "2", *TINY, env=env)
    assert p.returncode == 2 and "silp[ray]" in p.stderr and "pip install ray" in p.stderr


@pytest.mark.slow
def test_cut_off_run_is_resumed_not_restarted(tmp_path):
    one = ["--tasks", "2", "--algos", "ddpg", "--methods", "her", "--seeds", "1"]
    assert sweep(tmp_path, *one, *TINY).returncode == 0
    run = tmp_path / "task2_ddpg_her_s0"
    first = rows(run)
    p = sweep(tmp_path, *one, *TINY, "--epochs", "4")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "resuming task2_ddpg_her_s0" in p.stdout and "finished (resumed)" in p.stdout
    assert status(tmp_path)["task2_ddpg_her_s0"]["action"] == "resume"
    commands = [ln for ln in (tmp_path / "logs" / "task2_ddpg_her_s0.log").read_text().splitlines() if ln.startswith("# ") and "-m trainer" in ln]
    assert len(commands) == 2 and "--resume" not in commands[0] and commands[1].endswith("--resume")
    again = rows(run)
    assert [int(r["epoch"]) for r in again] == [1, 2, 3, 4]
    assert again[:2] == first  # the first two epochs (wall times included) come from the checkpoint


@pytest.mark.slow
def test_interrupted_sweep_continues_from_checkpoint(tmp_path):
    budget = [*TINY, "--epochs", "12", "--updates-per-epoch", "100", "--checkpoint-every", "1", "--eval-every", "4"]
    one = ["--tasks", "2", "--algos", "sac", "--methods", "baseline", "--seeds", "1"]
    run = tmp_path / "task2_sac_baseline_s0"
    proc = subprocess.Popen([sys.executable, "-m", "trainer", "sweep", "--out", str(tmp_path), *one, *budget], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (run / "checkpoint.pt").exists():
        assert proc.poll() is None and time.time() < deadline, "the run ended or never checkpointed"
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert status(tmp_path)["task2_sac_baseline_s0"]["state"] == "interrupted"
    assert not (run / "actor.safetensors").exists()
    p = sweep(tmp_path, *one, *budget)  # also shows the lock was released with the killed run
    assert p.returncode == 0, p.stdout + p.stderr
    assert "resuming task2_sac_baseline_s0" in p.stdout
    assert [int(r["epoch"]) for r in rows(run)] == [4, 8, 12]


def test_failed_run_is_reported_and_the_others_continue(tmp_path):
    base = base_config(TINY).replace(out=tmp_path, progress=False)
    # her: a corrupt checkpoint (the trainer fails); silp: another configuration (never touched)
    for method, change in (("her", {}), ("silp", {"gamma": 0.9})):
        cfg = base.replace(method=method, **change)
        cfg.run_dir.mkdir(parents=True)
        (cfg.run_dir / "config.json").write_text(cfg.to_json())
    (tmp_path / "task2_sac_her_s0" / "checkpoint.pt").write_bytes(b"not a checkpoint")
    p = sweep(tmp_path, "--tasks", "2", "--algos", "sac", "--methods", "baseline,her,silp", "--seeds", "1", *TINY)
    assert p.returncode == 1
    st = status(tmp_path)
    assert [st[n]["state"] for n in ("task2_sac_baseline_s0", "task2_sac_her_s0", "task2_sac_silp_s0")] == ["finished", "failed", "failed"]
    assert "cannot read checkpoint" in st["task2_sac_her_s0"]["error"]
    assert f"log: {tmp_path / 'logs' / 'task2_sac_her_s0.log'}" in p.stdout
    assert "differs in: gamma" in st["task2_sac_silp_s0"]["error"]
    assert json.loads((tmp_path / "task2_sac_silp_s0" / "config.json").read_text())["gamma"] == 0.9


@pytest.mark.parametrize(("args", "valid"), [
    (["--tasks", "1,4"], "valid: 1, 2, 3"),
    (["--methods", "baseline,dagger"], "valid: baseline, her, silp, bc"),
    (["--algos", "td3"], "valid: sac, ddpg"),
    (["--backend", "dask"], "valid: local, ray"),
    (["--seed", "3"], "--seeds"),
])
def test_bad_names_list_valid_ones(tmp_path, capsys, args, valid):
    assert train_main(["sweep", "--out", str(tmp_path), *args]) == 2
    assert valid in capsys.readouterr().err
    assert not (tmp_path / "sweep_status.json").exists()


def test_bad_name_through_the_cli(tmp_path):
    p = sweep(tmp_path, "--methods", "dagger")
    assert p.returncode == 2 and "unknown method 'dagger'; valid: baseline, her, silp, bc" in p.stderr


def _hand_made_run(root: Path, task: int, algo: str, method: str, seed: int, final: dict, **settings) -> None:
    d = root / f"task{task}_{algo}_{method}_s{seed}"
    d.mkdir(parents=True)
    cfg = {"task": task, "algo": algo, "method": method, "seed": seed, "epochs": 40, "episodes_per_epoch": 10, "updates_per_epoch": 64, "eval_episodes": 100, **settings}
    (d / "config.json").write_text(json.dumps(cfg))
    cols = ["epoch", "env_steps", "updates", "wall_s", "eval/success_rate"]
    with (d / "metrics.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, cols)
        w.writeheader()
        w.writerow({"epoch": 20, "env_steps": final["env_steps"] // 2, "updates": 1280, "wall_s": final["wall_s"] / 2, "eval/success_rate": 0.1})
        w.writerow({"epoch": 40, "updates": 2560, **final})


def test_report_table1_from_known_metrics(tmp_path):
    runs = tmp_path / "runs"
    _hand_made_run(runs, 2, "sac", "silp", 0, {"eval/success_rate": 0.5, "wall_s": 60.0, "env_steps": 1000})
    _hand_made_run(runs, 2, "sac", "silp", 1, {"eval/success_rate": 0.7, "wall_s": 180.0, "env_steps": 3000})
    _hand_made_run(runs, 1, "ddpg", "her", 0, {"eval/success_rate": 0.25, "wall_s": 30.0, "env_steps": 500})
    _hand_made_run(runs, 2, "sac", "bc", 0, {"eval/success_rate": 0.125, "wall_s": 6.0, "env_steps": 0})
    p = cli("report", str(runs), "--out", str(tmp_path / "rep"), "--reach", "0.6")
    assert p.returncode == 0, p.stderr
    rep = tmp_path / "rep"
    md = (rep / "table1.md").read_text()
    lines = {ln.split(" | ")[0].lstrip("| "): ln for ln in md.splitlines() if ln.startswith("| ")}
    # columns per task: ours, IQM [95 % CI], paper, time ours (min), time paper (h), env steps
    assert "| SAC-SILP | — | — | 98.6 | — | 7.38 | — | 60.0 ± 10.0 (n=2) | 60.0 [50.0, 70.0] | 97.6 | 2.0 | 8.43 | 2,000 |" in md
    assert "| DDPG-HER | 25.0 ± 0.0 (n=1) | 25.0 [25.0, 25.0] | 88.6 | 0.5 | 13.0 | 500 | — | — | 79.4 | — | 14.95 | — |" in md
    assert lines["BC"].startswith("| BC | — | — | 87.5 | — | — | — | 12.5 ± 0.0 (n=1) | 12.5 [12.5, 12.5] | 72.5 |")
    assert "Hidden layers multiplied in fp32 in every run." in md
    assert list(lines)[1:8] == ["DDPG-baseline", "DDPG-HER", "DDPG-SILP", "SAC-baseline", "SAC-HER", "SAC-SILP", "BC"]
    assert "Budget per run: 40 epochs × 10 episodes, 64 updates/epoch, evaluation on the first 100 draws" in md
    with (rep / "table1.csv").open(newline="") as f:
        table = {(r["method"], int(r["task"])): r for r in csv.DictReader(f)}
    silp = table[("SAC-SILP", 2)]
    assert (int(silp["seeds"]), float(silp["success_mean"]), float(silp["success_std"])) == (2, 60.0, 10.0)
    assert (float(silp["success_iqm"]), float(silp["success_ci_low"]), float(silp["success_ci_high"])) == (60.0, 50.0, 70.0)
    assert (float(silp["wall_s_mean"]), float(silp["env_steps_mean"]), float(silp["paper_success"])) == (120.0, 2000.0, 97.6)
    assert table[("SAC-baseline", 1)]["seeds"] == "0" and table[("SAC-baseline", 1)]["paper_success"] == "97.6"
    # --reach 0.6: only SILP seed 1 gets there, at its epoch-40 evaluation (3000 steps)
    assert (silp["reached"], float(silp["steps_to_reach_mean"])) == ("1", 3000.0)
    # each seed's final success, by seed; empty where a cell has no run
    assert (silp["finals"], table[("BC", 2)]["finals"], table[("SAC-baseline", 1)]["finals"]) == ("0:50 1:70", "0:12.5", "")
    assert table[("DDPG-HER", 1)]["reached"] == "0" and table[("DDPG-HER", 1)]["steps_to_reach_mean"] == ""
    detail = (rep / "table.md").read_text()
    # final, mean of the last 5 (both rows of each seed), best, steps to 60 %
    assert "| 2 | SAC-silp | 2 | 40 | 60.0 ± 10.0 | 35.0 | 60.0 | 3,000 (1/2) | 2.0 | 2,000 | 2,560 |" in detail
    assert "| 1 | DDPG-her | 1 | 40 | 25.0 | 17.5 | 25.0 | never (0/1) |" in detail
    assert "env steps to ≥ 60 % (seeds)" in detail
    assert "| 2 | SAC-bc | 1 | 40 | 12.5 | 11.2 | 12.5 | never (0/1) |" in detail
    assert cli("report", str(runs), "--out", str(tmp_path / "rep10"), "--reach", "0.1").returncode == 0
    assert "| 2 | SAC-bc | 1 | 40 | 12.5 | 11.2 | 12.5 | epoch 20 (1/1) |" in (tmp_path / "rep10" / "table.md").read_text()
    for name in ("fig4_task1", "fig4_task2", "curves"):
        for suffix in (".png", ".pdf", ".svg"):
            assert (rep / (name + suffix)).stat().st_size > 1000, name + suffix
    svg = (rep / "fig4_task2.svg").read_text()
    assert "Task 2: success rate" in svg and "Task 2: accumulated environment steps" in svg
    assert not list(rep.glob("*.tmp.*")), "no temporary files left"
    assert (rep / "table.md").read_text().count("\n") == 2 + 3 + 2


def test_report_lists_each_run_with_its_code_and_cpu(tmp_path):
    runs = tmp_path / "runs"
    _hand_made_run(runs, 2, "sac", "silp", 0, {"eval/success_rate": 0.53, "wall_s": 90.0, "env_steps": 1000})
    _hand_made_run(runs / "more", 3, "ddpg", "her", 1, {"eval/success_rate": 0.29, "wall_s": 30.0, "env_steps": 500})
    starts = [{"epoch": 0, "source_commit": "034307e995b5786fe5197d672bf420951b24ee36", "cpu_id": "AuthenticAMD family 23 model 1"},
              {"epoch": 400, "source_commit": "5eb88bb+dirty", "cpu_id": "AuthenticAMD family 25 model 1"}]
    (runs / "task2_sac_silp_s0" / "environment.json").write_text(json.dumps(starts))
    assert cli("report", str(runs), "--out", str(tmp_path / "rep")).returncode == 0
    lines = (tmp_path / "rep" / "runs.md").read_text().splitlines()
    assert len(lines) == 2 + 2
    assert lines[2] == ("| `more/task3_ddpg_her_s1` | 3 | DDPG-her | 1 | 29 | 40 | 0.5 | – | – |")
    assert lines[3] == ("| `task2_sac_silp_s0` | 2 | SAC-silp | 0 | 53 | 40 | 1.5 | `034307e` from 0, `5eb88bb+dirty` from 400 | "
                        "AuthenticAMD family 23 model 1, AuthenticAMD family 25 model 1 |")


def test_report_refuses_to_average_runs_of_different_settings(tmp_path):
    """Seeds of one row must share every training setting; a field an older config lacks
    counts with its legacy value (stay_fraction 0), and per-run fields (seed, out) may differ."""
    runs = tmp_path / "runs"
    final = {"eval/success_rate": 0.5, "wall_s": 60.0, "env_steps": 1000}
    _hand_made_run(runs, 2, "sac", "silp", 0, final, out="a")
    _hand_made_run(runs, 2, "sac", "silp", 1, final, out="b", stay_fraction=0.0, matmul_precision="bf16")
    assert cli("report", str(runs)).returncode == 0
    # the precision may differ between seeds (a per-run speed setting); the tables say which ran which
    with (runs / "table1.csv").open(newline="") as f:
        row = next(r for r in csv.DictReader(f) if r["method"] == "SAC-SILP" and r["task"] == "2")
    assert row["precisions"] == "bf16:1 fp32:1"
    assert "Hidden layers multiplied in bf16 in 1, fp32 in 1 runs" in (runs / "table1.md").read_text()
    _hand_made_run(runs, 2, "sac", "silp", 2, final, stay_fraction=0.1, target_entropy=-5.0)
    p = cli("report", str(runs))
    assert p.returncode == 2, p.stderr
    assert "trained with different settings (stay_fraction, target_entropy)" in p.stderr and "task2_sac_silp_s2" in p.stderr


def test_planning_time_uses_the_evaluation_episodes(local_sweep, tmp_path):
    from trainer.checkpoint import load_actor
    from trainer.evaluate import Evaluator

    actor = local_sweep / "task2_sac_baseline_s0" / "actor.safetensors"
    p = cli("planning-time", "--actor", str(actor), "--episodes", "8", "--task", "2", "--max-steps", "20", "--success-radius", "0.6",
            "--out", str(tmp_path / "pt.json"))
    assert p.returncode == 0, p.stderr
    res = json.loads((tmp_path / "pt.json").read_text())
    assert res["episodes"] == 8 and res["prm"]["samples"] == 100
    assert res["prm"]["s_per_episode_mean"] > 0 and res["policy"]["s_per_episode_mean"] > 0
    assert 0 <= res["prm"]["success_rate"] <= res["prm"]["found_rate"] <= 1
    assert sum(res["prm"]["outcomes"].values()) == 8
    # the policy's success equals the trainer's evaluator on the same 8 seeded, reachable episodes
    import torch

    net = load_actor(actor)
    evaluator = Evaluator(silp.EnvConfig(2, max_steps=20, success_radius=0.6), 8, 12345, reachable_only=True)
    assert res["reachable_only"] and res["draws"] == list(evaluator.draws)
    with torch.no_grad():
        ev = evaluator(lambda o: net(torch.as_tensor(o, dtype=torch.float32)).numpy().astype("float64"))
    assert res["policy"]["success_rate"] == ev["eval/success_rate"]
    full = cli("planning-time", "--actor", str(actor), "--episodes", "8", "--task", "2", "--max-steps", "20", "--success-radius", "0.6",
               "--all-draws", "--out", str(tmp_path / "pt_all.json"))
    assert full.returncode == 0, full.stderr
    assert json.loads((tmp_path / "pt_all.json").read_text())["draws"] == list(range(8))
    md = (tmp_path / "pt.md").read_text()
    assert "| pure PRM, 100 samples |" in md and "| 18.988 |" in md and "learned policy" in md
    # the env settings reach the policy's episodes: the first reading, as the evaluator sees it
    wide = cli("planning-time", "--actor", str(actor), "--episodes", "8", "--task", "task2-wide", "--max-steps", "20",
               "--success-radius", "0.6", "--collision-handling", "in-step", "--workspace-exit", "stay", "--out", str(tmp_path / "w.json"))
    assert wide.returncode == 0, wide.stderr
    res = json.loads((tmp_path / "w.json").read_text())
    config = silp.EnvConfig("task2-wide", max_steps=20, success_radius=0.6, collision_handling="in-step", workspace_exit="stay")
    evaluator = Evaluator(config, 8, 12345, reachable_only=True)
    assert (res["task"], res["collision_handling"], res["workspace_exit"]) == ("task2-wide", "in-step", "stay")
    assert res["draws"] == list(evaluator.draws)
    with torch.no_grad():
        ev = evaluator(lambda o: net(torch.as_tensor(o, dtype=torch.float32)).numpy().astype("float64"))
    assert res["policy"]["success_rate"] == ev["eval/success_rate"]
    bad = cli("planning-time", "--actor", str(actor), "--workspace-exit", "bounce", "--out", str(tmp_path / "bad.json"))
    assert bad.returncode == 2 and "workspace_exit" in bad.stderr and not (tmp_path / "bad.json").exists()


def test_iqm_and_its_bootstrap_interval():
    from trainer.report import iqm, iqm_ci

    assert iqm([0, 1, 2, 3, 100]) == 2.0  # floor(5/4) = 1 dropped from each end
    assert iqm([10, 20, 30, 40, 50, 60, 70, 1000]) == 45.0  # 2 dropped from each end
    assert iqm([5.0]) == 5.0
    x = [90.0, 92.0, 95.0, 97.0, 99.0]
    lo, hi = iqm_ci(x)
    assert min(x) <= lo <= iqm(x) <= hi <= max(x) and hi - lo > 1
    assert iqm_ci(x) == (lo, hi), "seeded: the same runs give the same interval"
