"""Run by ``freecadcmd`` from tests/test_freecad.py: build every GeomSpline feature on a
real document, edit sources, feed bad input, save and reopen; write what it measured
as JSON to $GEOMSPLINE_FC_OUT (the test asserts on it).  Each section records its own
traceback under "errors" so one failure does not hide the others."""

import json
import math
import os
import sys
import traceback

import Draft
import FreeCAD as App
import numpy as np
import Part
import Points
import Sketcher

V = App.Vector
OUT = os.environ["GEOMSPLINE_FC_OUT"]
result = {"modules": "freecad.geomspline" in sys.modules, "errors": {},
          "package": __import__("geomspline").__file__}
ctx = {}
rng = np.random.default_rng(7)


def signature(shape):
    """Geometry fingerprint: curve types, vertex coordinates, length, area."""
    if shape.isNull():
        return {"null": True}
    return {"types": [type(e.Curve).__name__ for e in shape.Edges],
            "faces": [type(f.Surface).__name__ for f in shape.Faces],
            "vertices": [[v.X, v.Y, v.Z] for v in shape.Vertexes],
            "length": shape.Length, "area": shape.Area, "valid": shape.isValid()}


def g1_gaps(shape):
    """Largest tangent jump (radians) between consecutive edges of the shape's wire."""
    wire = shape.Wires[0]
    edges = wire.OrderedEdges
    worst = 0.0
    for a, b in zip(edges, edges[1:] + (edges[:1] if wire.isClosed() else [])):
        ta = a.tangentAt(a.LastParameter) if a.Orientation == "Forward" else -a.tangentAt(a.FirstParameter)
        tb = b.tangentAt(b.FirstParameter) if b.Orientation == "Forward" else -b.tangentAt(b.LastParameter)
        worst = max(worst, ta.getAngle(tb))
    return worst


def max_dist(shape, points):
    return max(shape.distToShape(Part.Vertex(V(*p)))[0] for p in points)


def report(obj):
    return {"state": obj.State, **signature(obj.Shape), "segments": obj.SegmentCount}


def hidden(obj):
    """The feature's parameters hidden in the property editor."""
    return sorted(p[1] for p in obj.Proxy.PROPERTIES if "Hidden" in obj.getEditorMode(p[1]))


def cloud(name, points):
    obj = ctx["doc"].addObject("Points::Feature", name)
    kernel = Points.Points()
    kernel.addPoints([V(*p) for p in points])
    obj.Points = kernel
    return obj


def biarc():
    """BiarcSpline on a constrained sketch in a tilted plane; move a sketch vertex."""
    doc = ctx["doc"] = App.newDocument("GeomSplineTest")
    from freecad.geomspline import make
    ctx["make"] = make
    sk = doc.addObject("Sketcher::SketchObject", "Sketch")
    sk.Placement = App.Placement(V(5, -2, 3), App.Rotation(V(1, 1, 0), 35))
    corners = [(0, 0), (12, 4), (22, 12), (34, 10), (44, 2), (52, 6)]
    for i, (a, b) in enumerate(zip(corners, corners[1:])):
        sk.addGeometry(Part.LineSegment(V(*a, 0), V(*b, 0)))
        if i:
            sk.addConstraint(Sketcher.Constraint("Coincident", i - 1, 2, i, 1))
    doc.recompute()
    obj = ctx["biarc"] = make.make_biarc_spline(sk)
    doc.recompute()
    pts = [[v.X, v.Y, v.Z] for v in sk.Shape.Wires[0].OrderedVertexes]
    result["biarc"] = {**report(obj), "g1": g1_gaps(obj.Shape), "sketch_g1": g1_gaps(sk.Shape),
                       "through": max_dist(obj.Shape, pts), "points": len(pts),
                       "plane": max(abs(sk.Placement.inverse().multVec(v.Point).z) for v in obj.Shape.Vertexes)}
    move = getattr(sk, "movePoint", None) or sk.moveGeometry   # renamed in FreeCAD 1.1
    move(2, 2, V(30, 18, 0))          # the shared end of lines 2 and 3
    doc.recompute()
    moved = sk.Placement.multVec(V(30, 18, 0))
    result["biarc_moved"] = {**report(obj), "through_new": max_dist(obj.Shape, [[moved.x, moved.y, moved.z]])}
    loop = doc.addObject("Sketcher::SketchObject", "ClosedSketch")
    square = [(0, 0), (20, 0), (24, 15), (3, 18)]
    for a, b in zip(square, square[1:] + square[:1]):
        loop.addGeometry(Part.LineSegment(V(*a, 0), V(*b, 0)))
    doc.recompute()
    ring = make.make_biarc_spline(loop, name="ClosedBiarc")
    doc.recompute()
    result["biarc_closed"] = {**report(ring), "closed_property": ring.Closed, "closed": ring.Shape.Wires[0].isClosed(),
                              "g1": g1_gaps(ring.Shape)}


