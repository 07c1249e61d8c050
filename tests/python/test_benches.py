"""Every speed benchmark of ``benches/`` run end to end on a tiny budget: it finishes and
prints the figures its docstring promises (positive rates and times). The figures
themselves are measured in BENCHMARKS.md; here only that the scripts still run."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
from pathlib import Path
from types import ModuleType

import pytest

pytest.importorskip("torch", reason="the benches need torch (scripts/setup.sh installs it)")

BENCHES = Path(__file__).resolve().parents[2] / "benches"


def bench(name: str) -> ModuleType:
    """``benches/<name>.py`` as a module (benches/ is not a package)."""
    spec = importlib.util.spec_from_file_location(f"bench_script_{name}", BENCHES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run(capsys, name: str, *argv: str) -> list[str]:
    """The stdout lines of ``main(argv)`` of ``benches/<name>.py``."""
    bench(name).main(list(argv))
    return capsys.readouterr().out.splitlines()


def json_lines(lines: list[str]) -> list[dict]:
    return [json.loads(line) for line in lines if line.startswith("{")]


def test_bench_env(capsys):
    rows = json_lines(run(capsys, "bench_env", "--modes", "vecenv,task2,gym,env", "--reps", "1", "--batch", "8", "--steps", "64"))
    assert [r["mode"] for r in rows] == ["vecenv_batch8", "vecenv_task2_random_batch8", "gym_step_dict", "env_step"]
    for r in rows:
        assert r["kind"] == "rate" and r["median"] > 0 and r["cpu_median"] > 0 and r["us_per_step"] > 0
        assert r["steps"] == 64 and len(r["reps"]) == 1
    assert 0.0 <= rows[1]["coll_frac"] <= 1.0


def test_bench_gemm(capsys):
    rows = json_lines(run(capsys, "bench_gemm", "--n", "1", "--reps", "1"))
    assert [r["shape"] for r in rows] == [list(s) for s in bench("bench_gemm").SHAPES]
    for r in rows:
        assert min(r["torch_us"], r["openblas_us"], r["torch_gflops"], r["openblas_gflops"], r["ratio"]) > 0


def test_bench_gemm_ab(capsys):
    (r,) = json_lines(run(capsys, "bench_gemm_ab", "--only", "sac-256", "--method", "baseline", "--block", "2", "--pairs", "1"))
    assert r["net"] == "sac-256" and r["hidden"] == [256, 256] and r["pairs"] == 1
    assert r["torch_updates_per_s"] > 0 and r["openblas_updates_per_s"] > 0 and r["ratio_min"] <= r["ratio_median"] <= r["ratio_max"]


def test_bench_planner(capsys):
    plan, prm = json_lines(run(capsys, "bench_planner", "--episodes", "2", "--reps", "1", "--prm-episodes", "2", "--prm-samples", "100"))
    assert plan["bench"] == "plan_demos_batch" and plan["episodes"] == 2 and plan["states"] >= 2
    assert plan["demo_transitions"] >= 0 and plan["median_ms"] > 0
    assert prm["bench"] == "prm_task2" and prm["samples"] == 100 and prm["episodes"] == 2
    assert 0.0 <= prm["success_rate"] <= 1.0 and prm["median_ms_per_query"] > 0


def test_bench_policy(capsys):
    rows = json_lines(run(capsys, "bench_policy", "--n", "10", "--reps", "1"))
    assert [(r["runtime"], r["hidden"]) for r in rows] == [
        (rt, h) for h in ([512, 256, 64], [256, 256]) for rt in ("torch", "silp.NativePolicy (from Python)")
    ]
    assert all(r["actions_per_s"] > 0 and r["us_per_action"] > 0 for r in rows)


def test_bench_population(capsys):
    lines = run(capsys, "bench_population", "--runs", "1,2", "--block", "1", "--rounds", "1", "--warmup", "1")
    table = {line[:18].strip(): [float(x) for x in line[18:].split()] for line in lines[2:]}
    assert list(table) == ["single manual", "single autograd", "population R=1", "population R=2"]
    assert all(len(v) == 3 and min(v) > 0 for v in table.values())


def test_bench_population_run(capsys, tmp_path):
    out = tmp_path / "rounds.jsonl"
    lines = run(capsys, "bench_population_run", "--runs", "2", "--epochs", "1", "--eval-episodes", "2", "--out", str(out))
    rows = {cells[1].strip(): cells[2:4] for cells in (line.split("|") for line in lines[2:])}
    assert list(rows) == ["single run", "population R=2"]
    assert all(float(x) > 0 for v in rows.values() for x in v)
    (rec,) = [json.loads(x) for x in out.read_text().splitlines()]
    assert rec["s_per_run_epoch"].keys() == rows.keys()


def test_bench_reachable(capsys):
    (r,) = json_lines(run(capsys, "bench_reachable", "--tasks", "2", "--episodes", "3", "--reps", "1"))
    assert r["task"] == 2 and r["kept"] == 3 and r["median_s"] > 0 and len(r["wall_s"]) == 1


def test_bench_render(capsys):
    res = bench("bench_render").main(["--frames", "3", "--rounds", "1"])
    assert json.loads(capsys.readouterr().out) == res
    assert res["frames"] == 3 and res["fps_median"] > 0 and res["frame"] == "320x240"


def test_bench_update_overhead(capsys):
    (r,) = json_lines(run(capsys, "bench_update_overhead", "--only", "sac-256", "--methods", "baseline", "--block", "1", "--pairs", "1"))
    assert r["network"] == "sac-256" and r["method"] == "baseline"
    assert r["update_ms"] > 0 and r["without_products_ms"] > 0
    assert r["products_ms"] == pytest.approx(r["update_ms"] - r["without_products_ms"], abs=0.011)


def test_bench_updates(capsys):
    rows = json_lines(run(capsys, "bench_updates", "--only", "sac-256", "--n", "2", "--reps", "1", "--warmup", "1"))
    assert [(r["algo"], r["method"], r["precision"]) for r in rows] == [("sac", "baseline", "fp32"), ("sac", "silp", "fp32")]
    assert all(r["updates_per_s"] > 0 and r["updates_per_cpu_s"] > 0 and len(r["reps"]) == 1 for r in rows)


def test_profile_update(capsys):
    lines = run(capsys, "profile_update", "--hidden", "32", "32", "--n", "2", "--warmup", "1", "--impl", "autograd")
    r = json.loads(lines[-1])
    assert "Self CPU" in "\n".join(lines[:-1])  # the profiler's table
    assert r["hidden"] == [32, 32] and r["update_impl"] == "autograd" and 0 < r["gemm_share"] <= 1
    assert r["gemms_per_update"] > 0 and r["aten_calls_per_update"] >= r["gemms_per_update"] and r["profiled_ms_per_update"] > 0


def test_trace_gemm(capsys):
    lines = run(capsys, "trace_gemm", "--hidden", "64", "64", "--n", "2", "--warmup", "1")
    r = json.loads(lines[-1])
    assert lines[0].split() == ["product", "calls", "torch", "ms", "openblas", "ms"] and len(lines) > 3
    assert r["hidden"] == [64, 64] and all(r["products_ms"][b] > 0 and r["update_ms"][b] >= r["products_ms"][b] for b in ("torch", "openblas"))


def test_sb3_round(tmp_path):
    """sb3_round.sh against a stand-in for the anchors' ``bench_sb3.py`` (the real one needs a
    shared/anchors checkout and takes minutes): SB3's line, ours, SB3's line, pinned to one core."""
    script = BENCHES / "sb3_round.sh"
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    (tmp_path / "bench_sb3.py").write_text("import json, sys\nprint('noise')\nprint(json.dumps({'sb3_args': sys.argv[1:]}))\n")
    env = {**os.environ, "ANCHORS": str(tmp_path), "CORE": str(min(os.sched_getaffinity(0)))}
    p = subprocess.run(["bash", str(script), "--only", "sac-256", "--n", "2", "--reps", "1", "--warmup", "1"],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr[-3000:]
    first, *ours, last = json_lines(p.stdout.splitlines())
    assert first == last == {"sb3_args": ["sac", "1", "--arch", "256,256", "--warm", "1200", "--window", "2000"]}
    assert [r["method"] for r in ours] == ["baseline", "silp"] and all(r["updates_per_s"] > 0 for r in ours)
