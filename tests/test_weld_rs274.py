"""Welded programs run through LinuxCNC's own interpreter (rs274, see test_gcode_rs274):
it accepts every arc, and the canonical moves it prints for the welded program stay
within tol of those of the input program, both ways."""

from pathlib import Path

import numpy as np
import pytest

from geomspline.weld import weld_gcode

from drawings import NAMES
from gcode_paths import cnc_program, polyline, samples
from test_gcode_rs274 import AXES, PRINTED, canonical, rs274, run  # noqa: F401 (fixture)

pytestmark = pytest.mark.extras  # needs LinuxCNC's rs274
DATA = Path(__file__).parent / "data"


def _cuts(root, text, tmp_path, name):
    """rs274's feed moves of a program, sampled (arcs as it runs them)."""
    status, canon, messages = run(root, text, tmp_path, name)
    assert status == 0, messages
    calls = canonical(canon)
    assert "PROGRAM_END" in [c[0] for c in calls]
    return calls


@pytest.mark.parametrize("tol, names, scale, modal", [(0.01, NAMES, 10.0, False), (0.002, ("slot", "tab"), 3.0, False),
                                                     (0.01, NAMES, 10.0, True)])
def test_rs274_runs_the_welded_program_within_tol(rs274, tmp_path, tol, names, scale, modal):
    """Also with the moves written as modal G1 continuation lines."""
    before = cnc_program(names, scale=scale, spacing=0.06 * scale, modal=modal)
    after = "".join(weld_gcode(before.splitlines(keepends=True), tol, firmware="linuxcnc"))
    calls_in, calls_out = _cuts(rs274, before, tmp_path, "in.ngc"), _cuts(rs274, after, tmp_path, "out.ngc")
    names = [c[0] for c in calls_out]
    assert names.count("ARC_FEED") > 0 and len(calls_out) < len(calls_in)
    # the same traverses, plunges and program end: every call but the feed moves
    assert [c for c in calls_out if c[0] not in ("STRAIGHT_FEED", "ARC_FEED")] == \
        [c for c in calls_in if c[0] not in ("STRAIGHT_FEED", "ARC_FEED")]
    step = tol / 4
    path_in, path_out = _path(calls_in, step), _path(calls_out, step)
    reach = tol + 2 * PRINTED
    assert polyline(path_in).distance_to(path_out).max() <= reach
    assert polyline(path_out).distance_to(path_in).max() <= reach + step**2  # the sampled arcs' sag (r >= 1)


def _path(calls, step, plane="xy"):
    """Points (u, v) of the plane along every move rs274 makes, at most ``step`` apart
    (its arcs as spirals from the start radius to the end radius, as it runs them)."""
    iu, iv = AXES[plane]
    start, moves = None, []
    for name, v in calls:
        if name in ("STRAIGHT_TRAVERSE", "STRAIGHT_FEED"):
            start = start or (v[iu], v[iv])
            moves.append((1, (v[iu], v[iv]), None, None))
        elif name == "ARC_FEED":  # end (the plane's first, second axis), centre, turn (> 0 ccw), ...
            moves.append((3 if v[4] > 0 else 2, (v[0], v[1]), (v[2], v[3]), None))
    return samples(start, moves, step)


def test_linuxcnc_example_programs(rs274):
    """LinuxCNC's own example programs (subroutines, expressions, parameters, canned
    cycles, moves without a G word): none has a G1 run the welder may rewrite, and each
    comes out byte for byte as it went in."""
    programs = sorted((rs274 / "usr/share/linuxcnc/ncfiles").glob("*.ngc"))
    assert len(programs) > 20
    for path in programs:
        text = path.read_bytes().decode("latin-1")
        assert "".join(weld_gcode(text.splitlines(keepends=True), 0.01, firmware="linuxcnc", source=str(path))) == text


def test_rs274_runs_welded_helices(rs274, tmp_path):
    """A helical ramp welded into G2/G3 with Z: rs274 runs it, and its canonical moves
    (helices as it runs them) stay within tol of the input's in 3D, both ways."""
    from scipy.spatial import cKDTree

    from gcode_paths import helix_program, samples_3d

    tol = 0.01
    before = helix_program()
    after = "".join(weld_gcode(before.splitlines(keepends=True), tol, firmware="linuxcnc"))
    paths = [_feeds_3d(_cuts(rs274, text, tmp_path, name)) for name, text in (("in.ngc", before), ("out.ngc", after))]
    assert sum(m[2] is not None for m in paths[1]) > 0
    step = tol / 8
    pa, pb = samples_3d(paths[0], step), samples_3d(paths[1], step)
    assert max(cKDTree(pa).query(pb)[0].max(), cKDTree(pb).query(pa)[0].max()) <= tol + step / 2 + 2 * PRINTED


def _feeds_3d(calls):
    """rs274's feed moves in 3D [(start, end, centre or None, ccw)] (XY plane)."""
    pos, moves = None, []
    for call, v in calls:
        if call in ("STRAIGHT_TRAVERSE", "STRAIGHT_FEED", "ARC_FEED"):
            end = (v[0], v[1], v[5] if call == "ARC_FEED" else v[2])
            if pos is not None and call != "STRAIGHT_TRAVERSE":
                moves.append((pos, end, (v[2], v[3]) if call == "ARC_FEED" else None, call == "ARC_FEED" and v[4] > 0))
            pos = end
    return moves