def long_chain():
    """A biarc spline of more segments than Part.Wire joins in good time: still one wire
    of every edge, in order when open, through every point, G1; closed when closed."""
    from freecad.geomspline.shapes import FAST_WIRE
    out = {"fast_wire": FAST_WIRE}
    for closed in (False, True):
        n = FAST_WIRE // 2 + 200
        t = np.linspace(0, (2 if closed else 1.8) * math.pi, n, endpoint=not closed)
        pts = np.column_stack([30 * np.cos(t) + 5 * np.cos(7 * t), 20 * np.sin(t), np.zeros_like(t)])
        src = cloud(f"Chain{closed}", pts)
        obj = ctx["make"].make_biarc_spline(src, closed=closed, name=f"Chain{closed}")
        ctx["doc"].recompute()
        pts = np.array([[p.x, p.y, p.z] for p in src.Points.Points])   # as stored (single precision)
        wire = obj.Shape.Wires[0]
        vertices = np.array([[v.X, v.Y, v.Z] for v in wire.OrderedVertexes])
        first = wire.OrderedVertexes[0].Point
        # every point is a vertex of the wire (nearest vertex; the biarc junctions lie between)
        through = max(float(np.min(np.linalg.norm(vertices - p, axis=1))) for p in pts)
        out[str(closed)] = {"state": obj.State, "wires": len(obj.Shape.Wires), "edges": len(wire.Edges),
                            "segments": obj.SegmentCount, "closed": wire.isClosed(), "g1": g1_gaps(obj.Shape),
                            "through": through, "start": [first.x, first.y, first.z],
                            "points": len(pts)}
        ctx["doc"].removeObject(obj.Name)
    result["long_chain"] = out


def comb():
    """CurvaturePlot of the biarc spline."""
    source = ctx["biarc"]
    obj = ctx["make"].make_curvature_plot(source, samples=10)
    ctx["doc"].recompute()
    radii = [e.Curve.Radius for e in source.Shape.Edges if type(e.Curve).__name__ == "Circle"]
    result["comb"] = {**report(obj), "max_curvature": obj.MaxCurvature, "expected": 1 / min(radii),
                      "edges_source": len(source.Shape.Edges), "shape_type": obj.Shape.ShapeType}


def approx():
    """ArcApproximation of a points cloud; then bad input (tolerance 0) and recovery."""
    doc = ctx["doc"]
    t = np.linspace(0, math.pi / 2, 60)
    ellipse = np.column_stack([40 * np.cos(t), 15 * np.sin(t), np.full_like(t, 3.0)])
    obj = ctx["make"].make_arc_approximation(cloud("Cloud", ellipse), tolerance=0.05)
    doc.recompute()
    result["approx"] = {**report(obj), "g1": g1_gaps(obj.Shape), "through": max_dist(obj.Shape, ellipse),
                        "points": len(ellipse), "z": [v.Z for v in obj.Shape.Vertexes]}
    good = signature(obj.Shape)
    obj.Tolerance = 0.0
    doc.recompute()
    result["bad_tolerance"] = {"state": obj.State, "kept": signature(obj.Shape) == good,
                               "status": obj.getStatusString()}
    obj.Tolerance = 0.05
    doc.recompute()
    result["recovered"] = {"state": obj.State, "same": signature(obj.Shape) == good}


