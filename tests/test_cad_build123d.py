"""build123d front end, checked on the BREP it builds (OCCT measures everything)."""

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

bd = pytest.importorskip("build123d")

from OCP.BRep import BRep_Tool  # noqa: E402  (OCP comes with build123d)
from OCP.ShapeAnalysis import ShapeAnalysis_Surface  # noqa: E402
from OCP.TopExp import TopExp  # noqa: E402
from OCP.gp import gp_Pnt  # noqa: E402

from geomspline import ArcSpline, biarc_interpolate  # noqa: E402
from geomspline.approximate import approximate_arcs  # noqa: E402
from geomspline.cad import build123d as gb  # noqa: E402
from geomspline.cad import occ  # noqa: E402
from geomspline.core.edgeplan import edge_turns  # noqa: E402
from geomspline.fairing import fair_points  # noqa: E402
from geomspline.helix import helix_spline  # noqa: E402
from geomspline.scattered import ShepardInterpolator, ThinPlateSpline, franke  # noqa: E402

pytestmark = pytest.mark.extras  # needs build123d

LINE_OR_CIRCLE = {bd.GeomType.LINE, bd.GeomType.CIRCLE}


def curve(n, *, closed, noise=0.0, seed=0):
    """Points on a smooth, non-symmetric closed curve (or 80% of it)."""
    t = np.linspace(0, 2 * np.pi if closed else 1.6 * np.pi, n, endpoint=not closed)
    r = 3 + 0.6 * np.cos(3 * t) + 0.3 * np.sin(5 * t + 0.4)
    p = np.column_stack([r * np.cos(t), 0.7 * r * np.sin(t)])
    return p + noise * np.random.default_rng(seed).standard_normal(p.shape)


def ends(edge):
    """The BREP vertices (first, last) of an edge, as arrays."""
    first, last = (BRep_Tool.Pnt_s(TopExp.FirstVertex_s(edge.wrapped, True)),
                   BRep_Tool.Pnt_s(TopExp.LastVertex_s(edge.wrapped, True)))
    return np.array([first.X(), first.Y(), first.Z()]), np.array([last.X(), last.Y(), last.Z()])


def angle(a, b):
    a, b = np.asarray(tuple(a)), np.asarray(tuple(b))
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b))


def exact_area(spline):
    """Signed area of a closed arc spline: shoelace over the chords plus circular segments."""
    p, q = spline.start_points, spline.end_points
    shoelace = 0.5 * np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1])
    arc = spline.curvatures != 0
    phi = np.abs(spline.sweep_angles[arc])
    r = spline.radii[arc]
    return shoelace + np.sum(np.sign(spline.curvatures[arc]) * 0.5 * r * r * (phi - np.sin(phi)))


def assert_same(a, b):
    """The same exact curve: equal length, every edge of each on the other (BuildLine
    merges neighbouring edges on one line or circle, so edge counts may differ), and
    the vertices of the coarser one among the vertices of the finer one."""
    assert {e.geom_type for e in a.edges()} | {e.geom_type for e in b.edges()} <= LINE_OR_CIRCLE
    assert sum(e.length for e in a.edges()) == pytest.approx(sum(e.length for e in b.edges()), rel=1e-9)
    for x, y in ((a, b), (b, a)):
        for e in x.edges():
            for u in (0.0, 0.3, 0.7):
                assert y.distance_to(e.position_at(u)) < 1e-9
    coarse, fine = sorted((a, b), key=lambda s: len(s.edges()))
    fine_vertices = np.array([tuple(v) for v in fine.vertices()])
    for v in coarse.vertices():
        assert np.linalg.norm(fine_vertices - tuple(v), axis=1).min() < 1e-9


def check_exact_wire(wire, spline, points=None):
    """Every property the issue asks of an arc-spline wire, measured on the BREP."""
    assert wire.is_valid
    edges = wire.edges()
    assert len(edges) == len(spline)
    assert {e.geom_type for e in edges} <= LINE_OR_CIRCLE
    nxt = np.vstack([spline.start_points[1:], spline.start_points[:1] if spline.closed else spline.end_points[-1:]])
    for j, e in enumerate(edges):
        p, q = ends(e)
        np.testing.assert_allclose(p, [*spline.start_points[j], 0], atol=1e-7)
        np.testing.assert_allclose(q, [*nxt[j], 0], atol=1e-7)
        if spline.curvatures[j] == 0:
            assert e.geom_type == bd.GeomType.LINE
        elif e.geom_type == bd.GeomType.CIRCLE:
            assert e.radius == pytest.approx(spline.radii[j], rel=1e-9)
    if points is not None:  # biarcs: segments 2i, 2i+1 join P_i to P_{i+1}
        starts = np.array([ends(e)[0][:2] for e in edges[::2]])
        np.testing.assert_allclose(starts, points[: len(starts)], atol=1e-7)
    pairs = list(zip(edges, edges[1:] + (edges[:1] if spline.closed else [])))
    worst = max(angle(a.tangent_at(1), b.tangent_at(0)) for a, b in pairs)
    assert worst < 1e-7
    assert abs(wire.length - spline.total_length) <= 1e-9 * spline.total_length


