"""CadQuery plugin: the Workplane methods build the same BREP as the build123d helpers."""

import numpy as np
import pytest

cq = pytest.importorskip("cadquery")

import geomspline.cad.cadquery  # noqa: E402,F401  (registers the Workplane methods)
from OCP.BRep import BRep_Tool  # noqa: E402
from OCP.BRepAdaptor import BRepAdaptor_Curve  # noqa: E402
from OCP.GCPnts import GCPnts_AbscissaPoint  # noqa: E402
from OCP.TopAbs import TopAbs_EDGE  # noqa: E402
from OCP.TopExp import TopExp  # noqa: E402
from OCP.TopoDS import TopoDS  # noqa: E402

from geomspline import ArcSpline  # noqa: E402
from geomspline.approximate import approximate_arcs  # noqa: E402
from geomspline.biarc import biarc_interpolate  # noqa: E402
from geomspline.cad import occ  # noqa: E402
from geomspline.fairing import fair_points  # noqa: E402
from geomspline.helix import helix_spline  # noqa: E402
from geomspline.scattered import ThinPlateSpline, franke  # noqa: E402

pytestmark = pytest.mark.extras  # needs cadquery


def curve(n, *, closed, noise=0.01):
    t = np.linspace(0, 2 * np.pi if closed else 1.6 * np.pi, n, endpoint=not closed)
    r = 3 + 0.6 * np.cos(3 * t) + 0.3 * np.sin(5 * t + 0.4)
    p = np.column_stack([r * np.cos(t), 0.7 * r * np.sin(t)])
    return p + noise * np.random.default_rng(1).standard_normal(p.shape)


def pnt(p):
    return [p.X(), p.Y(), p.Z()]


def signature(shape):
    """(curve type, first vertex, last vertex, length) of each edge of a TopoDS shape."""
    out = []
    for edge in map(TopoDS.Edge_s, occ._subshapes(occ.topods(shape), TopAbs_EDGE)):
        curve_ = BRepAdaptor_Curve(edge)
        out.append((curve_.GetType(), pnt(BRep_Tool.Pnt_s(TopExp.FirstVertex_s(edge, True))),
                    pnt(BRep_Tool.Pnt_s(TopExp.LastVertex_s(edge, True))), GCPnts_AbscissaPoint.Length_s(curve_)))
    return out


def assert_same(a, b):
    sa, sb = signature(a), signature(b)
    assert len(sa) == len(sb) > 0
    for (ta, pa, qa, la), (tb, pb, qb, lb) in zip(sa, sb):
        assert ta == tb
        np.testing.assert_allclose(pa + qa, pb + qb, atol=1e-12)
        assert la == pytest.approx(lb, rel=1e-12)


def test_methods_are_registered_and_return_new_workplanes():
    for name in ("biarcSpline", "fairedSpline", "arcApproximation", "helixSpline", "compressionSpring",
                 "thinPlateSurface"):
        assert callable(getattr(cq.Workplane, name))
    wp = cq.Workplane("XY")
    out = wp.biarcSpline(curve(30, closed=False))
    assert out is not wp and out.parent is wp
    assert isinstance(out.val(), cq.Wire) and out.val().isValid()


def test_arc_splines_equal_the_build123d_shapes():
    gb = pytest.importorskip("geomspline.cad.build123d")
    pytest.importorskip("build123d")
    points = curve(150, closed=True)
    assert_same(cq.Workplane("XY").biarcSpline(points, closed=True).val(), gb.BiarcSpline(points, closed=True))
    smooth = curve(240, closed=True, noise=0.0)
    assert_same(cq.Workplane("XY").arcApproximation(smooth, 0.01, closed=True).val(),
                gb.ArcApproximation(smooth, 0.01, closed=True))
    assert_same(cq.Workplane("XY").fairedSpline(points, 0.02, closed=True, iterations=10).val(),
                gb.FairedArcSpline(points, 0.02, closed=True, iterations=10))
    helix = helix_spline([0, 2, 3, 5], [0.5, 0.0, 0.6], [0.3, 0.1, 0.0], origin=(1, 0, 2))
    assert_same(cq.Workplane("XY").helixSpline(helix).val(), gb.helix_spline_wire(helix))


def test_arc_spline_wires_are_exact_and_match_the_geometry():
    points = curve(200, closed=False)
    spline = biarc_interpolate(points)
    wire = cq.Workplane("XY").biarcSpline(points).val()
    assert_same(wire, occ.arc_spline_wire(spline))
    assert {e.geomType() for e in wire.Edges()} <= {"LINE", "CIRCLE"}
    assert wire.Length() == pytest.approx(spline.total_length, rel=1e-9)
    smooth = curve(200, closed=False, noise=0.0)
    approx = cq.Workplane("XY").arcApproximation(smooth, 0.01).val()
    assert_same(approx, occ.arc_spline_wire(approximate_arcs(smooth, 0.01)))
    faired = cq.Workplane("XY").fairedSpline(points, 0.01, iterations=10).val()
    assert_same(faired, occ.arc_spline_wire(fair_points(points, 0.01, iterations=10).spline))


def exact_area(spline):
    """Area of a closed arc spline: shoelace over the chords plus circular segments."""
    p, q = spline.start_points, spline.end_points
    phi = np.abs(spline.sweep_angles)
    segments = np.where(phi > 0, 0.5 * np.sign(spline.curvatures) * (phi - np.sin(phi))
                        / np.where(phi > 0, spline.curvatures, 1.0) ** 2, 0.0)
    return abs(0.5 * np.sum(p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]) + segments.sum())