def faired():
    """FairedSpline of a noisy Draft wire."""
    s = np.linspace(0, 50, 26)
    noisy = np.column_stack([s, 8 * np.sin(s / 9) + rng.normal(0, 0.15, s.size), np.zeros_like(s)])
    wire = Draft.make_wire([V(*p) for p in noisy])
    ctx["doc"].recompute()
    obj = ctx["make"].make_faired_spline(wire, tolerance=0.3)
    ctx["doc"].recompute()
    result["faired"] = {**report(obj), "g1": g1_gaps(obj.Shape), "through": max_dist(obj.Shape, noisy),
                        "max_displacement": obj.MaxDisplacement.Value, "tolerance": 0.3}


def choices():
    """"Automatic" / "no limit" as stored choices: the maker's None makes them, a number
    unmakes them and reaches the library; no property documents a magic 0."""
    doc, make = ctx["doc"], ctx["make"]
    from geomspline.fairing import fair_points
    t = np.linspace(0, math.pi / 2, 60)
    ellipse = np.column_stack([40 * np.cos(t), 15 * np.sin(t), np.zeros_like(t)])
    src = cloud("ChoiceCloud", ellipse)
    free = make.make_arc_approximation(src, tolerance=0.05, name="NoLimits")
    capped = make.make_arc_approximation(src, tolerance=0.05, max_radius=80.0, name="Capped")
    s = np.linspace(0, 50, 26)
    wavy = np.column_stack([s, 8 * np.sin(s / 9) + rng.normal(0, 0.15, s.size), np.zeros_like(s)])
    wavy_cloud = cloud("WavyCloud", wavy)
    plain = make.make_faired_spline(wavy_cloud, tolerance=0.3, iterations=3, name="Plain")
    told = make.make_faired_spline(wavy_cloud, tolerance=0.3, noise=0.05, name="Told")
    doc.recompute()
    radii = lambda o: [e.Curve.Radius for e in o.Shape.Edges if type(e.Curve).__name__ == "Circle"]   # noqa: E731
    ref = fair_points(wavy[:, :2], 0.3, iterations=3)
    ref_told, ref_estimated = fair_points(wavy[:, :2], 0.3, noise=0.05), fair_points(wavy[:, :2], 0.3)
    docs = [o.getDocumentationOfProperty(p[1]) for o in (free, plain) for p in o.Proxy.PROPERTIES]
    result["choices"] = {
        "free": [free.MinRadiusNoLimit, free.MaxRadiusNoLimit, free.MinLengthNoLimit],
        "capped": [capped.MaxRadiusNoLimit, capped.MaxRadius.Value], "free_radius": max(radii(free)),
        "capped_radius": max(radii(capped)), "states": [free.State, capped.State, plain.State],
        "plain": [plain.IterationsAutomatic, plain.Iterations],
        "plain_displacement": plain.MaxDisplacement.Value, "ref_displacement": float(ref.displacement.max()),
        "told": [told.NoiseAutomatic, told.Noise.Value, plain.NoiseAutomatic, told.State],
        "told_displacement": [told.MaxDisplacement.Value, float(ref_told.displacement.max()),
                              float(ref_estimated.displacement.max())],
        "modes": {"Iterations": plain.getEditorMode("Iterations"), "MaxRadius": capped.getEditorMode("MaxRadius"),
                  "MinRadius": capped.getEditorMode("MinRadius")},
        "magic_zero": [d for d in docs if "0:" in d or "0 for" in d or "0 lets" in d],
        "panel_fields": type(free.Proxy).editable(free)}
    for o in (free, capped, plain, told):
        doc.removeObject(o.Name)


