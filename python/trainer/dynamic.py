"""``silp-train dynamic``: learned policies under moving obstacles and goals, with and
without the safety filter (issue 6; the paper's Fig. 6-7 test, in simulation).

For every actor, every scenario (``static``, ``obstacle-jump``, ``goal-jump``, ``jump``,
``obstacle-drift``, ``goal-drift``; see ``crates/silp-env/src/scenario.rs``) and filter
setting, the actor runs natively (``silp.NativePolicy``, no torch) on the same seeded
episodes: episode ``i`` is env ``i`` of ``VecEnv(task, episodes, seed)`` after
``reset(seed)``, the trainer's evaluation set when ``--seed`` is its ``eval_seed``.

Writes to ``--out``: ``dynamic.json`` (every cell), ``dynamic.md`` (success rate and
collisions per 1000 episodes, filter off / on), ``trajectories.png`` (top view of the
end-effector paths before and after the jump, like the paper's Fig. 7) and, per scenario,
``<scenario>.mcap`` with the first ``--mcap-episodes`` episodes of the first actor and
the moving scene.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from silp.obs import OBSTACLE, SCENE

SCENARIOS = ("static", "obstacle-jump", "goal-jump", "jump", "obstacle-drift", "goal-drift")


def label_of(path: Path) -> str:
    """``task2_sac_silp_s0/actor.safetensors`` -> ``task2_sac_silp_s0``."""
    return path.parent.name if path.name == "actor.safetensors" else path.stem


def evaluate(policy, task: int, scenario: str, safety: bool, episodes: int, seed: int, margin: float) -> tuple[dict, object]:
    """One cell: success/collision figures and the episodes themselves."""
    import silp
    from trainer.rollout import run_episodes

    venv = silp.VecEnv(task=task, num_envs=episodes, seed=seed, scenario=scenario, safety_filter=safety, safety_margin=margin if safety else None)
    t0 = time.perf_counter()
    e = run_episodes(venv, seed, policy.act)
    wall = time.perf_counter() - t0
    coll = np.array([e.collided[: e.length[i], i].sum() for i in range(episodes)])
    f = venv.filter_stats()
    return {
        "scenario": scenario, "safety_filter": safety, "episodes": episodes,
        "success_rate": float(e.success.mean()), "collision_rate": float((coll > 0).mean()),
        "collisions_per_1000": float(1000.0 * coll.sum() / episodes), "episode_length": float(e.length.mean()),
        "filter_projected": f["projected"], "filter_relaxed": f["relaxed"], "filter_backtracked": f["backtracked"], "wall_s": wall,
    }, e


def change_step(e, i: int) -> int | None:
    """First step at which episode ``i``'s obstacle or goal differs from its start."""
    scene = e.visited[: e.length[i] + 1, i, SCENE]
    moved = np.flatnonzero(np.any(scene != scene[0], axis=1))
    return int(moved[0]) if len(moved) else None


