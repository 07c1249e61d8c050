"""Aggregates run folders into results tables (Markdown, CSV) and learning curves (PNG).

``silp-train report RUNS_DIR [--out DIR]`` (also ``python -m trainer.report``): every
subfolder with a ``metrics.csv`` and ``config.json`` is one run; runs with the same (task,
algo, method) are seeds of one row, and must share their evaluation set and every training
setting but the per-run ones (:data:`PER_RUN`), else :class:`ReportError`. It writes:

- ``table1.md``, ``table1.csv``: the paper's Table I. Rows are the paper's methods
  (DDPG-baseline ... SAC-SILP, BC), per task: final evaluation success rate (mean ± std over
  seeds, population std, and the number of seeds), training wall time, environment steps,
  and the paper's numbers beside ours (:mod:`trainer.paper`). The CSV has one row per
  (method, task).
- ``table.md``: one line per (task, algo, method) with epochs and updates as well, the mean
  of the last five evaluations, the best one, and the environment steps to the first
  evaluation at or above ``--reach`` (default 90 %; issue 4 compares SILP's steps to 90 %
  with the baselines'), averaged over the seeds that got there.
- ``runs.md``: one line per run folder, where its figures come from: task, algo, method,
  seed, final success, epochs, training minutes (``wall_s``), and from its
  ``environment.json`` the code (``source_commit``) and CPU (``cpu_id``) of each start or
  resume, with the epoch it started from.
- ``fig4_task{T}.png``: the paper's Fig. 4 for task T, success rate and accumulated
  environment steps over epochs, mean with a ±std band over seeds, one line per method;
  ``curves.png`` has every task, one row each.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from trainer.config import LEGACY, with_legacy
from trainer.logs import on_test_set, read_cell
from trainer.paper import TABLE_I

METHOD_LABEL = {"baseline": "baseline", "her": "HER", "silp": "SILP", "bc": "BC"}


def run_folders(root: Path) -> list[tuple[Path, dict, list[dict]]]:
    """(folder, config, metrics rows) of every run folder under ``root`` (a folder with a
    ``config.json`` and a ``metrics.csv`` of at least one row), in path order."""
    out = []
    for m in sorted(root.rglob("metrics.csv")):
        cfg_path = m.parent / "config.json"
        if not cfg_path.exists():
            continue
        with m.open(newline="") as f:
            rows = [{k: read_cell(v) for k, v in r.items()} for r in csv.DictReader(f)]
        if rows:
            out.append((m.parent, json.loads(cfg_path.read_text()), rows))
    return out


def load_runs(root: Path, folders: list[tuple[Path, dict, list[dict]]] | None = None) -> dict[tuple, list[tuple[dict, list[dict]]]]:
    """(task, algo, method) -> [(config, metrics rows)] for every run folder under ``root``
    (``folders``: :func:`run_folders` of ``root``, when already read)."""
    groups: dict[tuple, list] = defaultdict(list)
    paths: dict[tuple, list[Path]] = defaultdict(list)
    for folder, cfg, rows in run_folders(root) if folders is None else folders:
        groups[(cfg["task"], cfg["algo"], cfg["method"])].append((cfg, rows))
        paths[(cfg["task"], cfg["algo"], cfg["method"])].append(folder)
    for key, runs in groups.items():
        sets = {_eval_set(cfg) for cfg, _ in runs}
        if len(sets) > 1:
            names = ", ".join(f"{cfg.get('run_name') or cfg['seed']}: {_eval_set(cfg)}" for cfg, _ in runs)
            raise ReportError(f"runs of task {key[0]} {key[1]}-{key[2]} were evaluated on different sets ({names}); report them from separate folders")
        differ = _differing_settings([cfg for cfg, _ in runs])
        if differ:
            names = ", ".join(sorted(str(folder) for folder in paths[key]))
            raise ReportError(
                f"runs of task {key[0]} {key[1]}-{key[2]} were trained with different settings ({', '.join(differ)}): {names}; "
                "report them from separate folders"
            )
    return groups


PER_RUN = {"seed", "out", "run_name", "device", "threads", "resume", "progress", "mcap_episodes", "checkpoint_every", "bc_policies", "update_impl", "gemm",
           "matmul_precision", "actor_ema", "export_ema", "validation_episodes", "validation_seed", "test_episodes", "test_seed"}
"""Config fields that may differ between the seeds of one table row. ``matmul_precision``
is among them because it is chosen for the CPU at hand (bf16 only pays with native
bfloat16, docs/DESIGN.md) and learned alike in a paired timing run (REPRODUCTION.md);
the tables still say which runs used which (``precisions``). The actor averages, the
validation set and the test set only add evaluations (training is that of a run without
them); the :func:`policy_table` covers the runs that have them."""


POLICY_PREFIXES = ("eval_ema", "select/")
"""Column prefixes of the policies beside the training actor: its weight averages
(``actor_ema``) and the validation-selected policy (validation_episodes)."""


def _test_cell(runs, prefix: str) -> str:
    """Mean ± std of a policy's test-set success over the runs, "–" unless every run tested
    it on the same set."""
    key = on_test_set(prefix) + "success_rate"
    sets = {(cfg.get("test_episodes", 0), cfg.get("test_seed")) for cfg, _ in runs}
    vals = [r[-1].get(key, float("nan")) for _, r in runs]
    if len(sets) != 1 or not all(isinstance(v, float) and np.isfinite(v) for v in vals):
        return "–"
    sr = 100 * np.array(vals)
    return f"{sr.mean():.1f}" + (f" ± {sr.std():.1f}" if len(sr) > 1 else "")


def policy_table(groups) -> str:
    """Per (task, algo, method) and per policy that every one of its seeds evaluated (the
    training actor, each actor average, the validation-selected policy): the final success,
    mean ± std over those seeds, the mean of the last five evaluations and, where every seed
    ran the test set, the test success. Empty when no run has anything but the actor and no
    test set."""
    lines = [
        "| task | method | policy | seeds | final success (%) | last 5 evals (%) | test set (%) |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    tested = False
    for (task, algo, method), runs in sorted(groups.items()):
        prefixes = sorted({k.removesuffix("success_rate") for _, r in runs for k in r[-1] if k.startswith(POLICY_PREFIXES) and k.endswith("/success_rate")})
        if not prefixes and _test_cell(runs, "eval/") == "–":
            continue
        for prefix in ["eval/", *prefixes]:
            have = [(c, r) for c, r in runs if prefix + "success_rate" in r[-1]]
            sr = np.array([100 * r[-1][prefix + "success_rate"] for _, r in have])
            last5 = np.mean([[100 * x[prefix + "success_rate"] for x in r[-5:]] for _, r in have])
            name = {"eval/": "actor", "select/": "validation-selected"}.get(prefix, "average, rate " + prefix.removeprefix("eval_ema").rstrip("/"))
            std = f" ± {sr.std():.1f}" if len(sr) > 1 else ""
            test = _test_cell(have, prefix)
            tested = tested or test != "–"
            lines.append(f"| {task} | {algo.upper()}-{method} | {name} | {len(have)} | {sr.mean():.1f}{std} | {last5:.1f} | {test} |")
    if len(lines) == 2:
        return ""
    lines += ["", "Policies beside the training actor (``actor_ema``, validation_episodes), over the seeds that "
              "evaluated each; the validation-selected policy's last 5 are those of the running selection at each evaluation."]
    if tested:
        lines.append("Test set: the final policies once on ``test_episodes`` episodes of their own seed (test_seed), "
                     "after the last epoch.")
    return "\n".join(lines)


def _differing_settings(cfgs: list[dict]) -> list[str]:
    """The training settings (all but :data:`PER_RUN`) on which ``cfgs`` disagree; a field a
    config lacks counts with the value runs from before it existed had (config.LEGACY)."""
    full = [with_legacy(c) for c in cfgs]
    keys = set().union(*full) - PER_RUN
    return sorted(k for k in keys if len({json.dumps(c.get(k), sort_keys=True) for c in full}) > 1)


class ReportError(ValueError):
    """Runs that cannot be aggregated into one row (the message names them)."""


def _eval_set(cfg: dict) -> str:
    """The evaluation set a run used; runs from before ``eval_reachable_only`` used all draws."""
    n = cfg.get("eval_episodes")
    return f"{n} reachable draws" if cfg.get("eval_reachable_only", False) else f"first {n} draws"


REACH = 0.9
"""Default success rate whose first crossing :func:`first_reach` reports."""


def first_reach(rows: list[dict], threshold: float) -> tuple[int, float] | None:
    """(epoch, accumulated env steps) of the first evaluation with success >= ``threshold``."""
    for r in rows:
        if r["eval/success_rate"] >= threshold - 1e-9:
            return int(r["epoch"]), r["env_steps"]
    return None


def _reach_hits(runs, threshold: float) -> list[tuple[int, float]]:
    """:func:`first_reach` of every seed that got to ``threshold``."""
    return [h for h in (first_reach(r, threshold) for _, r in runs) if h is not None]


def _reach_cell(runs, threshold: float, method: str) -> str:
    """Mean env steps to ``threshold`` over the seeds that got there; for BC, which takes no
    env steps, the mean epoch instead."""
    hits = _reach_hits(runs, threshold)
    if not hits:
        return f"never (0/{len(runs)})"
    if method == "bc":
        return f"epoch {np.mean([e for e, _ in hits]):,.0f} ({len(hits)}/{len(runs)})"
    return f"{np.mean([s for _, s in hits]):,.0f} ({len(hits)}/{len(runs)})"


def table(groups, threshold: float = REACH) -> str:
    lines = [
        "| task | method | seeds | epochs | final success (%) | last 5 evals (%) | best (%) | "
        f"env steps to ≥ {100 * threshold:g} % (seeds) | wall time (min) | env steps | updates |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for (task, algo, method), runs in sorted(groups.items()):
        sr = np.array([100 * r[-1]["eval/success_rate"] for _, r in runs])
        wall = np.array([r[-1]["wall_s"] / 60 for _, r in runs])
        steps = np.array([r[-1]["env_steps"] for _, r in runs])
        upd = np.array([r[-1]["updates"] for _, r in runs])
        ep = int(min(r[-1]["epoch"] for _, r in runs))
        last5 = np.mean([[100 * x["eval/success_rate"] for x in r[-5:]] for _, r in runs])
        best = np.mean([max(100 * x["eval/success_rate"] for x in r) for _, r in runs])
        std = f" ± {sr.std():.1f}" if len(sr) > 1 else ""
        lines.append(
            f"| {task} | {algo.upper()}-{method} | {len(runs)} | {ep} | {sr.mean():.1f}{std} | {last5:.1f} | {best:.1f} | "
            f"{_reach_cell(runs, threshold, method)} | {wall.mean():.1f} | {steps.mean():,.0f} | {upd.mean():,.0f} |"
        )
    lines += ["", "last 5 evals and best: per seed, then averaged over seeds; env steps to the threshold: "
              "mean over the seeds that reached it (how many of them in brackets); for BC, which takes no env "
              "steps, the epoch."]
    return "\n".join(lines)


def row_label(algo: str, method: str) -> str:
    """The paper's row name: ``SAC-SILP``, ``DDPG-baseline``...; BC (trained with sac) is ``BC``."""
    if method == "bc" and algo == "sac":
        return "BC"
    return f"{algo.upper()}-{METHOD_LABEL.get(method, method)}"


