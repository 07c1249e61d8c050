"""silp's torch trainer: SAC and DDPG with the baseline, HER, SILP and BC methods.

Environments step in Rust (``silp.VecEnv``) and demonstrations are planned in Rust; this
package holds the networks, the replay buffers and the loop. Entry points: ``silp-train``
(:mod:`trainer.cli`) and ``silp-eval``.
"""

from trainer.config import ALGOS, METHODS, TrainConfig

__all__ = ["ALGOS", "METHODS", "TrainConfig"]
