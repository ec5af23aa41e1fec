"""Test-wide settings: property tests draw the same examples on every run, so a CI
result does not depend on the luck of the draw.  GEOMSPLINE_EXPLORE=1 draws new ones."""

import os

from hypothesis import settings

settings.register_profile("reproducible", derandomize=True, print_blob=True)
if not os.environ.get("GEOMSPLINE_EXPLORE"):
    settings.load_profile("reproducible")
