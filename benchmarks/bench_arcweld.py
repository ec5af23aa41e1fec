"""``geomspline arcweld`` beside ArcWelder (FormerLurker/ArcWelderLib, the welder of the
OctoPrint and Cura plugins), on the same G1 programs at the same tolerance.

* Inputs: G1-only G-code from Debian's prusa-slicer 2.5 (the torus of tests/data, and
  its bundled cylinder sliced here when ``prusa-slicer`` is installed, also in spiral
  vase mode: Z rises along every move, helices; and at scale 2.4, 1e5 moves, for the
  time target of 30x), a LinuxCNC G1 program cut from the line-and-arc drawings of
  tests/drawings.py, and FreeCAD 0.20's CAM output (tests/tools/freecad_adaptive.py run
  by ``freecadcmd`` at full size: Adaptive clearing, helical G1 ramps).
* ArcWelder: ``$ARCWELDER`` or ~/.cache/geomspline/arcwelder/ArcWelder, built from its
  source with ``cmake -DCMAKE_BUILD_TYPE=Release .. && make ArcWelderConsole``; run as
  ``ArcWelder -r=2T`` (its resolution is the band's width, +-T), with ``-z`` (3D arcs)
  on the vase and ``-z -y`` (also moves without E) on the CNC program.  Rows without
  it say so.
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
    vase = ["--spiral-vase", "--perimeters", "1", "--top-solid-layers", "0", "--fill-density", "0"]
    for label, scale, extra in (("cylinder, scale 0.3", "0.3", []), ("cylinder in spiral vase mode, scale 0.4", "0.4",
                                                                   vase)):
        target = folder / "sliced.gcode"
        if shutil.which("prusa-slicer"):
            subprocess.run(["prusa-slicer", "--export-gcode", "--scale", scale, *extra, "-o", str(target),
                            "/usr/share/PrusaSlicer/shapes/cylinder.stl"], capture_output=True, timeout=300)
        if target.exists():
            out.append((f"prusa-slicer {label}", target.read_text(), bool(extra)))
            target.unlink()
    out.append(("G1 program of 6 drawings (LinuxCNC)", cnc_program(NAMES, expressions=False), True))  # 3D arcs: -z
    cam = folder / "adaptive.ngc"
    if shutil.which("freecadcmd"):
        subprocess.run(["freecadcmd", str(ROOT / "tests/tools/freecad_adaptive.py")], capture_output=True, timeout=600,
                       env=dict(os.environ, GEOMSPLINE_CAM_OUT=str(cam), GEOMSPLINE_CAM_SIZE="1"))
    if cam.exists():
        out.append(("FreeCAD 0.20 CAM, Adaptive with helical ramps (LinuxCNC post)", cam.read_text(), True))
    else:
        out.append(("FreeCAD 0.20 CAM: freecadcmd with the Path workbench not found", None, True))
    big = folder / "big.gcode"
    if shutil.which("prusa-slicer"):
        subprocess.run(["prusa-slicer", "--export-gcode", "--scale", "2.4", "-o", str(big),
                        "/usr/share/PrusaSlicer/shapes/cylinder.stl"], capture_output=True, timeout=600)
    if big.exists():
        out.append(("prusa-slicer cylinder, scale 2.4 (1e5 moves)", big.read_text(), False))
    return out


def _measured(before, after, tol, helical):
    """Largest distance between the two programs' paths: per path in XY, or for helical
    programs over the whole program in 3D (at samples tol/4 apart)."""
    from gcode_paths import chains, distance, moves_3d, samples_3d

    if helical:
        from scipy.spatial import cKDTree

        pa, pb = (samples_3d(moves_3d(t), tol / 4) for t in (before, after))
        return float(max(cKDTree(pa).query(pb)[0].max(), cKDTree(pb).query(pa)[0].max()))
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
        for name, text, three_d in _inputs(folder):
            if text is None:
                rows.append(dict(workload=f"arcweld {name}"))
                continue
            cnc = name.startswith(("G1 program", "FreeCAD"))
            helical = three_d and not name.startswith("G1 program")  # measured in 3D
            big = "1e5" in name  # too long to measure by the tests' reader: certified only
            stats = WeldStats()
            start = time.perf_counter()
            ours = "".join(weld_gcode(text.splitlines(keepends=True), TOL, firmware="linuxcnc" if cnc else "marlin",
                                      stats=stats))
            ours_s = time.perf_counter() - start
            row = dict(workload=f"arcweld {name}, tol {TOL}: time", ours_s=ours_s, moves_in=_moves(text),
                       moves=_moves(ours), bytes=len(ours), certified=stats.error,
                       measured=None if big else _measured(text, ours, TOL, helical))
            if arcwelder is None:
                rows.append(dict(row, baseline_s=None, arcwelder="not found (see the module docstring)"))
                continue
            src, dst = folder / "in.gcode", folder / "out.gcode"
            src.write_text(text)
            args = [arcwelder, f"-r={2 * TOL}", "-p=NONE", "-l=ERROR"] + (["-z"] if three_d else []) + (["-y"] * cnc)
            start = time.perf_counter()
            subprocess.run(args + [str(src), str(dst)], capture_output=True, check=True, timeout=600)
            theirs_s = time.perf_counter() - start
            theirs = dst.read_text()
            rows.append(dict(row, baseline_s=theirs_s, ratio=ours_s / theirs_s, target="<= 30x" if big else "",
                             aw_moves=_moves(theirs), aw_bytes=len(theirs), aw_measured=None if big else _measured(text, theirs, TOL, helical)))
            rows.append(dict(workload=f"arcweld {name}: moves out, ours / ArcWelder's", ratio=_moves(ours) /
                             _moves(theirs), target="<= 1x"))
    return rows
