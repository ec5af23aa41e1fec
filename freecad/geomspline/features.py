"""Parametric GeomSpline features (``Part::FeaturePython`` proxies) and their makers.

Each proxy declares its properties (type, name, group, documentation, default; the
method options come from ``geomspline.options``, as for the command line and build123d),
rebuilds ``obj.Shape`` in ``execute()`` from its linked source, and on bad input reports
one line, marks the object in error and keeps the last good shape.  Documents saved
without the GUI or by an older version are migrated in ``onDocumentRestored``;
``onChanged`` hides the properties that do not apply.  No GUI imports here, so
``freecadcmd`` can recompute.
"""

import sys

import FreeCAD
import numpy as np

from geomspline.options import OPTIONS, option

from . import shapes, sources

__all__ = ["make_biarc_spline", "make_faired_spline", "make_arc_approximation",
           "make_helix_spline", "make_double_helix", "make_scattered_surface",
           "make_curvature_plot", "GeomSplineError"]

# FreeCAD 1.0 and later print "<Label>: <message>" for a feature whose execute() raises;
# 0.20 prints only the traceback, so there the feature prints its own line first
_FREECAD_REPORTS = int(FreeCAD.Version()[0]) >= 1


class GeomSplineError(RuntimeError):
    """Raised from execute() so that FreeCAD marks the feature in error."""


_TYPES = {"length": "App::PropertyLength", "angle": "App::PropertyAngle", "float": "App::PropertyFloat",
          "int": "App::PropertyInteger",
          "bool": "App::PropertyBool", "choice": "App::PropertyEnumeration"}
_NONE = {"int": "0: automatic", "length": "0: none"}   # how a None default reads in a property
SURFACE_METHODS = {"tps": "ThinPlate", "shepard": "Shepard"}   # enumeration labels (0.1 names)


def _opt(method, key, group, *, choices=None):
    """Property row of the library option ``key`` of ``method`` (``geomspline.options``)."""
    o = option(method, key)
    doc = f"{o.doc} ({o.range_text()}" + (f"; {_NONE[o.kind]})" if o.initial is None else ")")
    if o.kind == "choice":
        return (_TYPES[o.kind], o.prop, group, doc, list(choices or o.choices))
    return (_TYPES[o.kind], o.prop, group, doc, 0 if o.initial is None else o.initial)


def _value(obj, method, key):
    """Library value of a property: quantities as floats, 0 as None where None is the default."""
    o = option(method, key)
    v = getattr(obj, o.prop)
    v = getattr(v, "Value", v)
    return None if o.default is None and o.start is None and not v else v


_SOURCE = ("App::PropertyLinkSubList", "Source", "Source",
           "Sketch, Draft wire, points object or vertices giving the points, in order", None)
_CLOSED = ("App::PropertyBool", "Closed", "Spline",
           "Closed curve: the last point joins the first", False)
_OUTPUT = 8  # App::Prop_Output: setting it in execute() does not touch the object
_SEGMENTS = ("App::PropertyInteger", "SegmentCount", "Result", "Number of edges built", 0)
_POINTS = ("App::PropertyInteger", "PointCount", "Result", "Number of source points", 0)
_LINES_ARCS = (("App::PropertyInteger", "Lines", "Result", "Straight segments built", 0),
               ("App::PropertyInteger", "Arcs", "Result", "Circular arcs built", 0))


def _text(quantity):
    """A length in the user's unit schema, unless its rounding hides the value (then mm)."""
    v = float(quantity.Value)
    shown = quantity.UserString
    try:
        back = FreeCAD.Units.Quantity(shown).getValueAs("mm").Value
    except Exception:
        back = None
    return shown if back is not None and abs(back - v) <= 0.01 * abs(v) else f"{v:.3g} mm"


def _count_kinds(obj, spline):
    straight = np.abs(np.asarray(spline.curvatures)) * np.asarray(spline.lengths) < 1e-12
    obj.Lines, obj.Arcs = int(straight.sum()), int((~straight).sum())


def _missing_module(exc):
    """One line for a Python package FreeCAD's Python lacks (Debian's FreeCAD 1.1 has no scipy)."""
    name = (exc.name or str(exc)).split(".")[0]
    return (f"the Python package '{name}' is missing from FreeCAD's Python {sys.version.split()[0]}: "
            f"install it (Debian/Ubuntu: apt install python3-{name}; otherwise pip install {name} "
            "for that Python, or the Addon Manager's Python dependencies)")


