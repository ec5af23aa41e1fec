"""Exports read back: DXF with ezdxf, G-code and SVG by small parsers here, STEP/BREP with OCP."""

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from geomspline import ArcSpline, biarc_interpolate
from geomspline.export import gcode, svg_document, write_brep, write_dxf, write_gcode, write_step


def curve(n, *, closed):
    t = np.linspace(0, 2 * np.pi if closed else 1.6 * np.pi, n, endpoint=not closed)
    r = 30 + 6 * np.cos(3 * t) + 3 * np.sin(5 * t + 0.4)
    return np.column_stack([r * np.cos(t), 0.7 * r * np.sin(t)])


def mixed():
    """Lines, CCW and CW arcs, a 270-degree arc and a nearly flat one (radius 1e9)."""
    return ArcSpline.from_intrinsic((5.0, -2.0), 0.3, [0, 0.5, -0.25, 0, 1e-9, 1.0],
                                    [3.0, 2.0, 4.0, 1.0, 5.0, 1.5 * np.pi])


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
    path = write_dxf(spline, tmp_path / "s.dxf", units="inch")
    doc = ezdxf.readfile(path)
    assert doc.header["$INSUNITS"] == 1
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


def parse_gcode(text):
    """Moves (code, start, end, centre or None) of absolute-XY G-code with incremental I/J."""
    moves, pos, modal = [], None, {}
    for line in text.splitlines():
        words = WORD.findall(line)
        codes = [int(float(v)) for k, v in words if k == "G"]
        vals = {k: float(v) for k, v in words if k != "G"}
        if "F" in vals:
            modal["F"] = vals["F"]
        if not {"X", "Y"} & vals.keys():
            modal["header"] = codes
            continue
        end = np.array([vals["X"], vals["Y"]])
        code = next(c for c in codes if c in (0, 1, 2, 3))
        centre = None if code < 2 else pos + np.array([vals["I"], vals["J"]])
        moves.append((code, pos, end, centre))
        pos = end
    return moves, modal


@pytest.mark.parametrize("spline", CASES)
def test_gcode_parses_back_equal_to_the_spline(spline):
    text = gcode(spline, feed=800, digits=7)
    assert "nan" not in text.lower() and "inf" not in text.lower()
    moves, modal = parse_gcode(text)
    assert modal["header"] == [17, 21, 90, 94] and modal["F"] == 800
    assert text.count("F") == 1
    assert moves[0][0] == 0 and np.allclose(moves[0][2], spline.start_points[0], atol=1e-6)
    cuts = moves[1:]
    sweeps = np.abs(spline.sweep_angles)
    sagitta = np.where(sweeps > 0, 1 - np.cos(np.minimum(sweeps, np.pi) / 2), 0.0) * np.where(sweeps > 0, spline.radii, 0)
    expected = np.where(sagitta > 0.5e-7, np.maximum(1, np.ceil(sweeps / np.pi)), 1)
    assert len(cuts) == int(expected.sum())  # a line per segment, arcs over 180 degrees split
    ends = []
    for code, start, end, centre in cuts:
        if code == 1:
            assert_on_spline(spline, np.linspace(start, end, 9))
        else:
            radius, chord = np.linalg.norm(centre - start), np.linalg.norm(end - start)
            assert abs(np.linalg.norm(centre - end) - radius) < 1e-6
            half = min(chord / 2 / radius, 1.0)
            sag = radius - np.sqrt(radius * radius - (half * radius) ** 2)
            assert sag > 0.25e-7  # an arc that bulges: never a huge radius
            assert_on_spline(spline, arc_points(start, end, centre, ccw=code == 3))
        ends.append(end)
    ends = np.array(ends)
    for v in vertices(spline)[1:]:
        assert np.min(np.linalg.norm(ends - v, axis=1)) <= 1e-6


def test_gcode_units_rounding_and_flat_arcs(tmp_path):
    spline = mixed()
    path = write_gcode(spline, tmp_path / "p.nc", units="inch")
    text = open(path).read()
    moves, modal = parse_gcode(text)
    assert modal["header"][1] == 20 and "F" not in modal  # G20, no feed word unless asked
    assert all(len(v.split(".")[-1]) <= 5 for v in re.findall(r"[XYIJ](-?\d+\.\d+)", text))
    codes = [m[0] for m in moves]
    assert codes[5] == 1  # the radius-1e12 arc is a G1, not a huge I/J
    assert codes[2:4] == [3, 2]  # CCW, CW
    for _, start, end, centre in moves[1:]:
        assert spline.distance_to(end[None])[0] <= 1e-5
    with pytest.raises(ValueError, match="units"):
        gcode(spline, units="furlong")
    with pytest.raises(ValueError, match="feed"):
        gcode(spline, feed=float("nan"))
    with pytest.raises(ValueError, match="ArcSpline"):
        gcode([])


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
        write_step(mixed(), tmp_path / "x.step")