def bad_points():
    """Too few points and a NaN coordinate: clear errors, nothing built."""
    doc = ctx["doc"]
    out = {}
    for name, pts in (("FewPoints", [(1, 2, 0)]), ("NaNPoints", [(0, 0, 0), (1, float("nan"), 0), (2, 1, 0)])):
        obj = ctx["make"].make_biarc_spline(cloud(name + "Cloud", pts), name=name)
        doc.recompute()
        out[name] = {"state": obj.State, "null": obj.Shape.isNull(), "status": obj.getStatusString()}
        doc.removeObject(obj.Name)
    result["bad_points"] = out


def helix():
    """HelixSpline: constant k, tau against geomspline's own evaluation; expressions."""
    doc = ctx["doc"]
    obj = ctx["make"].make_helix_spline("0.2", "0.05", 60.0, 12)
    doc.recompute()
    from geomspline.helix import helix_spline_from_natural
    ref = helix_spline_from_natural(lambda s: 0.2, lambda s: 0.05, 60.0, 12)
    err = 0.0
    for i, e in enumerate(obj.Shape.Wires[0].OrderedEdges):
        for f in np.linspace(0, 1, 7):
            p = e.valueAt(e.getParameterByLength(f * e.Length))
            err = max(err, float(np.linalg.norm(np.array([p.x, p.y, p.z]) - ref.evaluate(ref.breaks[i] + f * ref.lengths[i]))))
    result["helix"] = {**report(obj), "g1": g1_gaps(obj.Shape), "max_error": err}
    obj.Curvature = "0.15 + 0.05*sin(s/10)"
    doc.recompute()
    result["helix_expr"] = report(obj)
    obj.Torsion = "__import__('os').getcwd()"
    doc.recompute()
    result["helix_unsafe"] = {"state": obj.State, "status": obj.getStatusString()}
    obj.Torsion = "0.05"
    doc.recompute()
    ctx["helix"] = obj


def helix_edges():
    """Long segments through the workbench's wire: the edge plan the OCP adapter builds
    too (HelixSpline.edges), so a 20-turn helix, a circle turning 3 pi and a whole turn
    rising 2.5e-8 keep their length and end point."""
    from freecad.geomspline.shapes import helix_spline_wire
    from geomspline.helix import helix_spline
    out = []
    for k, tau, turns in ((0.5, 0.2, 20.0), (0.5, 0.0, 1.5), (0.5, 1e-9, 1.0)):
        length = 2 * math.pi * turns / math.hypot(k, tau)
        h = helix_spline([0, length], [k], [tau])
        wire = helix_spline_wire(h)
        x = np.array([[p.x, p.y, p.z] for p in wire.discretize(400)])
        d = x - h.axis_points[0]
        d -= np.outer(d @ h.axes[0], h.axes[0])
        out.append({"length_error": abs(wire.Length - length) / length, "valid": wire.isValid(),
                    "off_cylinder": float(np.abs(np.linalg.norm(d, axis=1) - h.radii[0]).max()),
                    "edges": len(wire.Edges), "planned": len(h.edges().length)})
    result["helix_edges"] = out


def helix_let():
    """The command's expressions: s, length and let definitions (geomspline.app.specs.HelixSpec)."""
    doc, obj = ctx["doc"], ctx["helix"]
    from geomspline.helix import natural_helix
    from geomspline.io import HelixSpec
    lets = (("k0", "0.2"), ("b", "0.5*k0"))
    obj.Let = [f"{n} = {t}" for n, t in lets]
    obj.Curvature, obj.Torsion = "k0 + 0.1*s/length", "b*cos(s/length)"
    doc.recompute()
    ref, _ = natural_helix(HelixSpec(obj.Curvature, obj.Torsion, 60.0, 12, let=lets).equations(), 60.0, 12)
    ends = [e.valueAt(e.LastParameter) for e in obj.Shape.Wires[0].OrderedEdges]
    result["helix_let"] = {"state": obj.State, "valid": not obj.Shape.isNull(),
                           "end_gap": max(float(np.linalg.norm(np.array([p.x, p.y, p.z]) - ref.evaluate(b)))
                                          for p, b in zip(ends, ref.breaks[1:])) if ends else None}
    obj.Let = ["k0 0.2"]
    doc.recompute()
    result["helix_bad_let"] = {"state": obj.State, "status": obj.getStatusString()}
    obj.Let = [f"{n} = {t}" for n, t in lets]
    doc.recompute()


