"""Parametric GeomSpline features (``Part::FeaturePython`` proxies) and their makers.

Each proxy declares its properties (type, name, group, documentation, default),
rebuilds ``obj.Shape`` in ``execute()`` from its linked source, and on bad input
prints one line to the Report view, marks the object in error and keeps the
last good shape.  No GUI imports here, so ``freecadcmd`` can recompute.
"""

import FreeCAD
import numpy as np

from . import shapes, sources

__all__ = ["make_biarc_spline", "make_faired_spline", "make_arc_approximation",
           "make_helix_spline", "make_double_helix", "make_scattered_surface",
           "make_curvature_plot", "GeomSplineError"]


class GeomSplineError(RuntimeError):
    """Raised from execute() so that FreeCAD marks the feature in error."""


_SOURCE = ("App::PropertyLinkSubList", "Source", "Source",
           "Sketch, Draft wire, points object or vertices giving the points, in order", None)
_CLOSED = ("App::PropertyBool", "Closed", "Spline",
           "Closed curve: the last point joins the first", False)
_LAMBDA = ("App::PropertyFloat", "Lambda", "Spline",
           "Weight lambda > 1 of the optimal-tangent system (6.1.4); larger is stiffer", 1.5)
_OUTPUT = 8  # App::Prop_Output: setting it in execute() does not touch the object
_SEGMENTS = ("App::PropertyInteger", "SegmentCount", "Result", "Number of edges built", 0)


class _Feature:
    """Common part: properties, error handling, persistence."""

    ICON = ""
    PROPERTIES = ()
    OUTPUTS = (_SEGMENTS,)

    def __init__(self, obj):
        for props, attr in ((self.PROPERTIES, 0), (self.OUTPUTS, _OUTPUT)):
            for kind, name, group, doc, default in props:
                obj.addProperty(kind, name, group, doc, attr)
                if default is not None:
                    setattr(obj, name, default)
                if attr:
                    obj.setEditorMode(name, 1)   # read-only in the property editor
        obj.Proxy = self
        self.Type = type(self).__name__

    @classmethod
    def editable(cls):
        """Names of the parameters shown in the task panel."""
        return [p[1] for p in cls.PROPERTIES if not p[0].startswith("App::PropertyLink")]

    def execute(self, obj):
        try:
            shape = self.build(obj)
        except Exception as exc:  # every failure becomes one clear message
            text = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
            message = f"GeomSpline {obj.Label}: {text}"
            FreeCAD.Console.PrintError(message + "\n")
            raise GeomSplineError(message) from None
        obj.Shape = shape
        obj.SegmentCount = len(shape.Edges)

    def build(self, obj):
        raise NotImplementedError

    def dumps(self):
        return self.Type

    def loads(self, state):
        self.Type = state

    __getstate__ = dumps
    __setstate__ = loads


def _planar(obj):
    """Points of ``obj.Source`` in their plane: (xy (n, 2), placement)."""
    pts, _ = sources.source_points(obj.Source)
    placement = sources.plane_of(obj.Source, pts)
    return sources.to_plane(pts, placement, label=f"points of {obj.Source[0][0].Label}"), placement


def _tolerance(value, name="Tolerance"):
    value = float(value)
    if not value > 0:
        raise ValueError(f"{name} must be > 0, got {value:g}")
    return value


class BiarcSpline(_Feature):
    """G1 biarc spline (lines and arcs) through the source points (6.1)."""

    ICON = "BiarcSpline"
    PROPERTIES = (_SOURCE, _CLOSED, _LAMBDA)

    def build(self, obj):
        from geomspline.biarc import biarc_interpolate
        xy, placement = _planar(obj)
        spline = biarc_interpolate(xy, closed=obj.Closed, lam=obj.Lambda)
        return shapes.arc_spline_wire(spline, placement)