def plot_trajectories(cells: dict, path: Path, per_panel: int = 3) -> None:
    """Top view (x-y) of end-effector paths: grey before the change, coloured after;
    obstacle and goal dashed before, solid after."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    keys = [k for k in cells if k[1] in ("obstacle-jump", "goal-jump") and not k[2]]
    labels = sorted({k[0] for k in keys})
    scen = [s for s in ("obstacle-jump", "goal-jump") if any(k[1] == s for k in keys)]
    fig, axes = plt.subplots(len(scen), len(labels), figsize=(4.2 * len(labels), 4.0 * len(scen)), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for r, s in enumerate(scen):
        for c, lab in enumerate(labels):
            ax = axes[r][c]
            e = cells[(lab, s, False)]
            changed = {i: k for i in range(len(e.length)) if (k := change_step(e, i)) is not None}
            # successes first: they show how the policy adapts to the change
            shown = sorted(changed, key=lambda i: not e.success[i])[:per_panel]
            for n, i in enumerate(shown):
                k = changed[i]
                v = e.visited[: e.length[i] + 1, i]
                col = colors[n % len(colors)]
                ax.plot(v[: k + 1, 3], v[: k + 1, 4], color="0.6", lw=1.2)
                ax.plot(v[k:, 3], v[k:, 4], color=col, lw=1.6)
                ax.plot(*v[0, 3:5], "o", color=col, ms=4)
                for t, style in ((0, "--"), (k, "-")):
                    o = v[t, OBSTACLE]  # xmin, xmax, ymin, ymax, zmin, zmax
                    ax.add_patch(Rectangle((o[0], o[2]), o[1] - o[0], o[3] - o[2], fill=False, ls=style, ec=col, lw=1.0))
                    ax.plot(v[t, 12], v[t, 13], "*" if t else "x", color=col, ms=9 if t else 6)
                end = "reached" if e.success[i] else "missed"
                ax.plot([], [], color=col, label=f"ep {i}: change at step {k}, {end}")
            ax.set_title(f"{lab}\n{s}", fontsize=9)
            ax.set_xlim(-0.05, 0.85)
            ax.set_ylim(-0.35, 0.85)
            ax.set_aspect("equal")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.legend(fontsize=6, loc="lower right")
    fig.suptitle("End-effector paths, top view: grey before the change, colour after; "
                 "obstacle/goal dashed/x before, solid/* after", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(rows: list[dict], labels: list[str]) -> str:
    out = ["| scenario | " + " | ".join(f"{lab} success % (off / filter)" for lab in labels) + " | "
           + " | ".join(f"{lab} collisions per 1000 ep. (off / filter)" for lab in labels) + " |",
           "|---" * (1 + 2 * len(labels)) + "|"]
    cell = {(r["policy"], r["scenario"], r["safety_filter"]): r for r in rows}
    for s in dict.fromkeys(r["scenario"] for r in rows):
        succ = [f"{100 * cell[(lab, s, False)]['success_rate']:.1f} / {100 * cell[(lab, s, True)]['success_rate']:.1f}"
                if (lab, s, True) in cell else f"{100 * cell[(lab, s, False)]['success_rate']:.1f}" for lab in labels]
        coll = [f"{cell[(lab, s, False)]['collisions_per_1000']:.0f} / {cell[(lab, s, True)]['collisions_per_1000']:.0f}"
                if (lab, s, True) in cell else f"{cell[(lab, s, False)]['collisions_per_1000']:.0f}" for lab in labels]
        out.append(f"| {s} | " + " | ".join(succ) + " | " + " | ".join(coll) + " |")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="silp-train dynamic", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--actors", nargs="+", type=Path, required=True, help="actor .safetensors files (e.g. SAC-SILP and SAC-baseline)")
    ap.add_argument("--task", type=int, default=2, choices=(1, 2, 3))
    ap.add_argument("--episodes", type=int, default=1000, help="episodes per cell (default 1000)")
    ap.add_argument("--seed", type=int, default=12345, help="episode-set seed (silp-train's eval_seed)")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS), help=f"comma-separated, from: {', '.join(SCENARIOS)}")
    ap.add_argument("--filter", choices=("off", "on", "both"), default="both", help="safety filter setting(s) to run")
    ap.add_argument("--safety-margin", type=float, default=0.02)
    ap.add_argument("--mcap-episodes", type=int, default=10, help="episodes per scenario written to MCAP (0: none)")
    ap.add_argument("--out", type=Path, default=Path("runs/dynamic"))
    args = ap.parse_args(argv)
    scenarios = [s.strip() for s in args.scenarios.split(",") if s.strip()]
    bad = [s for s in scenarios if s not in SCENARIOS]
    if bad or args.episodes < 1:
        print(f"silp-train dynamic: unknown scenario(s) {bad}; valid: {', '.join(SCENARIOS)}" if bad
              else "silp-train dynamic: --episodes must be >= 1", file=sys.stderr)
        return 2
    import silp

    try:
        policies = {label_of(p): silp.NativePolicy(p) for p in args.actors}
    except silp.SilpError as e:
        print(f"silp-train dynamic: {e}", file=sys.stderr)
        return 2
    filters = {"off": [False], "on": [True], "both": [False, True]}[args.filter]
    args.out.mkdir(parents=True, exist_ok=True)
    rows, cells = [], {}
    total = len(policies) * len(scenarios) * len(filters)
    for lab, pol in policies.items():
        for s in scenarios:
            for f in filters:
                row, episodes = evaluate(pol, args.task, s, f, args.episodes, args.seed, args.safety_margin)
                row["policy"] = lab
                rows.append(row)
                cells[(lab, s, f)] = episodes
                print(f"[{len(rows)}/{total}] {lab} {s} filter={'on' if f else 'off'}: success {row['success_rate']:.3f}, "
                      f"{row['collisions_per_1000']:.0f} collisions/1000 ep. ({row['wall_s']:.1f} s)", flush=True)
                (args.out / "dynamic.json").write_text(json.dumps(rows, indent=1))
    md = markdown(rows, list(policies))
    (args.out / "dynamic.md").write_text(md)
    print(md)
    if any(k[1] in ("obstacle-jump", "goal-jump") and not k[2] for k in cells):
        plot_trajectories(cells, args.out / "trajectories.png")
    if args.mcap_episodes > 0:
        first = next(iter(policies.values()))
        for s in scenarios:
            silp.record_mcap(str(args.out / f"{s}.mcap"), first.act, task=args.task, episodes=min(args.mcap_episodes, args.episodes),
                             seed=args.seed, scenario=s, safety_filter=filters[-1],
                             safety_margin=args.safety_margin if filters[-1] else None)
    print(f"wrote {args.out}/dynamic.json, dynamic.md" + (", trajectories.png" if (args.out / "trajectories.png").exists() else "")
          + (", <scenario>.mcap" if args.mcap_episodes else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
