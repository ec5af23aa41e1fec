"""OCP construction shared by the build123d and CadQuery front ends.

Every function returns a raw ``TopoDS`` shape; OCP is imported inside the functions
so that importing this module never loads a CAD kernel.  Bad input raises
``ValueError`` that names the offending segment, never an OCCT exception.
"""

import numpy as np

VERTEX_TOL = 1e-7  # OCCT's Precision::Confusion()
_HELIX_TOL = 1e-9  # tolerance of the 3D curve OCCT builds for a helix on its cylinder


def topods(shape):
    """Return the ``TopoDS_Shape`` inside a build123d / CadQuery object (or itself)."""
    from OCP.TopoDS import TopoDS_Shape

    if hasattr(shape, "val") and callable(shape.val):  # cq.Workplane
        shape = shape.val()
    shape = getattr(shape, "wrapped", shape)
    if not isinstance(shape, TopoDS_Shape) or shape.IsNull():
        raise ValueError(f"expected a shape, got {type(shape).__name__}")
    return shape


def _finite(name, *arrays):
    for a in arrays:
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} has non-finite values")


def _chain(edges_and_vertices, closed):
    """Assemble edges that already share vertices into a wire: linear in the count."""
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Wire

    builder = BRep_Builder()
    wire = TopoDS_Wire()
    builder.MakeWire(wire)
    for edge in edges_and_vertices:
        builder.Add(wire, edge)
    wire.Closed(closed)
    return wire


def _vertices(points):
    from OCP.BRep import BRep_Builder
    from OCP.gp import gp_Pnt
    from OCP.TopoDS import TopoDS_Vertex

    builder = BRep_Builder()
    out = []
    for x, y, z in points.tolist():
        v = TopoDS_Vertex()
        builder.MakeVertex(v, gp_Pnt(x, y, z), VERTEX_TOL)
        out.append(v)
    return out


def _edge(maker, what):
    if not maker.IsDone():
        raise ValueError(f"{what}: OCCT could not build the edge (error {maker.Error()})")
    return maker.Edge()


def _check_joints(ends, starts, what):
    gaps = np.linalg.norm(ends - starts, axis=1)
    bad = np.flatnonzero(gaps > VERTEX_TOL)
    if bad.size:
        j = int(bad[0])
        raise ValueError(f"{what}: segment {j} ends {gaps[j]:.3g} away from the next vertex")


def arc_spline_wire(spline):
    """Exact ``TopoDS_Wire`` (Geom_Line / Geom_Circle edges, plane z = 0) of an ArcSpline."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.Geom import Geom_Circle, Geom_Line
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    p0 = np.asarray(spline.start_points, float)
    t0 = np.asarray(spline.start_tangents, float)
    k = np.asarray(spline.curvatures, float)
    length = np.asarray(spline.lengths, float)
    _finite("arc spline", p0, t0, k, length)
    short = np.flatnonzero(length <= VERTEX_TOL)
    if short.size:
        raise ValueError(
            f"arc spline segment {short[0]} is {length[short[0]]:.3g} long, "
            f"shorter than the CAD tolerance {VERTEX_TOL}"
        )
    m = len(k)
    corners = np.zeros((m + 1, 3))
    corners[:m, :2] = p0
    corners[m, :2] = p0[0] if spline.closed else np.asarray(spline.end_points, float)[-1]
    verts = _vertices(corners[: m + (not spline.closed)])
    if spline.closed:
        verts.append(verts[0])

    # end points of the OCCT curves, checked against the shared vertices
    normal = np.column_stack([-t0[:, 1], t0[:, 0]])
    xdir = -np.sign(k)[:, None] * normal  # from the centre to the start point (arcs)
    ends = p0 + t0 * length[:, None]
    arc = k != 0
    r, turn = 1.0 / np.abs(k[arc]), k[arc] * length[arc]
    c, s = np.cos(turn), np.sin(turn)
    xa = xdir[arc]
    ends[arc] = p0[arc] + r[:, None] * (np.column_stack([c * xa[:, 0] - s * xa[:, 1], s * xa[:, 0] + c * xa[:, 1]]) - xa)
    _check_joints(ends, corners[1:, :2], "arc spline")

    up, down = gp_Dir(0, 0, 1), gp_Dir(0, 0, -1)
    edges = []
    for j, (x, y, tx, tY, kj, lj, xx, xy) in enumerate(
        np.column_stack([p0, t0, k, length, xdir]).tolist()
    ):
        if kj == 0.0:
            curve, p_end = Geom_Line(gp_Pnt(x, y, 0.0), gp_Dir(tx, tY, 0.0)), lj
        else:
            r = 1.0 / abs(kj)
            axis = gp_Ax2(gp_Pnt(x - r * xx, y - r * xy, 0.0), up if kj > 0 else down, gp_Dir(xx, xy, 0.0))
            curve, p_end = Geom_Circle(axis, r), abs(kj) * lj
        maker = BRepBuilderAPI_MakeEdge(curve, verts[j], verts[j + 1], 0.0, p_end)
        edges.append(_edge(maker, f"arc spline segment {j}"))
    return _chain(edges, bool(spline.closed))


def planar_face(wire):
    """Planar ``TopoDS_Face`` bounded by a closed wire."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace

    if not wire.Closed():
        raise ValueError("a face needs a closed spline (closed=True)")
    maker = BRepBuilderAPI_MakeFace(wire, True)
    if not maker.IsDone():
        raise ValueError(f"the closed spline does not bound a planar face (error {maker.Error()})")
    return maker.Face()


