"""Exports an actor weight average (TrainConfig.actor_ema) from a run's last checkpoint as
an ``actor.safetensors``-format file, for the tools that take an exported actor
(``benches/failure_modes.py``, ``silp-eval``, ``silp.NativePolicy``).

Usage: python benches/export_ema.py RUN_DIR OUT.safetensors [--rate 0.0002]
``--rate`` picks the average by its rate (default: the run's first).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from trainer import checkpoint as ckpt_io


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("run", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("--rate", type=float, default=None)
    a = p.parse_args()
    cfg, agent = ckpt_io.load_agent(a.run)
    if not cfg.actor_ema:
        sys.exit(f"{a.run} keeps no actor averages (its config has no actor_ema)")
    rate = cfg.actor_ema[0] if a.rate is None else a.rate
    if rate not in cfg.actor_ema:
        sys.exit(f"{a.run} has no average of rate {rate}; it keeps {list(cfg.actor_ema)}")
    i = cfg.actor_ema.index(rate)
    ckpt_io.export_actor(agent.export_actor(agent.actor_emas[i]), a.out, ckpt_io.actor_meta(cfg, actor_ema=rate))
    print(f"wrote {a.out} (average of rate {rate} from {a.run})")


if __name__ == "__main__":
    main()
