"""``silp-train diagnose selection-study``: model selection after the fact.

Plays every policy a run kept with ``--snapshots`` on its validation set and on its test
set, per episode, and reports which test success each selection rule would have given: the
trainer's (best validation success over the first ``--val-small`` validation episodes, the
later on ties, as with ``--validation-episodes 100``), the same over all validation
episodes, the best clean success (reached without a collision, ``--select-by
clean_success``) over all of them, the final actor and averages, and the best test score of
any snapshot (an upper bound, not a rule: it looks at the test set). Each pick's test
success, clean success and collision rate are reported.

Usage: silp-train diagnose selection-study RUN_DIR [RUN_DIR ...] --out DIR
       [--val-episodes 1000] [--val-small 100] [--test-episodes 1000]
Each run's per-episode results are cached in DIR/<run>.npz (a rerun only plays new
snapshots); DIR/selection.md gets the table and each policy's dip (its largest fall below
its running best from epoch 100 on, in success and in clean success), DIR/test_curves.png
the test success (top) and clean success (bottom) of every snapshot over the epochs (the
test set only describes here; no rule reads it).
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np
import torch

from trainer.checkpoint import actor_policy, load_actor
from trainer.config import TrainConfig
from trainer.evaluate import Evaluator
from trainer.logs import ema_prefix, policy_name
from trainer.rollout import run_episodes

SNAPSHOT = re.compile(r"e(\d{4})_(.+)\.safetensors")


def snapshots(run: Path, ema_rates: list[float]) -> list[tuple[int, str, Path]]:
    """(epoch, policy, path) of the run's snapshots in the trainer's candidate order (epoch,
    then the actor, then the averages in config order), so that "later on ties" means the same."""
    order = {policy_name(prefix): i for i, prefix in enumerate(["eval/", *map(ema_prefix, ema_rates)])}
    found = []
    for p in (run / "snapshots").glob("*.safetensors"):
        m = SNAPSHOT.fullmatch(p.name)
        if m is None or m.group(2) not in order:
            raise SystemExit(f"{p}: not a snapshot of this run's candidates {sorted(order)}")
        found.append((int(m.group(1)), m.group(2), p))
    if not found:
        raise SystemExit(f"{run}: no snapshots/ (train with --snapshots)")
    return sorted(found, key=lambda x: (x[0], order[x[1]]))


def play(ev: Evaluator, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Per-episode success, and whether the episode had a collision, of the policy at
    ``path`` on ``ev``'s draws."""
    e = run_episodes(ev.venv, ev.seed, actor_policy(load_actor(path)), ev.draws)
    collided = np.array([e.collided[: e.length[i], i].any() for i in range(len(e.length))])
    return e.success.copy(), collided


def study_run(run: Path, out: Path, a: argparse.Namespace) -> dict:
    cfg = json.loads((run / "config.json").read_text())
    tc = TrainConfig.from_json(json.dumps(cfg))
    snaps = snapshots(run, cfg["actor_ema"])
    cache_path = out / f"{run.parent.name}_{run.name}.npz"
    cache = dict(np.load(cache_path)) if cache_path.exists() else {}
    sets = {}
    for name, episodes, seed in (("val", a.val_episodes, cfg["validation_seed"]), ("test", a.test_episodes, cfg["test_seed"])):
        sets[name] = Evaluator(tc.eval_env_config(), episodes, seed, tc.eval.eval_reachable_only)
    for i, (epoch, policy, path) in enumerate(snaps):
        for name, ev in sets.items():
            key = f"{name}/{epoch}/{policy}"
            if key not in cache or len(cache[key]) != len(ev.draws):
                cache[key], cache[key + "/collided"] = play(ev, path)
        if i % 20 == 19 or i == len(snaps) - 1:
            tmp = cache_path.with_suffix(".tmp.npz")
            np.savez(tmp, **cache)
            tmp.replace(cache_path)
            print(f"  {run.name}: {i + 1}/{len(snaps)} snapshots played", flush=True)
    val = np.array([cache[f"val/{e}/{p}"] for e, p, _ in snaps], dtype=float)
    val_clean = val * ~np.array([cache[f"val/{e}/{p}/collided"] for e, p, _ in snaps])
    test_hit = np.array([cache[f"test/{e}/{p}"] for e, p, _ in snaps])
    test_collided = np.array([cache[f"test/{e}/{p}/collided"] for e, p, _ in snaps])
    test, test_coll = test_hit.mean(1), test_collided.mean(1)
    test_clean = (test_hit & ~test_collided).mean(1)

    def later_argmax(score: np.ndarray) -> int:
        return int(np.flatnonzero(score == score.max())[-1])

    picks = {
        f"validation, first {a.val_small} (the trainer's rule)": later_argmax(val[:, : a.val_small].mean(1)),
        f"validation, all {val.shape[1]}": later_argmax(val.mean(1)),
        f"validation clean success, all {val.shape[1]}": later_argmax(val_clean.mean(1)),
    }
    last = max(e for e, _, _ in snaps)
    for j, (e, p, _) in enumerate(snaps):
        if e == last:
            picks[f"final {p}"] = j
    picks["best test score of any snapshot (bound, not a rule)"] = int(np.argmax(test))
    rules = {
        k: {"epoch": snaps[j][0], "policy": snaps[j][1], "test": float(test[j]), "test_clean": float(test_clean[j]), "test_collision_rate": float(test_coll[j])}
        for k, j in picks.items()
    }
    curves: dict[str, list[tuple[int, float, float]]] = {}
    for (e, p, _), t, c in zip(snaps, test, test_clean):
        curves.setdefault(p, []).append((e, float(t), float(c)))
    return {"rules": rules, "curves": curves}