def _helix_edge(j, p, t, axis, axis_point, radius, length, v1, v2):
    """One segment of a helix spline: a line, a circle arc or a helix on its cylinder."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.BRepLib import BRepLib
    from OCP.Geom import Geom_Circle, Geom_CylindricalSurface, Geom_Line
    from OCP.Geom2d import Geom2d_Line
    from OCP.gp import gp_Ax2, gp_Ax3, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d

    what = f"helix spline segment {j}"
    if radius == 0.0:
        return _edge(BRepBuilderAPI_MakeEdge(Geom_Line(gp_Pnt(*p), gp_Dir(*t)), v1, v2, 0.0, length), what)
    radial = p - axis_point
    radial -= axis * (radial @ axis)
    xdir = radial / np.linalg.norm(radial)
    ydir = np.cross(axis, xdir)
    du, dv = (t @ ydir) / radius, t @ axis  # turning rate and axial rate per unit length
    centre = gp_Pnt(*(p - radius * xdir))
    if abs(dv) * length <= VERTEX_TOL * 1e-3:  # no axial advance: a circle arc
        frame = gp_Ax2(centre, gp_Dir(*(axis if du > 0 else -axis)), gp_Dir(*xdir))
        return _edge(BRepBuilderAPI_MakeEdge(Geom_Circle(frame, radius), v1, v2, 0.0, abs(du) * length), what)
    surface = Geom_CylindricalSurface(gp_Ax3(centre, gp_Dir(*axis), gp_Dir(*xdir)), radius)
    line = Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(du, dv))
    edge = _edge(BRepBuilderAPI_MakeEdge(line, surface, v1, v2, 0.0, np.hypot(du, dv) * length), what)
    if not BRepLib.BuildCurves3d_s(edge, _HELIX_TOL, MaxSegment=2000):
        raise ValueError(f"{what}: OCCT could not build the 3D curve of the helix")
    return edge


def helix_spline_wire(helix):
    """``TopoDS_Wire`` of exact helical edges (circles for tau = 0, lines for k = 0)."""
    starts = np.asarray(helix.start_points, float)
    frames = np.asarray(helix.frames, float)
    axes = np.asarray(helix.axes, float)
    axis_points = np.asarray(helix.axis_points, float)
    radii = np.asarray(helix.radii, float)
    lengths = np.asarray(helix.lengths, float)
    _finite("helix spline", starts, frames, radii, lengths)
    m = len(lengths)
    corners = np.vstack([starts, np.asarray(helix.evaluate(helix.total_length), float).reshape(1, 3)])
    _check_joints(np.asarray(helix.evaluate(np.asarray(helix.breaks)[1:]), float), corners[1:], "helix spline")
    verts = _vertices(corners)
    edges = [
        _helix_edge(j, starts[j], frames[j, 0], axes[j], axis_points[j], radii[j], lengths[j], verts[j], verts[j + 1])
        for j in range(m)
    ]
    return _chain(edges, False)


def place_profile(profile, origin, frame):
    """Move a profile drawn on the XY plane to ``origin`` with x -> N, y -> B, z -> T."""
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Trsf
    from OCP.TopLoc import TopLoc_Location

    t, n, _ = np.asarray(frame, float)
    trsf = gp_Trsf()
    trsf.SetTransformation(gp_Ax3(gp_Pnt(*origin), gp_Dir(*t), gp_Dir(*n)), gp_Ax3())
    return profile.Moved(TopLoc_Location(trsf))


def sweep_frenet(spine, profile):
    """Solid swept by a planar profile (face or closed wire) along a wire, Frenet frame."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepOffsetAPI import BRepOffsetAPI_MakePipe
    from OCP.GeomFill import GeomFill_Trihedron
    from OCP.TopAbs import TopAbs_WIRE

    if profile.ShapeType() == TopAbs_WIRE:
        from OCP.TopoDS import TopoDS

        profile = planar_face(TopoDS.Wire_s(profile))
    pipe = BRepOffsetAPI_MakePipe(spine, profile, GeomFill_Trihedron.GeomFill_IsFrenet, False)
    pipe.Build()
    if not pipe.IsDone() or not BRepCheck_Analyzer(pipe.Shape()).IsValid():
        raise ValueError("the sweep failed: is the profile larger than the radius of curvature?")
    return pipe.Shape()