class _Feature:
    """Common part: properties, migration, error handling, persistence."""

    ICON = ""
    METHOD = None      # the key of geomspline.options.OPTIONS its parameters come from
    PROPERTIES = ()
    OUTPUTS = (_SEGMENTS,)

    @classmethod
    def option_of(cls, prop):
        """The ``geomspline.options.Option`` behind property ``prop`` (None if none)."""
        return next((o for o in OPTIONS.get(cls.METHOD, ()) if o.prop == prop), None)

    def __init__(self, obj):
        obj.Proxy = self
        self.Type = type(self).__name__
        self._add_properties(obj)
        self._update_modes(obj)

    def _add_properties(self, obj):
        """Add every declared property ``obj`` lacks; returns the names added."""
        added = []
        for props, attr in ((self.PROPERTIES, 0), (self.OUTPUTS, _OUTPUT)):
            for kind, name, group, doc, default in props:
                if name in obj.PropertiesList:
                    continue
                obj.addProperty(kind, name, group, doc, attr)
                added.append(name)
                if default is not None:
                    setattr(obj, name, default)
                if attr:
                    obj.setEditorMode(name, 1)   # read-only in the property editor
        return added

    def onDocumentRestored(self, obj):
        """Migrate a feature saved by an older version (or without the GUI): add the new
        properties with their defaults, carry renamed ones over (``migrate``), and set
        which properties show."""
        self.Type = type(self).__name__
        self._add_properties(obj)
        self.migrate(obj)
        self._update_modes(obj)
        if FreeCAD.GuiUp and getattr(obj.ViewObject, "Proxy", None) is None:   # saved by freecadcmd
            from .viewprovider import ViewProvider
            ViewProvider(obj.ViewObject, self.ICON)

    def migrate(self, obj):
        """Carry properties an older version named differently over to the current ones."""

    def onChanged(self, obj, prop):
        if prop in self.MODE_TRIGGERS:
            self._update_modes(obj)

    MODE_TRIGGERS = ()

    def hidden(self, obj):
        """Names of the parameters that do not apply with the current settings."""
        return set()

    def _update_modes(self, obj):
        names = {p[1] for p in self.PROPERTIES}
        if not names <= set(obj.PropertiesList):
            return   # still being built (onChanged during __init__)
        hide = self.hidden(obj)
        for name in names:
            obj.setEditorMode(name, 2 if name in hide else 0)

    @classmethod
    def editable(cls, obj=None):
        """Names of the parameters shown in the task panel (those that apply to ``obj``)."""
        hide = cls.hidden(obj.Proxy, obj) if obj is not None else set()
        return [p[1] for p in cls.PROPERTIES if not p[0].startswith("App::PropertyLink") and p[1] not in hide]

    def execute(self, obj):
        try:
            shape = self.build(obj)
        except Exception as exc:  # every failure becomes one clear message
            if isinstance(exc, ImportError):
                text = _missing_module(exc)
            elif isinstance(exc, ValueError):
                text = str(exc)
            else:
                text = f"{type(exc).__name__}: {exc}"
            if _FREECAD_REPORTS:         # FreeCAD prints "<Label>: <message>"
                raise GeomSplineError(f"GeomSpline: {text}") from None
            message = f"GeomSpline {obj.Label}: {text}"
            FreeCAD.Console.PrintError(message + "\n")
            raise GeomSplineError(message) from None
        obj.Shape = shape
        obj.SegmentCount = len(shape.Edges)

    def build(self, obj):
        raise NotImplementedError

    def summary(self, obj):
        """The result in words, one line (the task panel shows it)."""
        return f"{obj.SegmentCount} segments"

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


_LAMBDA = _opt("biarc", "lam", "Spline")


class BiarcSpline(_Feature):
    """G1 biarc spline (lines and arcs) through the source points (6.1)."""

    ICON = "BiarcSpline"
    METHOD = "biarc"
    PROPERTIES = (_SOURCE, _CLOSED, _LAMBDA)
    OUTPUTS = (_SEGMENTS, _POINTS, *_LINES_ARCS)

    def build(self, obj):
        from geomspline.biarc import biarc_interpolate
        xy, placement = _planar(obj)
        spline = biarc_interpolate(xy, closed=obj.Closed, lam=obj.Lambda)
        obj.PointCount = len(xy)
        _count_kinds(obj, spline)
        return shapes.arc_spline_wire(spline, placement)

    def summary(self, obj):
        return f"{obj.PointCount} points -> {obj.SegmentCount} segments ({obj.Lines} lines, {obj.Arcs} arcs)"


