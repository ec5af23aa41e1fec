"""Exports read back: DXF with ezdxf, G-code and SVG by small parsers here, STEP/BREP with
OCP and build123d (and FreeCAD when present); the segment table they all draw; atomic writes."""

import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy.spatial import cKDTree

from geomspline import ArcSpline, biarc_interpolate
from geomspline.formats import gcode_program, svg_document, write, write_brep, write_dxf, write_points, write_step
from geomspline.formats.gcode import gcode

pytestmark = pytest.mark.extras  # needs ezdxf and OCP


def curve(n, *, closed):
    t = np.linspace(0, 2 * np.pi if closed else 1.6 * np.pi, n, endpoint=not closed)
    r = 30 + 6 * np.cos(3 * t) + 3 * np.sin(5 * t + 0.4)
    return np.column_stack([r * np.cos(t), 0.7 * r * np.sin(t)])


def mixed():
    """Lines, CCW and CW arcs, a 270-degree arc and a nearly flat one (radius 1e9)."""
    return ArcSpline.from_intrinsic((5.0, -2.0), 0.3, [0, 0.5, -0.25, 0, 1e-9, 1.0],
                                    [3.0, 2.0, 4.0, 1.0, 5.0, 1.5 * np.pi])


def corner_spline():
    """A closed contour with deliberate corners (at segments 0, 1 and 4) and G1 joints."""
    return ArcSpline([(0, 0), (20, 0), (20, 20), (10, 30), (0, 30)],
                     [(1, 0), (0, 1), (0, 1), (-1, 0), (0, -1)], [0, 0, 0.1, 0, 0],
                     [20, 20, 5 * np.pi, 10, 30], closed=True, corners=[0, 1, 4])


CASES = [biarc_interpolate(curve(200, closed=True), closed=True), biarc_interpolate(curve(150, closed=False)),
         mixed(), ArcSpline.from_intrinsic((1, 0), np.pi / 2, [1.0], [2 * np.pi], closed=True)]


def arc_points(start, end, centre, ccw, n=9):
    """Points on the circular arc from start to end about centre (radius from start)."""
    a0 = np.arctan2(*(start - centre)[::-1])
    a1 = np.arctan2(*(end - centre)[::-1])
    sweep = np.mod(a1 - a0, 2 * np.pi) if ccw else -np.mod(a0 - a1, 2 * np.pi)
    if abs(sweep) < 1e-12 and np.allclose(start, end):  # a full circle
        sweep = 2 * np.pi if ccw else -2 * np.pi
    a = a0 + np.linspace(0, 1, n) * sweep
    return centre + np.linalg.norm(start - centre) * np.column_stack([np.cos(a), np.sin(a)])


def assert_on_spline(spline, pts, tol=1e-6):
    assert np.isfinite(pts).all()
    assert spline.distance_to(pts).max() <= tol


def vertices(spline):
    return np.vstack([spline.start_points, spline.start_points[:1] if spline.closed else spline.end_points[-1:]])


