"""``silp-train diagnose NAME ...``: analyses of finished runs and exported actors (how
policies fail, what their critics think there, which policy a selection rule picks), each
a module of ``trainer/diagnostics/`` whose ``main(argv)`` this runs.

``silp-train diagnose --help`` lists them; ``silp-train diagnose NAME --help`` gives one's
options and output."""

from __future__ import annotations

import importlib
import sys

DIAGNOSTICS = {
    "failure-modes": "trainer.diagnostics.failure_modes",
    "far-stall-q": "trainer.diagnostics.far_stall_q",
    "clean-success": "trainer.diagnostics.clean_success",
    "failure-overlap": "trainer.diagnostics.failure_overlap",
    "selection-study": "trainer.diagnostics.selection_study",
    "greedy-reach": "trainer.diagnostics.greedy_reach",
    "collision-reasons": "trainer.diagnostics.collision_reasons",
}
"""NAME -> module; ``failure_modes`` spells ``failure-modes`` too."""


def summary(name: str) -> str:
    """The first paragraph of NAME's docstring, less its ``silp-train diagnose NAME:`` head."""
    doc = importlib.import_module(DIAGNOSTICS[name]).__doc__ or ""
    head = " ".join(doc.split("\n\n")[0].split())
    return head.split(": ", 1)[-1]


def usage() -> str:
    return "usage: silp-train diagnose NAME [ARGS ...]\n\n" + "\n".join(f"  {n:<18} {summary(n)}" for n in DIAGNOSTICS)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2
    name = argv[0].replace("_", "-")
    if name not in DIAGNOSTICS:
        print(f"silp-train diagnose: unknown analysis {argv[0]!r}; valid: {', '.join(DIAGNOSTICS)}", file=sys.stderr)
        return 2
    return importlib.import_module(DIAGNOSTICS[name]).main(argv[1:])
