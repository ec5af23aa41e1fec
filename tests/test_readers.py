"""Files read back: every format the exports write returns the same geometry (write ->
read -> same curve), foreign DXF entities are read as the curves they are (bulges as
arcs, SPLINE on the B-spline, not its control polygon), errors name FILE:LINE."""

import numpy as np
import pytest
from scipy.interpolate import BSpline

from geomspline import ArcSpline
from geomspline.core.arcspline import arc_spline_from_pieces
from geomspline.formats import InputError, gcode_program, read, read_arc_splines, write_dxf, write_gcode, write_svg

from test_export import CASES, corner_spline, mixed

pytestmark = pytest.mark.extras  # needs ezdxf


def hausdorff(a, b):
    """Distance between two arc splines, both ways, exact on one side, sampled on the other."""
    fine = 1e-6 * max(a.total_length, b.total_length)
    return max(a.distance_to(b.sample(tol=fine)).max(), b.distance_to(a.sample(tol=fine)).max())


SPLINES = CASES + [corner_spline()]


@pytest.mark.parametrize("spline", SPLINES)
@pytest.mark.parametrize("ext", [".dxf", ".svg", ".nc"])
def test_write_read_is_the_same_curve(spline, ext, tmp_path):
    if ext == ".dxf":
        pytest.importorskip("ezdxf")
    path = tmp_path / f"c{ext}"
    if ext == ".nc":
        program = gcode_program(spline, feed=100, digits=6)
        path.write_text(program.text)
        bound = program.max_error
    else:
        (write_dxf if ext == ".dxf" else write_svg)(spline, path)
        bound = 1e-11 * np.abs(spline.sample(n=50)).max()
    back = read_arc_splines(path)
    assert len(back) == 1
    got = back[0]
    assert got.closed == spline.closed
    assert hausdorff(spline, got) <= bound + 1e-12
    assert got.total_length == pytest.approx(spline.total_length, rel=1e-6 if ext == ".nc" else 1e-9)
    if ext != ".nc":  # corners come back; G1 joints stay G1
        assert got.corners.tolist() == [int(i) for i in np.unique(spline.segments().source[spline.segments().corner])]


def test_several_paths_come_back_in_order(tmp_path):
    pytest.importorskip("ezdxf")
    splines = [mixed(), corner_spline()]
    for ext, write in ((".dxf", write_dxf), (".svg", write_svg), (".nc", write_gcode)):
        path = tmp_path / f"two{ext}"
        write(splines, path, **({"feed": 100, "digits": 7} if ext == ".nc" else {}))
        back = read_arc_splines(path)
        assert len(back) == 2
        for a, b in zip(splines, back):
            assert hausdorff(a, b) <= 2e-7


def test_read_of_our_dxf_gives_points_on_the_arcs(tmp_path):
    """The CLI reads its own DXF output (LINE/ARC chains) as points on the curve."""
    pytest.importorskip("ezdxf")
    spline = corner_spline()
    curve = read(write_dxf(spline, tmp_path / "d.dxf"))
    assert curve.closed
    assert spline.distance_to(curve.points).max() <= 1e-12
    gaps = np.linalg.norm(np.diff(curve.points, axis=0), axis=1)
    assert len(curve.points) > 50 and gaps.max() <= 20.0 + 1e-9  # arcs are sampled, lines are not