class FairedSpline(_Feature):
    """Biarc spline through the source points after fairing them within a tolerance (6.2)."""

    ICON = "FairedSpline"
    METHOD = "fair"
    PROPERTIES = (
        _SOURCE, _CLOSED, _opt("fair", "tol", "Fairing"), _opt("fair", "iterations", "Fairing"),
        _opt("fair", "mu", "Fairing"), _LAMBDA, _opt("fair", "fixed_ends", "Fairing"),
    )
    MODE_TRIGGERS = ("Closed",)

    def hidden(self, obj):
        return {"FixedEnds"} if obj.Closed else set()
    OUTPUTS = (_SEGMENTS, _POINTS,
               ("App::PropertyLength", "MaxDisplacement", "Result", "Largest distance a point was moved", 0.0),
               ("App::PropertyInteger", "InflectionsBefore", "Result", "Inflections of the source points", 0),
               ("App::PropertyInteger", "InflectionsAfter", "Result", "Inflections of the faired points", 0),
               ("App::PropertyFloat", "RoughnessBefore", "Result",
                "Curvature variation E_crv (6.1.3) of the source points", 0.0),
               ("App::PropertyFloat", "RoughnessAfter", "Result",
                "Curvature variation E_crv (6.1.3) of the faired points", 0.0))

    def summary(self, obj):
        return (f"{obj.PointCount} points moved at most {_text(obj.MaxDisplacement)} "
                f"(tolerance {_text(obj.Tolerance)}); inflections {obj.InflectionsBefore} -> "
                f"{obj.InflectionsAfter}; curvature variation {obj.RoughnessBefore:.3g} -> {obj.RoughnessAfter:.3g}; "
                f"{obj.SegmentCount} segments")

    def build(self, obj):
        from geomspline.fairing import curvature_roughness, fair_points
        xy, placement = _planar(obj)
        fixed = (0, len(xy) - 1) if obj.FixedEnds and not obj.Closed else ()
        result = fair_points(xy, _tolerance(obj.Tolerance.Value), iterations=_value(obj, "fair", "iterations"),
                             mu=obj.Mu, lam=obj.Lambda, closed=obj.Closed, fixed=fixed)
        obj.MaxDisplacement = float(np.max(np.abs(result.displacement)))
        obj.PointCount = len(xy)
        obj.InflectionsBefore, obj.InflectionsAfter = result.inflections_before, result.inflections_after
        obj.RoughnessBefore = curvature_roughness(xy, closed=obj.Closed)
        obj.RoughnessAfter = result.history[-1].roughness
        return shapes.arc_spline_wire(result.spline, placement)


class ArcApproximation(_Feature):
    """Fewest exact arcs and lines within a tolerance of the source points."""

    ICON = "ArcApproximation"
    METHOD = "approx"
    PROPERTIES = (
        _SOURCE, _CLOSED,
        *(_opt("approx", key, "Approximation")
          for key in ("tol", "min_radius", "max_radius", "min_length", "reference", "corner_angle")),
    )

    def build(self, obj):
        from geomspline.approximate import approximate_arcs
        xy, placement = _planar(obj)
        spline = approximate_arcs(xy, _tolerance(obj.Tolerance.Value), closed=obj.Closed,
                                  **{k: _value(obj, "approx", k) for k in ("min_radius", "max_radius", "min_length",
                                                                           "reference", "corner_angle")})
        obj.PointCount = len(xy)
        obj.Deviation = spline.max_deviation
        obj.Corners = len(spline.corners)
        _count_kinds(obj, spline)
        return shapes.arc_spline_wire(spline, placement)

    OUTPUTS = (_SEGMENTS, _POINTS, *_LINES_ARCS,
               ("App::PropertyInteger", "Corners", "Result", "Sharp corners kept", 0),
               ("App::PropertyLength", "Deviation", "Result",
                "Certified largest distance between the points' polyline and the arcs", 0.0))

    def summary(self, obj):
        return (f"{obj.PointCount} points -> {obj.SegmentCount} segments ({obj.Lines} lines, {obj.Arcs} arcs, "
                f"{obj.Corners} corners); certified deviation {_text(obj.Deviation)} "
                f"(tolerance {_text(obj.Tolerance)})")