def line_rule():
    """Nearly collinear points: arcs whose sagitta is within line_tol are built as lines
    and counted as lines (one rule, the segment table's)."""
    pts = [(0, 0, 0), (10, 0, 0), (20, 1e-6, 0), (30, 0, 0), (40, 2, 0)]
    obj = ctx["make"].make_biarc_spline(cloud("Flat", pts))
    ctx["doc"].recompute()
    kinds = [type(e.Curve).__name__ for e in obj.Shape.Edges]
    result["line_rule"] = {"state": obj.State, "counted": [obj.Lines, obj.Arcs],
                           "built": [kinds.count("Line"), kinds.count("Circle")], "edges": len(kinds)}


def double_helix():
    """DoubleHelix between the end of one parametric line and the start of another."""
    doc = ctx["doc"]
    l1 = doc.addObject("Part::Line", "Line1")
    l1.X1, l1.Y1, l1.Z1, l1.X2, l1.Y2, l1.Z2 = 0, 0, 0, 10, 0, 0
    l2 = doc.addObject("Part::Line", "Line2")
    l2.X1, l2.Y1, l2.Z1, l2.X2, l2.Y2, l2.Z2 = 20, 10, 5, 20, 20, 5
    doc.recompute()
    obj = ctx["make"].make_double_helix((l1, "Edge1"), (l2, "Edge1"))
    doc.recompute()

    def ends():
        edges = obj.Shape.Wires[0].OrderedEdges
        a, b = edges[0], edges[-1]
        return {"start": list(a.valueAt(a.FirstParameter)), "end": list(b.valueAt(b.LastParameter)),
                "start_tangent": list(a.tangentAt(a.FirstParameter).normalize()),
                "end_tangent": list(b.tangentAt(b.LastParameter).normalize())}
    result["double_helix"] = {**report(obj), "g1": g1_gaps(obj.Shape), **ends()}
    l2.Z1 = l2.Z2 = 9
    doc.recompute()
    result["double_helix_moved"] = {**report(obj), **ends()}


