"""OCP construction shared by the build123d and CadQuery front ends.

Every function returns a raw ``TopoDS`` shape; OCP is imported inside the functions
so that importing this module never loads a CAD kernel.  Bad input raises
``ValueError`` that names the offending segment, never an OCCT exception.
"""

import numpy as np

from ..core.edgeplan import CIRCLE, HELIX, LINE, VERTEX_TOL, check_joints
from ..core.validation import shown
_HELIX_TOL = 1e-9  # tolerance of the 3D curve OCCT builds for a helix on its cylinder


def topods(shape):
    """Return the ``TopoDS_Shape`` inside a build123d / CadQuery object (or itself).

    Raises
    ------
    ValueError
        For anything else, or a null shape.
    """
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


def _vertices(points):
    """Vertices at ``points`` (n, 3), to be shared by the edges that meet there."""
    from OCP.BRep import BRep_Builder
    from OCP.gp import gp_Pnt
    from OCP.TopoDS import TopoDS_Vertex

    make_vertex = BRep_Builder().MakeVertex
    point = gp_Pnt()  # reused: OCCT copies it
    out = []
    for x, y, z in points.tolist():
        point.SetCoord(x, y, z)
        v = TopoDS_Vertex()
        make_vertex(v, point, VERTEX_TOL)
        out.append(v)
    return out


def _wire(edges, closed):
    """Wire of edges that already share their vertices: linear in the edge count."""
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Wire

    builder = BRep_Builder()
    wire = TopoDS_Wire()
    builder.MakeWire(wire)
    add = builder.Add
    for edge in edges:
        add(wire, edge)
    wire.Closed(closed)
    return wire


def _edge(maker, what):
    if not maker.IsDone():
        raise ValueError(f"{what}: OCCT could not build the edge (error {maker.Error()})")
    return maker.Edge()


