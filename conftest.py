"""Test-wide settings.

- Property tests draw the same examples on every run, so a CI result does not depend
  on the luck of the draw; GEOMSPLINE_EXPLORE=1 draws new ones.
- Markers: every test is ``core`` (needs numpy, scipy, pytest and hypothesis only)
  unless its module is marked ``extras`` (CAD kernels, file and plot packages, LinuxCNC)
  or ``freecad`` (runs FreeCAD).  The runs on Debian's own Pythons select ``-m core``
  (and ``freecad``), so a new test file is in them unless it says otherwise.
"""

import os

import pytest
from hypothesis import settings

settings.register_profile("reproducible", derandomize=True, print_blob=True)
if not os.environ.get("GEOMSPLINE_EXPLORE"):
    settings.load_profile("reproducible")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("extras") or item.get_closest_marker("freecad"):
            continue
        item.add_marker(pytest.mark.core)