class HelixSpline(_Feature):
    """Helix spline from curvature k(s) and torsion tau(s) expressions (6.3.2)."""

    ICON = "HelixSpline"
    METHOD = "helix"
    PROPERTIES = (
        ("App::PropertyString", "Curvature", "Helix",
         "Curvature k(s) > 0 as an expression in arc length s (pi, sin, cos, exp, sqrt, ...)", "0.2"),
        ("App::PropertyString", "Torsion", "Helix", "Torsion tau(s) as an expression in s", "0.05"),
        _opt("helix", "length", "Helix"), _opt("helix", "segments", "Helix"), _opt("helix", "graded", "Helix"),
    )

    OUTPUTS = (_SEGMENTS, ("App::PropertyLength", "ErrorEstimate", "Result",
                           "Largest distance from a helix spline of 8 times more segments", 0.0))

    def summary(self, obj):
        return f"{obj.SegmentCount} helix segments; error estimate {_text(obj.ErrorEstimate)}"

    def build(self, obj):
        from geomspline.expressions import compile_expression
        if obj.Segments < 1:
            raise ValueError(f"Segments must be >= 1, got {obj.Segments}")
        from types import SimpleNamespace

        from geomspline.helix import natural_helix as helix_run
        equations = SimpleNamespace(k=compile_expression(obj.Curvature), tau=compile_expression(obj.Torsion))
        helix, obj.ErrorEstimate = helix_run(equations, _tolerance(obj.Length.Value, "Length"), obj.Segments,
                                             obj.Graded)
        wire = shapes.helix_spline_wire(helix)
        wire.Placement = obj.Placement
        return wire


class DoubleHelix(_Feature):
    """G1 double helix from the end of one edge to the end of another (6.4)."""

    ICON = "DoubleHelix"
    METHOD = "double_helix"
    PROPERTIES = (
        ("App::PropertyLinkSubList", "Edges", "Source", "The two edges to join, in order", None),
        ("App::PropertyEnumeration", "FirstEnd", "Source", "End of the first edge to start from",
         ["End", "Start"]),
        ("App::PropertyEnumeration", "SecondEnd", "Source", "End of the second edge to arrive at",
         ["Start", "End"]),
        _opt("double_helix", "objective", "Helix"), _opt("double_helix", "weight", "Helix"),
    )
    MODE_TRIGGERS = ("Objective",)

    def hidden(self, obj):
        return set() if obj.Objective == "mixed" else {"Weight"}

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
    """B-spline face z = F(x, y) within a tolerance of the interpolant of scattered points
    (thin plate 6.5.4 or Shepard 6.5.2): the interpolator and surface refinement of the
    command line and build123d."""

    ICON = "ScatteredSurface"
    METHOD = "surface"
    PROPERTIES = (
        ("App::PropertyLinkSubList", "Source", "Source", "Points object(s) or vertices with the data", None),
        _opt("surface", "method", "Surface", choices=SURFACE_METHODS.values()),
        *(_opt("surface", key, "Surface") for key in ("power", "radius", "smoothing", "grid", "tol")),
    )
    OUTPUTS = (_SEGMENTS, ("App::PropertyInteger", "PointCount", "Result", "Number of data points", 0),
               ("App::PropertyLength", "DataDeviation", "Result",
                "Largest distance of the interpolant from the data heights", 0.0),
               ("App::PropertyInteger", "Poles", "Result", "Poles of the B-spline surface", 0))
    def migrate(self, obj):
        # geomspline 0.1 sampled a fixed, unrefined GridX x GridY grid: the larger starts the refinement
        if "GridX" in obj.PropertiesList:
            obj.Grid = max(4, obj.GridX, obj.GridY)
            obj.removeProperty("GridX")
            obj.removeProperty("GridY")

    MODE_TRIGGERS = ("Method",)

    def summary(self, obj):
        return (f"{obj.PointCount} data points; interpolant {_text(obj.DataDeviation)} from the data; "
                f"surface within {_text(obj.SurfaceTolerance)} of it, {obj.Poles} poles")

    def hidden(self, obj):
        return {"Smoothing"} if obj.Method == "Shepard" else {"Power", "Radius"}

    def build(self, obj):
        from types import SimpleNamespace

        from geomspline.cad.occ import surface_spline
        from geomspline.scattered import make_interpolator
        pts, _ = sources.source_points(obj.Source)
        if len(pts) < 3:
            raise ValueError(f"needs at least 3 data points, got {len(pts)}")
        for key in ("power", "smoothing", "grid", "tol"):
            option("surface", key).check(_value(obj, "surface", key))
        bounds = (pts[:, 0].min(), pts[:, 0].max(), pts[:, 1].min(), pts[:, 1].max())
        if bounds[1] - bounds[0] <= 0 or bounds[3] - bounds[2] <= 0:
            raise ValueError("the points span no area in x and y")
        method = {label: key for key, label in SURFACE_METHODS.items()}[obj.Method]
        interp = make_interpolator(pts, SimpleNamespace(method=method, power=obj.Power, smoothing=obj.Smoothing,
                                                        radius=_value(obj, "surface", "radius")))
        tx, ty, c = surface_spline(interp, bounds, (obj.Grid, obj.Grid), obj.SurfaceTolerance.Value)
        obj.PointCount = len(pts)
        obj.DataDeviation = float(np.max(np.abs(interp(pts[:, :2]) - pts[:, 2])))
        obj.Poles = int(np.size(c))
        return shapes.bspline_function_face(tx, ty, c)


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

    def summary(self, obj):
        return f"largest curvature {obj.MaxCurvature:.4g} /mm (radius {1 / obj.MaxCurvature:.4g} mm)" \
            if obj.MaxCurvature > 0 else "the curve is straight"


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