def arc_spline_wire(spline, z=0.0, *, line_tol=None):
    """Exact ``TopoDS_Wire`` (Geom_Line / Geom_Circle edges, plane z) of an ArcSpline:
    one edge per row of ``spline.segments(line_tol=line_tol, max_sweep=None)``, so an arc
    is a line here exactly when it is one in every file the exports write.

    Parameters
    ----------
    spline : ArcSpline
    z : float
        Height of the plane.
    line_tol : float, optional, keyword-only
        As for :meth:`geomspline.ArcSpline.segments`.

    Returns
    -------
    OCP.TopoDS.TopoDS_Wire

    Raises
    ------
    ValueError
        For non-finite data or a segment shorter than ``VERTEX_TOL``.

    Examples
    --------
    >>> from geomspline import biarc_interpolate
    >>> wire = arc_spline_wire(biarc_interpolate([[0, 0], [10, 5], [20, 0]]))
    >>> type(wire).__name__
    'TopoDS_Wire'
    """
    from OCP.BRep import BRep_Builder
    from OCP.Geom import Geom_Circle, Geom_Line
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    from OCP.TopoDS import TopoDS_Edge, TopoDS_Wire

    _finite("arc spline", spline.start_points, spline.start_tangents, spline.curvatures, spline.lengths, z)
    length = np.asarray(spline.lengths, float)
    short = np.flatnonzero(length <= VERTEX_TOL)
    if short.size:
        raise ValueError(
            f"arc spline segment {short[0]} is {length[short[0]]:.3g} long, "
            f"shorter than the CAD tolerance {VERTEX_TOL}"
        )
    table = spline.segments(line_tol=line_tol, max_sweep=None)
    m, closed = len(table), table.closed
    corners = np.full((m + 1, 3), float(z))
    corners[:m, :2] = table.start
    corners[m, :2] = table.end[-1]

    # Arcs: a circle with axis +z (CCW) or -z (CW) and x axis (1, 0, 0), so that the
    # parameter is the polar angle (negated for CW).  Lines run from vertex to vertex,
    # parametrised by length.
    arc = table.is_arc
    sign = np.where(table.sweep < 0, -1.0, 1.0)
    chord = table.end - table.start
    span = np.linalg.norm(chord, axis=1)
    direction = np.divide(chord, span[:, None], out=np.zeros_like(chord), where=span[:, None] > 0)
    first = np.where(arc, np.mod(sign * np.nan_to_num(table.start_angle), 2 * np.pi), 0.0)
    last = np.where(arc, first + np.abs(table.sweep), span)
    radius = np.where(arc, table.radius, 0.0)
    centre = np.where(arc[:, None], table.centre, table.start)
    ends = np.where(arc[:, None], centre + radius[:, None] * np.column_stack([np.cos(last), sign * np.sin(last)]),
                    table.end)
    check_joints(ends, table.end, "arc spline")

    verts = _vertices(corners[: m + (not closed)])
    if closed:
        verts.append(verts[0])
    builder = BRep_Builder()
    make_edge, add, set_range = builder.MakeEdge, builder.Add, builder.Range
    wire = TopoDS_Wire()
    builder.MakeWire(wire)
    # gp objects are reused and updated in place (OCCT copies them into each curve), and
    # no Python list of edges is kept: wrapper objects dominate the cost here
    point, tangent = gp_Pnt(), gp_Dir()
    axes = {1.0: gp_Ax2(point, gp_Dir(0, 0, 1), gp_Dir(1, 0, 0)), -1.0: gp_Ax2(point, gp_Dir(0, 0, -1), gp_Dir(1, 0, 0))}
    kind = np.where(arc, sign, 0.0)
    rows = np.column_stack([kind, centre, np.where(arc[:, None], radius[:, None], direction), first, last]).tolist()
    for (sj, x, y, u, w, a, b), v0, v1 in zip(rows, verts, verts[1:]):
        point.SetCoord(x, y, z)
        if sj:
            axis = axes[sj]
            axis.SetLocation(point)
            curve = Geom_Circle(axis, u)
        else:
            tangent.SetCoord(u, w, 0.0)
            curve = Geom_Line(point, tangent)
        edge = TopoDS_Edge()
        make_edge(edge, curve, VERTEX_TOL)
        add(edge, v0)
        add(edge, v1.Reversed())
        set_range(edge, a, b)
        add(wire, edge)
    wire.Closed(closed)
    return wire


def planar_face(wire):
    """Planar ``TopoDS_Face`` bounded by a closed wire.

    Raises
    ------
    ValueError
        For an open wire.
    """
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace

    if not wire.Closed():
        raise ValueError("a face needs a closed spline (closed=True)")
    maker = BRepBuilderAPI_MakeFace(wire, True)
    if not maker.IsDone():
        raise ValueError(f"the closed spline does not bound a planar face (error {maker.Error()})")
    return maker.Face()


def helix_spline_wire(helix):
    """``TopoDS_Wire`` of a HelixSpline: helices as 2D lines on their cylinders (3D curve
    built by OCCT to 1e-9), circles for tau = 0, lines for k = 0.

    The edges are ``geomspline.core.edgeplan.helix_edges``: a segment that turns more than
    ``edgeplan.edge_turns`` is cut into equal pieces first, so the wire is exact for any
    length and turn count.

    Parameters
    ----------
    helix : HelixSpline

    Returns
    -------
    OCP.TopoDS.TopoDS_Wire
    """
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.BRepLib import BRepLib
    from OCP.Geom import Geom_Circle, Geom_CylindricalSurface, Geom_Line
    from OCP.Geom2d import Geom2d_Line
    from OCP.gp import gp_Ax2, gp_Ax3, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d

    kind, centre, axis, xdir, radius, du, dv, lengths, corners = helix.edges()
    verts = _vertices(corners)
    edges = []
    for j in range(len(lengths)):
        what = f"helix spline segment {j}"
        v0, v1, length = verts[j], verts[j + 1], lengths[j]
        if kind[j] == LINE:
            chord = corners[j + 1] - corners[j]
            span = float(np.linalg.norm(chord))
            maker = BRepBuilderAPI_MakeEdge(Geom_Line(gp_Pnt(*corners[j]), gp_Dir(*chord)), v0, v1, 0.0, span)
        elif kind[j] == CIRCLE:
            sense = axis[j] if du[j] > 0 else -axis[j]
            frame = gp_Ax2(gp_Pnt(*centre[j]), gp_Dir(*sense), gp_Dir(*xdir[j]))
            maker = BRepBuilderAPI_MakeEdge(Geom_Circle(frame, radius[j]), v0, v1, 0.0, abs(du[j]) * length)
        else:
            surface = Geom_CylindricalSurface(gp_Ax3(gp_Pnt(*centre[j]), gp_Dir(*axis[j]), gp_Dir(*xdir[j])), radius[j])
            line = Geom2d_Line(gp_Pnt2d(0.0, 0.0), gp_Dir2d(du[j], dv[j]))
            maker = BRepBuilderAPI_MakeEdge(line, surface, v0, v1, 0.0, np.hypot(du[j], dv[j]) * length)
        edge = _edge(maker, what)
        if kind[j] == HELIX and not BRepLib.BuildCurves3d_s(edge, _HELIX_TOL, MaxSegment=2000):
            raise ValueError(f"{what}: OCCT could not build the 3D curve of the helix")
        edges.append(edge)
    return _wire(edges, False)