def _mean_std(x) -> tuple[float, float]:
    a = np.asarray(x, dtype=float)
    return float(a.mean()), float(a.std())


def iqm(x) -> float:
    """Interquartile mean: the mean of the middle values after dropping ``floor(n/4)`` from
    each end (Agarwal et al., NeurIPS 2021, the ``rliable`` estimator; ``scipy.stats.trim_mean(x, 0.25)``)."""
    a = np.sort(np.asarray(x, dtype=float))
    k = int(0.25 * len(a))
    return float(a[k : len(a) - k].mean())


BOOTSTRAP_SAMPLES = 2000
"""Resamples of the percentile bootstrap of :func:`iqm_ci` (seeded: the same runs give the same interval)."""


def iqm_ci(x, level: float = 0.95, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of :func:`iqm` over runs (resampled with
    replacement, :data:`BOOTSTRAP_SAMPLES` times), as ``rliable`` reports for one task."""
    a = np.asarray(x, dtype=float)
    rng = np.random.default_rng(seed)
    stats = [iqm(a[rng.integers(0, len(a), len(a))]) for _ in range(BOOTSTRAP_SAMPLES)]
    lo, hi = np.quantile(stats, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def table1_rows(groups, threshold: float = REACH) -> list[dict]:
    """One dict per (method, task) of Table I, ours and the paper's; tasks are those with runs.
    ``reached`` counts the seeds whose evaluation got to ``threshold`` and ``steps_to_reach_mean``
    averages their env steps at the first such evaluation (None where none did)."""
    tasks = sorted({k[0] for k in groups})
    labels = list(TABLE_I) + sorted({row_label(a, m) for _, a, m in groups} - set(TABLE_I))
    by_label = {(row_label(a, m), t): runs for (t, a, m), runs in groups.items()}
    out = []
    for label in labels:
        for task in tasks:
            paper = TABLE_I.get(label, {}).get(task, (None, None))
            row: dict = {"method": label, "task": task, "seeds": 0, "paper_success": paper[0], "paper_hours": paper[1]}
            runs = by_label.get((label, task), [])
            if runs:
                last = [r[-1] for _, r in runs]
                success = [100 * x["eval/success_rate"] for x in last]
                row["seeds"] = len(runs)
                row["epochs"] = int(min(x["epoch"] for x in last))
                row["success_mean"], row["success_std"] = _mean_std(success)
                row["success_iqm"] = iqm(success)
                row["success_ci_low"], row["success_ci_high"] = iqm_ci(success)
                row["wall_s_mean"], row["wall_s_std"] = _mean_std([x["wall_s"] for x in last])
                row["env_steps_mean"], row["env_steps_std"] = _mean_std([x["env_steps"] for x in last])
                row["updates_mean"] = float(np.mean([x["updates"] for x in last]))
                row["precisions"] = _precisions([cfg for cfg, _ in runs])
                row["finals"] = _finals([cfg["seed"] for cfg, _ in runs], success)
                hits = _reach_hits(runs, threshold)
                row["reached"] = len(hits)
                row["steps_to_reach_mean"] = float(np.mean([s for _, s in hits])) if hits else None
            out.append(row)
    return out


def _precision_counts(cfgs: list[dict]) -> dict[str, int]:
    """How many runs multiplied their hidden layers in each precision, sorted by name."""
    counts: dict[str, int] = defaultdict(int)
    for c in cfgs:
        counts[c.get("matmul_precision", LEGACY.get("matmul_precision", "fp32"))] += 1
    return dict(sorted(counts.items()))


def _precisions(cfgs: list[dict]) -> str:
    """The precision mix of ``cfgs`` as one CSV cell, e.g. ``bf16:3 fp32:2``."""
    return " ".join(f"{k}:{n}" for k, n in _precision_counts(cfgs).items())


def _finals(seeds: list[int], success: list[float]) -> str:
    """Each seed's final success rate (%) as one CSV cell, by seed, e.g. ``0:96 1:95 2:98``."""
    return " ".join(f"{seed}:{round(pct, 1):g}" for seed, pct in sorted(zip(seeds, success)))


CSV_COLUMNS = ["method", "task", "seeds", "epochs", "success_mean", "success_std", "success_iqm", "success_ci_low", "success_ci_high", "wall_s_mean", "wall_s_std",
               "env_steps_mean", "env_steps_std", "updates_mean", "reached", "steps_to_reach_mean", "paper_success", "paper_hours",
               "precisions", "finals"]


def write_table1_csv(rows: list[dict], path: Path) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, CSV_COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items() if k in CSV_COLUMNS})