def make_biarc_spline(source, *, closed=None, lam=option("biarc", "lam").default, doc=None, name="BiarcSpline"):
    """BiarcSpline feature through the points of ``source`` (object, (obj, subs) or list)."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(BiarcSpline, name, doc, Source=links, Closed=closed, Lambda=lam)


def make_faired_spline(source, *, tolerance=0.1, iterations=0, mu=option("fair", "mu").default,
                       lam=option("fair", "lam").default, fixed_ends=option("fair", "fixed_ends").default,
                       closed=None, doc=None, name="FairedSpline"):
    """FairedSpline feature: fair the source points within ``tolerance``, then a biarc spline."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(FairedSpline, name, doc, Source=links, Closed=closed, Tolerance=tolerance,
                 Iterations=iterations, Mu=mu, Lambda=lam, FixedEnds=fixed_ends)


def make_arc_approximation(source, *, tolerance=0.01, min_radius=0.0, max_radius=0.0, min_length=0.0,
                           closed=None, doc=None, name="ArcApproximation"):
    """ArcApproximation feature: few arcs and lines within ``tolerance`` of the source points."""
    links = _links(source)
    closed = _closed_default(links) if closed is None else closed
    return _make(ArcApproximation, name, doc, Source=links, Closed=closed, Tolerance=tolerance,
                 MinRadius=min_radius, MaxRadius=max_radius, MinLength=min_length)


def make_helix_spline(curvature="0.2", torsion="0.05", length=60.0, segments=12, *, graded=False, doc=None,
                      name="HelixSpline"):
    """HelixSpline feature from curvature and torsion expressions in arc length s."""
    return _make(HelixSpline, name, doc, Curvature=curvature, Torsion=torsion, Length=length,
                 Segments=segments, Graded=graded)


def make_double_helix(first, second, *, first_end="End", second_end="Start", objective="normal",
                      weight=0.5, doc=None, name="DoubleHelix"):
    """DoubleHelix feature joining edge ``first`` = (obj, "EdgeN") to edge ``second``."""
    return _make(DoubleHelix, name, doc, Edges=[first, second], FirstEnd=first_end,
                 SecondEnd=second_end, Objective=objective, Weight=weight)


def make_scattered_surface(source, *, method="ThinPlate", power=2.0, radius=0.0, smoothing=0.0,
                           grid=option("surface", "grid").default, tolerance=option("surface", "tol").default,
                           doc=None, name="ScatteredSurface"):
    """ScatteredSurface feature: a B-spline face through scattered points z = F(x, y)."""
    return _make(ScatteredSurface, name, doc, Source=_links(source), Method=SURFACE_METHODS.get(method, method),
                 Power=power, Radius=radius, Smoothing=smoothing, Grid=grid, SurfaceTolerance=tolerance)


def make_curvature_plot(source, *, samples=16, scale=0.0, doc=None, name="CurvaturePlot"):
    """CurvaturePlot feature: the curvature comb of ``source``'s edges."""
    return _make(CurvaturePlot, name, doc, Source=source, Samples=samples, Scale=scale)