def test_lwpolyline_bulges_are_arcs(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    # a slot: two half circles of radius 5 joined by lines, bulge 1 = a half circle
    msp.add_lwpolyline([(0, 0, 0, 0, 0), (20, 0, 0, 0, 1), (20, 10, 0, 0, 0), (0, 10, 0, 0, 1)],
                       format="xyseb", close=True)
    doc.saveas(tmp_path / "slot.dxf")
    slot = read_arc_splines(tmp_path / "slot.dxf")[0]
    assert slot.closed and len(slot) == 4
    np.testing.assert_allclose(slot.curvatures, [0, 0.2, 0, 0.2], atol=1e-12)
    assert slot.total_length == pytest.approx(40 + 10 * np.pi, rel=1e-12)
    assert len(slot.corners) == 0  # tangent joints
    pts = read(tmp_path / "slot.dxf").points
    centre = np.array([20.0, 5.0])
    right = pts[pts[:, 0] > 20 + 1e-9]
    assert len(right) > 10  # the arc is sampled, not its chord
    np.testing.assert_allclose(np.linalg.norm(right - centre, axis=1), 5.0, atol=1e-9)


def test_spline_entity_is_read_on_the_curve_not_the_control_polygon(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    ctrl = np.array([(0, 0), (10, 20), (30, -20), (40, 10), (55, 0)], float)
    degree = 3
    knots = np.r_[[0.0] * (degree + 1), 0.5, [1.0] * (degree + 1)]
    doc = ezdxf.new()
    doc.modelspace().add_open_spline(np.column_stack([ctrl, np.zeros(len(ctrl))]), degree=degree, knots=knots)
    doc.saveas(tmp_path / "s.dxf")
    pts = read(tmp_path / "s.dxf").points
    reference = BSpline(knots, ctrl, degree)(np.linspace(0, 1, 20001))
    # every point read lies on the B-spline (reference spacing ~4e-3), and covers it
    from scipy.spatial import cKDTree
    assert cKDTree(reference).query(pts)[0].max() <= 5e-3
    assert cKDTree(pts).query(reference)[0].max() <= 1.0
    assert not np.any(np.all(np.isclose(pts, ctrl[1]), axis=1))  # not the control polygon


def test_reader_errors_name_the_file_and_line(tmp_path):
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_line((0, 0, 0), (1, 0, 0))
    msp.add_line((1, 0, 0), (2, 0, 5))  # leaves the plane
    doc.saveas(tmp_path / "bad.dxf")
    with pytest.raises(InputError) as err:
        read(tmp_path / "bad.dxf")
    assert err.value.line is not None
    lines = (tmp_path / "bad.dxf").read_text().splitlines()
    assert lines[err.value.line - 1].strip() == "LINE"
    assert str(err.value).startswith(f"{tmp_path / 'bad.dxf'}:{err.value.line}: LINE #")

    (tmp_path / "e.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg">\n<path d="M 0 0 L 1 1"/>\n'
                                    '<path d="M 0 0 C 1 1 2 2 3 3"/>\n</svg>\n')
    with pytest.raises(InputError, match=r"e\.svg:3: .*Bezier"):
        read_arc_splines(tmp_path / "e.svg")
    (tmp_path / "e2.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg">\n<path d="M 0 0 A 2 1 0 0 1 3 0"/>\n</svg>\n')
    with pytest.raises(InputError, match=r"e2\.svg:2: elliptical"):
        read_arc_splines(tmp_path / "e2.svg")
    (tmp_path / "e.nc").write_text("G21 G90\nF100\nG0 X0 Y0\nG1 X1 Y0\nG2 X1 Y0.5 R0.1\nM2\n")
    with pytest.raises(InputError, match=r"e\.nc:5: R0.1 is too small"):
        read_arc_splines(tmp_path / "e.nc")
    (tmp_path / "e2.nc").write_text("G21\nG1 X1 Y1 Z1 F100\n")
    with pytest.raises(InputError, match=r"e2\.nc:2: .*not a planar path"):
        read_arc_splines(tmp_path / "e2.nc")


def test_gcode_reader_planes_r_arcs_and_rapids(tmp_path):
    """R-format arcs, G18, G91 and Z moves between contours as CAM programs write them."""
    (tmp_path / "p.ngc").write_text(
        "%\n(two contours)\nG18 G21 G90\nG0 Z0 X0\nG1 Z10 X0 F200 ; a line\nG3 Z10 X10 R5\nG1 Z0\n"
        "G0 Y5\nG0 Z20 X0\nG91 G1 Z5\nG90\nG2 Z30 X0 R-5 (chord 5, R -5: the long way, 300 degrees)\nM30\n%\n")
    first, second = read_arc_splines(tmp_path / "p.ngc")
    # G18: u = Z, v = X; G3 is counter-clockwise in (Z, X)
    np.testing.assert_allclose(first.start_points[0], [0, 0])
    assert first.curvatures.tolist() == [0.0, pytest.approx(0.2), 0.0]
    np.testing.assert_allclose(first.evaluate(first.total_length), [0, 10], atol=1e-12)
    assert first.total_length == pytest.approx(10 + 5 * np.pi + 10)
    assert len(second) == 2 and second.curvatures[1] == pytest.approx(-0.2)
    assert abs(second.sweep_angles[1]) == pytest.approx(5 * np.pi / 3)


def test_pieces_make_corners_only_where_the_tangent_jumps():
    square = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], float)
    nan = np.full((4, 2), np.nan)
    s = arc_spline_from_pieces(square, np.roll(square, -1, axis=0), nan, [True] * 4, closed=True)
    assert s.corners.tolist() == [0, 1, 2, 3] and s.closed
    circle = arc_spline_from_pieces([(1, 0)], [(1, 0)], [(0, 0)], [True], closed=True)
    assert circle.total_length == pytest.approx(2 * np.pi) and len(circle.corners) == 0
    assert isinstance(circle, ArcSpline)


@pytest.mark.parametrize("spline", [CASES[1], mixed()])
def test_dxf_chains_join_in_any_order_and_direction(spline, tmp_path):
    """LINE/ARC entities of a foreign file in shuffled order, some lines reversed: one chain."""
    ezdxf = pytest.importorskip("ezdxf")
    source = ezdxf.readfile(write_dxf(spline, tmp_path / "a.dxf"))
    doc = ezdxf.new()
    msp = doc.modelspace()
    entities = list(source.modelspace())
    rng = np.random.default_rng(3)
    for i in rng.permutation(len(entities)):
        e = entities[i]
        if e.dxftype() == "LINE":
            ends = (e.dxf.end, e.dxf.start) if i % 2 else (e.dxf.start, e.dxf.end)
            msp.add_line(*ends)
        else:
            msp.add_arc(e.dxf.center, e.dxf.radius, e.dxf.start_angle, e.dxf.end_angle)
    doc.saveas(tmp_path / "b.dxf")
    back = read_arc_splines(tmp_path / "b.dxf")
    assert len(back) == 1
    got = back[0]
    if np.linalg.norm(got.start_points[0] - spline.start_points[0]) > 1e-9:  # read the other way round
        assert np.linalg.norm(got.start_points[0] - spline.evaluate(spline.total_length)) <= 1e-9
    assert hausdorff(spline, got) <= 1e-9
    assert got.total_length == pytest.approx(spline.total_length, rel=1e-12)


def test_helix_spec_files_are_read_and_checked(tmp_path):
    import json

    from geomspline.app.specs import HelixSpec, load_helix_spec, read_helix_spec

    path = tmp_path / "h.json"
    path.write_text(json.dumps({"curvature": "k0", "torsion": "0.2", "length": 12, "segments": 24,
                                "let": {"k0": 0.5}, "graded": True, "wire_radius": 0.3}))
    spec = read_helix_spec(path)
    assert (spec.length, spec.segments, spec.graded, spec.wire_radius, spec.let) == (12.0, 24, True, 0.3,
                                                                                   (("k0", "0.5"),))
    assert np.allclose(spec.equations().k(np.linspace(0, 12, 5)), 0.5)
    for bad, message in [({"curvature": "1", "torsion": "0", "length": 1}, "missing key 'segments'"),
                         ({"curvature": "1", "torsion": "0", "length": -1, "segments": 2}, "length must be"),
                         ({"curvature": "1", "torsion": "0", "length": 1, "segments": 2.5}, "segments must be"),
                         ({"curvature": "1", "torsion": "0", "length": 1, "segments": 2, "pitch": 1},
                          "unknown key 'pitch'"),
                         ({"let": [1]}, "'let' must be an object"), ([1, 2], "expected a JSON object")]:
        path.write_text(json.dumps(bad))
        with pytest.raises(InputError, match=message) as info:
            read_helix_spec(path)
        assert str(info.value).startswith(str(path))
    path.write_text('{"curvature": "1",\n "torsion": 0,,\n}')
    with pytest.raises(InputError, match=r"h\.json:2: "):
        load_helix_spec(path)
    with pytest.raises(ValueError, match="segments must be a whole number between 1 and 100,000"):
        HelixSpec("1", "0", 1.0, 10**6)


@pytest.mark.parametrize("ext", [".svg", ".nc"])
def test_the_point_reader_reads_svg_and_gcode_paths_like_dxf(ext, tmp_path):
    """`geomspline biarc slot.svg` (issue 31, item 11): read samples the first path of
    an SVG or G-code file on its lines and arcs, as it samples a DXF chain."""
    from geomspline.app.cli import main

    spline = corner_spline()
    path = tmp_path / f"c{ext}"
    (write_svg(spline, path) if ext == ".svg" else write_gcode(spline, path, feed=100, digits=6))
    curve = read(path)
    size = np.ptp(spline.sample(n=64), axis=0).max()
    assert curve.closed and len(curve.points) > 4 * len(spline)
    assert spline.distance_to(curve.points).max() < 1e-5 * size
    gaps = np.linalg.norm(np.diff(np.vstack([curve.points, curve.points[:1]]), axis=0), axis=1)
    assert gaps.sum() == pytest.approx(spline.total_length, rel=1e-4)  # all of the path, once round
    with pytest.raises(InputError, match="planar paths, not x y z points"):
        read(path, dim=3)
    assert main(["biarc", "-q", str(path), "-o", str(tmp_path / "b.csv")]) == 0
