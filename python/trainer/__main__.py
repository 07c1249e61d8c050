"""``python -m trainer`` = ``silp-train``."""

from trainer.cli import _train

_train()