def grid_face(x, y, z, tol):
    """``TopoDS_Face`` of a B-spline surface z = F(x, y) approximating a regular grid.

    ``x`` (nx,), ``y`` (ny,) evenly spaced; ``z`` (nx, ny) with z[i, j] = F(x[i], y[j]).
    """
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.GeomAPI import GeomAPI_PointsToBSplineSurface
    from OCP.GeomAbs import GeomAbs_Shape
    from OCP.TColStd import TColStd_Array2OfReal

    nx, ny = z.shape
    values = TColStd_Array2OfReal(1, nx, 1, ny)
    for i, row in enumerate(z.tolist(), 1):
        for j, value in enumerate(row, 1):
            values.SetValue(i, j, value)
    fit = GeomAPI_PointsToBSplineSurface()
    fit.Init(values, x[0], x[1] - x[0], y[0], y[1] - y[0], 3, 8, GeomAbs_Shape.GeomAbs_C2, tol)
    if not fit.IsDone():
        raise ValueError("OCCT could not approximate the sampled surface")
    return BRepBuilderAPI_MakeFace(fit.Surface(), 1e-9).Face()


def interpolator_face(interpolator, bounds, shape, tol, max_nodes=257):
    """Face of a B-spline surface within ``tol`` of ``interpolator`` over ``bounds``.

    Samples an (nx, ny) grid, fits it to tol/2 and checks the fit at the cell centres
    and edge midpoints; the grid is refined (2n - 1 nodes) until the check passes.
    """
    from OCP.BRep import BRep_Tool

    try:
        x0, x1, y0, y1 = (float(b) for b in np.ravel(bounds))
    except (TypeError, ValueError):
        raise ValueError("bounds must be (xmin, xmax, ymin, ymax)") from None
    if not (x0 < x1 and y0 < y1) or not np.all(np.isfinite([x0, x1, y0, y1])):
        raise ValueError(f"bounds must be finite with xmin < xmax and ymin < ymax, got {bounds}")
    nx, ny = (int(s) for s in shape)
    if nx < 4 or ny < 4:
        raise ValueError(f"shape must be at least (4, 4), got {shape}")
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol}")

    def sample(x, y):
        xx, yy = np.meshgrid(x, y, indexing="ij")
        z = np.asarray(interpolator(np.column_stack([xx.ravel(), yy.ravel()])), float)
        if z.shape != (xx.size,) or not np.all(np.isfinite(z)):
            raise ValueError("the interpolator must return finite values of shape (q,)")
        return z.reshape(xx.shape)

    while True:
        x, y = np.linspace(x0, x1, nx), np.linspace(y0, y1, ny)
        face = grid_face(x, y, sample(x, y), tol / 2)
        surface = BRep_Tool.Surface_s(face)
        xm, ym = (x[:-1] + x[1:]) / 2, (y[:-1] + y[1:]) / 2
        worst = 0.0
        for cx, cy in ((xm, ym), (xm, y), (x, ym)):
            z = sample(cx, cy)
            u, v = np.meshgrid(cx, cy, indexing="ij")
            got = [surface.Value(a, b).Z() for a, b in zip(u.ravel().tolist(), v.ravel().tolist())]
            worst = max(worst, float(np.max(np.abs(np.asarray(got) - z.ravel()))))
        if worst <= tol:
            return face
        if max(nx, ny) >= max_nodes:
            raise ValueError(f"surface still {worst:.3g} from the interpolator at a {nx}x{ny} grid (tol {tol})")
        nx, ny = 2 * nx - 1, 2 * ny - 1
