"""GeomSpline FreeCAD workbench: parametric features, commands and task panels.

A ``freecad.*`` namespace package: FreeCAD 0.20+ imports ``freecad.geomspline`` at
start-up from any ``sys.path`` entry (site-packages after ``pip install geomspline``,
or a Mod folder: an Addon Manager clone or ``geomspline freecad-install``) and, with
the GUI, ``freecad.geomspline.init_gui``.  The algorithms come from the ``geomspline``
package beside it.  Nothing here imports FreeCAD or FreeCADGui.  ``objects`` holds the
document objects (headless), ``gui`` the view providers, task panels and commands,
``make`` the makers that put both on a document; ``shapes`` and ``sources`` translate
between the library and Part; ``features`` and ``viewprovider`` name the classes for
documents saved before that split.
"""

import importlib
import importlib.util
import os
import sys

ICON_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "icons")
LEGACY_PACKAGE = "geomspline_fc"   # the module name documents of geomspline 0.1 refer to

__all__ = ["icon_path", "ICON_DIR", "LEGACY_PACKAGE"]


def icon_path(name):
    """Absolute path of the workbench icon ``icons/<name>.svg``."""
    return os.path.join(ICON_DIR, name + ".svg")


class _LegacyModules:
    """Resolve ``geomspline_fc[.X]`` (the proxies' module in files saved by geomspline
    0.1) to ``freecad.geomspline[.X]``, so those documents restore their features."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != LEGACY_PACKAGE and not fullname.startswith(LEGACY_PACKAGE + "."):
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        return None

    def exec_module(self, module):
        # the import system returns what sys.modules holds under the name after this
        name = module.__name__
        sys.modules[name] = importlib.import_module(__name__ + name[len(LEGACY_PACKAGE):])


if not any(type(f).__name__ == "_LegacyModules" for f in sys.meta_path):
    sys.meta_path.insert(0, _LegacyModules())   # before the path finder: no second copy
