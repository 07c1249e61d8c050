"""Analyses of finished runs and exported actors, one per module, each run as
``silp-train diagnose NAME ...`` (:data:`trainer.diagnose.DIAGNOSTICS`)."""