# ---------------------------------------------------------------------------------- DXF
@pytest.mark.parametrize("spline", CASES)
def test_dxf_reads_back_equal_to_the_spline(spline, tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    path = write_dxf(spline, tmp_path / "s.dxf", units="inch", layer="CUT")
    doc = ezdxf.readfile(path)
    auditor = doc.audit()
    assert not auditor.has_errors and not auditor.has_fixes
    assert doc.header["$INSUNITS"] == 1
    assert {e.dxf.layer for e in doc.modelspace()} == {"CUT"}
    entities = list(doc.modelspace())
    assert {e.dxftype() for e in entities} <= {"LINE", "ARC"}
    full_turns = np.abs(spline.sweep_angles) >= 2 * np.pi * (1 - 1e-9)
    assert len(entities) == len(spline) + np.count_nonzero(full_turns)  # one per segment
    pos, length = None, 0.0
    for e in entities:
        if e.dxftype() == "LINE":
            got = np.array([e.dxf.start, e.dxf.end])[:, :2]
            samples = np.linspace(got[0], got[1], 9)
            length += np.linalg.norm(got[1] - got[0])
        else:
            got = np.array([e.start_point, e.end_point])[:, :2]
            if pos is not None and np.linalg.norm(got[1] - pos) < np.linalg.norm(got[0] - pos):
                got = got[::-1]  # DXF arcs run counter-clockwise: this one is clockwise
            samples = np.array([tuple(v)[:2] for v in e.vertices(e.angles(9))])
            length += e.dxf.radius * np.radians((e.dxf.end_angle - e.dxf.start_angle) % 360)
            _, seg, _ = spline.closest(samples[4:5])
            np.testing.assert_allclose(np.array(e.dxf.center)[:2], spline.centers[seg[0]], atol=1e-6)
            assert e.dxf.radius == pytest.approx(spline.radii[seg[0]], rel=1e-9)
        assert_on_spline(spline, samples)
        if pos is None:
            np.testing.assert_allclose(got[0], spline.start_points[0], atol=1e-6)
        else:  # consecutive entities join
            np.testing.assert_allclose(got[0], pos, atol=1e-6)
        pos = got[1]
    np.testing.assert_allclose(pos, vertices(spline)[-1], atol=1e-6)
    assert length == pytest.approx(spline.total_length, rel=1e-9)


# ------------------------------------------------------------------------------- G-code
WORD = re.compile(r"([A-Z])(-?\d+(?:\.\d*)?)")
AXIS_WORDS = {17: ("X", "Y", "I", "J"), 18: ("Z", "X", "K", "I"), 19: ("Y", "Z", "J", "K")}


def parse_gcode(text):
    """Moves (code, start, end, centre or None) of absolute G-code with incremental arc
    centres, in the (u, v) coordinates of the plane it selects; and the modal words."""
    moves, pos, modal = [], None, {"plane": 17}
    for line in text.splitlines():
        words = WORD.findall(re.sub(r"\(.*?\)", "", line))
        codes = [float(v) for k, v in words if k == "G"]
        vals = {k: float(v) for k, v in words if k != "G"}
        for c in codes:
            if c in (17, 18, 19):
                modal["plane"] = int(c)
        if "F" in vals:
            modal["F"] = vals["F"]
        u, v, iu, iv = AXIS_WORDS[modal["plane"]]
        if not {u, v} & vals.keys():
            if codes:
                modal["header"] = codes
            elif "M" in vals:
                modal.setdefault("M", []).append(vals["M"])
            continue
        end = np.array([vals[u], vals[v]])
        code = next(int(c) for c in codes if c in (0, 1, 2, 3))
        centre = None if code < 2 else pos + np.array([vals[iu], vals[iv]])
        moves.append((code, pos, end, centre))
        pos = end
    return moves, modal


def written_path(moves, n=9):
    """Points along the cutting moves as a controller runs them (radius from start to end)."""
    out = []
    for code, start, end, centre in moves:
        if code == 0:
            continue
        if code == 1:
            out.append(np.linspace(start, end, n))
            continue
        r0, r1 = np.linalg.norm(start - centre), np.linalg.norm(end - centre)
        a0, a1 = np.arctan2(*(start - centre)[::-1]), np.arctan2(*(end - centre)[::-1])
        sweep = np.mod(a1 - a0, 2 * np.pi) if code == 3 else -np.mod(a0 - a1, 2 * np.pi)
        t = np.linspace(0, 1, 4 * n)
        out.append(centre + (r0 + (r1 - r0) * t)[:, None] * np.column_stack([np.cos(a0 + sweep * t), np.sin(a0 + sweep * t)]))
    return np.vstack(out)


def grbl_radius_error(start, end, centre):
    """grbl's rule (gcode.c): the end radius may differ from the start radius by at most
    0.005 mm, or 0.1% of the radius, and never by more than 0.5 mm."""
    r0, r1 = np.linalg.norm(start - centre), np.linalg.norm(end - centre)
    delta = abs(r1 - r0)
    return delta > 0.5 or (delta > 0.005 and delta > 0.001 * r0)


@pytest.mark.parametrize("spline", CASES + [corner_spline()])
def test_gcode_parses_back_equal_to_the_spline(spline):
    program = gcode_program(spline, feed=800, digits=7)
    text = program.text
    assert "nan" not in text.lower() and "inf" not in text.lower()
    moves, modal = parse_gcode(text)
    assert modal["header"][:4] == [17, 21, 90, 94] and modal["F"] == 800
    assert text.count("F") == 1 and modal["M"] == [2]
    assert [m[0] for m in moves].count(0) == 1  # one G0, to the start: none at a corner
    assert moves[0][0] == 0 and np.allclose(moves[0][2], spline.start_points[0], atol=1e-6)
    cuts = moves[1:]
    table = spline.segments(line_tol=0.5e-7)
    assert len(cuts) == len(table)  # one move per row of the segment table
    assert [c[0] == 1 for c in cuts] == (~table.is_arc).tolist()
    path = written_path(moves)
    assert spline.distance_to(path).max() <= program.max_error <= 1.5e-7
    # and the other way: every point of the spline is near the written path (its samples)
    gap = np.max(np.linalg.norm(np.diff(path, axis=0), axis=1))
    near = cKDTree(path).query(spline.sample(n=2000))[0]
    assert near.max() <= program.max_error + gap
    for v in vertices(spline)[1:]:
        assert np.min(np.linalg.norm(np.array([c[2] for c in cuts]) - v, axis=1)) <= 1e-6


def rounding_cases():
    """Splines where rounding bites: radii at the output resolution, nearly flat arcs,
    half circles, a random biarc spline with every size of arc."""
    rng = np.random.default_rng(7)
    k = np.concatenate([[1 / 1.5e-4, -1 / 3e-4, 1 / 6e-4, 1e-7, -1e-5], rng.choice([-1, 1], 40) / rng.uniform(2e-4, 50, 40)])
    length = np.concatenate([[np.pi / 2 * 1.5e-4, np.pi * 3e-4, 1.9 * np.pi * 6e-4, 40, 30], rng.uniform(1e-4, 20, 40)])
    length = np.minimum(length, 1.99 * np.pi / np.abs(k))
    yield ArcSpline.from_intrinsic((3.217e-5, -12.34567), 0.3, k, length)
    yield biarc_interpolate(rng.normal(0, 1, (60, 2)).cumsum(axis=0) * 3)
    yield corner_spline()


@pytest.mark.parametrize("digits", [3, 4, 5])
def test_gcode_rounding_stays_within_its_bound_and_grbl_accepts_every_arc(digits):
    h = 10.0**-digits
    for spline in rounding_cases():
        program = gcode_program(spline, feed=300, digits=digits)
        moves, _ = parse_gcode(program.text)
        # the grid, not the size of the arcs -- but arcs that LinuxCNC calls zero-radius
        # (r < 0.00005 inch) are lines, off by up to their radius
        tiny = spline.radii[spline.radii < 0.00127]
        assert program.max_error <= 1.5 * h + tiny.max(initial=0.0)
        assert spline.distance_to(written_path(moves)).max() <= program.max_error + 1e-12
        arcs = [m for m in moves if m[0] in (2, 3)]
        assert arcs
        for _, start, end, centre in arcs:
            r0, r1 = np.linalg.norm(start - centre), np.linalg.norm(end - centre)
            assert abs(r0 - r1) <= h * (1 + 1e-6)  # start and end radii agree within 10^-digits
            assert not grbl_radius_error(start, end, centre)
            assert np.linalg.norm(end - start) > 0  # never a full circle by accident


def test_gcode_within_the_certified_tolerance():
    """The written path plus the spline's certificate stays inside tol: more decimals when
    needed, or a clear error when the digits were fixed."""
    spline = biarc_interpolate(curve(80, closed=True), closed=True)
    spline.max_deviation = 0.01 - 3e-5  # as approximate_arcs would certify it for tol 0.01
    program = gcode_program(spline, feed=300, tol=0.01)
    assert program.digits > 4 and spline.max_deviation + program.max_error <= 0.01
    moves, _ = parse_gcode(program.text)
    assert spline.max_deviation + spline.distance_to(written_path(moves)).max() <= 0.01
    with pytest.raises(ValueError, match="digits"):
        gcode_program(spline, feed=300, tol=0.01, digits=4)
    relaxed = gcode_program(spline, feed=300, tol=0.011)
    assert relaxed.digits == 4


def test_gcode_options_units_and_errors(tmp_path):
    spline = mixed()
    with pytest.warns(UserWarning, match="feed"):
        text = gcode(spline, units="inch")
    moves, modal = parse_gcode(text)
    assert modal["header"][:2] == [17, 20] and modal["F"] > 0  # G20, a feed even when not asked
    assert all(len(v.split(".")[-1]) <= 5 for v in re.findall(r"[XYIJ](-?\d+\.\d+)", text))
    codes = [m[0] for m in moves]
    assert codes[5] == 1  # the radius-1e9 arc is a G1, not a huge I/J
    assert codes[2:4] == [3, 2]  # CCW, CW
    text = gcode(spline, feed=100, plane="zx", laser=80, program_end="M30", percent=True)
    lines = text.splitlines()
    assert lines[0] == lines[-1] == "%" and lines[-2] == "M30" and "G18" in lines[2]
    assert lines.index("M4 S80") == lines.index(next(ln for ln in lines if ln.startswith("G0"))) + 1
    assert lines[-3] == "M5"
    moves, _ = parse_gcode(text)
    np.testing.assert_allclose(moves[0][2], spline.start_points[0], atol=1e-4)  # (u, v) -> (Z, X)
    for bad, match in [(dict(units="furlong"), "units"), (dict(feed=float("nan")), "feed"), (dict(digits=2), "digits"),
                       (dict(plane="xz"), "plane"), (dict(program_end="M0"), "program_end"), (dict(laser=-1), "laser")]:
        with pytest.raises(ValueError, match=match):
            gcode(spline, **({"feed": 100} | bad))
    with pytest.raises(ValueError, match="ArcSpline"):
        gcode([], feed=100)


# ---------------------------------------------------------------------------------- SVG
def svg_arc_centre(p0, p1, r, large, sweep):
    """Centre of an SVG elliptical-arc command with rx = ry = r (SVG implementation notes)."""
    mid, half = (p0 + p1) / 2, (p1 - p0) / 2
    d = np.linalg.norm(half)
    h = np.sqrt(max(r * r - d * d, 0.0))
    normal = np.array([-half[1], half[0]]) / d
    return mid + (h if large != sweep else -h) * normal


@pytest.mark.parametrize("spline", CASES)
def test_svg_path_equals_the_spline(spline):
    root = ET.fromstring(svg_document([spline, spline]))
    # true size: width and height in mm, the viewBox in the same unit, y up
    x0, y0, w, h = (float(v) for v in root.get("viewBox").split())
    assert root.get("width") == f"{w:.12g}mm" and root.get("height") == f"{h:.12g}mm"
    pts = spline.sample(n=500)
    assert x0 < pts[:, 0].min() and pts[:, 0].max() < x0 + w
    assert -(y0 + h) < pts[:, 1].min() and pts[:, 1].max() < -y0  # drawn under scale(1,-1)
    assert root.find("{http://www.w3.org/2000/svg}g").get("transform") == "scale(1,-1)"
    assert ET.fromstring(svg_document(spline, units="inch")).get("width").endswith("in")
    paths = root.findall(".//{http://www.w3.org/2000/svg}path")
    assert len(paths) == 2
    tokens = re.findall(r"[MLAZ]|-?[\d.]+(?:e-?\d+)?", paths[0].get("d"))
    pos = start = np.array([float(tokens[1]), float(tokens[2])])
    i, arcs, samples = 3, 0, []
    while i < len(tokens):
        cmd = tokens[i]
        if cmd == "L":
            end = np.array([float(tokens[i + 1]), float(tokens[i + 2])])
            samples.append(np.linspace(pos, end, 9))
            i += 3
        elif cmd == "A":
            r, large, sweep = float(tokens[i + 1]), int(tokens[i + 4]), int(tokens[i + 5])
            end = np.array([float(tokens[i + 6]), float(tokens[i + 7])])
            assert large == 0
            samples.append(arc_points(pos, end, svg_arc_centre(pos, end, r, large, sweep), ccw=sweep == 1))
            arcs += 1
            i += 8
        else:
            assert cmd == "Z" and spline.closed and np.allclose(pos, start, atol=1e-6)
            i += 1
            continue
        pos = end
    assert_on_spline(spline, np.vstack(samples))
    assert arcs >= np.count_nonzero(np.abs(spline.curvatures) > 1e-6)


# ---------------------------------------------------------------------------- STEP, BREP
def edge_types(shape):
    """Sorted curve types of the distinct edges of a TopoDS shape."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS
    from OCP.TopTools import TopTools_IndexedMapOfShape

    edges = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, edges)
    assert edges.Extent() > 0
    return sorted(BRepAdaptor_Curve(TopoDS.Edge_s(edges.FindKey(i))).GetType().name
                  for i in range(1, edges.Extent() + 1))


def test_step_and_brep_read_back_with_the_same_edges(tmp_path):
    bd = pytest.importorskip("build123d")
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopoDS import TopoDS_Shape

    from geomspline.cad import build123d as gb
    from geomspline.helix import helix_spline

    wire = gb.arc_spline_wire(mixed())
    solid = bd.extrude(bd.Face(gb.arc_spline_wire(CASES[0])), 2.0)
    helix = gb.helix_spline_wire(helix_spline([0, 3, 5], [0.5, 0.4], [0.2, 0.0]))
    for shape in (wire, solid, helix):
        before = edge_types(shape.wrapped)
        reader = STEPControl_Reader()
        reader.ReadFile(str(write_step(shape, tmp_path / "s.step")))
        reader.TransferRoots()
        assert edge_types(reader.OneShape()) == before
        back = TopoDS_Shape()
        BRepTools.Read_s(back, str(write_brep(shape, tmp_path / "s.brep")), BRep_Builder())
        assert edge_types(back) == before
    assert "GeomAbs_Circle" in edge_types(wire.wrapped) and "GeomAbs_Line" in edge_types(wire.wrapped)
    with pytest.raises(ValueError, match="shape"):
        write_step(object(), tmp_path / "x.step")
    assert not (tmp_path / "x.step").exists()


def wires_of(shape):
    return shapes_of(shape, "WIRE")


def shapes_of(shape, kind):
    from OCP import TopAbs
    from OCP.TopExp import TopExp_Explorer

    out, explorer = [], TopExp_Explorer(shape, getattr(TopAbs, f"TopAbs_{kind}"))
    while explorer.More():
        out.append(explorer.Current())
        explorer.Next()
    return out


@pytest.mark.parametrize("spline", [CASES[0], CASES[1], mixed(), corner_spline(), CASES[3]])
def test_step_curve_is_one_wire_when_read_back(spline, tmp_path):
    """build123d reads a written spline back as one valid wire (closed when the spline is),
    with one edge per row of the segment table, every edge on the spline."""
    bd = pytest.importorskip("build123d")
    back = bd.import_step(write_step(spline, tmp_path / "c.step"))
    wires = back.wires()
    assert len(wires) == 1
    wire = wires[0]
    assert wire.is_valid and wire.is_closed == spline.closed
    assert len(wire.edges()) == len(spline.segments(max_sweep=None))
    pts = np.array([tuple(e.position_at(t))[:2] for e in wire.edges() for t in np.linspace(0, 1, 7)])
    assert_on_spline(spline, pts, tol=1e-6)
    assert wire.length == pytest.approx(spline.total_length, rel=1e-9)
    # several splines: one wire each; BREP keeps them too
    both = bd.import_step(write_step([spline, CASES[1]], tmp_path / "two.step"))
    assert len(both.wires()) == 2
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    shape = TopoDS_Shape()
    BRepTools.Read_s(shape, str(write_brep(spline, tmp_path / "c.brep")), BRep_Builder())
    assert len(wires_of(shape)) == 1


def test_step_face_of_a_closed_spline(tmp_path):
    bd = pytest.importorskip("build123d")
    spline = corner_spline()
    back = bd.import_step(write_step(spline, tmp_path / "f.step", face=True))
    faces = back.faces()
    assert len(faces) == 1 and faces[0].is_valid
    # 20 x 20 square, 10 x 10 square above it and a quarter disc of radius 10 beside that
    assert faces[0].area == pytest.approx(400 + 100 + 25 * np.pi, rel=1e-9)
    with pytest.raises(ValueError, match="closed"):
        write_step(CASES[1], tmp_path / "g.step", face=True)
    assert not (tmp_path / "g.step").exists()


FREECAD_READ = """
import sys, Part
s = Part.Shape()
s.read(sys.argv[-1])
print("WIRES", len(s.Wires), int(s.Wires[0].isValid()), int(s.Wires[0].isClosed()), len(s.Wires[0].Edges),
      repr(s.Wires[0].Length))
"""


def test_step_curve_is_one_wire_in_freecad(tmp_path):
    """FreeCAD (0.20 on Debian, its own OCCT) imports the written STEP of an arc spline and
    of a helix spline as one valid wire with every edge."""
    freecadcmd = shutil.which("freecadcmd")
    if freecadcmd is None:
        if os.environ.get("GEOMSPLINE_REQUIRE_FREECAD") == "1":
            pytest.fail("freecadcmd not found and GEOMSPLINE_REQUIRE_FREECAD=1 is set")
        pytest.skip("freecadcmd not found (make system-deps installs FreeCAD)")
    pytest.importorskip("OCP")
    from geomspline.cad.occ import helix_spline_wire

    script = tmp_path / "read.py"
    script.write_text(FREECAD_READ)
    spline, helix = corner_spline(), spring()
    for curve, closed, count in ((spline, "1", len(spline.segments(max_sweep=None))),
                                 (helix, "0", len(shapes_of(helix_spline_wire(helix), "EDGE")))):
        path = write_step(curve, tmp_path / "fc.step")
        done = subprocess.run([freecadcmd, str(script), str(path)], capture_output=True, text=True, timeout=300,
                              env=dict(os.environ, PYTHONPATH=""))
        line = next((ln for ln in done.stdout.splitlines() if "WIRES" in ln), None)
        assert line is not None, done.stdout + done.stderr
        words = line[line.index("WIRES"):].split()
        assert words[1:5] == ["1", "1", closed, str(count)]
        assert float(words[5]) == pytest.approx(curve.total_length, rel=1e-9)


def spring():
    """A helix spline of 40 segments with varying torsion (the README's spring)."""
    from geomspline.helix import helix_spline_from_natural

    return helix_spline_from_natural(lambda s: 0.2 + 0 * s, lambda s: 0.05 * np.cos(s / 10), 60.0, 40)


def test_step_helix_is_one_wire_when_read_back(tmp_path):
    """A HelixSpline, and its build123d wire, written to STEP come back as one open wire
    with every edge, joined end to end through the spline's joints (issue 31, item 8)."""
    bd = pytest.importorskip("build123d")
    from geomspline.cad.build123d import helix_spline_wire

    helix = spring()
    for i, source in enumerate((helix, helix_spline_wire(helix))):
        wires = bd.import_step(write_step(source, tmp_path / f"h{i}.step")).wires()
        assert len(wires) == 1
        wire = wires[0]
        edges = wire.edges()
        assert wire.is_valid and not wire.is_closed and len(edges) == len(helix_spline_wire(helix).edges())
        starts = np.array([tuple(e.position_at(0)) for e in edges])
        ends = np.array([tuple(e.position_at(1)) for e in edges])
        assert np.abs(ends[:-1] - starts[1:]).max() < 1e-7
        joints = np.vstack([helix.start_points, helix.evaluate(helix.total_length)])
        assert np.abs(np.vstack([starts, ends[-1:]]) - joints).max() < 1e-7
        assert wire.length == pytest.approx(helix.total_length, rel=1e-9)
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    shape = TopoDS_Shape()
    BRepTools.Read_s(shape, str(write_brep(helix, tmp_path / "h.brep")), BRep_Builder())
    assert len(wires_of(shape)) == 1
    with pytest.raises(ValueError, match="HelixSpline is a space curve"):
        write_dxf(helix, tmp_path / "h.dxf")
    assert not (tmp_path / "h.dxf").exists()


# --------------------------------------------------------------------- atomic writes
@pytest.mark.parametrize("ext, bad", [(".nc", dict(feed=-1)), (".svg", dict(units="px")), (".dxf", dict(units="px")),
                                      (".step", dict(units="px"))])
def test_a_failed_write_leaves_the_target_untouched(tmp_path, ext, bad):
    if ext == ".dxf":
        pytest.importorskip("ezdxf")
    if ext == ".step":
        pytest.importorskip("OCP")
    target = tmp_path / f"old{ext}"
    target.write_text("previous contents\n")
    with pytest.raises(ValueError):
        write(mixed(), target, **bad)
    assert target.read_text() == "previous contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]  # nothing half-written
    write(mixed(), target, **({"feed": 100} if ext == ".nc" else {}))
    assert target.read_text() != "previous contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]
    assert (target.stat().st_mode & 0o777) == 0o666 & ~_umask()


@pytest.mark.parametrize("call", ["open", "close"])
def test_a_ctrl_c_while_the_temporary_file_is_made_leaves_none(tmp_path, monkeypatch, call):
    # the demo's Ctrl-C test once left a .part file: the interrupt landed after mkstemp made it,
    # before the cleanup's try; here it lands just after the file is made (in os.close) or at once
    from geomspline.formats import files

    real = getattr(os, call)
    made = []

    def interrupted(*args, **kwargs):
        out = real(*args, **kwargs)  # the file is made (and closed) ...
        if call == "open":
            os.close(out)
        made.append(args[0])
        raise KeyboardInterrupt  # ... and the Ctrl-C lands as the call returns

    monkeypatch.setattr(files.os, call, interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_points(tmp_path / "p.csv", [[0.0, 0.0], [1.0, 2.0]])
    monkeypatch.undo()
    assert made and list(tmp_path.iterdir()) == []


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_command_that_cannot_keep_its_tolerance_leaves_the_old_file(tmp_path):
    """`approx --tol T --digits D -o x.nc` where D decimals cannot keep the path within T:
    status 2 with the reason, and the earlier x.nc is as it was."""
    from geomspline.app.cli import main

    example = os.path.join(os.path.dirname(__file__), "..", "geomspline", "examples", "naca0012_noisy.csv")
    target = tmp_path / "x.nc"
    target.write_text("an earlier program\n")
    assert main(["approx", example, "--tol", "0.05", "--digits", "1", "--feed", "500", "-o", str(target), "-q"]) == 2
    assert target.read_text() == "an earlier program\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.nc"]
    assert main(["approx", example, "--tol", "0.05", "--feed", "500", "-o", str(target), "-q"]) == 0
    assert target.read_text().startswith("(geomspline")


def test_write_by_extension_gives_each_writer_the_options_it_takes(tmp_path):
    import warnings

    from geomspline.formats import FeedWarning, read_arc_splines, read_points

    spline = mixed()
    options = dict(units="inch", feed=40, digits=5, plane="xy", program_end="M30", laser=None)
    nc = write(spline, tmp_path / "c.nc", **options)
    assert nc == tmp_path / "c.nc"
    text = nc.read_text()
    assert "G20" in text and "F40" in text and text.rstrip().endswith("M30")
    svg = write(spline, tmp_path / "c.svg", **options)  # feed, digits, ... are not SVG options
    assert 'width="' in svg.read_text() and "in\"" in svg.read_text()
    for path, scale in ((nc, 1.0), (svg, 25.4)):  # G-code reads back in its units, SVG in mm
        (back,) = read_arc_splines(path)
        assert abs(back.total_length - scale * spline.total_length) < 1e-4 * back.total_length
    pts = read_points(write(spline, tmp_path / "c.csv", chord_tol=1e-3))
    assert spline.distance_to(pts).max() < 1e-9 and len(pts) > len(spline)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FeedWarning)
        write(spline, tmp_path / "d.nc")
    assert any(issubclass(w.category, FeedWarning) for w in caught)
    with pytest.raises(ValueError, match="unknown output kind '.png'"):
        write(spline, tmp_path / "c.png")
