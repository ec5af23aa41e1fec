"""Make the GeomSpline workbench visible to a FreeCAD that does not see this Python.

FreeCAD 0.20+ puts every folder of its user ``Mod`` directory on ``sys.path`` and
imports the ``freecad.*`` namespace packages found there.  ``install()`` writes
``<Mod>/GeomSpline`` with the same layout as a clone of the repository (what the Addon
Manager makes): ``freecad/geomspline`` (the workbench) and ``geomspline`` (the
algorithms), as links to the installed packages (copies where links are not allowed).
A FreeCAD whose Python already sees the installed
packages (``pip install`` into that Python) needs no install step.  No FreeCAD import.
"""

import os
import shutil
import sys
from pathlib import Path

__all__ = ["install", "default_mod_dirs", "PACKAGE_DIR", "WORKBENCH_DIR"]

PACKAGE_DIR = Path(__file__).resolve().parent.parent               # geomspline/
WORKBENCH_DIR = PACKAGE_DIR.parent / "freecad" / "geomspline"       # beside it, checkout or wheel
MARK = ".geomspline-install"     # marks a folder this module made (safe to replace)
VERSIONED = ("v1-1",)            # FreeCAD 1.1 reads user Mods from FreeCAD/v1-1/Mod


def _data_home():
    home = Path.home()
    if sys.platform == "win32":
        return Path(os.environ.get("APPDATA", home / "AppData" / "Roaming")) / "FreeCAD"
    if sys.platform == "darwin":
        return home / "Library" / "Application Support" / "FreeCAD"
    return Path(os.environ.get("XDG_DATA_HOME") or home / ".local" / "share") / "FreeCAD"


def default_mod_dirs():
    """FreeCAD user Mod directories: ``<data>/FreeCAD/Mod`` (0.20, 1.0), the versioned
    ``<data>/FreeCAD/vX-Y/Mod`` of 1.1 and of any other version found there, and on
    Linux the legacy ``~/.FreeCAD/Mod`` when ``~/.FreeCAD`` exists."""
    base = _data_home()
    versions = set(VERSIONED)
    if base.is_dir():
        versions |= {p.name for p in base.glob("v[0-9]*-[0-9]*") if p.is_dir()}
    dirs = [base / "Mod"] + [base / v / "Mod" for v in sorted(versions)]
    legacy = Path.home() / ".FreeCAD"
    if sys.platform.startswith("linux") and legacy.is_dir():
        dirs.append(legacy / "Mod")
    return dirs


def _link(target, link):
    """Symbolic link ``link`` -> ``target``, or a copy where links are not permitted."""
    try:
        link.symlink_to(target, target_is_directory=target.is_dir())
    except OSError:
        if target.is_dir():
            shutil.copytree(target, link, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(target, link)


def install(target=None):
    """Write ``<Mod>/GeomSpline`` into ``target`` (a Mod directory) or the default ones.

    Returns the folders written.  Raises FileExistsError rather than replace a
    ``GeomSpline`` folder this function did not make, FileNotFoundError when the
    workbench package is not installed beside ``geomspline``.
    """
    if not (WORKBENCH_DIR / "init_gui.py").is_file():
        raise FileNotFoundError(f"no FreeCAD workbench at {WORKBENCH_DIR} (install the geomspline wheel "
                                "or use a checkout)")
    written = []
    for mod in [Path(target)] if target is not None else default_mod_dirs():
        folder = mod / "GeomSpline"
        if folder.is_symlink() or (folder.exists() and not (folder / MARK).is_file()):
            raise FileExistsError(f"{folder} exists and was not made by geomspline; remove it first")
        if folder.exists():
            shutil.rmtree(folder)
        (folder / "freecad").mkdir(parents=True)
        _link(WORKBENCH_DIR, folder / "freecad" / "geomspline")
        _link(PACKAGE_DIR, folder / "geomspline")
        (folder / MARK).write_text(f"written by geomspline freecad-install from {PACKAGE_DIR}\n", encoding="utf-8")
        written.append(folder)
    return written
