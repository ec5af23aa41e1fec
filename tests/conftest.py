"""Test-wide settings: property tests draw the same examples on every run, so a CI
result does not depend on the luck of the draw (run with --hypothesis-seed=N to explore)."""

from hypothesis import settings

settings.register_profile("geomspline", derandomize=True, print_blob=True)
settings.load_profile("geomspline")