def sweep_helix_spline(helix, profile):
    """Frenet sweep of a profile drawn on the XY plane along a HelixSpline.

    The profile is carried to the start with x -> N, y -> B, z -> T.  A profile that
    reaches past a centre of curvature (x >= 1/k) would sweep a self-intersecting solid:
    ``ValueError``.

    Parameters
    ----------
    helix : HelixSpline
    profile : OCP.TopoDS.TopoDS_Shape
        A face or closed wire on the XY plane.

    Returns
    -------
    OCP.TopoDS.TopoDS_Solid
    """
    return sweep_frenet(helix_spline_wire(helix), _start_profile(helix, profile))


def _start_profile(helix, profile):
    """The profile's face carried to the start of ``helix`` (x -> N, y -> B, z -> T)."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Trsf
    from OCP.TopLoc import TopLoc_Location

    face = _profile_face(profile)
    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(face, box, False, False)
    reach, k_max = box.Get()[3], float(np.max(helix.curvatures))
    if reach * k_max >= 1.0:
        raise ValueError(
            f"the profile reaches x = {reach:.4g} towards the centre of curvature, "
            f"beyond the smallest radius of curvature {1 / k_max:.4g}: the sweep would self-intersect"
        )
    t, n, _ = np.asarray(helix.frames[0], float)
    trsf = gp_Trsf()
    trsf.SetTransformation(gp_Ax3(gp_Pnt(*helix.start_points[0]), gp_Dir(*t), gp_Dir(*n)), gp_Ax3())
    return face.Moved(TopLoc_Location(trsf))


def circle_wire(radius):
    """``TopoDS_Wire`` of a circle of ``radius`` about the origin of the XY plane (a wire
    profile for ``sweep_helix_spline``)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeWire
    from OCP.gp import gp, gp_Circ

    if not float(radius) > 0:
        raise ValueError(f"profile radius must be > 0, got {shown(radius)}")
    return BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(gp_Circ(gp.XOY_s(), float(radius))).Edge()).Wire()


def helix_spline_shape(helix, wire_radius=None):
    """A circle of ``wire_radius`` swept along a HelixSpline (``TopoDS_Solid``: a spring),
    or without a radius its ``TopoDS_Wire``."""
    if not wire_radius:
        return helix_spline_wire(helix)
    return sweep_helix_spline(helix, circle_wire(wire_radius))


def _subshapes(shape, kind):
    from OCP.TopExp import TopExp_Explorer

    found = []
    explorer = TopExp_Explorer(shape, kind)
    while explorer.More():
        found.append(explorer.Current())
        explorer.Next()
    return found