def _but_feeds(calls):
    """The calls but feed moves, and feed rates set again to the same value (FreeCAD
    writes F on every move)."""
    out, feed = [], None
    for c in calls:
        if c[0] == "SET_FEED_RATE" and c[1] == feed or c[0] in ("STRAIGHT_FEED", "ARC_FEED"):
            continue
        feed = c[1] if c[0] == "SET_FEED_RATE" else feed
        out.append(c)
    return out


@pytest.mark.parametrize("tol", [0.01, 0.05])
def test_rs274_runs_welded_freecad_cam_output(rs274, tmp_path, tol):
    """FreeCAD 0.20's own CAM output (tests/tools/freecad_adaptive.py: Adaptive clearing,
    G1 only, with helical G1 ramps, posted for LinuxCNC): rs274 runs the welded program,
    with far fewer moves, and its feed moves stay within tol of the input's in 3D, both
    ways; traverses, comments and the rest are unchanged."""
    from scipy.spatial import cKDTree

    from gcode_paths import samples_3d

    before = (DATA / "freecad-adaptive.ngc").read_text()
    after = "".join(weld_gcode(before.splitlines(keepends=True), tol, firmware="linuxcnc"))
    calls = [_cuts(rs274, text, tmp_path, name) for name, text in (("in.ngc", before), ("out.ngc", after))]
    assert _but_feeds(calls[1]) == _but_feeds(calls[0])
    paths = [_feeds_3d(c) for c in calls]
    helices = [m for m in paths[1] if m[2] is not None and m[0][2] != m[1][2]]
    assert len(paths[1]) < len(paths[0]) / 3 and len(helices) > 0
    step = tol / 8
    pa, pb = samples_3d(paths[0], step), samples_3d(paths[1], step)
    assert max(cKDTree(pa).query(pb)[0].max(), cKDTree(pb).query(pa)[0].max()) <= tol + step / 2 + 2 * PRINTED


@pytest.mark.parametrize("plane, u, v, canon", [("G18", "Z", "X", "zx"), ("G19", "Y", "Z", "yz")])
def test_rs274_runs_welded_arcs_in_other_planes(rs274, tmp_path, plane, u, v, canon):
    """Runs in G18 (ZX) and G19 (YZ) become G2/G3 with K/I and J/K that rs274 runs on the
    input's path."""
    tol = 0.01
    t = np.linspace(0, 1.5 * np.pi, 121)
    lines = [f"{plane} G21 G90 G94 G91.1 G40", f"G0 {u}10 {v}0", "F600"]
    lines += [f"G1 {u}{10 * np.cos(a):.4f} {v}{5 * np.sin(a):.4f}" for a in t[1:]] + ["M2"]
    before = "\n".join(lines) + "\n"
    after = "".join(weld_gcode(before.splitlines(keepends=True), tol, firmware="linuxcnc"))
    assert len(after.splitlines()) < len(lines) / 4
    calls_in, calls_out = _cuts(rs274, before, tmp_path, "in.ngc"), _cuts(rs274, after, tmp_path, "out.ngc")
    assert [c[0] for c in calls_out].count("ARC_FEED") > 0
    step = tol / 8
    path_in, path_out = _path(calls_in, step, canon), _path(calls_out, step, canon)
    assert polyline(path_in).distance_to(path_out).max() <= tol + 2 * PRINTED
    assert polyline(path_out).distance_to(path_in).max() <= tol + 2 * PRINTED + step**2


def test_rs274_runs_welded_continuation_lines(rs274, tmp_path):
    """Modal G1 continuation lines (words without G1, as CAM posts write them) are
    welded; a continuation line after the run (past a comment) still moves straight in
    rs274, though the welded run ended in an arc, and the path stays within tol."""
    tol = 0.01
    t = np.linspace(0, np.pi, 91)
    lines = ["G17 G21 G90 G94 G91.1 G40", "G0 X10 Y0", "G1 X10 Y0 F600"]
    lines += [f"X{10 * np.cos(a):.4f} Y{10 * np.sin(a):.4f}" for a in t[1:]]
    lines += ["(straight on, in the modal G1)", "X-10 Y-5", "M2"]
    before = "\n".join(lines) + "\n"
    after = "".join(weld_gcode(before.splitlines(keepends=True), tol, firmware="linuxcnc"))
    assert after.count("\n") < len(lines) / 4
    assert "\nG3 X-10 Y0 " in after and "(straight on, in the modal G1)\nG1\nX-10 Y-5\nM2\n" in after
    calls_in, calls_out = _cuts(rs274, before, tmp_path, "in.ngc"), _cuts(rs274, after, tmp_path, "out.ngc")
    feeds = [c[0] for c in calls_out if c[0] in ("STRAIGHT_FEED", "ARC_FEED")]
    feeds = [(c[0], c[1][:2]) for c in calls_out if c[0] in ("STRAIGHT_FEED", "ARC_FEED")]
    # G1 X10 Y0 (to where it is), the arc, the bare G1 (rs274: a feed to where it is), the line
    assert feeds == [("STRAIGHT_FEED", [10, 0]), ("ARC_FEED", [-10, 0]), ("STRAIGHT_FEED", [-10, 0]),
                     ("STRAIGHT_FEED", [-10, -5])]
    step = tol / 8
    path_in, path_out = _path(calls_in, step), _path(calls_out, step)
    assert polyline(path_in).distance_to(path_out).max() <= tol + 2 * PRINTED
    assert polyline(path_out).distance_to(path_in).max() <= tol + 2 * PRINTED + step**2