def test_closed_spline_is_pending_and_extrudes_to_the_exact_volume():
    points = curve(120, closed=True)
    spline = biarc_interpolate(points, closed=True)
    solid = cq.Workplane("XY").biarcSpline(points, closed=True).extrude(2.0).val()
    assert solid.isValid()
    assert solid.Volume() == pytest.approx(2.0 * exact_area(spline), rel=1e-9)
    r, a = 0.5, 3.0  # a slot of lines and half circles
    slot = ArcSpline.from_intrinsic((0, 0), 0.0, [0, 1 / r, 0, 1 / r], [a, np.pi * r, a, np.pi * r], closed=True)
    face = cq.Face(occ.planar_face(occ.arc_spline_wire(slot)))
    assert face.Area() == pytest.approx(2 * r * a + np.pi * r * r, rel=1e-12) == exact_area(slot)


def test_workplane_coordinates_are_honoured():
    points = curve(40, closed=False)
    wire = cq.Workplane("XZ", origin=(0, 5, 0)).biarcSpline(points).val()
    got = np.array(sorted(pnt(BRep_Tool.Pnt_s(v.wrapped)) for v in wire.Vertices()))
    local = biarc_interpolate(points)
    corners = np.vstack([local.start_points, local.end_points[-1:]])
    want = np.array(sorted(zip(corners[:, 0], np.full(len(corners), 5.0), corners[:, 1])))  # XZ: y -> z
    np.testing.assert_allclose(got, want, atol=1e-9)


def test_thin_plate_surface_face():
    xy = np.random.default_rng(5).random((100, 2))
    f = franke(xy[:, 0], xy[:, 1])
    tps = ThinPlateSpline(xy, f)
    face = cq.Workplane("XY").thinPlateSurface(tps, (0, 1, 0, 1), shape=(17, 17), tol=1e-3).val()
    assert isinstance(face, cq.Face) and face.isValid()
    reference = cq.Face(occ.interpolator_face(tps, (0, 1, 0, 1), (17, 17), 1e-3))
    surface, ref_surface = BRep_Tool.Surface_s(face.wrapped), BRep_Tool.Surface_s(reference.wrapped)
    for u, v in np.random.default_rng(6).random((20, 2)).tolist():
        assert pnt(surface.Value(u, v)) == pytest.approx(pnt(ref_surface.Value(u, v)), abs=1e-12)
        assert surface.Value(u, v).Z() == pytest.approx(float(tps(np.array([[u, v]]))[0]), abs=1e-3)


def volume(solid):
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid.wrapped, props, 1e-9)
    return props.Mass()


def test_compression_spring_on_a_plate_and_at_points():
    D, d, L0 = 20.0, 2.0, 30.0
    alone = cq.Workplane("XY").compressionSpring(D, d, L0, 4, tol=1e-6, combine=False).val()
    assert isinstance(alone, cq.Solid) and alone.isValid()
    spring = alone.spring
    flats = sorted(round(f.Center().z, 9) for f in alone.Faces()
                   if f.geomType() == "PLANE" and abs(f.normalAt().z) > 1 - 1e-12)
    assert flats == [0.0, L0]  # ground at both ends
    box = alone.BoundingBox()
    assert box.xlen == pytest.approx(D + d, abs=1e-3) and box.ylen == pytest.approx(D + d, abs=1e-3)
    # the wire's volume less the ground-off ends (below half a wire turn each)
    wire_volume = np.pi * d * d / 4 * spring.wire_length
    assert wire_volume - np.pi * D * np.pi * d * d / 4 < alone.Volume() < wire_volume
    # on top of a plate: one solid, the volumes add (the ground end sits on the plate)
    plate = cq.Workplane("XY").box(40, 40, 5, centered=(True, True, False))
    fused = plate.faces(">Z").workplane().compressionSpring(D, d, L0, 4, tol=1e-6)
    assert len(fused.solids().vals()) == 1 and fused.val().isValid()
    # (OCCT's default volume integration is good to ~1e-3 on the swept faces: integrated to 1e-9)
    assert volume(fused.val()) == pytest.approx(40 * 40 * 5 + volume(alone), rel=1e-7)
    tops = [f.Center().z for f in fused.val().Faces() if f.geomType() == "PLANE" and abs(f.normalAt().z) > 1 - 1e-12]
    assert max(tops) == pytest.approx(5 + L0, abs=1e-9)  # (OCCT's boxes of the pipe faces are loose in z)
    # one spring at each point on the stack, in workplane coordinates
    two = cq.Workplane("XZ").pushPoints([(0, 0), (50, 0)]).compressionSpring(D, d, L0, 4, tol=1e-6, combine=False)
    assert [s.spring.rate for s in two.vals()] == [spring.rate] * 2
    centres = sorted(round(s.Center().x, 6) for s in two.vals())
    assert centres[1] - centres[0] == pytest.approx(50.0, abs=1e-6)
    for s in two.vals():  # XZ: the normal is -y
        assert min(v.Y for v in s.Vertices()) == pytest.approx(-L0, abs=1e-7)


def test_bad_input_is_a_value_error():
    with pytest.raises(ValueError, match="coincide"):
        cq.Workplane("XY").biarcSpline([[0, 0], [1, 0], [1, 0]])
    with pytest.raises(ValueError, match="solid height"):
        cq.Workplane("XY").compressionSpring(20.0, 2.0, 10.0, 6)
    with pytest.raises(ValueError, match="tol"):
        cq.Workplane("XY").arcApproximation(curve(10, closed=False), 0.0)
    with pytest.raises(ValueError, match="shape"):
        xy = np.random.default_rng(0).random((10, 2))
        cq.Workplane("XY").thinPlateSurface(ThinPlateSpline(xy, xy[:, 1]), (0, 1, 0, 1), shape=(2, 2))