def test_open_biarc_wire_is_exact():
    points = curve(300, closed=False)
    spline = biarc_interpolate(points)
    wire = gb.arc_spline_wire(spline)
    check_exact_wire(wire, spline, points)
    assert not wire.is_closed
    np.testing.assert_allclose(ends(wire.edges()[-1])[1][:2], points[-1], atol=1e-7)


def test_closed_biarc_wire_makes_face_with_exact_area():
    points = curve(400, closed=True)
    spline = biarc_interpolate(points, closed=True)
    wire = gb.arc_spline_wire(spline)
    check_exact_wire(wire, spline, points)
    assert wire.is_closed
    face = bd.Face(wire)
    assert face.is_valid and face.geom_type == bd.GeomType.PLANE
    assert face.area == pytest.approx(abs(exact_area(spline)), rel=1e-9)


def test_lines_arcs_and_nearly_flat_arcs():
    r, a = 0.75, 4.0  # a slot: line, half circle, line, half circle
    slot = ArcSpline.from_intrinsic((0, 0), 0.0, [0, 1 / r, 0, 1 / r], [a, np.pi * r, a, np.pi * r], closed=True)
    wire = gb.arc_spline_wire(slot)
    check_exact_wire(wire, slot)
    assert [e.geom_type for e in wire.edges()] == [bd.GeomType.LINE, bd.GeomType.CIRCLE] * 2
    assert bd.Face(wire).area == pytest.approx(2 * r * a + np.pi * r * r, rel=1e-12)
    # a 1e-12 curvature arc (radius 1e12) is a line for OCCT, within 1e-9 of the arc
    flat = ArcSpline.from_intrinsic((1e3, -2e3), 0.3, [0.5, 1e-12, -0.2], [1.0, 10.0, 2.0])
    wire = gb.arc_spline_wire(flat)
    check_exact_wire(wire, flat)
    assert [e.geom_type for e in wire.edges()] == [bd.GeomType.CIRCLE, bd.GeomType.LINE, bd.GeomType.CIRCLE]


def test_builder_and_algebra_modes_agree():
    points = curve(120, closed=True, noise=0.01)
    algebra = gb.BiarcSpline(points, closed=True)
    with bd.BuildLine() as line:
        gb.BiarcSpline(points, closed=True)
    assert_same(line.line, algebra)
    check_exact_wire(algebra, algebra.spline, points)
    with bd.BuildSketch() as sketch:
        with bd.BuildLine():
            gb.BiarcSpline(points, closed=True)
        bd.make_face()
    assert sketch.sketch.area == pytest.approx(abs(exact_area(algebra.spline)), rel=1e-9)

    smooth = curve(240, closed=True)
    approx = gb.ArcApproximation(smooth, 0.01, closed=True)
    with bd.BuildLine() as line:
        gb.ArcApproximation(smooth, 0.01, closed=True)
    assert_same(line.line, approx)
    assert_same(approx, gb.arc_spline_wire(approximate_arcs(smooth, 0.01, closed=True)))

    faired = gb.FairedArcSpline(points, 0.02, closed=True, iterations=10)
    with bd.BuildLine() as line:
        gb.FairedArcSpline(points, 0.02, closed=True, iterations=10)
    assert_same(line.line, faired)
    assert_same(faired, gb.arc_spline_wire(fair_points(points, 0.02, closed=True, iterations=10).spline))
    check_exact_wire(faired, faired.spline, faired.fairing.points)


def test_builder_object_follows_the_workplane():
    points = curve(60, closed=False, noise=0.01)
    with bd.BuildLine(bd.Plane.XZ) as line:
        spline = gb.BiarcSpline(points).spline
    got = np.array(sorted(tuple(ends(e)[0]) for e in line.line.edges()))
    local = np.vstack([spline.start_points])
    want = np.array(sorted(zip(local[:, 0], np.zeros(len(local)), local[:, 1])))  # XZ: local y is world z
    np.testing.assert_allclose(got, want, atol=1e-9)


