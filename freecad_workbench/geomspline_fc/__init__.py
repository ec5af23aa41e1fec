"""GeomSpline FreeCAD workbench: parametric features, commands and task panels.

Importing this package makes the ``geomspline`` package of the same repository
importable (its root is appended to ``sys.path`` when ``geomspline`` is not
installed).  Nothing here imports FreeCADGui; the GUI modules are
``viewprovider`` and ``commands``.
"""

import os
import sys

WORKBENCH_DIR = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
REPO_ROOT = os.path.dirname(WORKBENCH_DIR)
ICON_DIR = os.path.join(REPO_ROOT, "icons")

if os.path.isfile(os.path.join(REPO_ROOT, "geomspline", "__init__.py")) and REPO_ROOT not in sys.path:
    sys.path.append(REPO_ROOT)


def icon_path(name):
    """Absolute path of ``icons/<name>.svg``."""
    return os.path.join(ICON_DIR, name + ".svg")
