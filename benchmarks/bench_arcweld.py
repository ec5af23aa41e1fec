"""``geomspline arcweld`` beside ArcWelder (FormerLurker/ArcWelderLib, the welder of the
OctoPrint and Cura plugins), on the same G1 programs at the same tolerance.

* Inputs: G1-only G-code from Debian's prusa-slicer 2.5 (the torus of tests/data, and
  its bundled cylinder sliced here when ``prusa-slicer`` is installed), and a LinuxCNC
  G1 program cut from the line-and-arc drawings of tests/drawings.py.
* ArcWelder: ``$ARCWELDER`` or ~/.cache/geomspline/arcwelder/ArcWelder, built from its
  source with ``cmake -DCMAKE_BUILD_TYPE=Release .. && make ArcWelderConsole``; run as
  ``ArcWelder -r=2T`` (its resolution is the band's width, +-T), with ``-z -y`` on the
  CNC program (3D arcs, moves without E).  Rows without it say so.
* Both outputs are read back by the tests' reader; their deviation is measured per path
  (between the same lines of the input) both ways at points T/4 apart.  Ours is also
  certified (the bound the welder proves).
"""

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from geomspline.weld import WeldStats, weld_gcode

ROOT = Path(__file__).resolve().parents[1]
TOL = 0.025


def _arcwelder():
    path = os.environ.get("ARCWELDER") or str(Path.home() / ".cache/geomspline/arcwelder/ArcWelder")
    return path if os.access(path, os.X_OK) else None


def _inputs(folder):
    sys.path.insert(0, str(ROOT / "tests"))
    from drawings import NAMES
    from gcode_paths import cnc_program

    out = [("prusa-slicer torus (tests/data)", (ROOT / "tests/data/prusa-torus-m82.gcode").read_text(), False)]
    if shutil.which("prusa-slicer"):
        target = folder / "cylinder.gcode"
        subprocess.run(["prusa-slicer", "--export-gcode", "--scale", "0.3", "-o", str(target),
                        "/usr/share/PrusaSlicer/shapes/cylinder.stl"], capture_output=True, timeout=300)
        if target.exists():
            out.append(("prusa-slicer cylinder, scale 0.3", target.read_text(), False))
    out.append(("G1 program of 6 drawings (LinuxCNC)", cnc_program(NAMES, expressions=False), True))
    return out


def _measured(before, after, tol):
    from gcode_paths import chains, distance

    ca, cb = chains(before)[1], chains(after)[1]
    if len(ca) != len(cb):
        return float("nan")
    return max((distance(a, b, tol / 4) for a, b in zip(ca, cb) if a["moves"] != b["moves"]), default=0.0)


def _moves(text):
    return sum(line.lstrip().startswith(("G1 ", "G2 ", "G3 ")) for line in text.splitlines())


def run():
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        arcwelder = _arcwelder()
        for name, text, cnc in _inputs(folder):
            stats = WeldStats()
            start = time.perf_counter()
            ours = "".join(weld_gcode(text.splitlines(keepends=True), TOL, firmware="linuxcnc" if cnc else "marlin",
                                      stats=stats))
            ours_s = time.perf_counter() - start
            row = dict(workload=f"arcweld {name}, tol {TOL}: time", ours_s=ours_s, moves_in=_moves(text),
                       moves=_moves(ours), bytes=len(ours), certified=stats.error,
                       measured=_measured(text, ours, TOL))
            if arcwelder is None:
                rows.append(dict(row, baseline_s=None, arcwelder="not found (see the module docstring)"))
                continue
            src, dst = folder / "in.gcode", folder / "out.gcode"
            src.write_text(text)
            args = [arcwelder, f"-r={2 * TOL}", "-p=NONE", "-l=ERROR"] + (["-z", "-y"] if cnc else [])
            start = time.perf_counter()
            subprocess.run(args + [str(src), str(dst)], capture_output=True, check=True, timeout=600)
            theirs_s = time.perf_counter() - start
            theirs = dst.read_text()
            rows.append(dict(row, baseline_s=theirs_s, ratio=ours_s / theirs_s, target="",
                             aw_moves=_moves(theirs), aw_bytes=len(theirs), aw_measured=_measured(text, theirs, TOL)))
            rows.append(dict(workload=f"arcweld {name}: moves out, ours / ArcWelder's", ratio=_moves(ours) /
                             _moves(theirs), target="<= 1x"))
    return rows