def mixed_helix():
    """Helices of both hands, a circle (tau = 0) and a line (k = 0), frame not the identity."""
    frame = np.array([[0.0, 0.6, 0.8], [1.0, 0.0, 0.0], [0.0, 0.8, -0.6]])
    return helix_spline([0, 2, 3.5, 5, 6.5, 9], [0.5, 0.8, 0.0, 0.6, 0.4], [0.2, -0.3, 0.1, 0.0, 0.5],
                        origin=(1, 2, 3), frame=frame)


def test_helix_wire_matches_helix_spline():
    helix = mixed_helix()
    wire = gb.helix_spline_wire(helix)
    assert wire.is_valid
    edges = wire.edges()
    types = [e.geom_type for e in edges]
    assert types[2] == bd.GeomType.LINE and types[3] == bd.GeomType.CIRCLE
    worst = 0.0
    for j, e in enumerate(edges):
        fractions = np.linspace(0, 1, 21)
        s = helix.breaks[j] + fractions * helix.lengths[j]
        got = np.array([tuple(e.position_at(f)) for f in fractions])
        worst = max(worst, float(np.abs(got - helix.evaluate(s)).max()))
        tangents = np.array([tuple(e.tangent_at(f)) for f in fractions])
        np.testing.assert_allclose(tangents, helix.tangent(s), atol=1e-6)
        assert e.length == pytest.approx(helix.lengths[j], rel=1e-8)
    assert worst < 1e-6
    assert max(angle(a.tangent_at(1), b.tangent_at(0)) for a, b in zip(edges, edges[1:])) < 1e-7


def test_helix_edges_lie_on_their_cylinders():
    helix = helix_spline([0, 4 * np.pi], [0.8], [0.6])  # a = 0.8, pitch 2 pi 0.6
    edges = gb.helix_spline_wire(helix).edges()
    assert len(edges) == 1  # two turns: one edge (a 2D line on the cylinder)
    pts = np.array([tuple(e.position_at(f)) for e in edges for f in np.linspace(0, 1, 50)])
    axis, centre = helix.axes[0], helix.axis_points[0]
    d = pts - centre
    radial = np.linalg.norm(d - np.outer(d @ axis, axis), axis=1)
    np.testing.assert_allclose(radial, helix.radii[0], atol=1e-7)
    assert (d @ axis)[-1] == pytest.approx(2 * helix.pitches[0], rel=1e-7)  # two turns


def wire_against_helix(helix, samples=9):
    """Largest distance of the wire's edges from ``helix.evaluate`` (each edge is a piece of
    ``helix.edges()``), and the wire's length."""
    wire = gb.helix_spline_wire(helix)
    assert wire.is_valid
    pieces = helix.subdivided(edge_turns(helix))
    edges = wire.edges()
    assert len(edges) == len(pieces)
    fractions = np.linspace(0, 1, samples)
    worst = 0.0
    for j, e in enumerate(edges):
        got = np.array([tuple(e.position_at(f)) for f in fractions])
        worst = max(worst, float(np.abs(got - helix.evaluate(pieces.breaks[j] + fractions * pieces.lengths[j])).max()))
    return worst, wire.length


@settings(max_examples=40, deadline=None)
@given(k=st.floats(0.05, 5.0),
       tau=st.one_of(st.sampled_from([0.0, 1e-12, -1e-12, 1e-9, -1e-6]), st.floats(-3.0, 3.0)),
       turns=st.floats(0.1, 60.0))
@example(k=0.5, tau=1e-9, turns=1.0)  # one whole turn rising 2.5e-8: its ends were two vertices OCCT could not tell
@example(k=0.05, tau=-1e-12, turns=8.0)
def test_helix_wire_is_exact_for_any_turn_count_and_torsion(k, tau, turns):
    """BREP length and points of one long segment agree with HelixSpline.evaluate,
    whatever the number of turns and however small the torsion (tau = 0 is a circle
    traversed many times: its length is not taken modulo 2 pi)."""
    w = np.hypot(k, tau)
    length = 2 * np.pi * turns / w
    helix = helix_spline([0, length], [k], [tau])
    worst, wire_length = wire_against_helix(helix)
    assert wire_length == pytest.approx(length, rel=1e-8)
    assert worst < 1e-6 * max(1.0, helix.radii[0])


def test_long_circle_sweep_and_step_keep_the_length(tmp_path):
    from geomspline.formats import write_step
    from geomspline.helix import helix_spline_from_natural

    for tau in (0.0, 1e-12):
        helix = helix_spline_from_natural(1, tau, 20, 1)  # 3.2 turns of the unit circle
        assert gb.helix_spline_wire(helix).length == pytest.approx(20, rel=1e-12)
        solid = gb.sweep_helix_spline(helix, 0.1)
        assert solid.volume == pytest.approx(np.pi * 0.01 * 20, rel=1e-6)
        path = tmp_path / "helix.step"
        write_step(gb.helix_spline_wire(helix), str(path))
        back = bd.import_step(str(path))
        assert sum(e.length for e in back.edges()) == pytest.approx(20, rel=1e-9)