def _budget(groups) -> str:
    keys = ("epochs", "episodes_per_epoch", "updates_per_epoch")
    seen = sorted({(*(cfg.get(k) for k in keys), _eval_set(cfg)) for runs in groups.values() for cfg, _ in runs}, key=str)
    parts = [f"{e} epochs × {n} episodes, {u} updates/epoch, evaluation on the {v}" for e, n, u, v in seen]
    return ("Budget per run: " if len(parts) == 1 else "Budgets differ between runs: ") + "; ".join(parts)


def _precision_note(groups) -> str:
    mix = _precision_counts([cfg for runs in groups.values() for cfg, _ in runs])
    if len(mix) == 1:
        return f"Hidden layers multiplied in {next(iter(mix))} in every run."
    counts = ", ".join(f"{k} in {n}" for k, n in mix.items())
    return f"Hidden layers multiplied in {counts} runs (`matmul_precision`; each row's mix is table1.csv's `precisions`)."


def _paper(x: float | None) -> str:
    """A paper number as printed there: one decimal at least (79.0, 70.07, 13.0)."""
    if x is None:
        return "—"
    return f"{x:.1f}" if round(x, 1) == x else f"{x:g}"


def table1_markdown(rows: list[dict], groups) -> str:
    tasks = sorted({r["task"] for r in rows})
    head = ["method"]
    for t in tasks:
        head += [f"T{t} success, ours (%)", f"T{t} IQM [95 % CI] (%)", f"T{t} paper (%)", f"T{t} time, ours (min)", f"T{t} time, paper (h)", f"T{t} env steps"]
    lines = ["| " + " | ".join(head) + " |", "|---" + "|---:" * (len(head) - 1) + "|"]
    dash = "—"
    for label in dict.fromkeys(r["method"] for r in rows):
        cells = [label]
        for t in tasks:
            r = next(x for x in rows if x["method"] == label and x["task"] == t)
            if r["seeds"]:
                ours = f"{r['success_mean']:.1f} ± {r['success_std']:.1f} (n={r['seeds']})"
                cells += [ours, f"{r['success_iqm']:.1f} [{r['success_ci_low']:.1f}, {r['success_ci_high']:.1f}]"]
            else:
                cells += [dash, dash]
            cells += [_paper(r["paper_success"])]
            cells += [f"{r['wall_s_mean'] / 60:.1f}" if r["seeds"] else dash]
            cells += [_paper(r["paper_hours"])]
            cells += [f"{r['env_steps_mean']:,.0f}" if r["seeds"] else dash]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "Ours: final evaluation success rate, mean ± std (population) over n seeds, and its interquartile mean "
        "with a 95 % percentile-bootstrap interval over the seeds (Agarwal et al. 2021); time: training wall time of a run "
        "(evaluation excluded), mean over seeds; env steps: accumulated environment steps of a run, mean over seeds "
        "(BC collects its demonstrations before training; they are not counted). "
        "Paper: Table I of Luo et al., ICRA 2021 (hours on Gazebo). " + _budget(groups) + ". " + _precision_note(groups),
    ]
    return "\n".join(lines)