class FairedSpline(_Feature):
    """Biarc spline through the source points after fairing them within a tolerance (6.2)."""

    ICON = "FairedSpline"
    PROPERTIES = (
        _SOURCE, _CLOSED,
        ("App::PropertyLength", "Tolerance", "Fairing", "Largest allowed displacement of a point", 0.1),
        ("App::PropertyInteger", "Iterations", "Fairing", "Fairing sweeps; 0 lets the algorithm decide", 0),
        ("App::PropertyFloat", "Mu", "Fairing", "Step factor mu of each fairing sweep (0 < mu < 0.5)", 0.2),
        _LAMBDA,
        ("App::PropertyBool", "FixedEnds", "Fairing", "Keep the first and last points where they are", True),
    )
    OUTPUTS = (_SEGMENTS, ("App::PropertyLength", "MaxDisplacement", "Result",
                           "Largest distance a point was moved", 0.0))

    def build(self, obj):
        from geomspline.fairing import fair_points
        xy, placement = _planar(obj)
        fixed = (0, len(xy) - 1) if obj.FixedEnds and not obj.Closed else ()
        result = fair_points(xy, _tolerance(obj.Tolerance.Value), iterations=obj.Iterations or None,
                             mu=obj.Mu, lam=obj.Lambda, closed=obj.Closed, fixed=fixed)
        obj.MaxDisplacement = float(np.max(np.abs(result.displacement)))
        return shapes.arc_spline_wire(result.spline, placement)


class ArcApproximation(_Feature):
    """Fewest exact arcs and lines within a tolerance of the source points."""

    ICON = "ArcApproximation"
    PROPERTIES = (
        _SOURCE, _CLOSED,
        ("App::PropertyLength", "Tolerance", "Approximation", "Largest distance from a point to the arcs", 0.01),
        ("App::PropertyLength", "MinRadius", "Approximation", "Smallest arc radius; 0 for no limit", 0.0),
        ("App::PropertyLength", "MaxRadius", "Approximation",
         "Largest arc radius (flatter arcs become lines); 0 for no limit", 0.0),
    )

    def build(self, obj):
        from geomspline.approximate import approximate_arcs
        xy, placement = _planar(obj)
        spline = approximate_arcs(xy, _tolerance(obj.Tolerance.Value), closed=obj.Closed,
                                  min_radius=obj.MinRadius.Value or None,
                                  max_radius=obj.MaxRadius.Value or None)
        return shapes.arc_spline_wire(spline, placement)


class HelixSpline(_Feature):
    """Helix spline from curvature k(s) and torsion tau(s) expressions (6.3.2)."""

    ICON = "HelixSpline"
    PROPERTIES = (
        ("App::PropertyString", "Curvature", "Helix",
         "Curvature k(s) > 0 as an expression in arc length s (pi, sin, cos, exp, sqrt, ...)", "0.2"),
        ("App::PropertyString", "Torsion", "Helix", "Torsion tau(s) as an expression in s", "0.05"),
        ("App::PropertyLength", "Length", "Helix", "Total arc length", 60.0),
        ("App::PropertyInteger", "Segments", "Helix", "Number of constant-k, constant-tau helix segments", 12),
    )

    def build(self, obj):
        from geomspline.helix import helix_spline_from_natural
        from geomspline.expressions import compile_expression
        if obj.Segments < 1:
            raise ValueError(f"Segments must be >= 1, got {obj.Segments}")
        helix = helix_spline_from_natural(compile_expression(obj.Curvature),
                                          compile_expression(obj.Torsion),
                                          _tolerance(obj.Length.Value, "Length"), obj.Segments)
        wire = shapes.helix_spline_wire(helix)
        wire.Placement = obj.Placement
        return wire