@pytest.mark.parametrize("profile, area", [(0.05, np.pi * 0.05**2), ("rect", 0.08 * 0.04)])
def test_sweep_volume_is_profile_area_times_length(profile, area):
    helix = mixed_helix()
    if profile == "rect":
        profile = bd.Rectangle(0.08, 0.04)
    solid = gb.sweep_helix_spline(helix, profile)
    assert isinstance(solid, bd.Solid) and solid.is_valid
    assert solid.volume == pytest.approx(area * helix.total_length, rel=0.01)


def max_projection_distance(face, xy, f):
    surface = ShapeAnalysis_Surface(BRep_Tool.Surface_s(face.wrapped))
    gaps = []
    for (x, y), z in zip(xy.tolist(), f.tolist()):
        surface.ValueOfUV(gp_Pnt(x, y, z), 1e-10)
        gaps.append(surface.Gap())
    return max(gaps)


@pytest.mark.parametrize("kind, tol", [(ThinPlateSpline, 1e-3), (ShepardInterpolator, 1e-2)])
def test_surface_face_within_tol_of_every_data_point(kind, tol):
    xy = np.random.default_rng(3).random((150, 2))
    f = franke(xy[:, 0], xy[:, 1])
    face = gb.thin_plate_surface(kind(xy, f), (0, 1, 0, 1), shape=(17, 17), tol=tol)
    assert face.is_valid and face.geom_type == bd.GeomType.BSPLINE
    assert max_projection_distance(face, xy, f) <= tol
    assert face.area > 1.0  # the unit square, curved


def test_bad_input_is_a_value_error():
    with pytest.raises(ValueError, match="coincide"):
        gb.BiarcSpline([[0, 0], [0, 0], [1, 1]])
    with pytest.raises(ValueError, match="non-finite"):
        gb.BiarcSpline([[0, 0], [np.nan, 1], [1, 1]])
    with pytest.raises(ValueError, match="tol"):
        gb.ArcApproximation(curve(20, closed=False), -1.0)
    with pytest.raises(ValueError, match="tol"):
        gb.FairedArcSpline(curve(20, closed=False), 0.0)
    tiny = ArcSpline.from_intrinsic((0, 0), 0.0, [0, 1, 0], [1.0, 1e-9, 1.0])
    with pytest.raises(ValueError, match="segment 1"):
        gb.arc_spline_wire(tiny)
    with pytest.raises(ValueError, match="closed"):
        occ.planar_face(occ.arc_spline_wire(biarc_interpolate(curve(20, closed=False))))
    xy = np.random.default_rng(0).random((10, 2))
    tps = ThinPlateSpline(xy, xy[:, 0])
    with pytest.raises(ValueError, match="bounds"):
        gb.thin_plate_surface(tps, (1, 0, 0, 1))
    with pytest.raises(ValueError, match="radius"):
        gb.sweep_helix_spline(mixed_helix(), -1.0)
    with pytest.raises(ValueError, match="self-intersect"):
        gb.sweep_helix_spline(helix_spline([0, 3], [2.0], [0.1]), 1.0)  # profile radius 1 > 1/k


def test_importing_the_adapters_loads_no_cad_package():
    code = ("import sys, geomspline, geomspline.cad, geomspline.cad.occ, geomspline.cad.build123d, "
            "geomspline.formats, geomspline.export; "
            "print(sorted(m for m in ('build123d', 'cadquery', 'OCP', 'ezdxf') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_line_objects_are_module_level_classes_that_pickle_by_reference():
    import pickle

    from geomspline.cad import build123d_objects

    for name in ("BiarcSpline", "FairedArcSpline", "ArcApproximation"):
        cls = getattr(gb, name)
        assert cls is getattr(build123d_objects, name)
        assert cls.__qualname__ == name and "<locals>" not in cls.__qualname__
        assert issubclass(cls, bd.BaseLineObject)
        assert pickle.loads(pickle.dumps(cls)) is cls
        assert "Args:" in cls.__doc__ and "mode (Mode, optional)" in cls.__doc__
    assert {"BiarcSpline", "FairedArcSpline", "ArcApproximation"} <= set(dir(gb))
    wire = gb.BiarcSpline(curve(40, closed=True), closed=True)
    copy = pickle.loads(pickle.dumps(wire))
    assert type(copy) is gb.BiarcSpline
    assert np.allclose(copy.spline.start_points, wire.spline.start_points)
    assert abs(copy.length - wire.length) < 1e-9 * wire.length