DIP_FROM = 100
"""Epoch from which :func:`largest_fall` looks (before it the policies are still learning to reach)."""


def largest_fall(curve: list[tuple[int, float, float]], i: int) -> float:
    """The largest fall, in points, of column ``i`` of a ``(epoch, success, clean)`` curve
    below its running best, from epoch :data:`DIP_FROM` on: how deep the dip is."""
    x = 100 * np.array([pt[i] for pt in curve if pt[0] >= DIP_FROM])
    return float((np.maximum.accumulate(x) - x).max()) if len(x) else 0.0


def write_report(results: dict[str, dict], out: Path) -> None:
    rule_names = list(next(iter(results.values()))["rules"])
    runs = list(results)
    lines = ["| rule | " + " | ".join(runs) + " | mean |", "|---|" + "---:|" * (len(runs) + 1)]
    for rule in rule_names:
        cells = [results[r]["rules"].get(rule) for r in runs]
        vals = [c["test"] for c in cells if c is not None]
        cleans = [c["test_clean"] for c in cells if c is not None]
        colls = [c["test_collision_rate"] for c in cells if c is not None]
        text = [f"{100 * c['test']:.1f} / {100 * c['test_clean']:.1f} / {100 * c['test_collision_rate']:.1f} (e{c['epoch']} {c['policy']})" if c else "—" for c in cells]
        lines.append(f"| {rule} | " + " | ".join(text) + f" | {100 * np.mean(vals):.2f} / {100 * np.mean(cleans):.2f} / {100 * np.mean(colls):.1f} |")
    head = "Test-set success / clean success (reached, no collision) / collision rate (episodes with a collision), % (epoch and policy picked)"
    dips = ["| policy | " + " | ".join(runs) + " |", "|---|" + "---:|" * len(runs)]
    for p in next(iter(results.values()))["curves"]:
        dips.append(f"| {p} | " + " | ".join(" / ".join(f"{largest_fall(results[r]['curves'][p], i):.1f}" for i in (1, 2)) for r in runs) + " |")
    dip_head = f"Largest fall below the running best after epoch {DIP_FROM} on the test set, points: success / clean success"
    (out / "selection.md").write_text(head + "\n\n" + "\n".join(lines) + "\n\n" + dip_head + "\n\n" + "\n".join(dips) + "\n")
    print("\n".join(dips))
    print("\n".join(lines))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(runs), figsize=(5 * len(runs), 6.6), squeeze=False, sharey=True, sharex=True)
    for col, r in enumerate(runs):
        for p, pts in results[r]["curves"].items():
            e, t, c = zip(*pts)
            axes[0][col].plot(e, 100 * np.array(t), label=p, lw=1)
            axes[1][col].plot(e, 100 * np.array(c), label=p, lw=1)
        axes[0][col].set_title(r, fontsize=9)
        axes[1][col].set_xlabel("epoch")
        for row in axes:
            row[col].grid(alpha=0.3)
    axes[0][0].set_ylabel("test success, %")
    axes[1][0].set_ylabel("test clean success (no collision), %")
    axes[0][0].set_ylim(50, 100)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "test_curves.png", dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="silp-train diagnose selection-study", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", type=Path)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--val-episodes", type=int, default=1000)
    p.add_argument("--val-small", type=int, default=100)
    p.add_argument("--test-episodes", type=int, default=1000)
    a = p.parse_args(argv)
    if not 0 < a.val_small <= a.val_episodes:
        raise SystemExit("--val-small must be in 1..--val-episodes")
    torch.set_num_threads(1)
    a.out.mkdir(parents=True, exist_ok=True)
    results = {}
    for run in a.runs:
        results[f"{run.parent.name}/{run.name}"] = study_run(run, a.out, a)
    (a.out / "selection.json").write_text(json.dumps(results, indent=1))
    write_report(results, a.out)
    return 0