def spring():
    """CompressionSpring: one valid solid ground flat at 0 and L0 of outside diameter D + d,
    the library's numbers; a variable pitch; a STEP round trip; bad input."""
    doc, make = ctx["doc"], ctx["make"]
    obj = make.make_compression_spring(20.0, 2.0, 50.0, 6.0)
    doc.recompute()
    shape = obj.Shape
    flats = sorted(round(f.CenterOfMass.z, 9) for f in shape.Faces
                   if type(f.Surface).__name__ == "Plane" and abs(f.normalAt(0, 0).z) > 1 - 1e-12)
    def gap(radius):      # from the solid to a cylinder face about the axis
        face = next(f for f in Part.makeCylinder(radius, 80, V(0, 0, -10)).Faces if type(f.Surface).__name__ == "Cylinder")
        return shape.distToShape(face)[0]
    from geomspline.springs import compression_spring
    ref = compression_spring(20.0, 2.0, 50.0, 6.0)
    path = os.path.join(os.path.dirname(OUT), "spring.step")
    shape.exportStep(path)
    back = Part.read(path)
    result["spring"] = {
        "state": obj.State, "valid": shape.isValid(), "solids": len(shape.Solids), "flats": flats,
        "z": [min(v.Z for v in shape.Vertexes), max(v.Z for v in shape.Vertexes)], "gaps": [gap(12.0), gap(8.0)],
        "rate": obj.Rate, "ref_rate": ref.rate, "solid_height": obj.SolidHeight.Value, "ref_solid": ref.solid_height,
        "wire_length": obj.WireLength.Value, "ref_wire": ref.wire_length, "segments": obj.HelixSegments,
        "ref_segments": len(ref.centerline), "volume": shape.Volume, "summary": obj.Proxy.summary(obj),
        "step": {"solids": len(back.Solids), "valid": back.isValid(), "volume": back.Volume,
                 "faces": [len(back.Faces), len(shape.Faces)],
                 "gap": max(back.distToShape(Part.Vertex(v.Point))[0] for v in shape.Vertexes)},
        "hidden": hidden(obj), "warning": obj.Warning}
    obj.Pitch = "0:1, 0.5:2, 1:1"
    obj.FreeLength = 70.0
    doc.recompute()
    var = compression_spring(20.0, 2.0, 70.0, 6.0, pitch=[(0, 1), (0.5, 2), (1, 1)])
    # the solid's sections by the half plane x = 0, y > 0: one per turn, at the designed heights
    section = obj.Shape.common(Part.makeBox(0.01, 30, 80, V(-0.005, 0, -5)))
    heights = sorted(s.CenterOfMass.z for s in section.Solids)
    turns = np.arange(len(heights)) + 0.25     # y > 0 on the x = 0 plane: a quarter turn from the tip
    result["spring_variable"] = {"state": obj.State, "valid": obj.Shape.isValid(), "heights": heights,
                                 "design": [float(z) for z in var.height(turns)], "min": obj.MinPitch.Value,
                                 "max": obj.MaxPitch.Value, "ref": list(var.active_pitch)}
    obj.FreeLength, obj.Pitch = 17.0, ""
    doc.recompute()
    result["spring_touching"] = {"state": obj.State, "warning": obj.Warning, "summary": obj.Proxy.summary(obj)}
    obj.FreeLength = 10.0
    doc.recompute()
    result["spring_bad"] = {"state": obj.State, "status": obj.getStatusString(), "valid": obj.Shape.isValid()}
    obj.FreeLength, obj.Pitch, obj.Ends = 50.0, "", "open"
    doc.recompute()
    result["spring_open"] = {"state": obj.State, "hidden": hidden(obj), "solids": len(obj.Shape.Solids),
                             "flats": sum(type(f.Surface).__name__ == "Plane" and abs(f.normalAt(0, 0).z) > 1 - 1e-9
                                          for f in obj.Shape.Faces)}
    obj.Ends, obj.Handedness = "closed_ground", "left"
    doc.recompute()
    mirror = obj.Shape.mirror(V(0, 0, 0), V(0, 1, 0))   # the right-handed spring again
    result["spring_left"] = {"state": obj.State, "valid": obj.Shape.isValid(), "volume": obj.Shape.Volume,
                             "z": [min(v.Z for v in obj.Shape.Vertexes), max(v.Z for v in obj.Shape.Vertexes)],
                             "mirror_gap": max(mirror.distToShape(Part.Vertex(v.Point))[0] for v in shape.Vertexes)}
    obj.Handedness = "right"
    doc.recompute()


def surface():
    """ScatteredSurface (thin plate and Shepard) from a points cloud; which properties show."""
    doc = ctx["doc"]
    xy = rng.uniform(0, 30, (80, 2))
    height = 2 * np.sin(xy[:, 0] / 8) + 0.05 * xy[:, 1] ** 1.5
    terrain = cloud("Terrain", np.column_stack([xy, height]))
    out = {}
    for method, tol in (("ThinPlate", 1e-3), ("Shepard", 0.05)):   # Shepard's flat spots need more poles
        obj = ctx["make"].make_scattered_surface(terrain, method=method, tolerance=tol, name=method)
        doc.recompute()
        out[method] = {**report(obj), "z_range": float(np.ptp(height)), "points": obj.PointCount,
                       "tol": obj.SurfaceTolerance.Value, "data_deviation": obj.DataDeviation.Value,
                       "poles": obj.Poles, "max_data_distance": max_dist(obj.Shape, np.column_stack([xy, height])),
                       "hidden": hidden(obj)}
    obj.Method = "ThinPlate"
    out["switched"] = hidden(obj)
    obj.Method = "Shepard"
    result["surface"] = out