def _profile_face(profile):
    """The planar face of a profile: a face, a closed wire or edges, or a compound of one."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeWire
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_WIRE
    from OCP.TopoDS import TopoDS

    faces, wires = _subshapes(profile, TopAbs_FACE), _subshapes(profile, TopAbs_WIRE)
    if len(faces) > 1 or (not faces and len(wires) > 1):
        raise ValueError("the profile must be a single face or closed wire")
    if faces:
        return TopoDS.Face_s(faces[0])
    if wires:
        return planar_face(TopoDS.Wire_s(wires[0]))
    maker = BRepBuilderAPI_MakeWire()
    for edge in _subshapes(profile, TopAbs_EDGE):
        maker.Add(TopoDS.Edge_s(edge))
    if not maker.IsDone():
        raise ValueError("the profile's edges do not form a wire")
    return planar_face(maker.Wire())


def frenet_pipe(spine, profile):
    """The built ``BRepOffsetAPI_MakePipe`` of a planar face along a wire, Frenet frame
    (its ``Pipe()`` maps spine edges to faces)."""
    from OCP.BRepOffsetAPI import BRepOffsetAPI_MakePipe
    from OCP.GeomFill import GeomFill_Trihedron

    pipe = BRepOffsetAPI_MakePipe(spine, profile, GeomFill_Trihedron.GeomFill_IsFrenet, False)
    pipe.Build()
    if not pipe.IsDone():
        raise ValueError("OCCT could not sweep the profile along the spine")
    return pipe


def sweep_frenet(spine, profile):
    """Solid swept by a planar face along a wire with a Frenet frame."""
    from OCP.BRepCheck import BRepCheck_Analyzer

    shape = frenet_pipe(spine, profile).Shape()
    if not BRepCheck_Analyzer(shape).IsValid():
        raise ValueError("OCCT could not sweep the profile along the spine")
    return shape


def greville(t, degree=3):
    """Greville abscissae of the full knot vector ``t``: len(t) - degree - 1 pole sites.

    Examples
    --------
    >>> (3 * greville([0, 0, 0, 0, 1, 2, 2, 2, 2])).round(12).tolist()
    [0.0, 1.0, 3.0, 5.0, 6.0]
    """
    return np.convolve(np.asarray(t, float)[1:-1], np.ones(degree) / degree, mode="valid")


def bspline_face(tx, ty, coefficients, degree=3):
    """``TopoDS_Face`` of the B-spline function z(x, y) with knots ``tx``, ``ty`` (full,
    end knots repeated) and ``coefficients`` (len(tx)-degree-1, len(ty)-degree-1), as
    scipy's FITPACK stores it.  Poles sit at the Greville abscissae, so the surface is
    (x, y, z(x, y)) with parameters (u, v) = (x, y) exactly.

    Parameters
    ----------
    tx, ty : ndarray
        Full knot vectors.
    coefficients : (len(tx) - degree - 1, len(ty) - degree - 1) ndarray
    degree : int

    Returns
    -------
    OCP.TopoDS.TopoDS_Face
    """
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt
    from OCP.TColgp import TColgp_Array2OfPnt
    from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal

    def knots(t):
        values, mults = np.unique(t, return_counts=True)
        kv, km = TColStd_Array1OfReal(1, len(values)), TColStd_Array1OfInteger(1, len(values))
        for i, (value, mult) in enumerate(zip(values.tolist(), mults.tolist()), 1):
            kv.SetValue(i, value)
            km.SetValue(i, mult)
        return kv, km

    c = np.asarray(coefficients, float)
    gx, gy = greville(tx, degree), greville(ty, degree)
    poles = TColgp_Array2OfPnt(1, len(gx), 1, len(gy))
    set_pole = poles.SetValue
    for i, (x, row) in enumerate(zip(gx.tolist(), c.tolist()), 1):
        for j, (y, z) in enumerate(zip(gy.tolist(), row), 1):
            set_pole(i, j, gp_Pnt(x, y, z))
    (ukv, ukm), (vkv, vkm) = knots(tx), knots(ty)
    surface = Geom_BSplineSurface(poles, ukv, vkv, ukm, vkm, degree, degree)
    return BRepBuilderAPI_MakeFace(surface, 1e-9).Face()


def interpolator_fit(interpolator, bounds, shape, tol, max_knots=1025, progress=None):
    """Adaptive least-squares B-spline (``geomspline.scattered.fit_bspline_surface``) within
    ``tol`` of ``interpolator`` over ``bounds``: fitted to the interpolator's data sites
    (``.xy``) inside the bounds and to its values on the knot grid, which starts as
    ``shape`` = (ny, nx) and is refined where the error is; checked between the samples.
    Returns the ``SurfaceFit`` (``deviation`` = the achieved maximum error).

    Parameters
    ----------
    interpolator : callable
        (q, 2) -> (q,).
    bounds : (xmin, xmax, ymin, ymax)
    shape : (ny, nx)
    tol : float
    max_knots : int
    progress : callable, optional
        ``progress(round, (nx, ny), deviation)`` after each refinement round.

    Returns
    -------
    geomspline.scattered.SurfaceFit

    Raises
    ------
    ValueError
        For bad bounds or tolerance; ``SurfaceToleranceError`` for ``tol`` not reached
        (or not reachable) within the limits of ``fit_bspline_surface``.

    Examples
    --------
    >>> import numpy as np
    >>> from geomspline.scattered import ThinPlateSpline, franke
    >>> xy = np.random.default_rng(1).random((200, 2))
    >>> fit = interpolator_fit(ThinPlateSpline(xy, franke(xy)), (0, 1, 0, 1), (33, 33), 1e-3)
    >>> fit.deviation <= 1e-3
    True
    """
    from ..scattered import fit_bspline_surface

    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a finite number > 0, got {shown(tol)}")
    ny, nx = (int(shape), int(shape)) if np.ndim(shape) == 0 else (int(n) for n in shape)
    if nx < 4 or ny < 4:
        raise ValueError(f"shape must be at least (4, 4), got {shown(shape)}")
    try:
        x0, x1, y0, y1 = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"bounds must be (xmin, xmax, ymin, ymax), got {shown(bounds)}") from None
    if not (np.isfinite([x0, x1, y0, y1]).all() and x0 < x1 and y0 < y1):
        raise ValueError(f"bounds must be finite with xmin < xmax and ymin < ymax, got {shown(bounds)}")
    sites = np.asarray(getattr(interpolator, "xy", np.empty((0, 2))), float).reshape(-1, 2)
    sites = sites[(sites[:, 0] >= x0) & (sites[:, 0] <= x1) & (sites[:, 1] >= y0) & (sites[:, 1] <= y1)]
    z = np.asarray(interpolator(sites), float).reshape(-1) if len(sites) else np.empty(0)
    return fit_bspline_surface(sites, z, tol, bounds=(x0, x1, y0, y1), start=(max(nx, ny) - 1) // 2,
                               max_knots=max_knots, function=interpolator, progress=progress)


def interpolator_face(interpolator, bounds, shape, tol, max_knots=1025):
    """Face of the bicubic B-spline surface of ``interpolator_fit``."""
    return fit_face(interpolator_fit(interpolator, bounds, shape, tol, max_knots))


def surface_spline(interpolator, bounds, shape, tol, max_knots=1025):
    """(tx, ty, coefficients) of ``interpolator_fit``: numpy and scipy only (the FreeCAD
    feature builds its own face from them)."""
    fit = interpolator_fit(interpolator, bounds, shape, tol, max_knots)
    return fit.tx, fit.ty, fit.c


def fit_face(fit):
    """Face of a ``SurfaceFit`` (``fit_bspline_surface`` / ``interpolator_fit``)."""
    return bspline_face(fit.tx, fit.ty, fit.c)


def fit_faces(fits):
    """One compound of the faces of ``SurfaceFit``s (the tiles of a ``TiledSurface``)."""
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    compound, builder = TopoDS_Compound(), BRep_Builder()
    builder.MakeCompound(compound)
    for fit in fits:
        builder.Add(compound, fit_face(fit))
    return compound