class DoubleHelix(_Feature):
    """G1 double helix from the end of one edge to the end of another (6.4)."""

    ICON = "DoubleHelix"
    PROPERTIES = (
        ("App::PropertyLinkSubList", "Edges", "Source", "The two edges to join, in order", None),
        ("App::PropertyEnumeration", "FirstEnd", "Source", "End of the first edge to start from",
         ["End", "Start"]),
        ("App::PropertyEnumeration", "SecondEnd", "Source", "End of the second edge to arrive at",
         ["Start", "End"]),
        ("App::PropertyEnumeration", "Objective", "Helix",
         "What the free parameters minimise (see geomspline.double_helix)", ["normal", "fairness", "mixed"]),
        ("App::PropertyFloat", "Weight", "Helix", "Weight of the fairness term for 'mixed' (0..1)", 0.5),
    )

    def build(self, obj):
        from geomspline.double_helix import double_helix
        edges = [(o, s) for o, subs in obj.Edges for s in subs if s]
        if len(edges) != 2:
            raise ValueError(f"needs exactly 2 edges, got {len(edges)}")
        p1, t1 = sources.edge_end(*edges[0], obj.FirstEnd)
        p2, t2 = sources.edge_end(*edges[1], obj.SecondEnd)
        if obj.FirstEnd == "Start":     # leave the first edge, continuing away from it
            t1 = -t1
        if obj.SecondEnd == "End":      # arrive so as to run on along the second edge
            t2 = -t2
        helix = double_helix(p1, t1, p2, t2, objective=obj.Objective, weight=obj.Weight)
        return shapes.helix_spline_wire(helix)


class ScatteredSurface(_Feature):
    """B-spline face z = F(x, y) interpolating scattered points (Shepard or thin plate, 6.5)."""

    ICON = "ScatteredSurface"
    PROPERTIES = (
        ("App::PropertyLinkSubList", "Source", "Source", "Points object(s) or vertices with the data", None),
        ("App::PropertyEnumeration", "Method", "Surface", "Interpolation method", ["ThinPlate", "Shepard"]),
        ("App::PropertyFloat", "Power", "Surface", "Shepard: inverse-distance power (> 0)", 2.0),
        ("App::PropertyLength", "Radius", "Surface", "Shepard: support radius; 0 uses every point", 0.0),
        ("App::PropertyFloat", "Smoothing", "Surface", "Thin plate: smoothing (0 interpolates)", 0.0),
        ("App::PropertyInteger", "GridX", "Surface", "Surface grid samples along x", 20),
        ("App::PropertyInteger", "GridY", "Surface", "Surface grid samples along y", 20),
    )
    OUTPUTS = (_SEGMENTS, ("App::PropertyInteger", "PointCount", "Result", "Number of data points", 0))

    def build(self, obj):
        from geomspline.scattered import ShepardInterpolator, ThinPlateSpline
        pts, _ = sources.source_points(obj.Source)
        if min(obj.GridX, obj.GridY) < 4:
            raise ValueError(f"GridX and GridY must be >= 4, got {obj.GridX} and {obj.GridY}")
        if obj.Method == "Shepard":
            interp = ShepardInterpolator(pts[:, :2], pts[:, 2], power=obj.Power,
                                         radius=obj.Radius.Value or None)
        else:
            interp = ThinPlateSpline(pts[:, :2], pts[:, 2], smoothing=obj.Smoothing)
        x = np.linspace(pts[:, 0].min(), pts[:, 0].max(), obj.GridX)
        y = np.linspace(pts[:, 1].min(), pts[:, 1].max(), obj.GridY)
        if x[-1] - x[0] <= 0 or y[-1] - y[0] <= 0:
            raise ValueError("the points span no area in x and y")
        gx, gy = np.meshgrid(x, y, indexing="ij")
        z = np.asarray(interp(np.column_stack([gx.ravel(), gy.ravel()])), dtype=float).reshape(gx.shape)
        obj.PointCount = len(pts)
        return shapes.grid_face(x, y, z)


class CurvaturePlot(_Feature):
    """Curvature comb of a curve: teeth of length k * scale and the envelope of their tips."""

    ICON = "CurvaturePlot"
    PROPERTIES = (
        ("App::PropertyLink", "Source", "Source", "Object whose edges are plotted", None),
        ("App::PropertyInteger", "Samples", "Comb", "Teeth per edge", 16),
        ("App::PropertyFloat", "Scale", "Comb", "Tooth length per unit curvature; 0 picks one", 0.0),
    )
    OUTPUTS = (_SEGMENTS, ("App::PropertyFloat", "MaxCurvature", "Result",
                           "Largest curvature on the curve (1/mm)", 0.0))

    def build(self, obj):
        if obj.Source is None:
            raise ValueError("no source curve set")
        if obj.Samples < 1:
            raise ValueError(f"Samples must be >= 1, got {obj.Samples}")
        comb, k_max = shapes.curvature_comb(obj.Source.Shape, obj.Samples, obj.Scale)
        obj.MaxCurvature = k_max
        return comb