def no_scipy():
    """A FreeCAD Python without scipy: one line saying what to install."""
    doc = ctx["doc"]
    saved = {k: v for k, v in sys.modules.items() if k.split(".")[0] == "scipy" or k.startswith("geomspline.")}

    class Block:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] == "scipy":
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)

    for k in saved:
        del sys.modules[k]
    sys.meta_path.insert(0, Block())
    try:
        obj = ctx["make"].make_biarc_spline(cloud("NoScipyCloud", [(0, 0, 0), (5, 2, 0), (9, 1, 0)]),
                                                name="NoScipy")
        doc.recompute()
        result["no_scipy"] = {"state": obj.State, "status": obj.getStatusString()}
        doc.removeObject(obj.Name)
    finally:
        sys.meta_path = [f for f in sys.meta_path if not isinstance(f, Block)]
        sys.modules.update(saved)


def legacy():
    """A document saved by geomspline 0.1 (module geomspline_fc, GridX/GridY, no MinLength)."""
    import shutil
    path = os.path.join(os.path.dirname(OUT), "legacy.FCStd")
    shutil.copy(os.path.join(os.path.dirname(os.path.abspath(__file__)), "geomspline-0.1.FCStd"), path)
    doc = App.openDocument(path)
    objs = {o.Name: o for o in doc.Objects if o.TypeId == "Part::FeaturePython"}
    surface = objs["ScatteredSurface"]
    faired, approx = objs["FairedSpline"], objs["ArcApproximation"]
    # 0.1 stored Iterations 0 (automatic), MinRadius 0 (no limit), MaxRadius 500, Radius 0
    out_choices = {"iterations": [faired.IterationsAutomatic, faired.Iterations], "noise": faired.NoiseAutomatic,
                   "approx": [approx.MinRadiusNoLimit, approx.MaxRadiusNoLimit, approx.MaxRadius.Value,
                              approx.MinLengthNoLimit],
                   "radius": [surface.RadiusNoLimit, surface.Radius.Value]}
    out = {"choices": out_choices, "proxies": {n: f"{type(o.Proxy).__module__}.{type(o.Proxy).__name__}" for n, o in objs.items()},
           "grid": surface.Grid, "old_grid": "GridX" in surface.PropertiesList,
           "hidden": hidden(surface),
           "min_length": "MinLength" in objs["ArcApproximation"].PropertiesList,
           "graded": "Graded" in objs["HelixSpline"].PropertiesList,
           "fixed_ends": objs["FairedSpline"].FixedEnds}
    for o in objs.values():
        o.touch()
    doc.recompute()
    out["states"] = {n: o.State for n, o in objs.items()}
    out["valid"] = {n: (not o.Shape.isNull()) and o.Shape.isValid() for n, o in objs.items()}
    # the same result as the library's None for the migrated choices
    from geomspline.approximate import approximate_arcs
    from geomspline.fairing import fair_points
    from freecad.geomspline import sources
    from freecad.geomspline.objects.planar import planar_points
    xy, _ = planar_points(faired)
    ref = fair_points(xy, faired.Tolerance.Value, iterations=None, mu=faired.Mu, lam=faired.Lambda,
                      closed=faired.Closed, fixed=(0, len(xy) - 1) if faired.FixedEnds and not faired.Closed else ())
    out["faired_same"] = abs(faired.MaxDisplacement.Value - float(ref.displacement.max())) <= 1e-12 \
        and faired.InflectionsAfter == ref.inflections_after
    xy, _ = planar_points(approx)
    spline = approximate_arcs(xy, approx.Tolerance.Value, closed=approx.Closed, min_radius=None, max_radius=500.0,
                              min_length=None, reference=approx.Reference, corner_angle=approx.CornerAngle.Value)
    out["approx_same"] = [len(approx.Shape.Edges), len(spline.lengths), approx.Deviation.Value,
                          float(spline.max_deviation)]
    pts, _ = sources.source_points(surface.Source)
    out["surface_points"] = len(pts)
    App.closeDocument(doc.Name)
    result["legacy"] = out


