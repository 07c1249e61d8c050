"""Aggregates run folders into a results table (Markdown) and learning curves (PNG).

``python -m trainer.report RUNS_DIR [--out DIR]``: every subfolder with a ``metrics.csv``
and ``config.json`` is one run; runs with the same (task, algo, method) are seeds of one
row. The table gives the final evaluation success rate (mean ± std over seeds), the wall
time, environment steps and updates; the figure shows success rate and accumulated steps
over epochs (mean, with a min–max band when there are several seeds), like the paper's
Fig. 4.
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path

import numpy as np


def load_runs(root: Path) -> dict[tuple, list[tuple[dict, list[dict]]]]:
    groups: dict[tuple, list] = defaultdict(list)
    for m in sorted(root.rglob("metrics.csv")):
        cfg_path = m.parent / "config.json"
        if not cfg_path.exists():
            continue
        cfg = json.loads(cfg_path.read_text())
        rows = [{k: float(v) if v not in ("", None) else float("nan") for k, v in r.items()} for r in csv.DictReader(m.open())]
        if rows:
            groups[(cfg["task"], cfg["algo"], cfg["method"])].append((cfg, rows))
    return groups


def table(groups) -> str:
    lines = [
        "| task | method | seeds | epochs | final success (%) | wall time (min) | env steps | updates |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for (task, algo, method), runs in sorted(groups.items()):
        sr = np.array([100 * r[-1]["eval/success_rate"] for _, r in runs])
        wall = np.array([r[-1]["wall_s"] / 60 for _, r in runs])
        steps = np.array([r[-1]["env_steps"] for _, r in runs])
        upd = np.array([r[-1]["updates"] for _, r in runs])
        ep = int(min(r[-1]["epoch"] for _, r in runs))
        std = f" ± {sr.std():.1f}" if len(sr) > 1 else ""
        lines.append(
            f"| {task} | {algo.upper()}-{method} | {len(runs)} | {ep} | {sr.mean():.1f}{std} | {wall.mean():.1f} | {steps.mean():,.0f} | {upd.mean():,.0f} |"
        )
    return "\n".join(lines)


def figure(groups, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted({k[0] for k in groups})
    fig, axes = plt.subplots(len(tasks), 2, figsize=(11, 3.6 * len(tasks)), squeeze=False)
    for row, task in enumerate(tasks):
        a, b = axes[row]
        for (t, algo, method), runs in sorted(groups.items()):
            if t != task:
                continue
            n = min(len(r) for _, r in runs)
            ep = np.array([x["epoch"] for x in runs[0][1][:n]])
            sr = np.array([[100 * x["eval/success_rate"] for x in r[:n]] for _, r in runs])
            st = np.array([[x["env_steps"] for x in r[:n]] for _, r in runs])
            label = f"{algo.upper()}-{method} ({len(runs)} seed{'s' if len(runs) > 1 else ''})"
            line = a.plot(ep, sr.mean(0), label=label)[0]
            b.plot(ep, st.mean(0), label=label, color=line.get_color())
            if len(runs) > 1:
                a.fill_between(ep, sr.min(0), sr.max(0), alpha=0.2, color=line.get_color())
                b.fill_between(ep, st.min(0), st.max(0), alpha=0.2, color=line.get_color())
        a.set(title=f"Task {task}", xlabel="epoch", ylabel="evaluation success rate (%)", ylim=(0, 100))
        b.set(title=f"Task {task}", xlabel="epoch", ylabel="accumulated environment steps")
        for ax in (a, b):
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", type=Path)
    p.add_argument("--out", type=Path, default=None)
    a = p.parse_args()
    out = a.out or a.runs
    out.mkdir(parents=True, exist_ok=True)
    groups = load_runs(a.runs)
    if not groups:
        raise SystemExit(f"no runs (metrics.csv + config.json) under {a.runs}")
    md = table(groups)
    (out / "table.md").write_text(md + "\n")
    figure(groups, out / "curves.png")
    print(md)
    print(f"wrote {out / 'table.md'} and {out / 'curves.png'}")


if __name__ == "__main__":
    main()
