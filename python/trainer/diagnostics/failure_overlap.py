"""``silp-train diagnose failure-overlap``: are the test episodes a configuration fails the
same in every run?

The final actor and each actor average of every run's last checkpoint play one shared
episode set (by default the trainer's 1000-episode test set, ``--test-episodes 1000``, seed
2021), and for each policy kind it counts, per episode, how many of the runs fail it.

If the failures were the same episodes in every run (goals no policy of this kind learns
to reach within T steps), the success rate would be capped there; if they differ from run
to run, the gap is in the training, not in the episodes.

Usage: silp-train diagnose failure-overlap RUN_DIR [RUN_DIR ...] [--episodes 1000] [--seed 2021]
       [--out DIR]
Prints one JSON line per run and policy (its failed draws), then one per policy kind: the
number of episodes failed by exactly k of the runs for k = 1..R, the draws every run fails,
and the success a policy would have if it reached every episode some run reaches. With
``--out`` it writes ``overlap.json`` and ``overlap.png`` (episodes by the number of runs
that fail them, one bar group per policy kind) there.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from trainer import checkpoint as ckpt_io
from trainer.diagnostics.run_set import episode_set, episode_set_key, final_policies, run_set_parser
from trainer.evaluate import Evaluator
from trainer.rollout import run_episodes


def overlap(fails: np.ndarray, draws: tuple[int, ...]) -> dict:
    """``fails``: runs x episodes, True where the run's policy failed the episode."""
    runs, n = fails.shape
    k = fails.sum(0)
    return {
        "runs": runs,
        "episodes": n,
        "mean_success": round(float(1.0 - fails.mean()), 4),
        "failed_by_k_runs": {int(j): int((k == j).sum()) for j in range(1, runs + 1)},
        "failed_by_all": [int(draws[i]) for i in np.flatnonzero(k == runs)],
        "reached_by_some_run": round(float((k < runs).mean()), 4),
    }


def plot(summary: dict[str, dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = list(summary)
    runs = summary[kinds[0]]["runs"]
    ks = np.arange(1, runs + 1)
    width = 0.8 / len(kinds)
    fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * runs + 3), 3.6))
    for i, kind in enumerate(kinds):
        counts = [summary[kind]["failed_by_k_runs"][int(j)] for j in ks]
        ax.bar(ks + (i - (len(kinds) - 1) / 2) * width, counts, width, label=kind)
    ax.set_xlabel(f"failed by this many of the {runs} runs")
    ax.set_ylabel(f"test episodes (of {summary[kinds[0]]['episodes']})")
    ax.set_xticks(ks)
    ax.legend(fontsize=8)
    ax.set_title("Which test episodes the final policies fail, across runs")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    a = run_set_parser("failure-overlap", __doc__).parse_args(argv)
    torch.set_num_threads(1)
    ev: Evaluator | None = None
    key = None
    fails: dict[str, list[np.ndarray]] = {}
    for run in a.runs:
        cfg, agent = ckpt_io.load_agent(run)
        run_key = episode_set_key(cfg)
        if ev is None:
            ev, key = episode_set(cfg, a.episodes, a.seed), run_key
        elif run_key != key:
            raise SystemExit(f"{run}: evaluated on another episode set than {a.runs[0]} (task, T, radius, reachable, exit {run_key} vs {key})")
        for name, actor in final_policies(cfg, agent):
            e = run_episodes(ev.venv, ev.seed, ckpt_io.actor_policy(actor), ev.draws if ev.reachable_only else None)
            failed = ~e.success
            fails.setdefault(name, []).append(failed)
            print(json.dumps({"run": str(run), "policy": name, "success_rate": round(float(e.success.mean()), 4),
                              "failed_draws": [int(ev.draws[i]) for i in np.flatnonzero(failed)]}), flush=True)
    assert ev is not None
    summary = {name: overlap(np.stack(f), ev.draws) for name, f in fails.items() if len(f) == len(a.runs)}
    for name, s in summary.items():
        print(json.dumps({"policy": name, **s}))
    if a.out is not None:
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "overlap.json").write_text(json.dumps({"runs": [str(r) for r in a.runs], "seed": a.seed, "summary": summary}, indent=1))
        plot(summary, a.out / "overlap.png")
    return 0