def reopen():
    """Save as .FCStd, reopen, recompute every feature: same shapes."""
    doc = ctx["doc"]
    names = [o.Name for o in doc.Objects if o.TypeId == "Part::FeaturePython"
             and type(o.Proxy).__module__.startswith("freecad.geomspline")]   # not Draft's wire
    before = {n: signature(doc.getObject(n).Shape) for n in names}
    path = os.path.join(os.path.dirname(OUT), "geomspline_test.FCStd")
    doc.saveAs(path)
    App.closeDocument(doc.Name)
    doc = App.openDocument(path)
    restored = {n: signature(doc.getObject(n).Shape) for n in names}
    for n in names:
        doc.getObject(n).touch()
    doc.recompute()
    result["reopen"] = {"names": names, "before": before, "restored": restored,
                        "after": {n: signature(doc.getObject(n).Shape) for n in names},
                        "proxies": {n: type(doc.getObject(n).Proxy).__name__ for n in names},
                        "states": {n: doc.getObject(n).State for n in names}}


def presplit():
    """A document saved with one of each feature by the code before ``objects`` was split
    from the GUI (proxies in ``freecad.geomspline.features``): the shapes it stored, and
    the same after a recompute by this code."""
    import shutil
    path = os.path.join(os.path.dirname(OUT), "presplit.FCStd")
    shutil.copy(os.path.join(os.path.dirname(os.path.abspath(__file__)), "presplit.FCStd"), path)
    doc = App.openDocument(path)
    objs = {o.Name: o for o in doc.Objects if o.TypeId == "Part::FeaturePython"}
    out = {"proxies": {n: f"{type(o.Proxy).__module__}.{type(o.Proxy).__name__}" for n, o in objs.items()},
           "stored": {n: signature(o.Shape) for n, o in objs.items()}}
    arcs = [n for n, o in objs.items() if type(o.Proxy).__name__ == "ArcApproximation"]
    stored = {n: objs[n].Shape.copy() for n in arcs}
    for o in objs.values():
        o.touch()
    doc.recompute()
    out["states"] = {n: o.State for n, o in objs.items()}
    out["after"] = {n: signature(o.Shape) for n, o in objs.items()}
    out["apart"] = {n: hausdorff(stored[n], objs[n].Shape) for n in arcs}  # (the arc chain may move within tol)
    out["tolerance"] = {n: float(getattr(objs[n].Tolerance, "Value", objs[n].Tolerance)) for n in arcs}
    App.closeDocument(doc.Name)
    result["presplit"] = out


def hausdorff(a, b, samples=100):
    """Largest distance from points along each shape's edges to the other shape."""
    def far(x, y):
        pts = [p for e in x.Edges for p in e.discretize(Number=max(2, samples // len(x.Edges)))]
        return max(y.distToShape(Part.Vertex(p))[0] for p in pts)
    return max(far(a, b), far(b, a))


for section in (biarc, long_chain, comb, approx, faired, choices, bad_points, helix, helix_edges, helix_let, line_rule, double_helix, spring,
                surface, no_scipy, reopen,
                legacy, presplit):
    try:
        section()
    except Exception:
        result["errors"][section.__name__] = traceback.format_exc()
with open(OUT, "w") as f:
    json.dump(result, f)