def figure(groups, path: Path, tasks: list[int] | None = None) -> None:
    """Fig. 4: per task, success rate and accumulated env steps over epochs, mean ± std over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = tasks or sorted({k[0] for k in groups})
    order = list(TABLE_I)
    keyed = sorted(groups.items(), key=lambda kv: (order.index(row_label(kv[0][1], kv[0][2])) if row_label(kv[0][1], kv[0][2]) in order else 99, kv[0]))
    colors = {label: f"C{i}" for i, label in enumerate(order)}
    fig, axes = plt.subplots(len(tasks), 2, figsize=(11, 3.6 * len(tasks)), squeeze=False)
    for row, task in enumerate(tasks):
        a, b = axes[row]
        for (t, algo, method), runs in keyed:
            if t != task:
                continue
            label = row_label(algo, method)
            n = min(len(r) for _, r in runs)
            ep = np.array([x["epoch"] for x in runs[0][1][:n]])
            sr = np.array([[100 * x["eval/success_rate"] for x in r[:n]] for _, r in runs])
            st = np.array([[x["env_steps"] for x in r[:n]] for _, r in runs])
            c = colors.get(label)
            text = f"{label} ({len(runs)} seed{'s' if len(runs) > 1 else ''})"
            line = a.plot(ep, sr.mean(0), label=text, color=c)[0]
            a.fill_between(ep, np.clip(sr.mean(0) - sr.std(0), 0, 100), np.clip(sr.mean(0) + sr.std(0), 0, 100), alpha=0.2, color=line.get_color())
            if st.any():  # BC takes no environment steps
                b.plot(ep, st.mean(0), label=text, color=line.get_color())
                b.fill_between(ep, st.mean(0) - st.std(0), st.mean(0) + st.std(0), alpha=0.2, color=line.get_color())
        a.set(title=f"Task {task}: success rate", xlabel="epoch", ylabel="evaluation success rate (%)", ylim=(0, 100))
        b.set(title=f"Task {task}: accumulated environment steps", xlabel="epoch", ylabel="environment steps")
        for ax in (a, b):
            ax.grid(alpha=0.3)
        handles, labels = a.get_legend_handles_labels()
        if handles:  # one legend per task, beside the panels, covering no curve
            b.legend(handles, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


FIGURE_FORMATS = (".png", ".pdf", ".svg")
"""Every report figure is written in these formats, side by side (PNG for a quick look, PDF and
SVG for papers)."""


def _starts(folder: Path) -> tuple[str, str]:
    """The code and CPU cells of :func:`runs_markdown` from ``folder/environment.json`` (one
    entry per start or resume, trainer.provenance); "–" without one."""
    path = folder / "environment.json"
    if not path.exists():
        return "–", "–"
    entries = json.loads(path.read_text())
    code = ", ".join(f"`{(e.get('source_commit') or '?')[:7]}{'+dirty' if 'dirty' in (e.get('source_commit') or '') else ''}` from {e['epoch']}"
                     for e in entries)
    cpus = ", ".join(dict.fromkeys(str(e.get("cpu_id", "?")) for e in entries))
    return code, cpus


def runs_markdown(root: Path, folders: list[tuple[Path, dict, list[dict]]]) -> str:
    """``runs.md``: one line per run folder of ``folders`` (:func:`run_folders` of ``root``;
    see the module docstring)."""
    lines = ["| run | task | algo-method | seed | final success (%) | epochs | training (min) | code (`source_commit` from epoch) | CPU (`cpu_id`) |",
             "|---|---:|---|---:|---:|---:|---:|---|---|"]
    for folder, cfg, rows in folders:
        last = rows[-1]
        sr, wall = last.get("eval/success_rate", float("nan")), last.get("wall_s", float("nan"))
        code, cpus = _starts(folder)
        name = folder.relative_to(root).as_posix()
        lines.append(f"| `{name}` | {cfg['task']} | {str(cfg['algo']).upper()}-{cfg['method']} | {cfg['seed']} | "
                     f"{_number(100 * sr, '.0f')} | {_number(last.get('epoch'), '.0f')} | {_number(wall / 60, '.1f')} | {code} | {cpus} |")
    return "\n".join(lines)


def _number(x, fmt: str) -> str:
    return format(x, fmt) if isinstance(x, float) and np.isfinite(x) else "–"


def save_figure(fig, path: Path) -> None:
    """``fig`` as ``path`` (PNG) and beside it as PDF and SVG, each through a temporary name."""
    for suffix in FIGURE_FORMATS:
        target = path.with_suffix(suffix)
        tmp = target.with_name(target.stem + ".tmp" + suffix)
        fig.savefig(tmp, dpi=120, bbox_inches="tight")
        tmp.replace(target)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="silp-train report", description=__doc__.splitlines()[0])
    p.add_argument("runs", type=Path, help="folder holding run folders (searched recursively)")
    p.add_argument("--out", type=Path, default=None, help="where the tables and figures go (default: RUNS)")
    p.add_argument("--reach", type=float, default=REACH, help="success rate whose first crossing table.md and table1.csv report (default 0.9)")
    a = p.parse_args(argv)
    if not 0 < a.reach <= 1:
        p.error(f"--reach must be in (0, 1], got {a.reach}")
    out = a.out or a.runs
    try:
        folders = run_folders(a.runs)
        groups = load_runs(a.runs, folders)
    except ReportError as e:
        print(f"silp-train report: {e}", file=sys.stderr)
        return 2
    if not groups:
        print(f"silp-train report: no runs (metrics.csv + config.json) under {a.runs}", file=sys.stderr)
        return 1
    out.mkdir(parents=True, exist_ok=True)
    policies = policy_table(groups)
    (out / "table.md").write_text(table(groups, a.reach) + "\n" + (f"\n{policies}\n" if policies else ""))
    rows = table1_rows(groups, a.reach)
    md = table1_markdown(rows, groups)
    (out / "table1.md").write_text(md + "\n")
    write_table1_csv(rows, out / "table1.csv")
    (out / "runs.md").write_text(runs_markdown(a.runs, folders) + "\n")
    figure(groups, out / "curves.png")
    written = ["table1.md", "table1.csv", "table.md", "runs.md", "curves.png"]
    for t in sorted({k[0] for k in groups}):
        figure(groups, out / f"fig4_task{t}.png", [t])
        written.append(f"fig4_task{t}.png")
    print(md)
    print(f"wrote {', '.join(written)} in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
