"""Shared fixtures: hypothesis profile for CI."""

from hypothesis import settings

settings.register_profile("ci", max_examples=60, deadline=None)
settings.load_profile("ci")