# -- makers ------------------------------------------------------------------------

def _links(source):
    """Accept an object, a (obj, subnames) pair or a list of either ("" = whole object)."""
    items = source if isinstance(source, list) else [source]
    return [(s, ("",)) if not isinstance(s, tuple)
            else (s[0], (s[1],) if isinstance(s[1], str) else tuple(s[1])) for s in items]


def _make(proxy_class, name, doc, **values):
    doc = doc or FreeCAD.ActiveDocument or FreeCAD.newDocument()
    obj = doc.addObject("Part::FeaturePython", name)
    proxy_class(obj)
    for key, value in values.items():
        if value is not None:
            setattr(obj, key, value)
    if FreeCAD.GuiUp:
        from .viewprovider import ViewProvider
        ViewProvider(obj.ViewObject, proxy_class.ICON)
    return obj


def _closed_default(links):
    """Closed when the source is one closed wire; bad sources are reported by execute()."""
    try:
        return sources.source_points(links)[1]
    except ValueError:
        return False


def make_biarc_spline(source, *, closed=None, lam=1.5, doc=None, name="BiarcSpline"):
    """BiarcSpline feature through the points of ``source`` (object, (obj, subs) or list)."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(BiarcSpline, name, doc, Source=links, Closed=closed, Lambda=lam)


def make_faired_spline(source, *, tolerance=0.1, iterations=0, mu=0.2, lam=1.5, fixed_ends=True,
                       closed=None, doc=None, name="FairedSpline"):
    """FairedSpline feature: fair the source points within ``tolerance``, then a biarc spline."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(FairedSpline, name, doc, Source=links, Closed=closed, Tolerance=tolerance,
                 Iterations=iterations, Mu=mu, Lambda=lam, FixedEnds=fixed_ends)


def make_arc_approximation(source, *, tolerance=0.01, min_radius=0.0, max_radius=0.0, closed=None,
                           doc=None, name="ArcApproximation"):
    """ArcApproximation feature: few arcs and lines within ``tolerance`` of the source points."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(ArcApproximation, name, doc, Source=links, Closed=closed, Tolerance=tolerance,
                 MinRadius=min_radius, MaxRadius=max_radius)


def make_helix_spline(curvature="0.2", torsion="0.05", length=60.0, segments=12, *, doc=None,
                      name="HelixSpline"):
    """HelixSpline feature from curvature and torsion expressions in arc length s."""
    return _make(HelixSpline, name, doc, Curvature=curvature, Torsion=torsion, Length=length,
                 Segments=segments)


def make_double_helix(first, second, *, first_end="End", second_end="Start", objective="normal",
                      weight=0.5, doc=None, name="DoubleHelix"):
    """DoubleHelix feature joining edge ``first`` = (obj, "EdgeN") to edge ``second``."""
    return _make(DoubleHelix, name, doc, Edges=[first, second], FirstEnd=first_end,
                 SecondEnd=second_end, Objective=objective, Weight=weight)


def make_scattered_surface(source, *, method="ThinPlate", power=2.0, radius=0.0, smoothing=0.0,
                           grid=(20, 20), doc=None, name="ScatteredSurface"):
    """ScatteredSurface feature: a B-spline face through scattered points z = F(x, y)."""
    return _make(ScatteredSurface, name, doc, Source=_links(source), Method=method, Power=power,
                 Radius=radius, Smoothing=smoothing, GridX=grid[0], GridY=grid[1])


def make_curvature_plot(source, *, samples=16, scale=0.0, doc=None, name="CurvaturePlot"):
    """CurvaturePlot feature: the curvature comb of ``source``'s edges."""
    return _make(CurvaturePlot, name, doc, Source=source, Samples=samples, Scale=scale)
