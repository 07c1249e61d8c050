"""Run outputs: metrics CSV, TensorBoard scalars, the learning-curve PNG."""

from __future__ import annotations

import csv
from pathlib import Path

COLUMNS = [
    "epoch", "env_steps", "updates", "wall_s", "updates_per_s", "sps", "planner_s", "demos",
    "eval/success_rate", "eval/clean_success_rate", "eval/collision_rate", "eval/collisions_per_episode", "eval/episode_length",
    "train/success_rate", "charts/episodic_return", "losses/critic", "losses/actor", "losses/bc", "losses/alpha",
    "charts/q_filter_rate", "charts/alpha",
]
"""The columns of every ``metrics.csv``, in order; TensorBoard shows the same ones (:func:`tb_tag`)."""


def read_cell(v: str | None) -> float | str:
    """A metrics.csv cell as written by :func:`write_csv`: a number, NaN where empty, or the
    text of a text column (``select/policy``)."""
    if v in ("", None):
        return float("nan")
    try:
        return float(v)
    except ValueError:
        return v


def ema_prefix(rate: float) -> str:
    """The column prefix of an actor weight average's evaluation (``actor_ema``), e.g. ``eval_ema0.001/``."""
    return f"eval_ema{rate:g}/"


def policy_name(prefix: str) -> str:
    """The name a candidate's column prefix stands for: ``actor`` for ``eval/``, ``ema<rate>``
    for :func:`ema_prefix`'s (the ``select/policy`` column and snapshot file names)."""
    return "actor" if prefix == "eval/" else prefix.removeprefix("eval_")[:-1]


def on_test_set(prefix: str) -> str:
    """The test-set column prefix (``test_episodes``) of a policy's evaluation prefix:
    ``eval/`` -> ``test/``, ``eval_ema0.001/`` -> ``test_ema0.001/``, ``select/`` -> ``test_select/``."""
    return "test_select/" if prefix == "select/" else "test" + prefix.removeprefix("eval")


def write_csv(path: Path, rows: list[dict]) -> None:
    """:data:`COLUMNS`, then the actor averages', the validation set's and the test set's
    columns the rows hold (``actor_ema``, validation_episodes, test_episodes),
    atomically."""
    extra = sorted({k for r in rows for k in r if k.startswith(("eval_ema", "val", "select/", "test"))})
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.DictWriter(f, COLUMNS + extra, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)


def plot_curves(rows: list[dict], path: Path, title: str) -> None:
    """Success rate and accumulated environment steps over epochs (the paper's Fig. 4 layout)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from matplotlib.ticker import MaxNLocator

    ep = [r["epoch"] for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    # Markers, so that a run with one evaluation so far shows its point.
    a.plot(ep, [100 * r["eval/success_rate"] for r in rows], color="tab:red", marker="o", ms=3, label="actor")
    emas = sorted({k for r in rows for k in r if k.startswith("eval_ema") and k.endswith("/success_rate")})
    for k in emas:
        a.plot(ep, [100 * r.get(k, float("nan")) for r in rows], marker=".", label="average, rate " + k.split("/")[0].removeprefix("eval_ema"), alpha=0.8)
    if emas:
        a.legend(loc="lower right", fontsize=8)
    a.set(xlabel="epoch", ylabel="evaluation success rate (%)", ylim=(0, 100), title=title)
    a.grid(alpha=0.3)
    b.plot(ep, [r["env_steps"] for r in rows], color="tab:blue", marker="o", ms=3)
    b.set(xlabel="epoch", ylabel="accumulated environment steps")
    b.grid(alpha=0.3)
    for ax in (a, b):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    fig.tight_layout()
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)


PERF_COLUMNS = ("wall_s", "updates_per_s", "planner_s", "sps")
"""Unprefixed ``metrics.csv`` columns that TensorBoard shows under ``perf/``; the others
without a prefix go under ``charts/``."""


def tb_tag(column: str) -> str:
    """The TensorBoard tag of a ``metrics.csv`` column: the column itself where it has a
    prefix (``eval/``, ``losses/``, ``charts/``, ...), else ``perf/`` or ``charts/``."""
    if "/" in column:
        return column
    return ("perf/" if column in PERF_COLUMNS else "charts/") + column


class TensorBoard:
    """Scalars to TensorBoard (``torch.utils.tensorboard``; needs the tensorboard package),
    against environment steps as ``global_step`` (as SB3 and cleanrl log, so that curves
    overlay), every tag prefixed (:func:`tb_tag`)."""

    def __init__(self, logdir: Path) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self.w = SummaryWriter(str(logdir))

    def log(self, row: dict, step: int) -> None:
        for k, v in row.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k != "epoch":
                self.w.add_scalar(tb_tag(k), v, step)
        self.w.flush()

    def hparams(self, config: dict, final: dict) -> None:
        """The run's settings (scalars and strings; lists as strings) beside its final
        metrics, for TensorBoard's HParams view."""
        hp = {k: (v if isinstance(v, (int, float, str, bool)) else str(v)) for k, v in config.items() if v is not None}
        metrics = {"hparam/" + k: v for k, v in final.items() if isinstance(v, (int, float)) and not isinstance(v, bool) and k.startswith(("eval/", "test"))}
        self.w.add_hparams(hp, metrics, run_name=".")
        self.w.flush()

    def close(self) -> None:
        self.w.close()
