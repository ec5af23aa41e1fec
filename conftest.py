"""Test-wide settings for the suite in tests/ and the docstring examples in geomspline/.

- Property tests draw the same examples on every run, so a CI result does not depend
  on the luck of the draw; GEOMSPLINE_EXPLORE=1 draws new ones.
- Markers: every test is ``core`` (needs numpy, scipy, pytest and hypothesis only)
  unless its module is marked ``extras`` (CAD kernels, file and plot packages, LinuxCNC)
  or ``freecad`` (runs FreeCAD).  The runs on Debian's own Pythons select ``-m core``
  (and ``freecad``), so a new test file is in them unless it says otherwise.
"""

import importlib.util
import os

import pytest
from hypothesis import settings

settings.register_profile("reproducible", derandomize=True, print_blob=True)
if not os.environ.get("GEOMSPLINE_EXPLORE"):
    settings.load_profile("reproducible")

# the CAD adapters import their kernel at import time: their examples are extras, not
# collected where the kernel is missing (a Debian Python with numpy and scipy only)
_ADAPTERS = {"geomspline/cad/build123d.py": "build123d", "geomspline/cad/cadquery.py": "cadquery",
             "geomspline/cad/occ.py": "OCP"}
collect_ignore = [path for path, package in _ADAPTERS.items() if importlib.util.find_spec(package) is None]
collect_ignore += ["tests/freecad_scripts"]  # scripts that FreeCAD runs (tests/test_freecad.py), not test modules


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("extras") or item.get_closest_marker("freecad"):
            continue
        if "geomspline/cad/" in item.nodeid:
            item.add_marker(pytest.mark.extras)
        else:
            item.add_marker(pytest.mark.core)
